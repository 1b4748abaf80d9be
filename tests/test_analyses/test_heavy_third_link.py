"""Claim 2, reduced: under max_bandwidth tuning a heavier, re-balanced third link forbids
a stiffer servo within the same drives (the largest feasible w falls with link mass, and
at twice the preset's mass no servo holds the payload), while the payload becomes a
smaller relative change of the arm's inertia; the confound shown beside it: with a fixed
bandwidth the settled error falls as 1/Kp, with fixed gains it stays put, and the extra
mass costs power, energy and drive torque."""

import itertools

import numpy as np
import pytest
from helpers.factories import preset

from design import balanced
from design.loader import ROOT
from design.space import set_field
from design.task import load_task
from optimisation.analyses.heavy_third_link.relative import relative_change
from optimisation.metrics.coupling import actuated_inertia, workspace_grid

TASKS = {"trallfa": "machining_cell.yaml", "puma560": "machining_cell_puma560.yaml"}


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    """The quick analysis, run once for this module's tests, and its output folder."""
    from conftest import quick_analysis

    out = tmp_path_factory.mktemp("heavy_third_link")
    return quick_analysis("heavy_third_link", out), out


@pytest.mark.slow
def test_heavy_third_link_forbids_a_stiffer_servo(quick):
    r, tmp_path = quick
    for arm, p, pb in (("trallfa", 10, 5.0), ("puma560", 4, 2.5)):
        a = next(x for x in r.arms if x.label == arm)
        at = {f: i for i, f in enumerate(a.bandwidth.factors)}
        s = a.bandwidth.series[pb]
        # max_bandwidth (the test): the stiffest feasible servo gets softer with link
        # mass, and the 2x link has none for the payload range.
        w = [s["w"][at[f]] for f in (0.5, 1.0)]
        assert None not in w and w[0] >= w[1]
        feasible = [(f, s["w"][i]) for f, i in at.items() if s["w"][i] is not None]
        assert all(w1 <= w0 for (_, w0), (_, w1) in itertools.pairwise(feasible))
        assert s["w"][at[2.0]] is None
        assert max(f for f, _ in feasible) < 2.0
        assert a.bandwidth.heaviest_feasible_factor(pb) == max(f for f, _ in feasible)
        # Every chosen servo is within the drives' limits in its own closed loop.
        for f in (0.5, 1.0):
            assert s["within_drive_limits"][at[f]] == 1.0
        # The best link for the payload (least settled error, settled) is not a heavy one.
        settled = [(s["settled_error_max_mm"][at[f]], f) for f, _ in feasible]
        best = min((e, f) for e, f in settled if s["settled"][at[f]] >= 1.0)[1]
        assert best < 2.0
        # The relative reading: the payload's share of the inertia falls with link mass.
        factors = [m / a.link3_mass_kg for m in a.masses_kg]
        k1, k2 = (min(range(len(factors)), key=lambda k: abs(factors[k] - x)) for x in (1, 2))
        for j in ("shoulder", "elbow"):
            rise = a.relative[f"inertia_rise_{j}"]
            assert rise[k2] < rise[k1]
            assert all(np.diff(rise) <= 1e-12)
            assert a.relative_at_compared(f"inertia_rise_{j}") == (rise[k1], rise[k2])
            assert a.relative_falls_with_mass(f"inertia_rise_{j}")
        # The confound: re-tuned gains (Kp = M w^2) cut the settled error as Kp rises ...
        assert a.compared_factor == 2.0
        assert a.error_ratio("tuned", p) < 0.85
        assert min(a.tuned_kp_ratio[1:]) > 1.2
        # ... fixed gains leave the payload's gravity torque, so its settled error, alone.
        assert abs(a.error_ratio("fixed", p) - 1.0) < 0.01
        assert a.power_ratio(p) > 1.15
        assert a.energy_ratio(p) > 1.1
        lim_empty, lim_full = a.drive_limit_kg[0.0], a.drive_limit_kg[float(p)]
        assert lim_full is not None and lim_empty is not None and lim_full < lim_empty
        # Closed loop (batch engine) agrees with the static settled error at 1x: within
        # 2% on trallfa; the PUMA's published Coulomb friction holds its arm within a band
        # about the static balance (31.6 against 33.4 mm at 4 kg).
        loop = a.loop_run("tuned", 1.0, p).row["settled_error_max_mm"]
        static, _ = a.settled_error_static_mm("tuned", p)
        assert abs(loop / static - 1.0) < (0.02 if arm == "trallfa" else 0.1)
        assert (
            a.loop_run("fixed", 2.0, 0.0).row["tool_error_max_mm"]
            > a.loop_run("fixed", 1.0, 0.0).row["tool_error_max_mm"]
        )
    trallfa = r.arms[0]
    assert trallfa.has_tube and not r.arms[1].has_tube
    d1, d2 = trallfa.deflection_mm(10.0)
    assert d1 > 0 and abs(d2 - d1) < 1e-9
    assert trallfa.thicker_tube_deflection_mm(10.0) < 0.9 * d1
    # findings.json's numbers are the typed fields under their keys.
    assert r.numbers["trallfa_tuned_10kg_error_ratio_2x"] == trallfa.error_ratio("tuned", 10.0)
    for name in (
        "error_vs_link3_mass.png",
        "power_energy_vs_link3_mass.png",
        "bandwidth_vs_link3_mass.png",
        "relative_change_vs_link3_mass.png",
        "sweep.csv",
        "bandwidth.csv",
        "relative_change.csv",
    ):
        assert (tmp_path / name).stat().st_size > 500


