"""Perfect tracking compiled (models/batch/tracking.py): every run's torques, tool point,
reactions, peaks and RunSummary from one numba pass equal the numpy closed forms run on
the run's own series (closed_form.inverse_dynamics, reactions.joint_reactions,
kinematics.tool_position, RunSummary.of_log, peaks.fold) to 1e-9, and every metric of a
batch equals the one each design gets from its series alone (its runs without the
compiled pass's summary and peaks: the log path), on both presets, every law, a plant
error's arm and a design the drive-limited pace cannot time."""

from __future__ import annotations

from dataclasses import fields, replace

import numpy as np
import pytest
from test_optimisation.test_batched_metrics import HEAVY, PRESETS, _designs

from design.loader import ROOT
from design.settings import EvaluationSettings
from design.space import set_field, with_plant_error
from design.task import load_task
from models import closed_form
from models.batch import peaks
from models.kinematics import tool_position
from models.perfect_tracking import perfect_tracking_runs
from models.plant import actuation_matrix
from models.reactions import joint_reactions
from models.run_summary import RunSummary
from models.trajectory import plan, planned_cycle
from optimisation.evaluation import Evaluation, evaluate_designs
from optimisation.metrics.registry import compute_metrics, compute_metrics_batch

LAWS = ("pd_gravity_table", "computed_torque", "sliding_mode", "mrac")


def _close(actual, expected, name: str, rel: float = 1e-9) -> None:
    """Equal to ``rel`` of the largest |expected| (exact zeros stay exact)."""
    actual, expected = np.asarray(actual, float), np.asarray(expected, float)
    scale = float(np.abs(expected).max(initial=0.0))
    np.testing.assert_allclose(actual, expected, rtol=0, atol=rel * scale, err_msg=name)


def _logged(run):
    """The run as the log path reads it: its series only (no compiled summary or peaks)."""
    return replace(run, extras={"plant_error": run.extras.get("plant_error", "")})


@pytest.mark.parametrize("preset", PRESETS)
def test_compiled_runs_equal_the_numpy_closed_forms(preset):
    task = load_task(ROOT / f"studies/tasks/{PRESETS[preset]}.yaml")
    designs = _designs(preset, 2, seed=21)
    designs.append(with_plant_error(designs[0], HEAVY))  # the erring arm, its own drives
    runs = [
        (d, planned_cycle(d, task, EvaluationSettings()), m) for d in designs for m in (0.0, 6.0)
    ]
    for (design, _, payload), run in zip(runs, perfect_tracking_runs(runs)):
        q, v, a = run.q_rad, run.v_rad_per_s, run.a_ref_rad_per_s2
        tau = closed_form.inverse_dynamics(design, q, v, a, payload_kg=payload)
        b = actuation_matrix(design.elbow_actuation)
        _close(run.joint_torque_N_m, tau, "tau")
        _close(run.motor_torque_N_m, np.linalg.solve(b, tau.T).T, "u")
        _close(run.tool_position_m, tool_position(design, q), "tool")
        forces, moments = joint_reactions(design, q, v, a, payload_kg=payload)
        _close(run.reaction_force_N, forces, "forces")
        _close(run.reaction_moment_N_m, moments, "moments")
        logged = RunSummary.of_log(design, _logged(run))
        for f in fields(RunSummary):
            if f.name == "log":  # the log's own fold: test_the_compiled_log_summary_...
                continue
            _close(getattr(run.extras["summary"], f.name), getattr(logged, f.name), f.name)
        folded = peaks.fold(np.zeros(peaks.COLUMNS), run.motor_torque_N_m, v, b).max(0)
        for key, value in peaks.as_extras(folded).items():
            _close(run.extras["controller_rate_peaks"][key], value, key)


