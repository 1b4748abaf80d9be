"""Claim 7, reduced: the uncoordinated plan's tool path is not the coordinated one and moves
with a joint's speed setting, the time-coordinated plan is predictable; but with independent
PD servos both closed-loop paths move with the servo gain (the waist's coupling torques),
which a model-based controller removes; neither follows the Cartesian straight line."""

import pytest

# About 8-11 s each (a real analysis, reduced): `make test-fast` leaves them out.
pytestmark = pytest.mark.slow


def test_uncoordinated_plan_is_uncontrolled_and_pd_paths_move_with_gain(quick_analysis, tmp_path):
    n = quick_analysis("coordinated_motion", tmp_path)
    for arm in ("trallfa", "puma560"):
        unc, sim = f"{arm}_uncoordinated", f"{arm}_simultaneous"
        # The plan: uncoordinated leaves joint interpolation and moves with the waist's setting.
        assert (
            n[f"{unc}_reference_from_joint_interpolation_mm"]
            > 3 * n[f"{sim}_reference_from_joint_interpolation_mm"]
        )
        assert (
            n[f"{unc}_waist_setting_path_change_mm"] > 3 * n[f"{sim}_waist_setting_path_change_mm"]
        )
        assert n[f"{sim}_waist_setting_path_change_mm"] < 10.0
        # Closed loop, PD servos: the path moves with the gain under both schedules ...
        for s in (unc, sim):
            assert n[f"{s}_path_change_with_gain_mm"] > 20.0
            assert n[f"{s}_w3_from_reference_mm"] > 2 * n[f"{s}_w15_from_reference_mm"]
            assert n[f"{s}_mixed_gains_path_change_mm"] > 10.0
            # ... not under computed torque: the lag and the coupling are the servos'.
            assert (
                n[f"{s}_computed_torque_path_change_with_gain_mm"]
                < 0.1 * n[f"{s}_path_change_with_gain_mm"]
            )
            # Joint-space motion is far from the Cartesian straight line.
            assert n[f"{s}_w15_line_deviation_max_mm"] > 100.0
        # A waist-only move bends the arm joints under PD: the coupling torques.
        assert n[f"{arm}_waist_only_w3_arm_joint_error_max_rad"] > 0.05
        assert (
            n[f"{arm}_waist_only_path_change_with_gain_mm"]
            > 0.5 * n[f"{sim}_path_change_with_gain_mm"]
        )
    for name in ("tool_paths_trallfa.png", "deviation_vs_gain.png", "path_sensitivity.png"):
        assert (tmp_path / name).stat().st_size > 1000
