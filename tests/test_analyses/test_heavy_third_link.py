"""Claim 2, reduced: a heavier, re-balanced third link lowers the unmodelled payload's
settled error only when the gains are re-tuned to its inertia; with the base design's
gains fixed the error stays where it was, while peak power and energy rise and the
drives' torque limits cap the mass sooner with a heavier payload."""

import pytest

# About 8-11 s each (a real analysis, reduced): `make test-fast` leaves them out.
pytestmark = pytest.mark.slow


def test_heavy_third_link_pays_only_through_the_tuning_rule(quick_analysis, tmp_path):
    n = quick_analysis("heavy_third_link", tmp_path)
    for arm, p in (("trallfa", 10), ("puma560", 4)):
        # Re-tuned gains (Kp = M w^2): a 2x link cuts the settled error (as its Kp rises).
        assert n[f"{arm}_tuned_{p}kg_error_ratio_2x"] < 0.85
        assert min(n[f"{arm}_tuned_kp_ratio_2x"][1:]) > 1.2
        # Fixed gains: the payload's gravity torque is the same, so is the settled error.
        assert abs(n[f"{arm}_fixed_{p}kg_error_ratio_2x"] - 1.0) < 0.01
        # The extra mass costs power and energy.
        assert n[f"{arm}_{p}kg_power_ratio_2x"] > 1.15
        assert n[f"{arm}_{p}kg_energy_ratio_2x"] > 1.1
        # A heavier payload leaves less room for link mass within the drives' torque limits.
        lim_empty = n[f"{arm}_0kg_drive_limit_mass_kg"]
        lim_full = n[f"{arm}_{p}kg_drive_limit_mass_kg"]
        assert lim_full is not None and lim_empty is not None and lim_full < lim_empty
        # Closed loop agrees with the static settled error at the preset mass (within 2%).
        loop = n[f"{arm}_loop_tuned_1x_{p}kg_settled_error_max_mm"]
        static = n[f"{arm}_tuned_{p}kg_settled_error_static_at_1x_mm"]
        assert abs(loop / static - 1.0) < 0.02
        # With fixed gains the heavier link tracks the empty-arm cycle worse, not better.
        assert (
            n[f"{arm}_loop_fixed_2x_0kg_tool_error_max_mm"]
            > n[f"{arm}_loop_fixed_1x_0kg_tool_error_max_mm"]
        )
    # Density-scaled mass leaves the tube (and its deflection) as it was; a bigger tube
    # deflects less.
    d1 = n["trallfa_10kg_deflection_at_1x_mm"]
    assert d1 > 0 and abs(n["trallfa_10kg_deflection_at_2x_mm"] - d1) < 1e-9
    assert n["trallfa_10kg_deflection_thicker_tube_at_2x_mm"] < 0.9 * d1
    for name in ("error_vs_link3_mass.png", "power_energy_vs_link3_mass.png", "sweep.csv"):
        assert (tmp_path / name).stat().st_size > 1000
