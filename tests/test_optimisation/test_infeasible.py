"""Infeasible is not failed, and it is graded (issue 18, section 2): the drives' demand over
what they give by hand (models/drive_limits.worst_demand), NSGA-II's constraint values for
a design without a feasible servo (search/nsga2.search_values), the word columns of
cases.csv, and the exit 2 of a max_bandwidth study that gives no resonance."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
import yaml
from conftest import ROOT, SMOKE, run_cli
from helpers.factories import preset, two_stop_task

from design import ConfigError
from design.study import load_study
from models.drive_limits import first_violation, worst_demand
from models.perfect_tracking import perfect_tracking_run
from models.trajectory import plan
from optimisation.results.rows import CaseRow, parse_row, row_from_result
from optimisation.search.nsga2 import search_values

TASK = two_stop_task(
    [1.45, -0.35, 0.85], [0.9, 0.9, 0.8], dwell_a_s=0.2, dwell_b_s=0.2, cyclic=True
)


def _run_with(design, torque, speed):
    """A perfect-tracking run of ``design`` with its torques and joint rates replaced (its
    log read: without the compiled pass's summary, folded of the series replaced)."""
    trajectory = plan(design, TASK, schedule="decoupled_waist", profile="trapezoid")
    run = perfect_tracking_run(design=design, trajectory=trajectory, payload_kg=10.0)
    u = np.zeros_like(run.motor_torque_N_m)
    v = np.zeros_like(run.v_rad_per_s)
    for (k, j), value in torque.items():
        u[k, j] = value
    for (k, j), value in speed.items():
        v[k, j] = value
    extras = {k: x for k, x in run.extras.items() if k != "summary"}
    return replace(run, motor_torque_N_m=u, v_rad_per_s=v, extras=extras)


def test_the_graded_margin_is_the_worst_demand_over_what_the_drive_gives():
    """trallfa's drives: shoulder 700 N m below its corner speed; the waist's envelope
    above its 1.5 rad/s corner falls linearly to 0 at 1.875 rad/s, so at 1.6875 rad/s it
    gives 400 (1.875 - 1.6875) / 0.375 = 200 N m."""
    design = preset("trallfa")
    # Shoulder at 770 N m at rest: 770 / 700 - 1 = 0.1 over, its torque limit.
    run = _run_with(design, {(5, 1): 770.0}, {})
    v = worst_demand(design, run)
    assert (v.limit, v.drive, v.payload_kg) == ("torque", 1, 10.0)
    assert v.overload == pytest.approx(0.1, rel=1e-12) and v.time_s == run.t_s[5]
    # The waist driving at 1.6875 rad/s with 250 N m: 250 / 200 - 1 = 0.25, the envelope's;
    # the larger of the two excesses is the worst.
    run = _run_with(design, {(5, 1): 770.0, (9, 0): 250.0}, {(9, 0): 1.6875})
    v = worst_demand(design, run)
    assert (v.limit, v.drive, v.time_s) == ("envelope", 0, run.t_s[9])
    assert v.overload == pytest.approx(0.25, rel=1e-12)
    # Braking (u against v) the full limit is there (250 / 400: within), so what is left is
    # the speed itself, past its 1.5 rad/s limit (the corner): 1.6875 / 1.5 - 1 = 0.125.
    run = _run_with(design, {(9, 0): -250.0}, {(9, 0): 1.6875})
    v = worst_demand(design, run)
    assert (v.limit, v.drive) == ("speed", 0) and v.overload == pytest.approx(0.125, rel=1e-12)
    # Within every limit: the share left, 350 / 700 - 1.
    run = _run_with(design, {(5, 1): 350.0}, {(5, 1): 0.6})
    assert worst_demand(design, run).overload == pytest.approx(-0.5, rel=1e-12)
    # The elbow at 2.2 rad/s (limit 2.0): 0.1 over its speed; first_violation finds the
    # earliest break (the shoulder's at sample 5 before it).
    run = _run_with(design, {(5, 1): 700.0}, {(7, 2): 2.2})
    v = worst_demand(design, run)
    assert (v.limit, v.drive) == ("speed", 2) and v.overload == pytest.approx(0.1, rel=1e-12)
    first = first_violation(design, run)
    assert (first.limit, first.drive, first.time_s) == ("torque", 1, run.t_s[5])
    assert first_violation(design, _run_with(design, {(5, 1): 699.0}, {})) is None


def _row(case_id, *, failed=False, feasible=False, **values):
    return CaseRow(case_id, "optimise", 0, feasible, failed, "", values)


def test_nsga2_sees_the_graded_violation_of_a_design_without_a_servo():
    study = load_study(
        ROOT / "studies" / "trallfa_counterweight.yaml",
    )
    objectives = {"coupling_index_max": 0.1, "peak_total_power_W": 300.0}
    margins = {"margin_within_drive_limits": -1.0}  # within_drive_limits 0; settled missing
    rows = [
        _row("a", **objectives, **margins, drive_limit_violation=0.03),
        _row("b", **objectives, **margins, drive_limit_violation=0.6),
        _row("c", failed=True),
        _row(
            "d",
            feasible=True,
            **objectives,
            settled_error_max_mm=5.0,
            margin_within_drive_limits=0.0,
            margin_settled=0.0,
        ),
    ]
    unsettled = {"margin_within_drive_limits": 0.0, "margin_settled": -1.0}
    rows.append(_row("e", **objectives, settled_error_max_mm=200.0, **unsettled))
    f, g, ok = search_values(study, rows)
    # Both constraints of a, b carry their 0/1 violation plus the grade (one is broken, one
    # cannot be measured without a servo).
    np.testing.assert_array_equal(g[0], [1.03, 1.03])
    np.testing.assert_array_equal(g[1], [1.6, 1.6])
    # pymoo's summed violation: graded among designs without a servo, and behind a design
    # whose servo exists but does not settle (e: 1).
    cv = np.maximum(g, 0).sum(1)
    assert cv[4] == 1.0 < cv[0] < cv[1]
    assert np.all(g[2] == 1e30) and np.all(f[2] == 1e30)  # a failure stays shunned
    np.testing.assert_array_equal(g[3], [0.0, 0.0])
    assert f[0, 1] == 1e30 and f[0, 0] == 0.1  # the missing objective only
    assert list(ok) == [False, False, False, True, False]


def test_the_word_columns_round_trip_and_refuse_other_words():
    cells = {"case_id": "s1", "stage": "sweep", "generation": None, "feasible": False}
    row = row_from_result(
        {**cells, "failed": False, "binding_limit": "torque", "binding_drive": "shoulder"}
    )
    assert row.labels == {"binding_limit": "torque", "binding_drive": "shoulder"}
    text = row.cells(["binding_limit", "binding_drive", "bandwidth_limit"])
    assert text == {"binding_limit": "torque", "binding_drive": "shoulder", "bandwidth_limit": ""}
    with pytest.raises(ValueError, match="binding_limit must be one of"):
        parse_row({"case_id": "s1", "stage": "sweep", "binding_limit": "wobble"})


def test_a_max_bandwidth_study_without_any_resonance_exits_2(tmp_path):
    design = (ROOT / "studies" / "designs" / "trallfa.yaml").read_text()
    unstiff = "\n".join(
        line for line in design.splitlines() if "stiffness_N_m_per_rad:" not in line
    )
    (tmp_path / "arm.yaml").write_text(unstiff)
    data = yaml.safe_load(SMOKE.read_text())
    data["base_design"] = str(tmp_path / "arm.yaml")
    data["evaluation"]["controller_settings"] = {"tuning": "max_bandwidth"}
    path = tmp_path / "study.yaml"
    path.write_text(yaml.safe_dump(data))
    result = run_cli("run", path, "--out", tmp_path / "out", "--quiet")
    assert result.code == 2, result.err
    key = f"{path}: evaluation.controller_settings.structural_resonance_rad_per_s"
    assert key in result.err and "Traceback" not in result.err
    for drive in ("waist", "shoulder", "elbow"):
        assert f"drives.{drive}.stiffness_N_m_per_rad" in result.err
    assert not (tmp_path / "out" / "cases.csv").exists()
    # One resonance for every design, or the stiffnesses, and the study is accepted.
    from optimisation.search.cases import check_study

    data["evaluation"]["controller_settings"]["structural_resonance_rad_per_s"] = 100.0
    path.write_text(yaml.safe_dump(data))
    check_study(load_study(path))
    data["base_design"] = str(ROOT / "studies" / "designs" / "trallfa.yaml")
    del data["evaluation"]["controller_settings"]["structural_resonance_rad_per_s"]
    path.write_text(yaml.safe_dump(data))
    check_study(load_study(path))
    with pytest.raises(ConfigError):
        data["base_design"] = str(tmp_path / "arm.yaml")
        path.write_text(yaml.safe_dump(data))
        check_study(load_study(path))