@pytest.mark.parametrize("preset", PRESETS)
def test_the_compiled_log_summary_equals_the_closed_forms(preset):
    """The log summary the compiled pass folds of a perfect-tracking run (its series is
    its log) equals, to 1e-9, the same quantities of its series from models/closed_form.py
    and numpy: drive speeds, the first break of a limit (a weak shoulder's), the payload's
    deflection, |C v|^2 and |M vdot|^2 summed (vdot np.gradient of v), the waist rate's
    and the inertial torques' peaks (at the reference's acceleration), the reference's
    peaks and work; the settling windows' error 0."""
    from models.batch.scalar import payload_deflection
    from models.drive_limits import first_violation
    from models.run_summary import deflection_constants

    task = load_task(ROOT / f"studies/tasks/{PRESETS[preset]}.yaml")
    designs = _designs(preset, 2, seed=41)
    designs.append(set_field(designs[0], "drives.shoulder.torque_limit_N_m", 50.0))
    runs = [
        (d, planned_cycle(d, task, EvaluationSettings()), m) for d in designs for m in (0.0, 6.0)
    ]
    broken = 0
    for (design, _, payload), run in zip(runs, perfect_tracking_runs(runs)):
        log, t, q, v = run.extras["summary"].log, run.t_s, run.q_rad, run.v_rad_per_s
        b = actuation_matrix(design.elbow_actuation)
        b_inv_t = np.linalg.inv(b).T
        u, w = run.motor_torque_N_m, v @ b
        assert log.samples == len(t)
        _close(log.peak_speed_rad_per_s, np.abs(w).max(0), "speed")
        expected = first_violation(design, _logged(run))
        assert (log.first_violation is None) == (expected is None)
        if expected is not None:
            broken += 1
            assert first_violation(design, run) == expected
        constants = deflection_constants(design, payload)
        if constants is not None:
            phi = q[:, 1] + q[:, 2]
            trig = (np.cos(q[:, 0]), np.sin(q[:, 0]), np.cos(q[:, 1]), np.sin(q[:, 1]))
            d = np.stack(payload_deflection(*constants, *trig, np.sin(phi), np.cos(phi)), -1)
            _close(log.payload_deflection_max_m, np.linalg.norm(d, axis=1).max(), "d")
            _close(log.total_error_max_m, np.linalg.norm(d, axis=1).max(), "e + d")
        still = v.copy()
        still[:, 0] = 0.0
        cv = closed_form.bias(design, q, v, payload_kg=payload)
        delta = (cv - closed_form.bias(design, q, still, payload_kg=payload)) @ b_inv_t
        m = closed_form.mass_matrix(design, q, payload_kg=payload)
        ma = np.einsum("nij,nj->ni", m, np.gradient(v, t, axis=0))
        inertial = np.einsum("nij,nj->ni", m, run.a_ref_rad_per_s2) @ b_inv_t
        _close(log.coupling_sums[0], np.sum(cv**2), "|C v|^2")
        _close(log.coupling_sums[1], np.sum(ma**2), "|M vdot|^2")
        _close(log.waist_torque_max_N_m, np.abs(delta[:, 1:]).max(), "waist rate")
        _close(log.waist_inertial_max_N_m, np.abs(inertial[:, 1:]).max(), "inertial")
        power = np.maximum(u * w, 0.0).sum(1)
        supply = (np.abs(w) * [j.torque_limit_N_m for j in design.drives.as_tuple()]).sum(1)
        _close(log.reference_peak_torque_N_m, np.abs(u).max(0), "reference u")
        _close(log.reference_peak_total_power_W, power.max(), "reference power")
        _close(log.reference_peak_supply_power_W, supply.max(), "reference supply")
        _close(log.reference_energy_J, np.trapezoid(power, t), "reference work")
        assert np.all(log.settled_error_mean_m == 0.0) and np.all(log.settling_spread_m == 0.0)
        assert len(log.settled_error_mean_m) == len(runs[0][1].stops)
    assert broken >= 1  # the weak shoulder breaks its limit