@pytest.mark.slow
def test_each_design_gets_its_own_ceiling_from_its_own_resonance(quick):
    """Under each design's own resonance (the study's null override, r = 2) every design
    and payload range gets its own ceiling per drive: min(2 pi 500 Hz / 20, omega_R,i / 2),
    omega_R,i from models/resonance.py on that design's planned cycle with the range's
    heaviest payload.  A heavier link 3 moves more inertia on the same drive stiffness, so
    the shoulder's and the elbow's ceilings fall with its mass; and a design the search
    stopped below its ceiling says so (drive_limits), one at it says resonance."""
    from design.settings import EvaluationSettings
    from models.resonance import resonance
    from models.trajectory import planned_cycle
    from optimisation.analyses.heavy_third_link.designs import heavy_design

    r, _ = quick
    assert r.resonance_ratio == 2.0
    sampling = 2 * np.pi * 500.0 / 20.0
    for a in r.arms:
        assert a.bandwidth.override_rad_per_s is None
        task = load_task(ROOT / "studies" / "tasks" / TASKS[a.label])
        base = preset(a.label)
        for top, s in a.bandwidth.series.items():
            for i, f in enumerate(a.bandwidth.factors):
                d = heavy_design(base, f, balance_payload_kg=0.0)
                plan = planned_cycle(d, task, EvaluationSettings())
                omega = resonance(d, plan, (0.0, top)).omega_rad_per_s
                assert s["resonance"][i] == pytest.approx(omega, rel=1e-12)
                hand = [min(sampling, w / 2.0) for w in omega]
                assert s["ceiling"][i] == pytest.approx(hand, rel=1e-12)
                if s["w_drives"][i] is not None:  # every drive at one share of its ceiling
                    share = np.array(s["w_drives"][i]) / np.array(hand)
                    assert share == pytest.approx(share[0], rel=1e-9) and share[0] <= 1 + 1e-12
                    assert s["limit"][i] == (
                        "resonance" if share[0] > 1 - 1e-12 else "drive_limits"
                    )
            c = np.array(s["ceiling"])  # factors ascending
            assert np.all(np.diff(c[:, 1]) < 0) and np.all(np.diff(c[:, 2]) < 0)
            assert len({tuple(x) for x in c}) == len(a.bandwidth.factors)


