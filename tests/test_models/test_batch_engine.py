"""The batched closed-loop engine (models/batch/) against the Drake diagram it mirrors.

Its parts first (the closed-form plant against Drake, the stacked gravity tables and the
batched laws against the single-design ones), then whole runs: designs x payload cases in
one batch against ``simulate`` on a short two-stop task, a diverging run failing alone,
chunking changing nothing, and the metric registry reading the results.
"""

from dataclasses import replace

import numpy as np
import pytest
from helpers.factories import metrics_of_runs, preset, random_design, two_stop_task

from design.arm import JOINT_NAMES
from design.settings import SlidingModeSettings, settings_for
from design.task import Task
from models import drives
from models import dynamics as dy
from models.batch.arm import ArmDynamics
from models.batch.control import BatchedControllerModel
from models.batch.engine import EngineSettings, Grid, Run, simulate_batch
from models.batch.gravity import GravityTables
from models.controllers import CONTROLLERS, ControllerSettings, build_controller_model
from models.kinematics import tool_position
from models.plant import actuation_matrix, build_arm_plant
from models.simulation import SimulationSettings, simulate
from models.trajectory import plan, setpoint_joints

#: The payload cases paired with Drake, per case below: none and the heaviest on trallfa
#: (where sliding mode's worst agreements quoted below were measured), one of the two on
#: each other case, so that every law's batch mixes both.  The payload is a number the same
#: code runs with (no branch on it), and each pairing is a Drake closed loop.
PAYLOADS = {
    "trallfa": (0.0, 10.0),
    "puma560": (10.0,),
    "trallfa-parallelogram": (0.0,),
    "trallfa-parallelogram-coulomb": (10.0,),
}
#: Two stops per preset (the smoke study's for trallfa; the PUMA cell's first two).
STOPS = {
    "trallfa": ((1.45, -0.35, 0.85), (0.9, 0.9, 0.8)),
    "puma560": ((0.70, -0.17, 0.45), (0.17, 0.60, 0.40)),
}
#: name -> (preset, elbow actuation, Coulomb friction per drive in N m or None: the preset's).
#: The presets carry their envelopes, the PUMA 560 its published Coulomb friction; the last
#: case adds Coulomb friction to a parallelogram arm.
CASES = {
    "trallfa": ("trallfa", "relative", None),
    "puma560": ("puma560", "relative", None),
    "trallfa-parallelogram": ("trallfa", "parallelogram", None),
    "trallfa-parallelogram-coulomb": ("trallfa", "parallelogram", (20.0, 30.0, 15.0)),
}


def _two_stop_task(preset_name: str, dwell_s: float = 0.2) -> Task:
    a, b = STOPS[preset_name]
    return two_stop_task(
        a, b, dwell_a_s=dwell_s, dwell_b_s=dwell_s, cyclic=True, names=("chuck", "gauge")
    )


def _case(name: str):
    preset_name, actuation, coulomb = CASES[name]
    design = replace(preset(preset_name), elbow_actuation=actuation)
    if coulomb is not None:
        d = design.drives
        friction = {
            n: replace(getattr(d, n), coulomb_friction_N_m=c) for n, c in zip(JOINT_NAMES, coulomb)
        }
        design = replace(design, drives=replace(d, **friction))
    task = _two_stop_task(preset_name)
    return design, task, plan(design, task, schedule="decoupled_waist")


def _coulomb(design, v):
    """The drives' Coulomb friction tau_c tanh(v / v_s) (N m), which Drake's plant lacks."""
    return drives.coulomb_torque_N_m(
        drives.coulomb_friction_N_m(design), drives.coulomb_smoothing_speed_rad_per_s(design), v
    )


# --- the parts ---------------------------------------------------------------------------


