"""The batched metrics (registry.compute_metrics_batch): every metric of a batch of
designs, computed in one pass over stacked arrays, equals each design's own evaluation
(the batch of one), on random designs of both presets, both PD-type controllers, and a
plant error's arm; and a batch of perfect-tracking cases gives the rows each case gives
alone."""

from dataclasses import replace

import numpy as np
import pytest

from design import load_design
from design.loader import ROOT
from design.settings import EvaluationSettings, PlantError
from design.space import set_field
from design.study import load_study
from design.task import load_task
from optimisation.evaluation import evaluate_designs
from optimisation.metrics import METRICS, compute_metrics
from optimisation.metrics.design_metrics import payload_capacities, payload_capacity
from optimisation.metrics.registry import compute_metrics_batch
from optimisation.search.cases import Case, evaluate_case, evaluate_cases, sweep_cases

PRESETS = {"trallfa": "machining_cell", "puma560": "machining_cell_puma560"}
#: A plant error both presets have the fields for: a heavier link 3, a weaker shoulder.
HEAVY = PlantError(
    name="heavy",
    scale={"link3.mass_kg": 1.3, "drives.shoulder.torque_limit_N_m": 0.9},
)


def _designs(preset: str, n: int, seed: int) -> list:
    """``n`` designs around ``preset``: counterweight and link 3's mass drawn at random."""
    base = load_design(ROOT / f"studies/designs/{preset}.yaml")
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        design = set_field(base, "counterweight.mass_kg", rng.uniform(0, 30))
        design = set_field(design, "counterweight.distance_m", rng.uniform(0.1, 0.4))
        out.append(set_field(design, "link3.mass_kg", rng.uniform(4, 20)))
    return out


def _assert_equal(batch: dict, alone: dict) -> None:
    """The same metrics, each equal to 1e-12 relative (bitwise where nothing differs)."""
    assert batch.keys() == alone.keys()
    for name, value in alone.items():
        assert batch[name] == pytest.approx(value, rel=1e-12, abs=0.0), name


@pytest.mark.parametrize("preset", PRESETS)
@pytest.mark.parametrize("controller", ["pd_gravity_table", "computed_torque"])
def test_a_batch_equals_each_design_alone(preset, controller):
    task = load_task(ROOT / f"studies/tasks/{PRESETS[preset]}.yaml")
    settings = EvaluationSettings(
        controller=controller,
        fidelity="perfect_tracking",
        payloads_kg=(0.0, 5.0, 10.0),
        plant_errors=(HEAVY,),
        workspace_grid=9,
    )
    designs = _designs(preset, 4, seed=3)
    # The batch's controller models are all built before any metric: their shared Drake
    # plant was last moved to another design, for all but one design of the batch.
    evs = evaluate_designs(designs, task, settings)
    assert all(ev.controller_model is not None for ev in evs)
    batch = compute_metrics_batch(evs)
    alone = [compute_metrics(evaluate_designs([d], task, settings)[0]) for d in designs]
    assert {"payload_capacity_kg", "settled_error_static_mm"} <= batch[0].keys()
    for b, a in zip(batch, alone):
        _assert_equal(b, a)
    # The designs differ, so a batch that mixed them up would not pass.
    assert len({round(b["payload_capacity_kg"], 9) for b in batch}) == len(batch)


def test_payload_capacities_are_each_designs():
    """The stacked search over designs, drives and zoom levels gives each design's own
    capacity and worst pose, in the batch's order."""
    designs = _designs("trallfa", 3, seed=5) + _designs("puma560", 2, seed=6)
    values, poses = payload_capacities(designs)
    for design, value, pose in zip(designs, values, poses):
        one, at = payload_capacity(design)
        assert value == one
        np.testing.assert_array_equal(pose, at)


def test_batched_metrics_are_registered_with_both_paths():
    """A batched metric's design value, run value and arm value all come from its batch
    function (the formula lives once); a batched design metric (one value per evaluation)
    has no run or arm value."""
    batched = [m for m in METRICS.values() if m.batch_fn is not None]
    assert {"payload_capacity_kg", "gravity_table_error_max_N_m"} <= {m.name for m in batched}
    for m in batched:
        per_design = m.name == "gravity_table_error_max_N_m"
        assert per_design or m.run_fn is not None or m.arm_fn is not None, m.name