def test_a_study_case_keeps_no_reaction_series_and_the_same_metrics():
    """Without logs (a study's cases) perfect tracking's runs keep no reaction series,
    (0, 3, 3) as the batch engine's, and every metric is the one with them, bit for bit:
    the structure metrics read the reactions' peaks of the compiled pass's summary."""
    task = load_task(ROOT / "studies/tasks/machining_cell.yaml")
    settings = EvaluationSettings(
        fidelity="perfect_tracking", payloads_kg=(0.0, 5.0), plant_errors=(HEAVY,)
    )
    designs = _designs("trallfa", 2, seed=45)
    logged = evaluate_designs(designs, task, settings)
    bare = evaluate_designs(designs, task, settings, logs=False)
    for ev in bare:
        for run in ev.runs:
            assert run.reaction_force_N.shape == run.reaction_moment_N_m.shape == (0, 3, 3)
            assert len(run.motor_torque_N_m) == len(run.t_s) > 0
    assert all(r.reaction_force_N.shape[0] > 0 for ev in logged for r in ev.runs)
    for a, b in zip(compute_metrics_batch(logged), compute_metrics_batch(bare)):
        assert a == b and "peak_reaction_force_elbow_N" in a


def _per_design_path(ev: Evaluation) -> dict:
    """The evaluation's metrics from its runs' series alone (the log path)."""
    alone = replace(ev, runs=tuple(_logged(r) for r in ev.runs), cache={})
    return compute_metrics(alone)


def _assert_metrics_equal(batch: dict, alone: dict) -> None:
    assert batch.keys() == alone.keys()
    for name, value in alone.items():
        assert batch[name] == pytest.approx(value, rel=1e-9, abs=1e-12), name


@pytest.mark.parametrize("preset", PRESETS)
@pytest.mark.parametrize("controller", LAWS)
def test_a_batchs_metrics_equal_each_designs_from_its_series(preset, controller):
    task = load_task(ROOT / f"studies/tasks/{PRESETS[preset]}.yaml")
    settings = EvaluationSettings(
        controller=controller,
        fidelity="perfect_tracking",
        payloads_kg=(0.0, 5.0),
        plant_errors=(HEAVY,),
        workspace_grid=7,
    )
    evs = evaluate_designs(_designs(preset, 2, seed=23), task, settings)
    for ev, batch in zip(evs, compute_metrics_batch(evs)):
        assert "rms_torque_waist_N_m" in batch and "peak_reaction_force_elbow_N" in batch
        _assert_metrics_equal(batch, _per_design_path(ev))


def test_a_pace_infeasible_design_beside_a_timed_one():
    """At pace drive_limited a design whose shoulder cannot hold the arm has no plan (no
    runs): the batch's metrics are each design's all the same."""
    task = load_task(ROOT / "studies/tasks/machining_cell.yaml")
    settings = EvaluationSettings(
        fidelity="perfect_tracking", pace="drive_limited", payloads_kg=(0.0, 10.0)
    )
    base = _designs("trallfa", 1, seed=25)[0]
    weak = set_field(base, "drives.shoulder.torque_limit_N_m", 50.0)
    evs = evaluate_designs([base, weak], task, settings)
    assert evs[0].runs and not evs[1].runs and evs[1].infeasibility is not None
    for ev, batch in zip(evs, compute_metrics_batch(evs)):
        _assert_metrics_equal(batch, _per_design_path(ev))


@pytest.mark.parametrize("preset", PRESETS)
@pytest.mark.parametrize("elbow", ["relative", "parallelogram"])
def test_the_workspace_inertias_equal_the_closed_forms(preset, elbow):
    """coupling.actuated_inertias_of (the batch closed form's block-diagonal mass terms,
    M_y^-1 = B^T M^-1 B) equals B^-1 M B^-T of models/closed_form.py's mass matrices and
    its numpy inverse to 1e-9, keeping M_y's exact zeros (the waist's decoupling)."""
    from optimisation.metrics.coupling import actuated_inertias_of, workspace_grid

    designs = [replace(d, elbow_actuation=elbow) for d in _designs(preset, 3, seed=27)]
    payloads = [0.0, 4.0, 9.0]
    poses = np.stack([workspace_grid(d, 9) for d in designs])
    m = closed_form.mass_matrices(designs, poses, payloads_kg=payloads)
    b_inv = np.stack([np.linalg.inv(actuation_matrix(d.elbow_actuation)) for d in designs])
    expected = b_inv[:, None] @ m @ np.swapaxes(b_inv, -1, -2)[:, None]
    m_y, m_y_inv = actuated_inertias_of(designs, poses, payloads)
    _close(m_y, expected, "M_y")
    _close(m_y_inv, np.linalg.inv(expected), "M_y^-1")
    np.testing.assert_array_equal(m_y == 0.0, expected == 0.0)
    assert np.abs(expected[..., 1, 2]).max() > 0.0  # shoulder and elbow coupled