def test_closed_form_plant_equals_drake():
    """Forward and inverse dynamics, mass matrix and energy of stacked runs (rotors,
    friction, real links, payloads) against each run's Drake plant: 1e-9 of the scale."""
    rng = np.random.default_rng(3)
    designs = [preset("trallfa"), preset("puma560")] + [
        random_design(rng, slender=False, rotor=True, friction=True) for _ in range(4)
    ]
    payloads = rng.uniform(0.0, 8.0, len(designs))
    singles = [ArmDynamics.of(d, payload_kg=p) for d, p in zip(designs, payloads)]
    batch = ArmDynamics.stack(singles)
    q, v, tau = (
        rng.uniform(-2.0, 2.0, (3, len(designs), 3)) * np.array([1.0, 1.0, 50.0])[:, None, None]
    )
    vdot = batch.forward_dynamics(q, v, tau)
    mass = batch.mass_matrix(q)
    energy = batch.mechanical_energy(q, v)
    for i, (design, payload) in enumerate(zip(designs, payloads)):
        arm = build_arm_plant(design=design, payload_kg=payload)
        context = arm.plant.CreateDefaultContext()
        dy.set_state(arm, context, q[i], v[i])
        # Drake's plant has no Coulomb friction (the PUMA 560's): its known term is applied.
        expected = dy.forward_dynamics(arm, context, tau[i] - _coulomb(design, v[i]))
        np.testing.assert_allclose(vdot[i], expected, rtol=0, atol=1e-9 * np.abs(expected).max())
        m = dy.mass_matrix(arm, context)
        np.testing.assert_allclose(mass[i], m, rtol=0, atol=1e-9 * np.abs(m).max())
        back = singles[i].inverse_dynamics(q[i], v[i], vdot[i])
        np.testing.assert_allclose(back, tau[i], rtol=0, atol=1e-9 * np.abs(tau[i]).max())
        e = dy.mechanical_energy(arm, context)
        assert abs(energy[i] - e) < 1e-9 * abs(e)


#: Designs, beliefs and table resolutions for the controller-model checks.
CELLS = (
    ("trallfa", "relative", SlidingModeSettings()),
    ("puma560", "relative", SlidingModeSettings(model_payload="balanced")),
    (
        "trallfa",
        "parallelogram",
        SlidingModeSettings(
            model_payload=3.0, gravity_resolution_rad=0.02, bandwidth_rad_per_s=(12.0, 15.0, 18.0)
        ),
    ),
    (
        "trallfa",
        "relative",
        SlidingModeSettings(
            link3_inertia_error=0.2, model_payload=5.0, bandwidth_rad_per_s=(20.0, 9.0, 14.0)
        ),
    ),
)


def _model(cell):
    name, actuation, settings = cell
    design = replace(preset(name), elbow_actuation=actuation)
    return build_controller_model(design, settings, q_nominal=np.array([0.1, 0.4, 0.7]))


def _models():
    return [_model(cell) for cell in CELLS]


def test_stacked_gravity_tables_equal_each_database_bit_for_bit():
    """Mixed grids (sizes differ), poses inside and outside them, and a NaN pose."""
    models = _models()
    tables = GravityTables.stack([m.gravity for m in models])
    rng = np.random.default_rng(0)
    for _ in range(50):
        q = rng.uniform(-4.0, 4.0, (len(models), 3))
        expected = np.array([m.gravity.at(x) for m, x in zip(models, q)])
        np.testing.assert_array_equal(tables.at(q), expected)
    assert np.isnan(tables.at(np.full((len(models), 3), np.nan))[:, 1:]).all()


