"""Claim 3, reduced: at equal cycle time with the drive-limited pace (the deciding
comparison), decoupling the waist needs more of the supply its drives draw than
simultaneous motion (constant-pressure on trallfa, bus power with and without regeneration
on the PUMA).  With the nominal drives decoupling needs the smallest constant-pressure
supply of the three schedules, on a longer cycle; its mechanical peak lies between the
others'.  Finishing in the same time with sped-up drives it needs about twice the peak
mechanical power of time-coordinated simultaneous motion, and a larger supply."""

import pytest

from optimisation.analyses.decoupled_waist.paced import CRITERIA


@pytest.mark.slow  # a real analysis, reduced: `make test-fast` leaves it out
def test_decoupling_needs_the_smallest_supply_on_the_nominal_drives(quick_analysis, tmp_path):
    r = quick_analysis("decoupled_waist", tmp_path)
    for arm in ("trallfa", "puma560"):
        a = next(x for x in r.arms if x.label == arm)
        nominal = a.nominal  # schedule -> metric
        # The deciding comparison: equal cycle time at the drive-limited pace, on the supply
        # of the arm's drive kind: decoupling needs more than simultaneous motion.
        assert a.kind == {"trallfa": "hydraulic", "puma560": "electric"}[arm]
        for metric in CRITERIA[a.kind].values():
            assert a.paced.ratio(metric) > 1.0
        assert a.paced.schedules["simultaneous"].stretch > 1.0  # decoupled is the slower pace
        d, s, u = (nominal[k] for k in ("decoupled_waist", "simultaneous", "uncoordinated"))
        # The primary finding: nominal drives, the smallest constant-pressure supply.
        for other in (s, u):
            assert d["peak_supply_power_W"] < other["peak_supply_power_W"]
            # Along the reference (perfect tracking) too on trallfa; on the PUMA's cell, whose
            # planned cycle the planning margin lengthened, the simultaneous reference needs
            # slightly less (the closed loop, above, still ranks decoupled first).
            if arm == "trallfa":
                assert d["reference_peak_supply_power_W"] < other["reference_peak_supply_power_W"]
        # ... which the sped-up drives of equal cycle time lose against simultaneous motion.
        assert a.equal_time_ratio(1.0, "simultaneous", supply=True) > 1.0
        # Robustness: the nominal supply ranking holds in most varied cases, the equal-time
        # mechanical one in none.
        cases = len(a.robustness)
        assert cases == 4
        # (the PUMA wins half of its quick cases since the planning margin)
        assert a.robustness_decoupled_first("nominal_supply") >= cases / 2
        assert a.robustness_decoupled_first("equal_time_mechanical") == 0
        # Nominal drives: the decoupled cycle is longer, and its peak below the uncoordinated one.
        assert d["cycle_time_s"] > s["cycle_time_s"] + 0.5
        assert s["cycle_time_s"] == u["cycle_time_s"]
        assert d["peak_total_power_W"] < u["peak_total_power_W"]
        if arm == "trallfa":  # on the PUMA the two mechanical peaks are within 4 %
            assert s["peak_total_power_W"] < d["peak_total_power_W"]
        # Equal cycle time (the drives sped up for the decoupled schedule only).
        dec, sim = a.at("decoupled_waist", 1.0), a.at("simultaneous", 1.0)
        assert dec.speed_scale > 1.2
        assert sim.speed_scale == 1.0
        assert a.equal_time_ratio(1.0, "simultaneous") > 1.5
        # (against the uncoordinated schedule it is on either side: 0.89x on trallfa's cell,
        # 1.17x on the PUMA's, since the planning margin: not a direction to assert)
        assert not dec.closed_loop_failed and not sim.closed_loop_failed
        assert dec.peak_total_power_W > sim.peak_total_power_W  # closed loop
        # ... and at every cycle time of the sweep, about twice the simultaneous peak.
        assert a.sweep_ratio("simultaneous").min() > 1.5
        # On the decoupled schedule's own power budget, simultaneous motion is faster.
        assert a.cycle_time_at_budget_s["simultaneous"] < d["cycle_time_s"] - 0.5
    # findings.json is built from the typed result (numbers.py), not beside it.
    assert r.numbers["trallfa_paced_constant_pressure_supply_decoupled_over_simultaneous"] == (
        r.arms[0].paced.ratio("peak_supply_power_W")
    )
    for name in (
        "paced_supply_vs_time.png",
        "total_power_vs_time.png",
        "schedule_metrics.png",
        "peak_power_vs_cycle_time.png",
        "robustness.png",
    ):
        assert (tmp_path / name).stat().st_size > 1000
    assert (tmp_path / "findings.json").exists()