def test_gravity_table_errors_of_a_batch_are_each_designs():
    """gravity_table_error_max_N_m of a batch whose tables differ in size (the elbow's
    range and the table's resolution differ) equals each design's alone, bit for bit, in
    the batch's order; a law without a table has none.  Its kernel is compiled once for
    a batch and for one design alone (the same argument types and layouts)."""
    from optimisation.metrics.controller import _table_errors

    task = load_task(ROOT / "studies/tasks/machining_cell.yaml")
    designs = _designs("trallfa", 3, seed=7)
    designs[1] = set_field(designs[1], "drives.elbow.position_min_rad", -0.2)
    fine = EvaluationSettings(fidelity="perfect_tracking", payloads_kg=(0.0,))
    evs = evaluate_designs(designs, task, fine)
    evs += evaluate_designs(designs[:1], task, replace(fine, controller="computed_torque"))
    sizes = {ev.controller_model.gravity.t2s_N_m.shape for ev in evs[:3]}
    assert len(sizes) == 2
    name = "gravity_table_error_max_N_m"
    batch = METRICS[name].batch_fn(evs)
    alone = [METRICS[name].fn(ev) for ev in evs]
    assert batch == alone and batch[3] is None and all(v > 0.0 for v in batch[:3])
    assert len(set(batch[:3])) == 3
    assert len(_table_errors.signatures) == 1, _table_errors.signatures


def test_perfect_tracking_cases_batched_give_the_rows_of_each_case():
    """evaluate_cases runs a perfect-tracking study's cases as one batch; each row equals
    the row of that case evaluated alone (timing columns aside)."""
    study = load_study(ROOT / "studies/smoke.yaml")
    cases = sweep_cases(study)[:4]
    together = evaluate_cases(study, cases)
    for case, row in zip(cases, together):
        alone = evaluate_case(study, case)
        assert row.keys() == alone.keys()
        for key, value in alone.items():
            if key in ("seconds", "dynamics_seconds"):
                continue
            if isinstance(value, float):
                assert row[key] == pytest.approx(value, rel=1e-12, abs=0.0), key
            else:
                assert row[key] == value, key


@pytest.mark.parametrize("controller", ["pd_gravity_table", "computed_torque"])
def test_rest_poses_solved_together_are_each_set_points(controller):
    """static_settled_poses solves every set-point and payload of a design in one Newton
    iteration over stacked rows, each row stopping at its own convergence: each rest pose
    equals the one solved alone, and is a root of the static balance (it moved)."""
    from models.controllers import build_controller_model
    from models.perfect_tracking import static_settled_pose, static_settled_poses

    design = _designs("trallfa", 1, seed=9)[0]
    task = load_task(ROOT / "studies/tasks/machining_cell.yaml")
    settings = EvaluationSettings(controller=controller, fidelity="perfect_tracking")
    ev = evaluate_designs([design], task, settings)[0]
    cs = ev.settings.controller_settings
    model = build_controller_model(design, cs, q_nominal=ev.trajectory.q_start)
    stops = np.array([s.q for s in ev.trajectory.stops])
    q_ref = np.concatenate([stops, stops])
    payloads = np.repeat([2.0, 9.0], len(stops))
    together = static_settled_poses(model, cs, controller, q_ref=q_ref, payload_kg=payloads)
    for q, ref, m in zip(together, q_ref, payloads):
        alone = static_settled_pose(model, cs, controller, q_ref=ref, payload_kg=m)
        np.testing.assert_allclose(q, alone, rtol=1e-12, atol=1e-15)
        assert np.max(np.abs(q - ref)) > 1e-6  # the payload moved it off the set-point


def test_rest_poses_of_several_models_in_one_call_are_each_models():
    """pd_rest_poses solves the set-points of several controller models (their own
    gravity tables, of different sizes, gains and true arms) in one compiled call: each
    model's rest poses equal, bit for bit, those of its model alone."""
    from models.controllers import build_controller_model
    from models.perfect_tracking import pd_rest_poses, static_settled_poses

    designs = _designs("trallfa", 3, seed=11)
    designs[2] = set_field(designs[2], "drives.elbow.position_min_rad", -0.3)
    task = load_task(ROOT / "studies/tasks/machining_cell.yaml")
    settings = EvaluationSettings(fidelity="perfect_tracking")
    items = []
    for k, ev in enumerate(evaluate_designs(designs, task, settings)):
        cs = ev.settings.controller_settings
        model = build_controller_model(ev.design, cs, q_nominal=ev.trajectory.q_start)
        stops = np.array([s.q for s in ev.trajectory.stops])
        items.append((model, np.concatenate([stops, stops]), np.repeat([k, 8.0], len(stops))))
    assert len({model.gravity.t2s_N_m.shape for model, _, _ in items}) == 2
    together = pd_rest_poses(items)
    for (model, q_ref, payloads), q in zip(items, together):
        cs = settings.controller_settings
        alone = static_settled_poses(
            model, cs, "pd_gravity_table", q_ref=q_ref, payload_kg=payloads
        )
        np.testing.assert_array_equal(q, alone)
        assert np.max(np.abs(q - q_ref)) > 1e-6
    assert not np.array_equal(together[0], together[1])