@pytest.mark.parametrize("controller", list(CONTROLLERS))
def test_a_batched_law_equals_the_law_on_each_model(controller):
    """CONTROLLERS[name] on a BatchedControllerModel gives, run by run, what it gives on
    each run's ControllerModel (the function SampledController calls), memory rates too."""
    settings = settings_for(controller)  # the models: sliding mode's, switching terms too
    models = _models()
    batch = BatchedControllerModel.stack(models)
    batched = CONTROLLERS[controller](batch, settings)
    singles = [CONTROLLERS[controller](m, settings) for m in models]
    rng = np.random.default_rng(1)
    q, v, q_ref, v_ref, a_ref = rng.uniform(-1.0, 1.0, (5, len(models), 3))
    memory = np.array(batched.memory0) * rng.uniform(0.5, 2.0, np.shape(batched.memory0))
    u, rate = batched.law(0.0, q, v, q_ref, v_ref, a_ref, memory)
    for i, spec in enumerate(singles):
        np.testing.assert_array_equal(spec.memory0, batched.memory0[i])
        u1, rate1 = spec.law(0.0, q[i], v[i], q_ref[i], v_ref[i], a_ref[i], memory[i])
        np.testing.assert_allclose(u[i], u1, rtol=1e-12, atol=1e-12 * np.abs(u1).max())
        np.testing.assert_allclose(rate[i], rate1, rtol=1e-12, atol=1e-300)


def test_computed_torque_model_is_the_believed_plant():
    """The closed form computed torque uses equals the believed design's Drake plant
    (payload belief and link-3 inertia error included) to 1e-9."""
    rng = np.random.default_rng(2)
    for cell in CELLS:
        # Checked as each is built: models share one Drake Context per role (PLANTS), which
        # the next build re-targets, so only the newest model's arm/context is its own.
        model = _model(cell)
        q, v, a = rng.uniform(-2.0, 2.0, (3, 3))
        dy.set_state(model.arm, model.context, q, v)
        expected = dy.inverse_dynamics(model.arm, model.context, a) + _coulomb(model.design, v)
        ours = model.dynamics.inverse_dynamics(q, v, a)
        np.testing.assert_allclose(ours, expected, rtol=0, atol=1e-9 * np.abs(expected).max())


def test_the_grid_holds_every_event_time():
    fast = Grid.of(ControllerSettings(rate_Hz=500.0), SimulationSettings())
    assert (fast.control_every, fast.log_every, fast.watch_every) == (1, 5, 5)
    slow = Grid.of(ControllerSettings(rate_Hz=50.0), SimulationSettings(log_period_s=0.01))
    assert (slow.control_every, slow.log_every, slow.watch_every) == (2, 1, 1)
    with pytest.raises(ValueError, match="sampled"):
        Grid.of(ControllerSettings(rate_Hz=None), SimulationSettings())


# --- whole runs against simulate -----------------------------------------------------------


#: `make test-fast` pairs the default law only: each law's pairing is 8 Drake closed loops
#: (some 5 s of CPU); the other three are left to `make test` (marked slow).
PAIRED_LAWS = [
    pytest.param(c, marks=() if c == "pd_gravity_table" else pytest.mark.slow, id=c)
    for c in CONTROLLERS
]


@pytest.fixture(scope="module", params=PAIRED_LAWS)
def paired(request):
    """Per controller: every case x payload in ONE engine batch, and each by simulate."""
    controller = request.param
    cases = {name: _case(name) for name in CASES}
    runs = [Run(d, t, p) for name, (d, _, t) in cases.items() for p in PAYLOADS[name]]
    # Sliding mode: the report's law, whose drift along its line the tolerances below were
    # measured on; without a disturbance bound (one per design, not shared by a batch) the
    # feed-forward law's switching term holds no unmodelled payload (its engines' agreement:
    # tests/test_models/test_sliding_feedforward.py).
    # Each drive at its own w (the parallelogram cases carry it through B).
    old_law = settings_for(controller, bandwidth_rad_per_s=(13.0, 15.0, 17.0))
    if controller == "sliding_mode":
        old_law = replace(old_law, sliding_feedforward=False)
    batch = simulate_batch(runs, controller=controller, controller_settings=old_law)
    pairs = {}
    for run, ours in zip(runs, batch):
        name = next(n for n, c in cases.items() if c[0] is run.design)
        drake = simulate(
            design=run.design,
            trajectory=run.trajectory,
            controller=controller,
            payload_kg=run.payload_kg,
            controller_settings=old_law,
        )
        pairs[(name, run.payload_kg)] = (drake, ours, run.trajectory)
    return controller, pairs