@pytest.mark.parametrize("preset", PRESETS)
def test_the_workspace_figures_are_the_inertias_reduced(preset):
    """coupling.workspace_figures (the compiled pass that keeps no M_y) equals, bit for
    bit, the reductions of actuated_inertias_of's M_y and M_y^-1 at the same poses: the
    largest pairwise coupling index, M_y's diagonal and M_jj (M^-1)_jj - 1, per run of a
    batch whose arms, payloads, elbows and joint ranges differ (each distinct grid's sines
    and cosines taken once, every other pass taking its own)."""
    from optimisation.metrics.coupling import (
        _distinct_poses,
        actuated_inertias_of,
        coupling_indices,
        workspace_figures,
        workspace_poses,
    )

    task = load_task(ROOT / f"studies/tasks/{PRESETS[preset]}.yaml")
    settings = EvaluationSettings(
        fidelity="perfect_tracking", payloads_kg=(0.0, 5.0), plant_errors=(HEAVY,)
    )
    designs = _designs(preset, 2, seed=43)
    designs[1] = replace(designs[1], elbow_actuation="parallelogram")
    low = designs[1].drives.elbow.position_min_rad - 0.2  # a wider elbow range: its own grid
    designs[1] = set_field(designs[1], "drives.elbow.position_min_rad", low)
    evs = evaluate_designs(designs, task, replace(settings, workspace_grid=7))
    pairs = [(ev, run) for ev in evs for run in ev.finished_runs]
    pair_max, diagonal, residual = workspace_figures(pairs)
    arms = [ev.run_design(run) for ev, run in pairs]
    poses = np.stack([workspace_poses(ev, run) for ev, run in pairs])
    m, m_inv = actuated_inertias_of(arms, poses, [run.payload_kg for _, run in pairs])
    np.testing.assert_array_equal(pair_max, coupling_indices(m).max(axis=-1))
    np.testing.assert_array_equal(diagonal, np.einsum("...ii->...i", m))
    np.testing.assert_array_equal(
        residual, np.einsum("...ii->...i", m) * np.einsum("...ii->...i", m_inv) - 1.0
    )
    assert len(pairs) == 8 and len({float(x.max()) for x in pair_max}) == len(pairs)
    assert pair_max.shape == (len(pairs), 49)
    # Two grids, each's sines and cosines taken once for the runs that share it.
    grids, grid_of = _distinct_poses(pairs)
    assert len(grids) == 2 and grid_of.tolist() == [0] * 4 + [1] * 4


@pytest.mark.parametrize("preset", PRESETS)
def test_the_compiled_capacity_is_the_paper_static_torques_minimum(preset):
    """payload_capacities (compiled) is, per design, the payload limit of models/paper.py's
    static torques at the pose it reports (to 1e-9), and no grid pose of the box holds
    less (the 61 x 61 grid of the paper's torques, in numpy)."""
    from design.mass_properties import paper_parameters
    from models import paper
    from optimisation.metrics.design_metrics import payload_capacities, payload_limit_kg

    designs = _designs(preset, 3, seed=29)
    designs.append(replace(designs[0], elbow_actuation="parallelogram"))
    values, poses = payload_capacities(designs)
    for design, value, pose in zip(designs, values, poses):
        d = design.drives
        a = np.linspace(d.shoulder.position_min_rad, d.shoulder.position_max_rad, 61)
        b = np.linspace(d.elbow.position_min_rad, d.elbow.position_max_rad, 61)
        grid = np.stack([np.zeros(61 * 61), *(x.ravel() for x in np.meshgrid(a, b))], -1)
        q = np.concatenate([pose[None], grid])
        b_inv_t = np.linalg.inv(actuation_matrix(design.elbow_actuation)).T
        u0 = paper.static_torque(paper_parameters(design, payload_kg=0.0), q) @ b_inv_t
        u1 = paper.static_torque(paper_parameters(design, payload_kg=1.0), q) @ b_inv_t
        limits = np.array([x.torque_limit_N_m for x in d.as_tuple()])
        m = payload_limit_kg(u0, u1 - u0, limits).min(axis=1)
        assert value == pytest.approx(m[0], rel=1e-9)
        assert value <= m[1:].min() * (1 + 1e-9)


