"""The max_bandwidth tuning (optimisation/tuning.py) and the tuning rules' gains.

The bracketing against a known feasibility threshold (the search's logic, one batch call
per step); on the real plant: trallfa on the two-stop task breaks its waist's speed limit
at every w (the plan cruises at the limit and any closed loop overshoots it), so the case
fails with the reason; with twice the speed limits every move stays below them and the
ceiling is chosen, the final evaluation runs there and the gain columns report it.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from helpers.factories import preset, two_stop_task

from design.settings import (
    ControllerSettings,
    EvaluationSettings,
    bandwidth_ceiling_rad_per_s,
    check_evaluation,
    drive_ceilings_rad_per_s,
)
from models.controllers import build_controller_model
from models.drive_limits import within_limits
from models.resonance import Resonance
from optimisation import tuning
from optimisation.evaluation import evaluate, evaluate_designs
from optimisation.metrics import compute_metrics

TASK = two_stop_task(
    [1.45, -0.35, 0.85],
    [0.9, 0.9, 0.8],
    dwell_a_s=0.2,
    dwell_b_s=0.2,
    cyclic=True,
    names=("chuck", "gauge"),
)


def _settings(**controller) -> EvaluationSettings:
    """max_bandwidth on the batch engine; the ceiling the sampling rule (157 rad/s: a
    design-independent resonance far above it), unless ``controller`` says otherwise."""
    controller = {"structural_resonance_rad_per_s": 1e6, **controller}
    cs = ControllerSettings(tuning="max_bandwidth", **controller)
    return EvaluationSettings(
        engine="batch", payloads_kg=(0.0, 10.0), workspace_grid=5, controller_settings=cs
    )


def _fast(design, factor: float = 2.0):
    """``design`` with every drive's speed limit ``factor`` times higher."""
    drives = design.drives
    faster = {
        name: replace(getattr(drives, name), speed_limit_rad_per_s=factor * d.speed_limit_rad_per_s)
        for name, d in zip(("waist", "shoulder", "elbow"), drives.as_tuple())
    }
    return replace(design, drives=replace(drives, **faster))


def test_the_ceiling_is_the_sampling_rule_or_the_resonance_over_its_ratio():
    c = ControllerSettings(rate_Hz=500.0, sampling_ratio=20.0)
    sampling = 2 * math.pi * 500 / 20
    assert bandwidth_ceiling_rad_per_s(c) == pytest.approx(sampling, rel=1e-12)
    # The design's own resonances: a third of the lowest (Slotine and Li's rule).
    assert bandwidth_ceiling_rad_per_s(c, (90.0, 60.0, 120.0)) == 20.0
    assert bandwidth_ceiling_rad_per_s(c, (900.0, 600.0, 1200.0)) == pytest.approx(sampling)
    # The override wins over the design's, over resonance_ratio.
    c = replace(c, structural_resonance_rad_per_s=100.0)
    assert bandwidth_ceiling_rad_per_s(c, (30.0, 60.0, 90.0)) == pytest.approx(100.0 / 3)
    assert bandwidth_ceiling_rad_per_s(replace(c, resonance_ratio=2.0)) == 50.0


class _Fake:
    """A fake plant for the search's logic: feasibility a known function of the case's
    design (a number or tuple standing in) and its w per drive; the runs at a w are one
    verdict (``_simulate`` and ``_verdict`` replaced)."""

    def __init__(self, monkeypatch, feasible):
        self.calls = []

        def simulate(cases, frequencies, settings, reuse=None):
            self.calls.append(len(frequencies))
            return [[feasible(c.design, w)] for c, w in zip(cases, frequencies)]

        monkeypatch.setattr(tuning, "_simulate", simulate)
        monkeypatch.setattr(tuning, "_verdict", all)
        rigid = Resonance((None,) * 3, (1.0,) * 3, (0.0,) * 3, 0.0, (math.inf,) * 3)
        monkeypatch.setattr(tuning, "_resonance", lambda case: rigid)


#: A resonance so high that the sampling rule is the ceiling, as the fakes' designs are
#: numbers, not arms (the design's own resonance has its tests in test_resonance.py).
RIGID = {"structural_resonance_rad_per_s": 1e9}


def _w(bw) -> float:
    """The one w of a design whose drives share one ceiling (every drive's the same)."""
    w = bw.bandwidth_rad_per_s
    assert w[0] == w[1] == w[2]
    return w[0]