def _pointwise(design) -> float:
    """How closely the engine's samples follow Drake's, as a share of the peak: 1e-5, and
    2.5e-4 with Coulomb friction (its steep tanh near rest; see the agreement test)."""
    return 2.5e-4 if drives.has_coulomb_friction(design) else 1e-5


def _without_envelopes(design):
    """The design with every drive's no-load speed removed (a flat torque limit)."""
    d = design.drives
    flat = {n: replace(getattr(d, n), no_load_speed_rad_per_s=None) for n in JOINT_NAMES}
    return replace(design, drives=replace(d, **flat))


def _near(ours: float, theirs: float, *, rel: float, atol: float) -> bool:
    return abs(ours - theirs) <= max(rel * abs(theirs), atol)


def _dwell_ends(result, trajectory) -> np.ndarray:
    """Log indices at the end of each dwell (as optimisation.metrics.error takes them)."""
    return np.array(
        [
            max(0, int(np.searchsorted(result.t_s, s.t_leave_s, side="right")) - 1)
            for s in trajectory.stops
        ]
    )


def _peak_total_power_W(result, design) -> float:
    """max over time of sum_i max(u_i y_i', 0) with y' = B^T v (W): the actuator
    metric's peak total power (optimisation/metrics/actuator.py)."""
    y_dot = result.v_rad_per_s @ actuation_matrix(design.elbow_actuation)
    return float(np.maximum(result.motor_torque_N_m * y_dot, 0.0).sum(1).max())


@pytest.mark.parametrize("case", list(CASES))
def test_the_engine_agrees_with_simulate(paired, case):
    """Tool error (max, RMS, at each dwell's end) within 1% or 0.05 mm, peak |u| per drive
    and peak total power within 1%, the same verdict and log times.  Measured, worst over
    cases and payloads: pd_gravity_table, computed_torque and mrac within 4e-10 m and 1e-6
    relative on the tool errors, 2e-8 on the peaks.  Sliding mode amplifies the 1e-9 rad
    the integrators differ by (its settled state drifts along the switching line): up to
    0.43 mm (1.2%) at a dwell's end (trallfa at 10 kg), where Drake's own accuracy 1e-6
    against 1e-10 moves it 0.2 mm (0.56%) and the engine is 0.22 mm (0.6%) from Drake at
    1e-10, so its dwell ends are held to 2%; peaks within 3e-4.  Reactions (closed-form
    Newton-Euler here, Drake's output there): peaks within 1%, and every sample within
    1e-5 of the peak but for sliding mode, whose switched torque jumps at single samples:
    its peak waist reaction force (trallfa, 10 kg) is 371.1 N here, 372.0 N on Drake at
    accuracy 1e-10 and 351.2 N on Drake at its default 1e-6, so sliding mode's reaction
    peaks are held to 6%, the reference's own error.

    Coulomb friction and the torque-speed envelope are on in the presets (the PUMA 560's
    friction, both presets' envelopes).  The friction's steep tanh near rest (slope
    tau_c / v_s = 520 N m s/rad on the PUMA waist) costs the fixed-step rk3 accuracy: on the
    PUMA 560 the engine is 9e-8 rad from Drake at accuracy 1e-10 where Drake's default is
    9e-9, so its samples agree to 1.6e-5 to 6.5e-5 of the peak torque and reaction
    (measured), held to ``_pointwise(design)`` = 2.5e-4; the tool errors still agree to
    1e-7 relative."""
    controller, pairs = paired
    design = _case(case)[0]
    for payload in PAYLOADS[case]:
        drake, ours, trajectory = pairs[(case, payload)]
        assert ours.failed == drake.failed and not drake.failed, (drake.reason, ours.reason)
        np.testing.assert_allclose(ours.t_s, drake.t_s, rtol=0, atol=1e-12)
        e_d, e_o = drake.tool_error_m, ours.tool_error_m
        ends = _dwell_ends(drake, trajectory)
        for mine, theirs in [
            (e_o.max(), e_d.max()),
            (np.sqrt(np.mean(e_o**2)), np.sqrt(np.mean(e_d**2))),
        ]:
            assert _near(mine, theirs, rel=0.01, atol=5e-5), (controller, payload, mine, theirs)
        rel_ends = 0.02 if controller == "sliding_mode" else 0.01
        for mine, theirs in zip(e_o[ends], e_d[ends]):
            assert _near(mine, theirs, rel=rel_ends, atol=5e-5), (controller, payload, mine)
        peak_d = np.abs(drake.motor_torque_N_m).max(0)
        np.testing.assert_allclose(np.abs(ours.motor_torque_N_m).max(0), peak_d, rtol=0.01)
        power_d = _peak_total_power_W(drake, design)
        assert _near(_peak_total_power_W(ours, design), power_d, rel=0.01, atol=1e-9)
        for field in ("reaction_force_N", "reaction_moment_N_m"):
            theirs, mine = getattr(drake, field), getattr(ours, field)
            peak = np.abs(theirs).max(0)
            rtol = 0.06 if controller == "sliding_mode" else 0.01  # (see the docstring)
            np.testing.assert_allclose(np.abs(mine).max(0), peak, rtol=rtol, atol=1e-4 * peak.max())
            if controller != "sliding_mode":  # (its switched torque, and so vdot, jumps)
                assert np.abs(mine - theirs).max() < _pointwise(design) * peak.max(), field
        np.testing.assert_allclose(ours.q_ref_rad, drake.q_ref_rad, rtol=0, atol=1e-12)
        assert ours.model_payload_kg == drake.model_payload_kg
        assert ours.controller == drake.controller and ours.fidelity == "closed_loop"