# The helpers, against independent quantities (fast: perfect tracking, no closed loop).


def _arm(label: str):
    from design.analysis import load_analysis
    from design.loader import ROOT

    a = load_analysis(ROOT / "studies" / "paper" / "decoupled_waist.yaml")
    return next((d, t) for lbl, d, t in a.arms if lbl == label)


@pytest.mark.parametrize("schedule", ["decoupled_waist", "simultaneous", "uncoordinated"])
def test_reference_supply_power_agrees_with_the_metric_and_scales_with_k(schedule):
    """reference_load's peak supply power: at least the metric's on the same reference (it
    adds the breakpoints to the grid) and within 2 % of it; and exactly k times as large
    with the drives k times as fast (speeds x k, torque limits kept: sum L_i |k y_i'|), to
    1e-6: the one-sided samples sit 1e-7 s from each breakpoint whatever k, so they are not
    time-scaled exactly (an error of a eps / v, about 1e-7 here)."""
    from design.settings import EvaluationSettings
    from optimisation.analyses.decoupled_waist.load import reference
    from optimisation.evaluation import evaluate
    from optimisation.metrics import compute_metrics

    design, task = _arm("trallfa")
    ev = evaluate(
        design,
        task,
        EvaluationSettings(schedule=schedule, fidelity="perfect_tracking", payloads_kg=(5.0,)),
    )
    metric = compute_metrics(ev, ["reference_peak_supply_power_W"])["reference_peak_supply_power_W"]
    ours = reference(design, task, schedule, "trapezoid", 5.0, 1.0)["peak_supply_power_W"]
    assert metric * (1 - 1e-12) <= ours <= 1.02 * metric
    fast = reference(design, task, schedule, "trapezoid", 5.0, 1.7)["peak_supply_power_W"]
    assert fast == pytest.approx(1.7 * ours, rel=1e-6)


def test_generated_tasks_are_seeded_and_inside_the_drives_ranges():
    from optimisation.analyses.decoupled_waist.robustness import (
        RANGE_MARGIN,
        acceleration_scaled,
        generated_task,
    )

    design, _ = _arm("puma560")
    a = generated_task(design, setpoints=5, seed=3)
    assert a == generated_task(design, setpoints=5, seed=3)
    assert a != generated_task(design, setpoints=5, seed=4)
    for j, drive in enumerate(design.drives.as_tuple()):
        span = drive.position_max_rad - drive.position_min_rad
        for sp in a.setpoints:
            assert drive.position_min_rad + RANGE_MARGIN * span <= sp.joints_rad[j]
            assert sp.joints_rad[j] <= drive.position_max_rad - RANGE_MARGIN * span
    doubled = acceleration_scaled(design, 2.0)
    for old, new in zip(design.drives.as_tuple(), doubled.drives.as_tuple(), strict=True):
        assert new.acceleration_limit_rad_per_s2 == 2.0 * old.acceleration_limit_rad_per_s2
        assert new.speed_limit_rad_per_s == old.speed_limit_rad_per_s