def test_bisection_brackets_a_known_threshold_with_one_batch_per_step(monkeypatch):
    thresholds = [7.0, 40.0, 200.0, 1.0]  # feasible iff w <= threshold (case i)
    fake = _Fake(monkeypatch, lambda t, w: max(w) <= t)
    c = ControllerSettings(
        tuning="max_bandwidth", bisection_steps=6, bandwidth_tolerance=None, **RIGID
    )
    cases = [tuning.TuningCase(t, None, c, ()) for t in thresholds]
    out = tuning.max_bandwidths(cases, settings=EvaluationSettings(controller_settings=c))
    ceiling, w_min = bandwidth_ceiling_rad_per_s(c), c.min_bandwidth_rad_per_s
    ratio = (ceiling / w_min) ** (1 / 2**6)
    for t, bw in zip(thresholds[:2], out[:2]):
        lo, hi = bw.bracket
        assert bw.scale == lo and _w(bw) == lo * ceiling <= t < hi * ceiling
        assert hi / lo == pytest.approx(ratio, rel=1e-9)
        assert bw.limit == "drive_limits"
    assert out[2].bandwidth_rad_per_s == (ceiling,) * 3  # feasible at the ceiling
    assert out[2].scale == 1.0 and out[2].limit == "sampling"
    assert out[3].bandwidth_rad_per_s is None and out[3].scale is None  # infeasible at w_min
    assert "no servo between every drive at w_min" in out[3].reason
    assert out[3].runs_at_min == (False,)  # its runs at w_min, kept for the grading
    # The ceiling for all four, w_min for the three infeasible there, the interior scan for
    # the one infeasible at both (SCAN_POINTS scales, then each finer level's midpoints),
    # then the two open ones.
    levels = tuning.scan_levels(w_min / ceiling, 1.0)
    scan = [
        tuning.SCAN_POINTS,
        *((tuning.SCAN_POINTS + 1) * 2 ** (k - 1) for k in range(1, levels + 1)),
    ]
    assert fake.calls == [4, 3, *scan, 2, 2, 2, 2, 2, 2]


def test_the_bracket_is_refined_to_the_tolerance(monkeypatch):
    """By default the bisection goes on until hi / lo <= 1.01, so the chosen w is within 1 %
    below the feasible edge: with [10, 50] rad/s and 4 steps the bracket was 5^(1/16) =
    1.106 wide; 1 % needs ceil(log2(ln 5 / ln 1.01)) = 8 steps."""
    edges = [17.1, 28.0, 11.0]
    _Fake(monkeypatch, lambda t, w: max(w) <= t)
    c = ControllerSettings(
        tuning="max_bandwidth",
        bisection_steps=4,
        min_bandwidth_rad_per_s=10.0,
        structural_resonance_rad_per_s=150.0,  # ceiling 50 rad/s
    )
    assert tuning.bisection_steps(c, 10.0, 50.0) == 8
    assert tuning.bisection_steps(replace(c, bandwidth_tolerance=None), 10.0, 50.0) == 4
    cases = [tuning.TuningCase(t, None, c, ()) for t in edges]
    out = tuning.max_bandwidths(cases, settings=EvaluationSettings(controller_settings=c))
    for edge, bw in zip(edges, out):
        lo, hi = bw.bracket
        assert lo * 50.0 == _w(bw) <= edge < hi * 50.0
        assert hi / lo == pytest.approx(5 ** (1 / 2**8), rel=1e-9)
        assert hi / lo <= 1.01 and edge / _w(bw) < 1.01


def test_a_design_whose_lowest_ceiling_is_below_w_min_has_no_servo(monkeypatch):
    fake = _Fake(monkeypatch, lambda t, w: True)
    c = ControllerSettings(tuning="max_bandwidth", min_bandwidth_rad_per_s=10.0, **RIGID)
    monkeypatch.setattr(
        tuning, "_ceilings", lambda c, design, r: (design, ("resonance", "sampling", "sampling"))
    )
    cases = [tuning.TuningCase(t, None, c, ()) for t in ((8.0, 40.0, 50.0), (30.0, 40.0, 50.0))]
    low, high = tuning.max_bandwidths(cases, settings=EvaluationSettings(controller_settings=c))
    assert low.bandwidth_rad_per_s is None and low.runs_at_min == ()
    assert "waist drive's resonance ceiling 8 rad/s is below w_min = 10" in low.reason
    assert high.bandwidth_rad_per_s == (30.0, 40.0, 50.0) and high.limit == "resonance"
    assert fake.calls == [1]  # only the design with room was simulated