def test_logged_torque_is_the_one_held_over_the_last_period(paired):
    """The one-sample convention: u logged at t_k is the sample taken at t_k - period.
    Outside sliding mode the logs agree to 1e-5 of the peak (2.5e-4 with Coulomb friction,
    see above), while a one-sample shift of either log would differ by about 1% of it."""
    controller, pairs = paired
    if controller == "sliding_mode":
        pytest.skip("its switching amplifies 1e-9 rad into single-sample torque jumps")
    for (name, _), (drake, ours, _) in pairs.items():
        peak = np.abs(drake.motor_torque_N_m).max()
        tol = _pointwise(_case(name)[0])
        assert np.abs(ours.motor_torque_N_m - drake.motor_torque_N_m).max() < tol * peak
        shifted = np.abs(ours.motor_torque_N_m[1:] - drake.motor_torque_N_m[:-1]).max()
        assert shifted > 1e-3 * peak


# --- failure, chunks, metrics ----------------------------------------------------------------


def test_a_diverging_run_fails_alone_with_its_reason():
    """A payload far beyond the drives (300 kg) collapses the arm: that run fails with the
    watchdog's reason, at the check simulate fails it, its log ending there; the other
    payload cases of the batch finish with their full logs."""
    design, _, trajectory = _case("trallfa")
    runs = [Run(design, trajectory, p) for p in (0.0, 300.0, 5.0)]
    results = simulate_batch(runs, controller="pd_gravity_table")
    drake = simulate(
        design=design, trajectory=trajectory, controller="pd_gravity_table", payload_kg=300.0
    )
    assert drake.failed and "tool strayed" in drake.reason
    failed = results[1]
    assert failed.failed and failed.reason == drake.reason
    assert failed.extras["t_end_s"] == drake.extras["t_end_s"] < trajectory.duration_s
    np.testing.assert_allclose(failed.t_s, drake.t_s, rtol=0, atol=1e-12)
    assert np.all(np.isfinite(failed.q_rad)) and failed.motor_torque_N_m.shape == (
        len(failed.t_s),
        3,
    )
    for ok in (results[0], results[2]):
        assert not ok.failed and ok.reason == ""
        assert ok.extras["t_end_s"] == trajectory.duration_s
        assert ok.t_s[-1] > trajectory.duration_s - SimulationSettings().log_period_s


