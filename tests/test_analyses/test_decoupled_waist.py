"""Claim 3, reduced: with the nominal drives (the paper's criterion) decoupling the waist
needs the smallest constant-pressure supply of the three schedules, on a longer cycle; its
mechanical peak lies between the others'.  Finishing in the same time it needs about twice
the peak mechanical power of time-coordinated simultaneous motion, and a larger supply."""

import pytest

# About 8-11 s each (a real analysis, reduced): `make test-fast` leaves them out.
pytestmark = pytest.mark.slow


def test_decoupling_needs_the_smallest_supply_on_the_nominal_drives(quick_analysis, tmp_path):
    n = quick_analysis("decoupled_waist", tmp_path)
    for arm in ("trallfa", "puma560"):
        dec, sim, unc = (f"{arm}_{s}" for s in ("decoupled_waist", "simultaneous", "uncoordinated"))
        # The primary finding: nominal drives, the smallest constant-pressure supply.
        for other in (sim, unc):
            assert n[f"{dec}_peak_supply_power_W"] < n[f"{other}_peak_supply_power_W"]
            assert (
                n[f"{dec}_reference_peak_supply_power_W"]
                < n[f"{other}_reference_peak_supply_power_W"]
            )
        # ... which the sped-up drives of equal cycle time lose against simultaneous motion.
        assert n[f"{arm}_at_1x_supply_decoupled_over_simultaneous"] > 1.0
        # Robustness: the nominal supply ranking holds in most varied cases, the equal-time
        # mechanical one in none.
        cases = n[f"{arm}_robustness_cases"]
        assert cases == 4 and len(n[f"{arm}_robustness_rows"]) == cases
        assert n[f"{arm}_robustness_decoupled_first_nominal_supply"] > cases / 2
        assert n[f"{arm}_robustness_decoupled_first_equal_time_mechanical"] == 0
        # Nominal drives: the decoupled cycle is longer, and its peak below the uncoordinated one.
        assert n[f"{dec}_cycle_time_s"] > n[f"{sim}_cycle_time_s"] + 0.5
        assert n[f"{sim}_cycle_time_s"] == n[f"{unc}_cycle_time_s"]
        assert n[f"{dec}_peak_total_power_W"] < n[f"{unc}_peak_total_power_W"]
        assert n[f"{sim}_peak_total_power_W"] < n[f"{dec}_peak_total_power_W"]
        # Equal cycle time (the drives sped up for the decoupled schedule only).
        assert n[f"{dec}_at_1x_speed_scale"] > 1.2
        assert n[f"{sim}_at_1x_speed_scale"] == 1.0
        assert n[f"{arm}_at_1x_decoupled_over_simultaneous"] > 1.5
        assert n[f"{arm}_at_1x_decoupled_over_uncoordinated"] > 0.98
        assert (
            n[f"{dec}_at_1x_peak_total_power_W"] > n[f"{sim}_at_1x_peak_total_power_W"]
        )  # closed loop
        # ... and at every cycle time of the sweep, about twice the simultaneous peak.
        assert n[f"{arm}_sweep_min_decoupled_over_simultaneous"] > 1.5
        # On the decoupled schedule's own power budget, simultaneous motion is faster.
        assert n[f"{sim}_cycle_time_at_power_budget_s"] < n[f"{dec}_cycle_time_s"] - 0.5
    for name in ("total_power_vs_time.png", "schedule_metrics.png", "peak_power_vs_cycle_time.png"):
        assert (tmp_path / name).stat().st_size > 1000
    assert (tmp_path / "findings.json").exists()