@pytest.mark.parametrize("preset", PRESETS)
def test_the_compiled_table_error_is_the_lookup_against_the_paper(preset):
    """gravity_table_error_max_N_m (compiled) equals the controller's GravityTable looked up
    in numpy against models/paper.py's static torques of its believed design, at the
    table's nodes and the centres of its cells and edges, to 1e-9."""
    from design.mass_properties import paper_parameters
    from models import paper
    from models.controllers import model_payload_kg

    task = load_task(ROOT / f"studies/tasks/{PRESETS[preset]}.yaml")
    settings = EvaluationSettings(fidelity="perfect_tracking", payloads_kg=(0.0, 5.0))
    for ev in evaluate_designs(_designs(preset, 2, seed=31), task, settings):
        db, cs = ev.controller_model.gravity, ev.settings.controller_settings
        p = paper_parameters(ev.controller_model.design, payload_kg=model_payload_kg(ev.design, cs))
        axes = [np.concatenate([x, 0.5 * (x[1:] + x[:-1])]) for x in (db.theta2_rad, db.theta3_rad)]
        a, b = np.meshgrid(*axes, indexing="ij")
        q = np.stack([np.zeros(a.size), a.ravel(), b.ravel()], -1)
        expected = np.abs(db(q) - paper.static_torque(p, q))[:, 1:].max()
        got = compute_metrics(ev, ["gravity_table_error_max_N_m"])["gravity_table_error_max_N_m"]
        assert got == pytest.approx(expected, rel=1e-9)
        assert expected > 1e-3  # the table's interpolation errs: a real figure


@pytest.mark.parametrize("preset", PRESETS)
def test_the_compiled_motion_terms_equal_the_closed_forms(preset):
    """coupling.run_motions (one compiled pass over every run's samples) equals, per run,
    models/closed_form.py's C(q, v) v, C(q, v') v' (v' = v, theta1' = 0) and M(q) of the arm
    it simulated carrying its payload, to 1e-9; a still waist's difference is exactly 0."""
    from optimisation.metrics.coupling import run_motions

    task = load_task(ROOT / f"studies/tasks/{PRESETS[preset]}.yaml")
    settings = EvaluationSettings(
        fidelity="perfect_tracking", payloads_kg=(0.0, 5.0), plant_errors=(HEAVY,)
    )
    evs = evaluate_designs(_designs(preset, 2, seed=33), task, settings)
    pairs = [(ev, run) for ev in evs for run in ev.finished_runs]
    for (ev, run), (cv, cv_still, m) in zip(pairs, run_motions(pairs)):
        arm, q, v = ev.run_design(run), run.q_rad, run.v_rad_per_s
        still = v.copy()
        still[:, 0] = 0.0
        _close(cv, closed_form.bias(arm, q, v, payload_kg=run.payload_kg), "C v")
        _close(cv_still, closed_form.bias(arm, q, still, payload_kg=run.payload_kg), "C v'")
        _close(m, closed_form.mass_matrix(arm, q, payload_kg=run.payload_kg), "M")
        at_rest = v[:, 0] == 0.0
        assert at_rest.any() and np.all(cv[at_rest] == cv_still[at_rest])