def test_a_feasible_band_inside_infeasible_ends_is_found(monkeypatch):
    """Feasible only for 8 <= w <= 20 rad/s (too slow lags into a limit, too stiff overshoots
    into one): the scan finds the band and the bisection brackets its upper edge; a band
    between two neighbouring scales of the scan's finest level stays infeasible, with the
    reason."""
    ceiling, w_min = 2 * math.pi * 500 / 20, 2.0
    n = tuning.scan_scales(w_min / ceiling, 1.0) + 1  # the finest level's intervals
    step = (ceiling / w_min) ** (1 / n)
    between = (w_min * step**7 * 1.001, w_min * step**8 * 0.999)
    bands = [(8.0, 20.0), between]
    _Fake(monkeypatch, lambda b, w: b[0] <= max(w) <= b[1])
    c = ControllerSettings(tuning="max_bandwidth", bisection_steps=6, **RIGID)
    cases = [tuning.TuningCase(b, None, c, ()) for b in bands]
    inside, missed = tuning.max_bandwidths(
        cases, settings=EvaluationSettings(controller_settings=c)
    )
    lo, hi = inside.bracket
    assert 8.0 <= _w(inside) <= 20.0 < _w(inside) * hi / lo
    assert hi / lo <= 1.01
    assert missed.bandwidth_rad_per_s is None and "interior" in missed.reason
    assert f"{n - 1} interior scales, neighbours at most {tuning.SCAN_SPACING:g} apart" in (
        missed.reason
    )


def _band_probe(band: tuple[float, float], calls: list[int]):
    """A pure probe for ``search_scales``: feasible iff alpha is in ``band``; records each
    batch's size in ``calls``."""

    def probe(pairs, keep):
        calls.append(len(pairs))
        return [band[0] <= a <= band[1] for _, a in pairs]

    return probe


def test_the_scan_finds_a_narrow_band_near_the_top_that_four_scales_miss():
    """Floor alpha_min = 0.1, feasible only at 0.80 <= alpha <= 0.88 (a stiffer drive's band
    below its ceiling): four log-spaced scales of [0.1, 1] (0.158, 0.251, 0.398, 0.631)
    miss it; the scan's finer levels find it and the bisection brackets its upper edge 0.88
    within 1 %.  A design without a band costs its two ends and every scale of the finest
    level, and each level is one batch."""
    c = ControllerSettings(tuning="max_bandwidth")
    calls: list[int] = []
    (scale,) = tuning.search_scales([0.1], _band_probe((0.80, 0.88), calls), c)
    lo, hi = scale.bracket
    assert scale.alpha == lo and 0.80 <= lo <= 0.88 < hi and hi / lo <= 1.01
    assert not any(0.80 <= 0.1 * 10 ** (k / 5) <= 0.88 for k in range(1, 5))  # the 4 miss it
    calls.clear()
    (none,) = tuning.search_scales([0.1], _band_probe((2.0, 3.0), calls), c)
    levels, S = tuning.scan_levels(0.1, 1.0), tuning.SCAN_SPACING
    assert none.alpha is None and (S ** (5 * 2 ** (levels - 1)) < 10 <= S ** (5 * 2**levels))
    assert calls == [1, 1, 4, *(5 * 2 ** (k - 1) for k in range(1, levels + 1))]
    assert sum(calls[2:]) == tuning.scan_scales(0.1, 1.0) == 5 * 2**levels - 1


@pytest.mark.parametrize(
    "start", [0.1, 0.13, 0.21, 0.37, 0.5, 0.66, 0.8, 0.85, 1.0 / tuning.SCAN_SPACING]
)
def test_a_band_as_wide_as_the_scan_spacing_is_found_wherever_it_lies(start):
    """Feasible only on [a, S a], S = SCAN_SPACING: the finest level's neighbours are at
    most S apart, so one of them is inside, wherever a lies in [alpha_min, 1 / S]."""
    c = ControllerSettings(tuning="max_bandwidth")
    band = (start, start * tuning.SCAN_SPACING)
    (scale,) = tuning.search_scales([0.1], _band_probe(band, []), c)
    assert scale.alpha is not None and band[0] <= scale.alpha <= band[1]


