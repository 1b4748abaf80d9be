"""Claim 7, reduced: the uncoordinated plan's tool path is not the coordinated one and moves
with a joint's speed setting, the time-coordinated plan is predictable; but with independent
PD servos both closed-loop paths move with the servo gain (the waist's coupling torques),
which a model-based controller removes; neither follows the Cartesian straight line.  With
step commands (Figure 1's mechanism) the path depends on the stiff servos' gains more than
the time-coordinated planned path does, and strays further from joint interpolation; the
step-commanded drives saturate, the planned ones stay within their limits."""

import pytest

# About 8-11 s each (a real analysis, reduced): `make test-fast` leaves them out.
pytestmark = pytest.mark.slow


def test_uncoordinated_plan_is_uncontrolled_and_pd_paths_move_with_gain(quick_analysis, tmp_path):
    r = quick_analysis("coordinated_motion", tmp_path)
    gains = r.parameters.gains_rad_per_s
    w3, w15 = gains.index(3.0), gains.index(15.0)
    for label in ("trallfa", "puma560"):
        arm = r.arm(label)
        runs = arm.schedules
        assert {run.schedule for run in runs} == {"uncoordinated", "simultaneous"}
        unc, sim = arm.schedule("uncoordinated"), arm.schedule("simultaneous")
        # The plan: uncoordinated leaves joint interpolation and moves with the waist's setting.
        assert (
            unc.reference_from_joint_interpolation_mm
            > 3 * sim.reference_from_joint_interpolation_mm
        )
        assert unc.waist_setting_path_change_mm > 3 * sim.waist_setting_path_change_mm
        assert sim.waist_setting_path_change_mm < 10.0
        # Closed loop, PD servos: the path moves with the gain under both schedules ...
        for run in runs:
            assert run.path_change_with_gain_mm > 20.0
            assert run.from_reference_mm[w3] > 2 * run.from_reference_mm[w15]
            assert run.mixed_gains_path_change_mm > 10.0
            assert run.mixed_gains_path_change_mm == max(run.mixed_from_uniform_mm)
            # ... not under computed torque: the lag and the coupling are the servos'.
            assert run.comparison_path_change_with_gain_mm < 0.1 * run.path_change_with_gain_mm
            # Joint-space motion is far from the Cartesian straight line.
            assert run.line_max_mm[w15] > 100.0
        # The change with gain: on trallfa a waist-only move bends the arm joints under PD
        # (the coupling torques); on the PUMA the waist's Coulomb friction stalls it at
        # 3 rad/s (a dead band of friction / Kp), so the low-gain move ends far short.
        waist = arm.waist_only
        step, planned = arm.command("step"), arm.command("planned")
        if label == "trallfa":
            assert waist.arm_joint_error_max_rad[waist.gains_rad_per_s.index(3.0)] > 0.05
        else:
            assert waist.stall_band_gain_rad_per_s == 3.0 and waist.stall_band_rad > 0.3
            assert planned.run_arrival_error_mm[planned.uniform(3.0)] > 100.0
            assert planned.run_arrival_error_mm[planned.uniform(15.0)] < 5.0
        assert waist.path_change_with_gain_mm > 0.5 * sim.path_change_with_gain_mm
        # Step commands against the planned profile, at the stiff end (12 -> 15 rad/s) and
        # with an unequal stiff gain (elbow 9 rad/s): the step path moves more with the gain.
        assert step.gains_rad_per_s[-2:] == (12.0, 15.0)
        assert step.stiff_path_change_mm == step.neighbour_change_mm[-1]
        assert step.stiff_path_change_mm > 1.5 * planned.stiff_path_change_mm
        assert planned.stiff_path_change_mm < 10.0  # the planned path settles
        assert step.mixed_gains_path_change_mm > planned.mixed_gains_path_change_mm
        top = step.uniform(15.0)
        assert (
            step.from_joint_interpolation_mm[top] > 1.5 * planned.from_joint_interpolation_mm[top]
        )
        # Labelled honestly: stiff step commands saturate the drives, the plan does not.
        assert not step.within_limits[top]
        assert planned.runs_within_drive_limits == planned.runs == len(planned.run_names())
    # findings.json's numbers are the typed fields under their keys.
    assert (
        r.numbers["trallfa_step_stiff_path_change_mm"]
        == r.arm("trallfa").command("step").stiff_path_change_mm
    )
    for name in (
        "tool_paths_trallfa.png",
        "deviation_vs_gain.png",
        "path_sensitivity.png",
        "step_commands.png",
    ):
        assert (tmp_path / name).stat().st_size > 1000


def test_distance_from_a_polyline_by_hand_in_blocks(monkeypatch):
    """Points above an L-shaped polyline (0,0,0)-(1,0,0)-(1,1,0), taken a few per block:
    each distance is the hand value (height over a leg, or to the corner or an end)."""
    import numpy as np

    from optimisation.analyses.coordinated_motion import paths

    monkeypatch.setattr(paths, "POLYLINE_BLOCK_PAIRS", 4)  # 2 segments: 2 points a block
    line = np.array([[0.0, 0, 0], [1, 0, 0], [1, 1, 0]])
    points = np.array(
        [[0.5, 0, 2], [1, 0.5, 3], [-3, 0, 4], [1, 5, 0], [2, -1, 0], [0.25, 0.5, 0], [1, 1, 1]]
    )
    want = [2.0, 3.0, 5.0, 4.0, np.sqrt(2.0), 0.5, 1.0]
    np.testing.assert_allclose(paths.point_to_polyline_m(points, line), want, rtol=1e-15)


def test_polyline_search_near_each_point_is_the_pass_over_every_segment(monkeypatch):
    """On a long polyline (a helix of 400 segments, some of zero length) the distances
    searched near each point are bit for bit those of the pass over every segment, for
    points on the vertices, near the line and far from it."""
    import numpy as np

    from optimisation.analyses.coordinated_motion import paths

    t = np.linspace(0.0, 1.0, 401)[:, None]
    line = np.hstack([np.cos(6 * t), np.sin(6 * t), 0.3 * t])
    line[100:104] = line[100]
    rng = np.random.default_rng(7)
    picks = line[rng.integers(0, len(line), 600)]
    points = np.concatenate(
        [picks[:200], picks[200:400] + rng.normal(0, 1e-3, (200, 3)), picks[400:] * 3.0]
    )
    assert len(line) - 1 > paths.POLYLINE_SEARCH_SEGMENTS
    searched = paths.point_to_polyline_m(points, line)
    monkeypatch.setattr(paths, "POLYLINE_SEARCH_SEGMENTS", len(line))
    every = paths.point_to_polyline_m(points, line)
    assert np.array_equal(searched.view(np.int64), every.view(np.int64))
    assert searched[:200].max() < 1e-15 and searched[400:].min() > 0.1