def test_the_bandwidth_sweep_reads_its_feasible_and_best_designs():
    """A hand-made sweep: 1.5x has no servo; 2x is feasible but not settled; of the feasible
    settled designs 1x has the least settled error; NaN (no run) reads as None."""
    from optimisation.analyses.heavy_third_link.result import BandwidthSweep

    nan = float("nan")
    series = {
        "w": [30.0, 25.0, None, 12.0],
        "settled_error_max_mm": [4.0, 3.0, nan, 1.0],
        "settled": [1.0, 1.0, nan, 0.0],
    }
    sweep = BandwidthSweep((0.5, 1.0, 1.5, 2.0), None, {5.0: series}, ())
    assert sweep.feasible_factors(5.0) == [0.5, 1.0, 2.0]
    assert sweep.heaviest_feasible_factor(5.0) == 2.0
    assert sweep.best(5.0) == (1.0, 3.0)
    assert sweep.value(5.0, "settled_error_max_mm", 2) is None
    assert sweep.value(5.0, "settled_error_max_mm", 3) == 1.0
    none = BandwidthSweep(
        (1.0,), None, {5.0: {"w": [None], "settled_error_max_mm": [nan], "settled": [nan]}}, ()
    )
    assert none.heaviest_feasible_factor(5.0) is None and none.best(5.0) is None


@pytest.mark.parametrize("name", ["trallfa", "puma560"])
def test_relative_change_is_the_payloads_point_mass_term(name):
    """The elbow drive's inertia (theta3 or phi) does not depend on the pose, and the
    payload adds exactly P l3^2 to it (a point mass at the tool, eqs. 10-15); no payload
    changes nothing."""
    d = balanced(preset(name), payload_kg=0.0)
    poses = workspace_grid(d, 7)
    p = 2.5
    m0 = actuated_inertia(d, poses, 0.0)[:, 2, 2]
    mp = actuated_inertia(d, poses, p)[:, 2, 2]
    np.testing.assert_allclose(mp - m0, p * d.gripper.tool_distance_m**2, rtol=1e-9)
    r = relative_change(d, p, 7)
    assert r["inertia_rise_elbow"] == pytest.approx(
        p * d.gripper.tool_distance_m**2 / m0.min(), rel=1e-9
    )
    zero = relative_change(d, 0.0, 7)
    assert all(zero[f"inertia_rise_{j}"] == 0.0 for j in ("waist", "shoulder", "elbow"))
    assert zero["coupling_index_rise_max"] == 0.0


def test_a_balanced_parallelogram_link_leaves_the_coupling_to_the_payload():
    """Trallfa balanced (c3 = 0) with its elbow driven through a parallelogram: no
    shoulder-elbow coupling empty (the cross term goes with the link's first moment, 0 at
    c3 = 0, plus the payload's), some loaded, and
    less of it with a heavier link."""
    light = relative_change(balanced(preset("trallfa"), payload_kg=0.0), 10.0, 9)
    assert light["coupling_index_max_empty_parallelogram"] < 1e-12
    assert light["coupling_index_max_loaded_parallelogram"] > 0.1
    heavy = balanced(set_field(preset("trallfa"), "link3.mass_kg", 14.8), payload_kg=0.0)
    heavy_r = relative_change(heavy, 10.0, 9)
    assert (
        heavy_r["coupling_index_max_loaded_parallelogram"]
        < light["coupling_index_max_loaded_parallelogram"]
    )