def test_each_drives_ceiling_is_its_own_resonance_over_r_or_the_sampling_limit():
    """Resonances (60, 90, 600) rad/s, r = 3, 500 Hz / 20: ceilings (20, 30, 157.08) rad/s,
    the elbow's the sampling limit 2 pi 500 / 20; the override gives every drive its own."""
    c = ControllerSettings(rate_Hz=500.0, sampling_ratio=20.0, resonance_ratio=3.0)
    sampling = 2 * math.pi * 500 / 20
    ceilings, limits = drive_ceilings_rad_per_s(c, (60.0, 90.0, 600.0))
    assert ceilings == (20.0, 30.0, sampling)
    assert limits == ("resonance", "resonance", "sampling")
    over = replace(c, structural_resonance_rad_per_s=150.0)
    assert drive_ceilings_rad_per_s(over, (60.0, 90.0, 600.0)) == ((50.0,) * 3, ("resonance",) * 3)


def _resonant(monkeypatch, omega):
    """The tuning's resonances replaced by ``omega`` per drive (the designs are numbers)."""
    r = Resonance((1.0,) * 3, (1.0,) * 3, (0.0,) * 3, 10.0, omega)
    monkeypatch.setattr(tuning, "_resonance", lambda case: r)
    monkeypatch.setattr(tuning, "missing_stiffness_keys", lambda design, c: [])


def test_every_drive_runs_at_the_same_share_of_its_own_ceiling(monkeypatch):
    """Resonances (60, 90, 600) rad/s: ceilings (20, 30, 157.08).  Feasible at every
    ceiling: w = the ceilings, set by resonance.  Feasible only while the waist stays at or
    below 12 rad/s: alpha = 12 / 20 = 0.6 within 1 %, so w = alpha (20, 30, 157.08),
    the drives in the ratio of their ceilings."""
    fake = _Fake(monkeypatch, lambda t, w: w[0] <= t)
    _resonant(monkeypatch, (60.0, 90.0, 600.0))
    c = ControllerSettings(tuning="max_bandwidth", min_bandwidth_rad_per_s=2.0)
    ceilings, _ = drive_ceilings_rad_per_s(c, (60.0, 90.0, 600.0))
    cases = [tuning.TuningCase(t, None, c, ()) for t in (100.0, 12.0)]
    free, edge = tuning.max_bandwidths(cases, settings=EvaluationSettings(controller_settings=c))
    assert free.bandwidth_rad_per_s == ceilings and free.limit == "resonance"
    assert free.ceiling_rad_per_s == ceilings
    assert free.ceiling_limits == ("resonance", "resonance", "sampling")
    lo, hi = edge.bracket
    assert edge.scale == lo <= 0.6 < hi and hi / lo <= 1.01 and edge.limit == "drive_limits"
    assert edge.bandwidth_rad_per_s == tuple(lo * x for x in ceilings)
    assert fake.calls[:2] == [2, 1]  # every ceiling for both, then alpha_min = 2 / 20


def test_the_scale_search_finds_the_edge_of_a_coupled_feasibility(monkeypatch):
    """A synthetic torque-like limit on all drives together: feasible iff
    sum_i m_i w_i^2 <= K.  With w = alpha c, the edge is alpha* = sqrt(K / sum_i m_i c_i^2):
    the search's scale is its feasible end within the tolerance, and the floor is
    alpha_min = w_min / min_i c_i."""
    m, k = (3.0, 5.0, 0.5), 2.0e3
    _Fake(monkeypatch, lambda t, w: sum(mi * wi**2 for mi, wi in zip(m, w)) <= k)
    _resonant(monkeypatch, (60.0, 90.0, 240.0))
    c = ControllerSettings(tuning="max_bandwidth", min_bandwidth_rad_per_s=2.0)
    ceilings, _ = drive_ceilings_rad_per_s(c, (60.0, 90.0, 240.0))  # (20, 30, 80)
    (bw,) = tuning.max_bandwidths(
        [tuning.TuningCase(None, None, c, ())], settings=EvaluationSettings(controller_settings=c)
    )
    edge = math.sqrt(k / sum(mi * ci**2 for mi, ci in zip(m, ceilings)))
    lo, hi = bw.bracket
    assert lo <= edge < hi and hi / lo <= 1.01 and edge / lo < 1.01
    assert bw.floor_rad_per_s == 2.0 and min(bw.bandwidth_rad_per_s) > 2.0
    # The search alone, with a pure probe: the same edge from the floor 2 / 20.
    probe = lambda pairs, keep: [  # noqa: E731
        sum(mi * (a * ci) ** 2 for mi, ci in zip(m, ceilings)) <= k for _, a in pairs
    ]
    (scale,) = tuning.search_scales([2.0 / 20.0], probe, c)
    assert scale.alpha == lo and scale.bracket == (lo, hi)


