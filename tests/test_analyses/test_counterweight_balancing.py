"""Claim 1, reduced: at the balancing counterweight the parallelogram arm is decoupled and
constant; without it, or with another payload, it is not; the relative elbow stays coupled."""


def test_balancing_decouples_the_parallelogram_arm(quick_analysis, tmp_path):
    n = quick_analysis("counterweight_balancing", tmp_path)
    for arm in ("trallfa", "puma560"):
        assert n[f"{arm}_parallelogram_coupling_at_balance"] < 1e-9
        assert n[f"{arm}_parallelogram_variation_at_balance"] < 1e-9
        assert n[f"{arm}_parallelogram_coupling_without_counterweight"] > 0.1
        assert n[f"{arm}_relative_coupling_at_balance"] > 0.1  # I3 couples theta2, theta3
        assert n[f"{arm}_elbow_static_torque_at_balance_N_m"] < 1e-9
        assert n[f"{arm}_elbow_static_torque_without_counterweight_N_m"] > 1.0
        assert n[f"{arm}_parallelogram_coupling_payload_+5kg"] > 0.05
    for name in ("coupling_vs_counterweight.png", "payload_mismatch.png"):
        assert (tmp_path / name).stat().st_size > 1000
    assert (tmp_path / "findings.json").exists()