@pytest.mark.parametrize(
    ("gains", "guards", "reason"),
    [
        # test_closed_loop's diverging runs: stiff and undamped at 50 Hz (logged at twice
        # the controller's rate), and a negative stiffness with the speed guard off.
        (((1e9,) * 3, (0.0,) * 3, 50.0), {}, "speed"),
        (((-1e3,) * 3, (0.0,) * 3, 500.0), {"max_speed_factor": 1e9}, "tool strayed"),
    ],
)
def test_the_watchdog_stops_a_run_where_simulate_does(gains, guards, reason):
    """Without torque-speed envelopes: with them the drives cannot drive the arm past
    1.25 times their speed limits, so the speed guard (5 times) would never trip."""
    design = _without_envelopes(preset("trallfa"))
    trajectory = plan(design, _two_stop_task("trallfa", dwell_s=1.0))
    kp, kd, rate = gains
    controller_settings = ControllerSettings(kp_N_m_per_rad=kp, kd_N_m_s_per_rad=kd, rate_Hz=rate)
    settings = SimulationSettings(**guards)
    ours = simulate_batch(
        [Run(design, trajectory, 0.0)],
        controller="pd_gravity_table",
        controller_settings=controller_settings,
        settings=settings,
    )[0]
    drake = simulate(
        design=design,
        trajectory=trajectory,
        controller="pd_gravity_table",
        payload_kg=0.0,
        controller_settings=controller_settings,
        settings=settings,
    )
    assert ours.failed and drake.failed and reason in ours.reason and reason in drake.reason
    assert ours.extras["t_end_s"] == drake.extras["t_end_s"]
    assert len(ours.t_s) == len(drake.t_s)


def test_chunks_do_not_change_a_run():
    """Two designs whose cycles end at different times, run as one chunk or as chunks of
    three and one.  Every run's log is the same."""
    runs = [
        Run(d, t, p)
        for name in ("trallfa", "puma560")
        for d, _, t in [_case(name)]
        for p in (0.0, 7.0)
    ]
    assert runs[0].trajectory.duration_s != runs[2].trajectory.duration_s
    one = simulate_batch(runs, controller="mrac")
    split = simulate_batch(runs, controller="mrac", engine=EngineSettings(chunk_runs=3))
    for a, b in zip(one, split):
        assert a.failed == b.failed is False
        np.testing.assert_allclose(a.q_rad, b.q_rad, rtol=0, atol=1e-12)
        np.testing.assert_allclose(a.motor_torque_N_m, b.motor_torque_N_m, rtol=1e-10, atol=1e-9)
        assert a.extras["t_end_s"] == b.extras["t_end_s"]


def test_the_metric_registry_reads_engine_runs_as_it_reads_simulate_runs():
    """Every metric of the default evaluation (pd_gravity_table, payloads 0/5/10 kg) from
    engine runs equals the one from simulate's runs within 1e-6 (measured 5e-9)."""
    from design.settings import EvaluationSettings

    design, task, trajectory = _case("trallfa")
    settings = EvaluationSettings()
    ours = simulate_batch(
        [Run(design, trajectory, p) for p in settings.payloads_kg], controller=settings.controller
    )
    theirs = [
        simulate(design=design, trajectory=trajectory, controller=settings.controller, payload_kg=p)
        for p in settings.payloads_kg
    ]
    values = metrics_of_runs(design, task, settings, trajectory, ours, theirs)
    assert set(values[0]) == set(values[1]) and len(values[0]) > 40
    for name, theirs_value in values[1].items():
        assert _near(values[0][name], theirs_value, rel=1e-6, atol=1e-9), name