def _without_planning_margin(design):
    """``design`` planned at its full speed limits (planning_speed_fraction 1)."""
    return replace(design, drives=design.drives.with_each(planning_speed_fraction=1.0))


def _fixed(w: float) -> EvaluationSettings:
    """``_settings()`` at one fixed bandwidth ``w`` (rad/s) for every drive."""
    s = _settings()
    cs = replace(s.controller_settings, tuning="fixed_bandwidth", bandwidth_rad_per_s=w)
    return replace(s, controller_settings=cs)


def test_the_scan_finds_trallfas_soft_servo_band_without_its_margin():
    """Planned at exactly its speed limits, trallfa's servo is within its drives only in a
    narrow band just above w_min = 2 rad/s, so soft that it lags behind the plan instead of
    overshooting it: the old scan's four scales (w 4.8, 11.5, 27.4, 65.6 rad/s) all miss it,
    the finer levels find it.  Checked independently at fixed bandwidths: within the drives
    at the chosen w, not at 2 nor at 3 rad/s."""
    design = _without_planning_margin(preset("trallfa"))
    ev = evaluate(design, TASK, _settings())
    assert not ev.failed and ev.infeasibility is None, ev.reason
    w = _w(ev.bandwidth)
    assert 2.0 < w < 3.0 and ev.bandwidth.limit == "drive_limits"
    for at, within in ((w, True), (2.0, False), (3.0, False)):
        fixed = evaluate(design, TASK, _fixed(at))
        assert all(within_limits(fixed.design, r) for r in fixed.runs) == within, at


def test_trallfa_breaks_its_waist_speed_limit_from_3_rad_s_without_its_margin():
    """Planned at exactly its speed limits, every closed loop from 3 rad/s up overshoots the
    waist's (below it, the band the test above finds)."""
    design = _without_planning_margin(preset("trallfa"))
    ev = evaluate(design, TASK, _settings(min_bandwidth_rad_per_s=3.0))
    # Infeasible, not failed: graded and named, its runs perfect tracking's.
    assert not ev.failed and ev.infeasibility is not None
    assert "no servo between every drive at w_min = 3 rad/s" in ev.reason
    assert all(r.fidelity == "perfect_tracking" for r in ev.runs) and len(ev.runs) == 2
    inf = ev.infeasibility
    assert (inf.limit, inf.drive) == ("speed", "waist")
    assert "the waist drive's speed" in ev.reason
    at_ceiling = ev.bandwidth.runs_at_ceiling
    assert len(at_ceiling) == 2 and len(ev.bandwidth.runs_at_min) == 2
    assert inf.violation > 0
    m = compute_metrics(ev)
    assert "bandwidth_shoulder_rad_per_s" not in m and "kp_shoulder_N_m_per_rad" not in m
    assert "settled_error_max_mm" not in m and "settled_error_static_mm" not in m
    assert m["within_drive_limits"] == 0.0 and m["drive_limit_violation"] == inf.violation
    assert m["reference_peak_total_power_W"] > 0 and "coupling_index_max" in m
    # Independently: the closed loop at w_min and at the ceiling, each over the limit.
    for w in (3.0, bandwidth_ceiling_rad_per_s(ev.settings.controller_settings)):
        fixed = evaluate(design, TASK, _fixed(w))
        assert not all(within_limits(fixed.design, r) for r in fixed.runs)
        if w > 3.0:
            # The plan is exactly at the limit (within it), so the servo's overshoot grades:
            # the first speed break of its runs at the ceiling (the search's probes keep no
            # log), |y'| / limit - 1, recomputed here from the logged run.
            run = next(r for r in fixed.runs if r.payload_kg == inf.payload_kg)
            k = int(np.flatnonzero(run.t_s == inf.time_s)[0])
            limit = design.drives.waist.speed_limit_rad_per_s
            speed = np.abs(run.v_rad_per_s[: k + 1, 0]) / limit
            assert speed[k] - 1 == pytest.approx(inf.violation, rel=1e-12)
            assert np.all(speed[:k] <= 1 + 1e-9)  # the first break
        if not fixed.failed:  # (a run that strays too far is a failed one)
            assert compute_metrics(fixed)["within_drive_limits"] == 0.0


