"""Claim 6, reduced: every law tuned by max_bandwidth within the same drives, plant errors
in the simulated arm.  Computed torque tracks best with an exact model; sliding mode with
the model's feed-forward (Slotine and Li) has a bound of the model's uncertainty only and
tracks the motion better than PD, but at rest its layer has PD's stiffness, so it is as
sensitive as PD to plant errors and payload; without feed-forward it never leaves its
boundary layer, where it is the PD servo, so its numbers are PD's; the old fractions (a
thin layer, a gain below the bound) cycle at the heavy stop and chatter.  MRAC learns from cycle to
cycle, but a PD servo at MRAC's final gains settles as well: what it adapts is stiffness,
past the ceiling."""

import numpy as np
import pytest

# A real analysis, reduced (some 30 s of closed loops): `make test-fast` leaves it out.
pytestmark = pytest.mark.slow

LAWS = ("pd_gravity_table", "computed_torque", "sliding_mode", "mrac")


def own_ceilings(label: str, payloads_kg) -> tuple[tuple, tuple]:
    """The preset's drives' first resonances on the quick study's cycle (its first two
    set-points, 1 s dwells, decoupled waist) with the heaviest payload (models/resonance.py)
    and, by hand, each drive's ceiling min(2 pi 500 Hz / 20, omega_R / 2) (rad/s)."""
    from helpers.factories import preset

    from design.loader import ROOT
    from design.settings import EvaluationSettings
    from design.task import load_task
    from models.resonance import resonance
    from models.trajectory import planned_cycle
    from optimisation.analyses.common import short_task

    name = {"trallfa": "machining_cell", "puma560": "machining_cell_puma560"}[label]
    task = short_task(load_task(ROOT / "studies" / "tasks" / f"{name}.yaml"), 2, 1.0)
    d = preset(label)
    plan = planned_cycle(d, task, EvaluationSettings(schedule="decoupled_waist"))
    omega = resonance(d, plan, payloads_kg).omega_rad_per_s
    return omega, tuple(min(2 * np.pi * 500.0 / 20.0, w / 2.0) for w in omega)