@pytest.mark.parametrize("preset", PRESETS)
@pytest.mark.parametrize("controller", ["pd_gravity_table", "mrac"])
def test_the_compiled_rest_poses_balance_the_paper_gravity(preset, controller):
    """static_settled_poses of a PD-type law (compiled Newton) returns poses where the
    law's static torque, Kp B^T (q_ref - q) + B^-1 G_db(q) with the table looked up in
    numpy, balances B^-1 G_true(q) of models/paper.py, to the solve's tolerance; the
    payload moved them off their set-points."""
    from design.mass_properties import paper_parameters
    from models import paper
    from models.perfect_tracking import static_settled_poses

    task = load_task(ROOT / f"studies/tasks/{PRESETS[preset]}.yaml")
    settings = EvaluationSettings(controller=controller, fidelity="perfect_tracking")
    ev = evaluate_designs(_designs(preset, 1, seed=35), task, settings)[0]
    model = ev.controller_model
    stops = np.array([s.q for s in ev.trajectory.stops])
    q_ref, payloads = np.concatenate([stops, stops]), np.repeat([3.0, 11.0], len(stops))
    cs = ev.settings.controller_settings
    q = static_settled_poses(model, cs, controller, q_ref=q_ref, payload_kg=payloads)
    for qi, ref, m in zip(q, q_ref, payloads):
        g_true = paper.static_torque(paper_parameters(model.design, payload_kg=m), qi[None])[0]
        law = model.kp * ((ref - qi) @ model.B) + model.gravity(qi[None])[0] @ model.B_inv.T
        residual = law - g_true @ model.B_inv.T
        assert np.abs(residual).max() <= 1e-8 * (1.0 + np.abs(model.kp).max())
        assert np.abs(qi - ref).max() > 1e-6


def test_designs_planned_alike_share_one_sampling():
    """Two designs differing only in link 3's mass plan the same cycle (two objects, planned
    apart: planned_cycle would share one): their runs share one sampling of it, and each
    run equals the one it gets alone."""
    task = load_task(ROOT / "studies/tasks/machining_cell.yaml")
    light, heavy = (
        set_field(_designs("trallfa", 1, seed=37)[0], "link3.mass_kg", m) for m in (6.0, 14.0)
    )
    s = EvaluationSettings()
    plans = [plan(d, task, schedule=s.schedule, profile=s.profile) for d in (light, heavy)]
    assert plans[0] is not plans[1]
    runs = [(light, plans[0], 2.0), (heavy, plans[1], 2.0)]
    together = perfect_tracking_runs(runs)
    assert together[0].q_rad is together[1].q_rad  # one sampling
    for run, alone in zip(together, (perfect_tracking_runs([r])[0] for r in runs)):
        np.testing.assert_array_equal(run.q_rad, alone.q_rad)
        np.testing.assert_array_equal(run.motor_torque_N_m, alone.motor_torque_N_m)
    assert not np.array_equal(together[0].motor_torque_N_m, together[1].motor_torque_N_m)


def test_a_runs_tags_join_its_extras_and_change_nothing_else():
    """perfect_tracking_runs' ``extras``: each run's tags join its own extras (the study's
    plant error name, given in the call rather than by copying every result), beside the
    compiled pass's summary and peaks, and every series and summary is the untagged run's."""
    task = load_task(ROOT / "studies/tasks/machining_cell.yaml")
    design = _designs("trallfa", 1, seed=53)[0]
    trajectory = planned_cycle(design, task, EvaluationSettings())
    runs = [(design, trajectory, m) for m in (0.0, 4.0)]
    tags = [{"plant_error": ""}, {"plant_error": "heavy"}]
    tagged = perfect_tracking_runs(runs, extras=tags)
    for run, alone, tag in zip(tagged, perfect_tracking_runs(runs), tags):
        assert list(run.extras) == [*alone.extras, "plant_error"]
        assert run.extras["plant_error"] == tag["plant_error"]
        assert "plant_error" not in alone.extras
        peaks_of = (run.extras["controller_rate_peaks"], alone.extras["controller_rate_peaks"])
        for key in peaks_of[1]:
            np.testing.assert_array_equal(peaks_of[0][key], peaks_of[1][key])
        summary, expected = run.extras["summary"], alone.extras["summary"]
        for f in fields(expected):
            if f.name != "log":
                np.testing.assert_array_equal(getattr(summary, f.name), getattr(expected, f.name))
        np.testing.assert_array_equal(run.motor_torque_N_m, alone.motor_torque_N_m)