def test_the_energy_meter_and_end_state_match_simulate():
    """With ``meter_energy`` the actuator work and friction loss (integrated with the
    plant's scheme) and the mechanical energy at start and end match the Drake diagram's
    EnergyMeter and plant within 1e-6 of the work."""
    design, _, trajectory = _case("trallfa-parallelogram")
    settings = SimulationSettings(meter_energy=True)
    ours = simulate_batch(
        [Run(design, trajectory, 4.0)], controller="pd_gravity_table", settings=settings
    )[0]
    drake = simulate(
        design=design,
        trajectory=trajectory,
        controller="pd_gravity_table",
        payload_kg=4.0,
        settings=settings,
    )
    scale = abs(drake.extras["actuator_work_J"]) + drake.extras["friction_loss_J"]
    assert drake.extras["friction_loss_J"] > 0.05 * scale
    for key in ("actuator_work_J", "friction_loss_J", "energy_start_J", "energy_end_J"):
        assert abs(ours.extras[key] - drake.extras[key]) < 1e-6 * scale, key
    assert np.isnan(
        simulate_batch([Run(design, trajectory, 4.0)], controller="mrac")[0].extras[
            "actuator_work_J"
        ]
    )


def test_a_step_commanded_run_agrees_and_its_watchdog_watches_the_dwells_only():
    """The step profile (the set-point handed to each servo at once): the tool starts the
    move as far from its reference as the move is long, so with a tool bound a tenth of
    that both engines finish it (the bound applies in the dwells), agreeing on the tool
    error at each dwell's end (1% or 0.05 mm), the peak torques (1%: the servos saturate)
    and the reference.  The same bound fails a servo too slow to arrive (0.5 rad/s), on
    both engines, at the same check inside a dwell."""
    design, task = preset("trallfa"), _two_stop_task("trallfa", dwell_s=1.0)
    trajectory = plan(design, task, schedule="simultaneous", profile="step")
    q = setpoint_joints(design, task)
    jump_m = float(np.linalg.norm(tool_position(design, q[1]) - tool_position(design, q[0])))
    settings = SimulationSettings(max_tool_error_m=0.1 * jump_m)
    for w, fails in ((8.0, False), (0.5, True)):
        cs = ControllerSettings(bandwidth_rad_per_s=w)
        kw = dict(controller="pd_gravity_table", controller_settings=cs, settings=settings)
        ours = simulate_batch([Run(design, trajectory, 0.0)], **kw)[0]
        drake = simulate(design=design, trajectory=trajectory, payload_kg=0.0, **kw)
        assert ours.failed == drake.failed == fails, (ours.reason, drake.reason)
        assert ours.extras["t_end_s"] == drake.extras["t_end_s"]
        if fails:
            assert ours.reason == drake.reason and "tool strayed" in ours.reason
            t_fail = drake.extras["t_end_s"]
            assert any(s.t_arrive_s <= t_fail <= s.t_leave_s for s in trajectory.stops)
            continue
        assert drake.tool_error_m.max() > 0.9 * jump_m  # far off its reference by design
        ends = _dwell_ends(drake, trajectory)
        for mine, theirs in zip(ours.tool_error_m[ends], drake.tool_error_m[ends]):
            assert _near(mine, theirs, rel=0.01, atol=5e-5)
        peak = np.abs(drake.motor_torque_N_m).max(0)
        np.testing.assert_allclose(np.abs(ours.motor_torque_N_m).max(0), peak, rtol=0.01)
        np.testing.assert_allclose(ours.q_ref_rad, drake.q_ref_rad, rtol=0, atol=1e-12)
        assert not drake.v_ref_rad_per_s.any() and not ours.a_ref_rad_per_s2.any()