def test_rival_controllers(quick_analysis, tmp_path):
    r = quick_analysis("rival_controllers", tmp_path)
    assert r.failures == ()
    assert r.resonance_ratio == 2.0 and r.resonance_override is None
    for label, heavy in (("trallfa", 10), ("puma560", 4)):
        arm = r.arm(label)
        variants = {v.variant: v for v in arm.variants}
        # Each preset's own resonances set its drives' ceilings (no assumed 100 rad/s): a
        # half of each drive's omega_R, each preset its own.
        omega, hand = own_ceilings(label, arm.payloads_kg)
        assert arm.resonance_rad_per_s == pytest.approx(omega, rel=1e-12)
        assert arm.ceiling_rad_per_s == pytest.approx(hand, rel=1e-12)
        ceiling = arm.ceiling_rad_per_s
        assert r.numbers[f"{label}_bandwidth_ceiling_elbow_rad_per_s"] == ceiling[2]
        for c in LAWS:
            assert variants[c].law == c and not variants[c].failures
            assert variants[c].bandwidth_rad_per_s <= max(ceiling) * (1 + 1e-12)
        # The PD servo's drives (Kp = M_y w_i^2) each at one share of their own ceiling.
        share = np.array(variants["pd_gravity_table"].gains.bandwidth_rad_per_s) / ceiling
        assert share == pytest.approx(share[0], rel=1e-9) and share[0] <= 1 + 1e-12

        def at(c, kg, name, arm=arm):
            return arm.row(c, kg)[name]

        # An exact model: computed torque and sliding mode's feed-forward (the same model)
        # track alike (within 10 %: under each preset's own, lower, ceilings either may be
        # ahead on the quick cycle), both by far better than the other laws.
        err = {c: at(c, 0, "tool_error_max_mm") for c in LAWS}
        model_based = ("computed_torque", "sliding_mode")
        assert err["computed_torque"] == pytest.approx(err["sliding_mode"], rel=0.1)
        others = min(v for c, v in err.items() if c not in model_based)
        assert max(err[c] for c in model_based) < 0.2 * others
        # Sliding mode without feed-forward (labelled): tuned within the drives, it never
        # leaves its boundary layer, where the bound rule is the PD servo, so at the same w
        # its numbers are PD's.
        old, pd = variants["sliding_mode_pd"], variants["pd_gravity_table"]
        assert old.tuned and old.summary.all_within_drive_limits
        assert np.isfinite(old.gains.boundary_layer_rad[1])  # the shoulder's layer is bounded
        assert old.gains.disturbance_bound_N_m[0] > 0.0  # inertial and friction torques
        for kg in (0, heavy):
            assert old.outside_layer_fraction[kg] == 0.0
        assert old.bandwidth_rad_per_s == pd.bandwidth_rad_per_s
        for name in ("plant_error_settled_change_mm", "settled_error_growth_mm_per_kg"):
            assert getattr(old.summary, name) == pytest.approx(getattr(pd.summary, name), rel=1e-9)
        # Slotine and Li's law (the headline): D is the model's uncertainty only, below the
        # PD-equivalent law's on every drive, so its layer is thinner; the feed-forward
        # tracks the motion better than PD; at rest its layer is PD's stiffness, so its
        # settled error and plant-error change stay within 1 % of PD's.
        sm = variants["sliding_mode"]
        assert sm.tuned and sm.summary.all_within_drive_limits
        for d_sm, d_old in zip(
            sm.gains.disturbance_bound_N_m, old.gains.disturbance_bound_N_m, strict=True
        ):
            assert 0.0 < d_sm < d_old
        assert at("sliding_mode", heavy, "tool_error_max_mm") < 0.8 * at(
            "pd_gravity_table", heavy, "tool_error_max_mm"
        )
        for name in ("plant_error_settled_change_mm", "settled_error_growth_mm_per_kg"):
            assert getattr(sm.summary, name) == pytest.approx(getattr(pd.summary, name), rel=0.01)
        # MRAC learns from one cycle to the next; the PD servo does not ...
        assert variants["mrac"].adaptation_ratio < 0.95
        assert pd.adaptation_ratio == pytest.approx(1.0, abs=0.01)
        # ... but the PD servo at MRAC's final gains settles within 10 % of MRAC: what
        # adapts is the stiffness, beyond the ceiling the other laws are held to.
        mrac = at("mrac", heavy, "settled_error_max_mm")
        assert at("pd_mrac_gains", heavy, "settled_error_max_mm") <= 1.1 * mrac
        assert at("pd_mrac_gains", heavy, "within_drive_limits") == 1.0
        final = arm.mrac_gains.bandwidth_rad_per_s
        assert any(final[j] > ceiling[j] for j in (1, 2))  # shoulder or elbow past its own
        # A belief error of the link-3 inertia matters most to the law that uses the model.
        assert variants["computed_torque"].belief_inertia_error_sensitivity > 1.0
    # The feed-forward law given room below the ceiling (a layer twice as thin): settled
    # within the drives, its switching spring at the ceiling's stiffness, so no less
    # sensitive to the plant errors than PD at the ceiling (to 1 %).
    trallfa = r.arm("trallfa")
    room = trallfa.variant("sliding_mode_room")
    assert trallfa.row("sliding_mode_room", 10.0)["settled"] == 1.0
    assert room.summary.all_within_drive_limits
    pd_change = trallfa.variant("pd_gravity_table").summary.plant_error_settled_change_mm
    assert room.summary.plant_error_settled_change_mm > 0.99 * pd_change
    # The old fractions below the ceiling: a thin layer, left in most samples at 10 kg;
    # trallfa's heavy stop ends in a sustained cycle, outside the drives, and chatters.
    fractions = trallfa.variant("sliding_mode_fractions")
    assert fractions.outside_layer_fraction[10.0] > 0.5
    row = trallfa.row("sliding_mode_fractions", 10.0)
    assert row["settled"] == 0.0 and row["within_drive_limits"] == 0.0
    assert row["ringing_ratio"] > 0.9
    rate = "dwell_torque_rate_rms_N_m_per_s"
    assert row[rate] > 100.0 * trallfa.row("sliding_mode_pd", 10.0)[rate]
    # findings.json's numbers are the typed fields under their keys.
    assert r.numbers["trallfa_mrac_adaptation_ratio"] == trallfa.variant("mrac").adaptation_ratio
    for name in ("error_vs_payload.png", "robustness.png", "chattering.png", "adaptation.png"):
        assert (tmp_path / name).stat().st_size > 1000


