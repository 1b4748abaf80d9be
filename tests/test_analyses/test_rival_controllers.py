"""Claim 6, reduced: with an exact model computed torque tracks best; with a payload its
model lacks, MRAC's adapted gains leave far less settled error than the PD servo, and
improve from one visit of a set-point to the next; sliding mode is no less sensitive than
PD to the payload, and chatters in the dwells."""

import pytest

# About 8-11 s each (a real analysis, reduced): `make test-fast` leaves them out.
pytestmark = pytest.mark.slow


def test_rival_controllers(quick_analysis, tmp_path):
    n = quick_analysis("rival_controllers", tmp_path)
    assert n["failed_runs"] == 0
    for arm, heavy in (("trallfa", 10), ("puma560", 4)):
        err = {
            c: n[f"{arm}_{c}_payload_0kg_tool_error_max_mm"]
            for c in ("pd_gravity_table", "computed_torque", "sliding_mode", "mrac")
        }
        # An exact model: computed torque tracks best, by far.
        assert err["computed_torque"] < 0.2 * min(
            v for c, v in err.items() if c != "computed_torque"
        )
        # A payload the models lack: every controller errs more ...
        for c in err:
            assert n[f"{arm}_{c}_payload_{heavy}kg_tool_error_max_mm"] > err[c]
        # ... MRAC adapts: much less settled error than the PD servo, and less on the
        # second visit of a set-point than on the first; PD learns nothing.
        pd = n[f"{arm}_pd_gravity_table_payload_{heavy}kg_settled_error_max_mm"]
        assert n[f"{arm}_mrac_payload_{heavy}kg_settled_error_max_mm"] < 0.5 * pd
        assert n[f"{arm}_mrac_adaptation_ratio"] < 0.95
        assert abs(n[f"{arm}_pd_gravity_table_adaptation_ratio"] - 1.0) < 0.01
        # Sliding mode is not insensitive to the load: its error grows at least as fast.
        assert (
            n[f"{arm}_sliding_mode_error_growth_mm_per_kg"]
            >= n[f"{arm}_pd_gravity_table_error_growth_mm_per_kg"]
        )
        # It chatters where the others hold a steady torque.
        key = f"payload_{heavy}kg_dwell_torque_rate_rms_N_m_per_s"
        assert n[f"{arm}_sliding_mode_{key}"] > 10.0 * n[f"{arm}_pd_gravity_table_{key}"]
        # A 20 % link-3 inertia error matters most to the law that uses the model most.
        assert n[f"{arm}_computed_torque_inertia_error_sensitivity"] > 1.0
    for name in ("error_vs_payload.png", "robustness.png", "chattering.png", "adaptation.png"):
        assert (tmp_path / name).stat().st_size > 1000