def test_unusable_robustness_parameters_are_refused_before_any_work(tmp_path):
    import dataclasses

    from design.analysis import load_analysis
    from design.loader import ROOT
    from design.schema import ConfigError
    from optimisation.analyses import run_analysis

    a = load_analysis(ROOT / "studies" / "paper" / "decoupled_waist.yaml")
    bad = {**a.spec.parameters, "acceleration_scales": [0.0, 1.0], "generated_setpoints": 1}
    a = dataclasses.replace(
        a, spec=dataclasses.replace(a.spec, parameters=bad, out_dir=str(tmp_path / "out"))
    )
    with pytest.raises(ConfigError) as exc:
        run_analysis(a)
    paths = [p.path for p in exc.value.problems]
    assert paths == ["parameters.acceleration_scales", "parameters.generated_setpoints"]
    assert not (tmp_path / "out").exists()


def test_arms_without_one_drive_kind_are_refused_before_any_work(tmp_path):
    """The supply criterion follows the drives' kind: an arm whose drives do not all state
    one (here the PUMA's elbow unstated, trallfa's waist electric) is refused, naming it."""
    import dataclasses

    from design.analysis import load_analysis
    from design.loader import ROOT
    from design.schema import ConfigError
    from optimisation.analyses import run_analysis

    a = load_analysis(ROOT / "studies" / "paper" / "decoupled_waist.yaml")
    (tl, trallfa, tt), (pl, puma, pt) = a.arms
    mixed = dataclasses.replace(
        trallfa,
        drives=dataclasses.replace(
            trallfa.drives, waist=dataclasses.replace(trallfa.drives.waist, kind="electric")
        ),
    )
    unstated = dataclasses.replace(
        puma,
        drives=dataclasses.replace(
            puma.drives, elbow=dataclasses.replace(puma.drives.elbow, kind=None)
        ),
    )
    a = dataclasses.replace(
        a,
        arms=((tl, mixed, tt), (pl, unstated, pt)),
        spec=dataclasses.replace(a.spec, out_dir=str(tmp_path / "out")),
    )
    with pytest.raises(ConfigError) as exc:
        run_analysis(a)
    paths = [p.path for p in exc.value.problems]
    assert paths == ["cases[0].design (trallfa)", "cases[1].design (puma560)"]
    assert all("hydraulic or electric" in p.reason for p in exc.value.problems)
    assert not (tmp_path / "out").exists()


def test_a_single_drive_s_supply_by_hand():
    """The waist alone on a trapezoid (no friction; gravity does not load it, and the still
    shoulder and elbow draw no power): u = J a while accelerating, so the bus peaks at the
    end of the acceleration phase, J a v (motoring, and net: no other drive to feed or be
    fed), and the constant-pressure supply at cruise, L |v|, with v the planning speed,
    J = M11 at the pose (closed form), a the acceleration limit, L the torque limit."""
    from design.task import SetPoint, Task
    from models import closed_form
    from models.trajectory import plan
    from optimisation.analyses.decoupled_waist.load import reference_load

    design, _ = _arm("trallfa")
    waist = dataclasses_replace(design.drives.waist, viscous_friction_N_m_s_per_rad=0.0)
    design = dataclasses_replace(design, drives=dataclasses_replace(design.drives, waist=waist))
    q = (-0.9, 0.3, 0.8)
    task = Task(
        name="waist_only",
        setpoints=(
            SetPoint(name="a", joints_rad=q, dwell_s=0.5),
            SetPoint(name="b", joints_rad=(1.1, 0.3, 0.8), dwell_s=0.5),
        ),
        cyclic=False,
    )
    tr = plan(design, task, schedule="decoupled_waist", profile="trapezoid")
    load = reference_load(design, tr, 5.0)
    j = float(closed_form.mass_matrix(design, q, payload_kg=5.0)[0, 0])
    v, a = waist.planning_speed_rad_per_s, waist.acceleration_limit_rad_per_s2
    assert v * v / a < 2.0  # the move cruises: the planning speed is reached
    assert load["peak_supply_power_W"] == pytest.approx(waist.torque_limit_N_m * v, rel=1e-9)
    assert load["peak_total_power_W"] == pytest.approx(j * a * v, rel=1e-6)
    assert load["peak_net_power_W"] == pytest.approx(j * a * v, rel=1e-6)