@pytest.mark.parametrize(
    ("override", "key"),
    [
        ({"controllers": ["pd_gravity_table", "bang_bang"]}, "parameters.controllers"),
        ({"drake_check": ["computed_torque"], "controllers": ["mrac"]}, "parameters.drake_check"),
        ({"payloads_kg": {"trallfa": [0.0, 10.0]}}, "parameters.payloads_kg"),
        ({"friction_scales": [0.0]}, "parameters.friction_scales"),
        ({"sliding_room_fraction": 1.5}, "parameters.sliding_room_fraction"),
        ({"log_period_s": 0.0}, "parameters.log_period_s"),
        ({"resonance_ratio": 0.0}, "parameters.resonance_ratio"),
        ({"bandwidth_tolerance": -0.01}, "parameters.bandwidth_tolerance"),
        (
            {"structural_resonance_rad_per_s": {"trallfa": 100.0}},
            "parameters.structural_resonance_rad_per_s",
        ),
        ({"structural_resonance_rad_per_s": -1.0}, "parameters.structural_resonance_rad_per_s"),
    ],
)
def test_bad_parameters_are_refused_before_any_work(tmp_path, override, key):
    """A parameter no run can use is a ConfigError naming it, raised before any closed loop
    (and before the output folder is made)."""
    import dataclasses

    from design.analysis import load_analysis
    from design.loader import ROOT
    from design.schema import ConfigError
    from optimisation.analyses import run_analysis

    a = load_analysis(ROOT / "studies" / "paper" / "rival_controllers.yaml")
    spec = dataclasses.replace(
        a.spec,
        parameters={**a.spec.parameters, **override},
        quick={},
        out_dir=str(tmp_path / "out"),
    )
    with pytest.raises(ConfigError) as exc:
        run_analysis(dataclasses.replace(a, spec=spec))
    assert any(p.path == key for p in exc.value.problems), exc.value.problems
    assert not (tmp_path / "out").exists()


def test_ringing_ratio_tells_a_sustained_cycle_from_a_decaying_one():
    """A sinusoid of constant amplitude over the dwell: 1; one decaying as exp(-t / tau):
    the amplitude ratio over a quarter of the dwell, exp(-T / (4 tau)), to the resolution
    of the sampled peaks; an error that is still: 0."""
    from types import SimpleNamespace

    import numpy as np

    from optimisation.analyses.rival_controllers import ringing_ratio

    t = np.arange(0.0, 2.0, 1e-4)
    stop = SimpleNamespace(t_arrive_s=0.0, t_leave_s=2.0)
    trajectory = SimpleNamespace(stops=(stop,))
    wave = np.sin(2 * np.pi * 40.0 * t)  # 20 periods per quarter

    def run(error_m):
        return SimpleNamespace(t_s=t, tool_error_m=error_m)

    sustained = ringing_ratio(run(1e-3 + 2e-4 * wave), trajectory)
    assert sustained == pytest.approx(1.0, abs=1e-6)
    tau = 0.8
    decaying = ringing_ratio(run(1e-3 + 2e-4 * np.exp(-t / tau) * wave), trajectory)
    assert decaying == pytest.approx(np.exp(-0.5 / tau), rel=0.02)
    assert ringing_ratio(run(np.full(t.shape, 1e-3)), trajectory) == 0.0
