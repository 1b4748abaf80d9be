"""Plant errors: the simulated arm differs from the one its controller believes in.

Zero error gives the nominal numbers exactly; a heavier link 3 in the plant under a nominal
model settles where the hand static balance Kp e = B^-1 (G_plant - G_db) puts it; the
controller's model (gains, gravity table) stays the nominal one; bad errors are refused
before any work, naming the key.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from helpers.factories import preset
from test_design.test_study_file import _assert_rejected, _problems, _smoke_data, _write

from design.mass_properties import paper_parameters
from design.settings import EvaluationSettings, PlantError
from design.space import with_plant_error
from design.task import task_from_mapping
from models import paper
from models.controllers import build_controller_model
from optimisation.evaluation import evaluate
from optimisation.metrics import compute_metrics

HEAVY = PlantError(name="heavy_link3", scale={"link3.mass_kg": 1.2})


def _task(dwell_s: float):
    return task_from_mapping(
        {
            "name": "hold",
            "cyclic": False,
            "setpoints": [
                {"name": "a", "position_m": [1.45, -0.35, 0.85], "dwell_s": 0.2},
                {"name": "b", "position_m": [0.9, 0.9, 0.8], "dwell_s": dwell_s},
            ],
        },
        source="test",
    )


def _settings(**changes) -> EvaluationSettings:
    return replace(
        EvaluationSettings(engine="batch", payloads_kg=(0.0, 10.0), workspace_grid=5), **changes
    )


def test_a_zero_error_gives_the_nominal_numbers_exactly():
    design, task = preset("trallfa"), _task(0.3)
    nominal = evaluate(design, task, _settings())
    same = PlantError(name="none", scale={"link3.mass_kg": 1.0, "gripper.mass_kg": 1.0})
    with_error = evaluate(design, task, _settings(plant_errors=(same,)))
    assert not nominal.failed and not with_error.failed
    assert len(with_error.runs) == 2 * len(nominal.runs)
    assert [r.extras["plant_error"] for r in with_error.runs] == ["", "", "none", "none"]
    for a, b in zip(nominal.runs * 2, with_error.runs):
        np.testing.assert_array_equal(a.q_rad, b.q_rad)
        np.testing.assert_array_equal(a.motor_torque_N_m, b.motor_torque_N_m)
    assert compute_metrics(nominal) == compute_metrics(with_error)


def test_a_heavier_link3_settles_at_the_hand_static_balance_and_the_model_stays_nominal():
    """pd_gravity_table, nominal model, plant link 3 20% heavier (its inertia with it):
    at rest Kp B^T (q_ref - q) = B^-1 (G_plant(q) - G_db(q)), G_db the nominal table."""
    design, task = preset("trallfa"), _task(4.0)
    ev = evaluate(design, task, _settings(payloads_kg=(0.0,), plant_errors=(HEAVY,)))
    assert not ev.failed, ev.reason
    nominal_run, heavy_run = ev.runs
    plant = with_plant_error(design, HEAVY)
    assert plant.link3 != design.link3
    model = build_controller_model(
        design, ev.settings.controller_settings, q_nominal=ev.trajectory.q_start
    )
    # The controller's model is the nominal one: its gains and gravity table.
    np.testing.assert_array_equal(ev.controller_model.kp, model.kp)
    np.testing.assert_array_equal(ev.controller_model.kd, model.kd)
    for table in ("t2s_N_m", "t3s_N_m"):
        np.testing.assert_array_equal(
            getattr(ev.controller_model.gravity, table), getattr(model.gravity, table)
        )
    q_ref = ev.trajectory.stops[-1].q
    for run, arm in ((heavy_run, plant), (nominal_run, design)):
        q = run.q_rad[-1]
        assert np.abs(run.v_rad_per_s[-1]).max() < 1e-9  # at rest
        g_plant = paper.static_torque(paper_parameters(arm, payload_kg=0.0), q)
        rhs = model.B_inv @ (g_plant - model.gravity.at(q))
        lhs = model.kp * (model.B.T @ (q_ref - q))
        np.testing.assert_allclose(lhs, rhs, rtol=0, atol=1e-6 * np.abs(rhs).max() + 1e-9)
    e_heavy = np.abs(q_ref - heavy_run.q_rad[-1]).max()
    e_nominal = np.abs(q_ref - nominal_run.q_rad[-1]).max()
    assert e_heavy > 10 * e_nominal  # the table's own error is far smaller than 20% of m3
    m_nom = compute_metrics(replace(ev, runs=(nominal_run,), cache={}))
    m_all = compute_metrics(ev)
    assert m_all["settled_error_max_mm"] > m_nom["settled_error_max_mm"]  # worst case covers it


def test_the_drake_engine_runs_the_same_plant_error():
    design, task = preset("trallfa"), _task(0.3)
    settings = _settings(payloads_kg=(10.0,), plant_errors=(HEAVY,))
    batch = evaluate(design, task, settings)
    drake = evaluate(design, task, replace(settings, engine="drake"))
    for a, b in zip(batch.runs, drake.runs):
        assert a.extras["plant_error"] == b.extras["plant_error"]
        np.testing.assert_allclose(a.q_rad, b.q_rad, rtol=0, atol=1e-6)


@pytest.mark.parametrize(
    ("error", "key", "word"),
    [
        ({"name": "x", "scale": {"link3.bogus_kg": 1.2}}, "scale.link3.bogus_kg", "no field"),
        ({"name": "x", "scale": {"link3.mass_kg": 0.0}}, "scale.link3.mass_kg", "positive"),
        ({"name": "x", "scale": {"link3.mass_kg": -1.0}}, "scale.link3.mass_kg", "positive"),
        ({"name": "x", "set": {"gripper.mass_kg": -3.0}}, "set.gripper.mass_kg", ""),
        ({"name": "x"}, "", "changes nothing"),
        ({"name": "bad name", "scale": {"link3.mass_kg": 1.2}}, "name", "unique name"),
    ],
)
def test_a_bad_plant_error_is_refused_naming_its_key(tmp_path, error, key, word):
    data = _smoke_data()
    data["evaluation"]["fidelity"] = "closed_loop"
    data["evaluation"]["plant_errors"] = [error]
    path = _write(tmp_path, data)
    where = "evaluation.plant_errors[0]" + (f".{key}" if key else "")
    _assert_rejected(_problems(path), path, where, word)


def test_perfect_tracking_runs_each_error_case_on_its_arm():
    """At perfect tracking the error runs are inverse dynamics of the plant error's arm and
    their static settled error that arm's balance: the closed loop's after a long hold."""
    from optimisation.metrics import METRICS

    design, task = preset("trallfa"), _task(4.0)
    settings = _settings(payloads_kg=(10.0,), plant_errors=(HEAVY,))
    tracked = evaluate(design, task, replace(settings, fidelity="perfect_tracking"))
    closed = evaluate(design, task, settings)
    assert [r.extras["plant_error"] for r in tracked.runs] == ["", "heavy_link3"]
    static = METRICS["settled_error_static_mm"].run_fn
    settled = METRICS["settled_error_max_mm"].run_fn
    for a, b in zip(tracked.runs, closed.runs):
        assert static(tracked, a) == pytest.approx(settled(closed, b), rel=1e-6)
    m = compute_metrics(tracked)
    assert m["settled_error_static_mm"] == static(tracked, tracked.runs[1])


def test_the_metrics_of_an_error_run_are_of_its_arm():
    """settled_error_static_mm of the heavy-link run is the static balance of that arm under
    the nominal model (equal to the closed loop's settled error after a long hold), and the
    reference torques are inverse dynamics of that arm."""
    from models import closed_form
    from models.plant import actuation_matrix
    from optimisation.metrics import METRICS

    design, task = preset("trallfa"), _task(4.0)
    ev = evaluate(design, task, _settings(payloads_kg=(10.0,), plant_errors=(HEAVY,)))
    nominal_run, heavy_run = ev.runs
    static = METRICS["settled_error_static_mm"].run_fn
    settled = METRICS["settled_error_max_mm"].run_fn
    for run in (nominal_run, heavy_run):
        assert static(ev, run) == pytest.approx(settled(ev, run), rel=1e-6)
    assert static(ev, heavy_run) > static(ev, nominal_run)
    from optimisation.metrics.actuator import reference_motor_torques

    plant = with_plant_error(design, HEAVY)
    tau = closed_form.inverse_dynamics(
        plant,
        heavy_run.q_ref_rad,
        heavy_run.v_ref_rad_per_s,
        heavy_run.a_ref_rad_per_s2,
        payload_kg=10.0,
    )
    u = np.linalg.solve(actuation_matrix(plant.elbow_actuation), tau.T).T
    np.testing.assert_allclose(reference_motor_torques(ev, heavy_run), u, rtol=1e-12)
    assert not np.allclose(reference_motor_torques(ev, nominal_run), u)


def test_a_study_row_has_each_error_cases_goal_columns(tmp_path):
    from design.study import load_study
    from optimisation.search.cases import Case, columns, evaluate_cases

    data = _smoke_data()
    data["evaluation"].update(
        fidelity="closed_loop",
        engine="batch",
        plant_errors=[
            {"name": "heavy_link3", "scale": {"link3.mass_kg": 1.2}},
            {"name": "light_gripper", "set": {"gripper.mass_kg": 3.0}},
        ],
    )
    data["objectives"][1]["metric"] = "settled_error_max_mm"
    study = load_study(_write(tmp_path, data))
    header = columns(study)
    for name in ("heavy_link3", "light_gripper"):
        assert f"error_{name}_settled_error_max_mm" in header
        assert f"error_{name}_reference_peak_torque_shoulder_N_m" in header
        assert f"error_{name}_coupling_index_max" in header
    (row,) = evaluate_cases(study, [Case("c0", "sweep", None, (20.0, 10.0))])
    assert not row["failed"], row["reason"]
    worst = row["settled_error_max_mm"]
    per_error = [row[f"error_{n}_settled_error_max_mm"] for n in ("heavy_link3", "light_gripper")]
    assert max(per_error) <= worst
    assert (
        row["error_heavy_link3_settled_error_max_mm"]
        > row["error_light_gripper_settled_error_max_mm"]
    )


def test_the_cli_refuses_a_bad_plant_error_with_exit_2(tmp_path):
    from test_design.test_study_checks import _refused_by_cli

    data = _smoke_data()
    data["evaluation"]["plant_errors"] = [{"name": "h", "scale": {"link9.mass_kg": 1.2}}]
    _refused_by_cli(tmp_path, data, "evaluation.plant_errors[0].scale.link9.mass_kg", "no field")