def dataclasses_replace(obj, **changes):
    import dataclasses

    return dataclasses.replace(obj, **changes)


def test_paced_schedules_meet_at_the_slower_cycle_within_the_drives():
    """Drive-limited pace: each schedule's own fastest cycle, then both at the slower one's
    (the faster slowed by exactly (T - dwells) / its motion time), every torque within the
    drives; the ratios are the closed-loop numbers' own quotients."""
    from design.analysis import load_analysis
    from design.loader import ROOT
    from optimisation.analyses import load_parameters
    from optimisation.analyses.common import short_task
    from optimisation.analyses.decoupled_waist.paced import ALL_CRITERIA, paced_schedules

    a = load_analysis(ROOT / "studies" / "paper" / "decoupled_waist.yaml")
    p = load_parameters(a, quick=True)
    design, task = _arm("trallfa")
    task = short_task(task, 2)  # one move, not cyclic: the dwell at its end only
    paced, loads = paced_schedules("t", design, task, p, 5.0)
    by = paced.schedules
    own = {s: by[s].own_cycle_time_s for s in ("decoupled_waist", "simultaneous")}
    assert paced.equal_cycle_time_s == max(own.values())
    slow = max(own, key=own.get)
    fast = min(own, key=own.get)
    assert by[slow].stretch == 1.0 and by[fast].stretch > 1.0
    dwell = sum(sp.dwell_s for sp in task.setpoints[1:])
    stretch = (own[slow] - dwell) / (own[fast] - dwell)
    assert by[fast].stretch == pytest.approx(stretch, rel=1e-12)
    for s in own:
        assert by[s].within_drive_limits == 1.0
        assert loads[s]["t_s"][-1] == pytest.approx(max(own.values()), rel=1e-12)
    for metric in ALL_CRITERIA.values():
        ratio = by["decoupled_waist"].closed[metric] / by["simultaneous"].closed[metric]
        assert paced.ratio(metric) == ratio
        # along the reference, the load's own peaks
        ref = loads["decoupled_waist"][metric] / loads["simultaneous"][metric]
        assert paced.ratio(metric, reference=True) == ref


def test_equal_time_on_the_nominal_drives_takes_the_nominal_closed_loop(monkeypatch):
    """A schedule whose nominal cycle is the equal-time target (k = 1: the simultaneous
    schedule at fraction 1) has its nominal drives there, so its equal-time row reads the
    nominal closed loop instead of simulating the same run again; a shorter target
    simulates the sped-up drives."""
    from types import SimpleNamespace

    import optimisation.analyses.decoupled_waist as dw
    from models.trajectory import plan

    design, task = _arm("trallfa")
    simulated = []
    nominal = SimpleNamespace(failed=False, peak=123.0)

    def closed_loop(fast, *_):
        simulated.append(fast)
        return SimpleNamespace(failed=False, peak=456.0)

    monkeypatch.setattr(dw, "closed_loop", closed_loop)
    monkeypatch.setattr(dw, "compute_metrics", lambda ev, _: {"peak_total_power_W": ev.peak})
    p = dw.Parameters(payload_kg=5.0)
    t_nominal = plan(design, task, schedule="simultaneous", profile=p.profile).duration_s
    for frac, peak in ((1.0, 123.0), (0.85, 456.0)):
        row, _ = dw.equal_time_schedule(
            "trallfa", design, task, "simultaneous", p, 5.0, frac, frac * t_nominal, nominal
        )
        assert row.peak_total_power_W == peak
    assert len(simulated) == 1 and simulated[0] != design