@pytest.mark.slow
def test_the_search_finds_the_band_inside_infeasible_ends():
    """Under the labelled override (one assumed 100 rad/s resonance for every design, r =
    2: a 50 rad/s ceiling, the study's rule before issue 18 section 5), trallfa at 1x with
    0-10 kg is infeasible at 2 and at 50 rad/s (checked here) but feasible between: the
    tuning search's interior scan finds the band itself (so the analysis needs no scan of
    its own), and every closed-loop run at the chosen w is within the drives' limits."""
    from design.loader import ROOT
    from design.settings import ControllerSettings, EvaluationSettings
    from design.task import load_task
    from models.drive_limits import within_limits
    from optimisation.analyses.heavy_third_link.bandwidth import bandwidth_settings, tuned_range
    from optimisation.evaluation import evaluate_designs
    from optimisation.metrics import compute_metrics

    task = load_task(ROOT / "studies/tasks/machining_cell.yaml")
    d = balanced(preset("trallfa"), payload_kg=0.0)
    override = bandwidth_settings(100.0, resonance_ratio=2.0, bandwidth_tolerance=None)
    (ev,) = tuned_range([d], task, (0.0, 10.0), override)
    assert ev.bandwidth.ceiling_rad_per_s == (50.0, 50.0, 50.0)
    w = compute_metrics(ev)["bandwidth_shoulder_rad_per_s"]
    assert 2.0 < w < 50.0
    assert ev.runs and all(within_limits(ev.run_design(r), r) for r in ev.runs)
    for end in (2.0, 50.0):
        fixed = EvaluationSettings(
            fidelity="closed_loop",
            engine="batch",
            payloads_kg=(0.0, 10.0),
            controller_settings=ControllerSettings(bandwidth_rad_per_s=end),
        )
        (at_end,) = evaluate_designs([d], task, fixed)
        assert not all(within_limits(at_end.run_design(r), r) for r in at_end.runs)


def _drive_without_stiffness(arms):
    """The arms with the first one's elbow drive given no stiffness (rigid)."""
    import dataclasses

    (label, d, task), *rest = arms
    elbow = dataclasses.replace(d.drives.elbow, stiffness_N_m_per_rad=None)
    d = dataclasses.replace(d, drives=dataclasses.replace(d.drives, elbow=elbow))
    return ((label, d, task), *rest)


@pytest.mark.parametrize(
    ("override", "key", "why"),
    [
        ({"resonance_ratio": 0.0}, "parameters.resonance_ratio", "positive"),
        ({"bandwidth_tolerance": 0.0}, "parameters.bandwidth_tolerance", "positive"),
        (
            {"structural_resonance_rad_per_s": {"trallfa": 100.0}},
            "parameters.structural_resonance_rad_per_s",
            "'puma560'",
        ),
        (
            {"structural_resonance_rad_per_s": 0.0},
            "parameters.structural_resonance_rad_per_s",
            "positive",
        ),
        ({}, "parameters.structural_resonance_rad_per_s", "drives.elbow.stiffness_N_m_per_rad"),
    ],
)
def test_a_ceiling_no_run_can_use_is_refused_before_any_work(tmp_path, override, key, why):
    """The ceiling's parameters are checked before any closed loop (and before the output
    folder is made): a ratio or tolerance that is not positive, an override that names no
    value for an arm or is not positive, and, with each design's own resonance (the study's
    null), a drive without a stiffness, named by its key; with the override given, that
    same design is accepted by the check."""
    import dataclasses

    from design.analysis import load_analysis
    from design.schema import ConfigError
    from optimisation.analyses import load_parameters
    from optimisation.analyses.common import ceiling_problems
    from optimisation.analyses.heavy_third_link import compute

    a = load_analysis(ROOT / "studies" / "paper" / "heavy_third_link.yaml")
    spec = dataclasses.replace(
        a.spec, parameters={**a.spec.parameters, **override}, out_dir=str(tmp_path / "out")
    )
    a = dataclasses.replace(a, spec=spec)
    if not override:
        a = dataclasses.replace(a, arms=_drive_without_stiffness(a.arms))
    p = load_parameters(a)
    with pytest.raises(ConfigError) as exc:
        compute(a, p)
    problems = exc.value.problems
    assert problems and all(q.path == key and why in q.reason for q in problems), problems
    assert not (tmp_path / "out").exists()
    if not override:  # one assumed resonance for every design needs no stiffness
        assert (
            ceiling_problems(a.arms, dataclasses.replace(p, structural_resonance_rad_per_s=100.0))
            == []
        )
