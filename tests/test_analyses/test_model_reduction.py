"""Claim 5, reduced: gravity compensation (4)-(6) is exact; the decoupled models (7)-(12) are
near-exact only while the arm moves alone, and err while the waist turns or all joints move
together; the balanced model (13)-(15) needs c3 = 0.  The cost side (speedups over the Drake
plant) is timing: reported, not asserted on."""

import pytest

# About 8-11 s each (a real analysis, reduced): `make test-fast` leaves them out.
pytestmark = pytest.mark.slow


def test_reduced_models_are_exact_only_where_the_paper_says(quick_analysis, tmp_path):
    n = quick_analysis("model_reduction", tmp_path)
    for arm in ("trallfa", "puma560"):
        for variant in ("unbalanced", "balanced"):
            for schedule in ("decoupled_waist", "simultaneous"):
                key = f"{arm}_{variant}_{schedule}"
                # The replay of the Drake plant reproduces the closed-loop log.
                assert n[f"{key}_drake_replay_vs_log_rad"] < 1e-6
                # (4)-(6) and (1)-(3) with the drives: Drake to rounding.
                for model in ("full", "gravity_compensated"):
                    assert n[f"{key}_{model}_acceleration_error_relative"] < 1e-10
                    assert n[f"{key}_{model}_replay_tool_error_max_mm"] < 1e-6
                # (10)-(12) are (7)-(9) in other variables.
                dec = n[f"{key}_decoupled_waist_replay_tool_error_max_mm"]
                assert abs(n[f"{key}_reduced_replay_tool_error_max_mm"] - dec) <= 1e-6 * dec
            # Decoupled waist: near-exact while the arm moves alone ...
            dec = f"{arm}_{variant}_decoupled_waist_decoupled_waist"
            sim = f"{arm}_{variant}_simultaneous_decoupled_waist"
            assert n[f"{dec}_arm_alone_acceleration_error_relative"] < 0.05
            assert n[f"{dec}_arm_alone_replay_tool_error_max_mm"] < 10.0
            # ... but not while the waist turns alone, nor with all joints together.
            assert n[f"{dec}_waist_alone_acceleration_error_relative"] > 0.1
            assert n[f"{sim}_together_acceleration_error_relative"] > 0.1
            assert (
                n[f"{sim}_together_replay_tool_error_max_mm"]
                > 10.0 * n[f"{dec}_arm_alone_replay_tool_error_max_mm"]
            )
        # The balanced model equals the decoupled one at c3 = 0, and errs without it.
        bal = f"{arm}_balanced_decoupled_waist"
        unb = f"{arm}_unbalanced_decoupled_waist"
        assert abs(n[f"{arm}_balanced_c3_m"]) < 1e-12
        same = n[f"{bal}_decoupled_waist_arm_alone_acceleration_error_relative"]
        assert abs(n[f"{bal}_balanced_arm_alone_acceleration_error_relative"] - same) < 1e-6 * same
        assert (
            n[f"{unb}_balanced_arm_alone_acceleration_error_relative"]
            > 3.0 * (n[f"{unb}_decoupled_waist_arm_alone_acceleration_error_relative"])
        )
        # Cost: every closed form's speedup over the Drake plant is reported.  Its size is a
        # timing (it varies with the machine's load), so it is not asserted on.
        for model in ("full", "gravity_compensated", "decoupled_waist", "reduced", "balanced"):
            assert f"{arm}_{model}_speedup_vectorised" in n
    # The PUMA's geared drives are not in the paper's equations: leaving them out is wrong.
    assert (
        n["puma560_unbalanced_decoupled_waist_full_without_drives_acceleration_error_relative"]
        > 0.1
    )
    for name in ("replay_error_trallfa.png", "acceleration_error.png", "speedup.png"):
        assert (tmp_path / name).stat().st_size > 1000