def test_perfect_tracking_runs_stacked_are_each_run():
    """perfect_tracking_runs passes the runs of several designs, trajectories and payloads
    to one compiled call: each run equals its perfect_tracking_run alone, and its
    reactions the one-design Newton-Euler pass (joint_reactions) to 1e-12."""
    from models import perfect_tracking as pt
    from models.reactions import joint_reactions
    from models.trajectory import planned_cycle

    task = load_task(ROOT / "studies/tasks/machining_cell.yaml")
    settings = EvaluationSettings(fidelity="perfect_tracking")
    designs = _designs("trallfa", 3, seed=11)
    plans = [planned_cycle(d, task, settings) for d in designs]
    runs = [(d, t, m) for d, t in zip(designs, plans) for m in (0.0, 7.5)]
    together = pt.perfect_tracking_runs(runs)
    for (design, trajectory, payload), run in zip(runs, together):
        alone = pt.perfect_tracking_run(design=design, trajectory=trajectory, payload_kg=payload)
        for name in ("t_s", "q_rad", "motor_torque_N_m", "tool_position_m"):
            np.testing.assert_array_equal(getattr(run, name), getattr(alone, name))
        forces, moments = joint_reactions(
            design, run.q_rad, run.v_rad_per_s, run.a_ref_rad_per_s2, payload_kg=payload
        )
        scale = np.abs(forces).max()
        np.testing.assert_allclose(run.reaction_force_N, forces, rtol=0, atol=1e-12 * scale)
        scale = np.abs(moments).max()
        np.testing.assert_allclose(run.reaction_moment_N_m, moments, rtol=0, atol=1e-12 * scale)
        assert run.payload_kg == payload


def test_motion_terms_in_chunks_are_each_runs(monkeypatch):
    """The velocity and waist-rate coupling of a batch whose runs' motion terms are stacked
    in several chunks (a run never split) equal each run's own (its batch of one)."""
    from optimisation.metrics import coupling

    monkeypatch.setattr(coupling, "MOTION_CHUNK_SAMPLES", 1000)
    task = load_task(ROOT / "studies/tasks/machining_cell_puma560.yaml")
    settings = EvaluationSettings(fidelity="perfect_tracking", payloads_kg=(0.0, 4.0, 8.0))
    evs = evaluate_designs(_designs("puma560", 3, seed=13), task, settings)
    pairs = [(ev, run) for ev in evs for run in ev.finished_runs]
    assert sum(len(run.t_s) for _, run in pairs) > 3 * coupling.MOTION_CHUNK_SAMPLES
    names = (
        "velocity_coupling_ratio",
        "waist_velocity_torque_max_N_m",
        "waist_velocity_coupling_max",
    )
    for name in names:
        metric = METRICS[name]
        together = metric.batch_fn(evs)
        alone = [metric.batch_fn([ev])[0] for ev in evs]
        assert together == pytest.approx(alone, rel=1e-12, abs=0.0), name
        runs = [metric.run_fn(ev, run) for ev, run in pairs]
        assert len(set(runs)) > 1, name  # the runs differ: a mix-up would show


def test_a_batch_without_runs_keeps_each_cases_reason():
    """A batch whose designs cannot reach the task has no run to stack: each row is failed
    with the task's reason (not the batched metrics' error), alone or beside good cases."""
    study = load_study(ROOT / "studies/smoke.yaml")
    good = sweep_cases(study)[0]
    short = set_field(study.space.base, "link2.length_m", 0.2)
    bad = Case("bad", "baseline", None, good.x, design=short)
    for batch in ([bad], [good, bad]):
        rows = {row["case_id"]: row for row in evaluate_cases(study, batch)}
        assert rows["bad"]["failed"] and rows["bad"]["reason"].startswith("task: "), rows
        if good in batch:
            assert not rows[good.case_id]["failed"]
            assert rows[good.case_id]["coupling_index_max"] > 0.0