def test_trallfa_with_its_planning_margin_takes_the_ceiling():
    """The preset cruises at 90% of its speed limits: the ceiling keeps every run within
    the drives (checked independently), which a slow servo at w_min does not."""
    ev = evaluate(preset("trallfa"), TASK, _settings())
    assert not ev.failed, ev.reason
    ceiling = bandwidth_ceiling_rad_per_s(ev.settings.controller_settings)
    assert compute_metrics(ev)["bandwidth_shoulder_rad_per_s"] == ceiling
    assert all(within_limits(ev.design, r) for r in ev.runs)
    s = _settings()
    cs = replace(s.controller_settings, tuning="fixed_bandwidth", bandwidth_rad_per_s=2.0)
    slow = evaluate(preset("trallfa"), TASK, replace(s, controller_settings=cs))
    assert not all(within_limits(slow.design, r) for r in slow.runs)


def test_a_design_within_its_limits_everywhere_gets_the_ceiling_and_its_gains():
    design = _fast(preset("trallfa"))
    settings = _settings()
    (ev,) = evaluate_designs([design], TASK, settings)
    assert not ev.failed, ev.reason
    ceiling = bandwidth_ceiling_rad_per_s(settings.controller_settings)
    m = compute_metrics(ev)
    assert m["bandwidth_shoulder_rad_per_s"] == ceiling
    assert m["within_drive_limits"] == 1.0
    model = build_controller_model(
        design, ev.settings.controller_settings, q_nominal=ev.trajectory.q_start
    )
    np.testing.assert_allclose(model.kp, model.nominal_inertia_kg_m2 * ceiling**2, rtol=1e-12)
    assert m["kp_shoulder_N_m_per_rad"] == pytest.approx(model.kp[1], rel=1e-12)
    assert m["kd_elbow_N_m_s_per_rad"] == pytest.approx(
        2 * ceiling * model.nominal_inertia_kg_m2[2], rel=1e-12
    )
    # The final runs used the chosen w: their settled error is that of a fixed ceiling tuning.
    fixed = replace(
        settings.controller_settings, tuning="fixed_bandwidth", bandwidth_rad_per_s=ceiling
    )
    again = evaluate(design, TASK, replace(settings, controller_settings=fixed))
    for a, b in zip(ev.runs, again.runs):
        np.testing.assert_array_equal(a.q_rad, b.q_rad)


@pytest.mark.parametrize(
    ("changes", "key", "word"),
    [
        ({"tuning": "fixed_gains"}, "kp_N_m_per_rad", "needs the gains"),
        ({"tuning": "fixed_gains", "kp_N_m_per_rad": (1.0, 1.0, 1.0)}, "kd_N_m_s_per_rad", "needs"),
        (
            {"tuning": "max_bandwidth", "kp_N_m_per_rad": (1.0, 1.0, 1.0)},
            "kp_N_m_per_rad",
            "remove",
        ),
        (
            {"tuning": "max_bandwidth", "min_bandwidth_rad_per_s": 500.0},
            "min_bandwidth_rad_per_s",
            "ceiling",
        ),
        ({"bisection_steps": 0}, "bisection_steps", "at least 1"),
        ({"structural_resonance_rad_per_s": 0.0}, "structural_resonance_rad_per_s", "positive"),
    ],
)
def test_bad_tunings_are_refused_naming_the_key(changes, key, word):
    s = EvaluationSettings(controller_settings=ControllerSettings(**changes))
    problems = check_evaluation(s, source="f.yaml")
    hits = [p for p in problems if p.path == f"evaluation.controller_settings.{key}"]
    assert hits and word in hits[0].reason, [str(p) for p in problems]


def test_within_limits_by_hand_and_the_metric_uses_it():
    """A run whose largest |y'| is put at 1 + 2e-9 times its limit fails, at exactly the
    limit it passes (the 1e-9 slack); a torque at its limit is saturated and fails, 1 - 2e-9
    below it passes; a failed run never passes; the metric agrees."""
    from optimisation.metrics import METRICS

    design = _fast(preset("trallfa"))
    ev = evaluate(design, TASK, replace(_settings(), controller_settings=ControllerSettings()))
    run = ev.runs[0]
    assert not run.failed
    # The log's test: without the compiled loop's summary, whose samples it would read.
    run = replace(run, extras={k: x for k, x in run.extras.items() if k != "summary"})
    drives = design.drives.as_tuple()
    metric = METRICS["within_drive_limits"].run_fn
    for j, d in enumerate(drives):
        for field, limit, factors in (
            ("motor_torque_N_m", d.torque_limit_N_m, ((1.0 - 2e-9, True), (1.0, False))),
            # relative elbow: y' = q'
            ("v_rad_per_s", d.speed_limit_rad_per_s, ((1.0, True), (1.0 + 2e-9, False))),
        ):
            for factor, ok in factors:
                x = np.zeros_like(getattr(run, field))
                x[len(x) // 2, j] = -factor * limit
                probe = replace(run, **{field: x})
                assert within_limits(design, probe) is ok, (j, field, factor)
                assert metric(ev, probe) == float(ok)
    assert not within_limits(design, replace(run, failed=True, reason="x"))


def test_the_early_stop_gives_the_verdicts_of_the_full_runs(monkeypatch):
    """The watchdog at 1 + 1e-9 times the speed limits stops a run that breaks one; the
    verdict at each w is that of the runs to their end."""
    from optimisation.evaluation import _planned, run_cases

    settings = _settings()
    cases = []
    for design in (preset("trallfa"), _fast(preset("trallfa")), _fast(preset("trallfa"), 1.3)):
        p = _planned(design, TASK, settings)
        runs = tuple((d, m) for d, m, _ in run_cases(design, settings))
        cases.append(tuning.TuningCase(design, p.trajectory, settings.controller_settings, runs))
    ws = [(2.0,) * 3, (15.0,) * 3, (157.0,) * 3]
    grid = [c for c in cases for _ in ws], [w for _ in cases for w in ws]
    assert tuning._early_stop(settings.simulation, [c.design for c in cases]) != settings.simulation

    def verdicts():
        return [tuning._verdict(runs) for runs in tuning._simulate(*grid, settings)]

    early = verdicts()
    monkeypatch.setattr(tuning, "_early_stop", lambda simulation, designs: simulation)
    full = verdicts()
    assert early == full
    assert True in full and False in full  # both verdicts are exercised


def _tuned_row(values):
    """A recorded sweep row of ``values`` whose max_bandwidth search chose (31.5, 20, 25)
    rad/s."""
    from optimisation.results.rows import BANDWIDTH_COLUMNS, CaseRow

    w = dict(zip(BANDWIDTH_COLUMNS, (31.5, 20.0, 25.0)))
    return CaseRow("s1", "sweep", None, True, False, "", {**values, **w})


def test_the_fronts_verification_runs_each_design_at_its_chosen_servo():
    """Drake re-runs a max_bandwidth case at the w the batch engine chose (recorded in its
    row), not a search of its own: the engines are compared on the same gains."""
    from conftest import SMOKE

    from design.study import load_study
    from optimisation.results.rows import CaseRow
    from optimisation.search.verification import row_case

    study = load_study(
        SMOKE,
        overrides={
            "evaluation.fidelity": "closed_loop",
            "evaluation.controller_settings.tuning": "max_bandwidth",
        },
    )
    values = {"counterweight_mass_kg": 20.0, "link3_mass_kg": 10.0}
    tuned = _tuned_row(values)
    settings = row_case(study, tuned).settings(study)
    assert settings.controller_settings.tuning == "fixed_bandwidth"
    assert settings.controller_settings.bandwidth_rad_per_s == (31.5, 20.0, 25.0)
    untuned = CaseRow("s2", "sweep", None, False, True, "x", values)  # no servo was found
    assert row_case(study, untuned).settings(study).controller_settings.tuning == "max_bandwidth"


def test_sensitivities_of_a_tuned_case_use_its_servo_without_a_search(monkeypatch):
    from conftest import SMOKE

    from design.study import load_study
    from optimisation.sensitivity import sensitivity_rows

    def no_search(*args, **kwargs):
        raise AssertionError("the case was tuned already")

    monkeypatch.setattr(tuning, "max_bandwidths", no_search)
    study = load_study(SMOKE, overrides={"evaluation.controller_settings.tuning": "max_bandwidth"})
    values = {"counterweight_mass_kg": 20.0, "link3_mass_kg": 10.0}
    row = _tuned_row(values)
    rows = sensitivity_rows(study, row, "asked")
    settled = [r for r in rows if r["metric"] == "settled_error_static_mm"]
    assert settled and all(r["status"] == "exact" for r in settled)


@pytest.mark.parametrize(
    "law, changes, reported",
    [
        ("pd_gravity_table", {"tuning": "fixed_gains"}, False),
        ("pd_gravity_table", {}, False),  # given gains win under fixed_bandwidth too
        ("pd_gravity_table", {"kd_N_m_s_per_rad": None}, True),  # Kd from w
        ("computed_torque", {"tuning": "fixed_gains"}, True),  # its stiffness is w's
        ("sliding_mode", {"tuning": "fixed_gains"}, True),  # its slope C is w
        ("sliding_mode", {"tuning": "fixed_gains", "sliding_slope_per_s": 6.0}, False),
    ],
)
def test_the_bandwidth_is_reported_only_where_it_sets_something(law, changes, reported):
    """With given gains a PD law never reads w: its bandwidth columns are blank (None), not
    the default 15 rad/s; a law that reads w elsewhere (computed_torque's stiffness, sliding
    mode's slope) keeps it; at perfect tracking, one design."""
    from design.settings import settings_for

    gains = {"kp_N_m_per_rad": (4e4, 4e4, 1e4), "kd_N_m_s_per_rad": (2e3, 2e3, 5e2)}
    cs = settings_for(law, ControllerSettings(bandwidth_rad_per_s=(14.0, 15.0, 16.0)))
    cs = replace(cs, **{**gains, **changes})
    ev = evaluate(
        preset("trallfa"),
        TASK,
        EvaluationSettings(
            fidelity="perfect_tracking", controller=law, controller_settings=cs, workspace_grid=5
        ),
    )
    assert not ev.failed, ev.reason
    names = [f"bandwidth_{j}_rad_per_s" for j in ("waist", "shoulder", "elbow")]
    m = compute_metrics(ev, names)  # a None metric is left out (a blank column)
    assert [m.get(n) for n in names] == ([14.0, 15.0, 16.0] if reported else [None] * 3)


def test_a_tuned_design_keeps_the_searchs_runs_at_its_choice_bit_for_bit(monkeypatch):
    """A study's evaluation (no logs) takes the search's own feasible runs at the chosen w
    as its final runs, simulating nothing more, and every metric is bit for bit that of a
    fresh run at that w as a fixed tuning: at the ceiling (the first probe) and inside the
    bracket (a bisection's midpoint)."""
    from models.batch import engine
    from optimisation.metrics.registry import compute_metrics_batch

    designs = [preset("trallfa"), _without_planning_margin(preset("trallfa"))]
    settings = _settings()
    calls = []
    simulate_batch = engine.simulate_batch

    def counted(runs, **kw):
        calls.append((len(runs), kw["engine"].stop_at_saturation))
        return simulate_batch(runs, **kw)

    monkeypatch.setattr(engine, "simulate_batch", counted)
    tuned = evaluate_designs(designs, TASK, settings, logs=False)
    assert [ev.bandwidth.limit for ev in tuned] == ["sampling", "drive_limits"]
    assert calls and all(probe for _, probe in calls)  # no final runs after the search
    monkeypatch.setattr(engine, "simulate_batch", simulate_batch)
    again = [
        evaluate_designs(
            [d], TASK, tuning.as_tuned(settings, ev.bandwidth.bandwidth_rad_per_s), logs=False
        )[0]
        for d, ev in zip(designs, tuned)
    ]
    for a, b in zip(compute_metrics_batch(tuned), compute_metrics_batch(again)):
        # The search's own figures (scale, bracket, ceilings, resonances) are the tuned
        # evaluation's only; every metric of the runs is both's.
        assert len(b) > 50
        assert {k: repr(a[k]) for k in b} == {k: repr(v) for k, v in b.items()}
