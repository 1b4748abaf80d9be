"""Claim 2's verdict under max_bandwidth tuning and the relative reading: what the
heavier link does to the stiffest servo the drives allow, to the payload's settled error
at that servo, and to the payload's share of the arm's inertia and coupling."""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from optimisation.analyses.heavy_third_link.result import ArmResult, Result

#: The rules the max_bandwidth verdict holds under (its tuning, plant and drives).
RULES = (
    "rules: pd_gravity_table servo whose model has no payload, tuning max_bandwidth "
    "(per design and payload range the largest w, each drive's w_i <= min(2 pi 500 Hz / "
    "20, omega_R,i / {ratio:g}), {ceil}, whose closed loop, on the batch engine, keeps "
    "every drive within its torque envelope and speed limit without saturating, for every "
    "payload of the range), nominal plant (no plant errors), drives with Coulomb friction, "
    "torque-speed envelope and the planner's 0.9 speed margin, counterweight re-balanced "
    "(c3 = 0 empty) at every mass"
)


def feasible_series(arm: ArmResult) -> list[tuple[float, list, float, bool]]:
    """(factor, each drive's w rad/s, settled error mm, settled) of the headline range's
    feasible designs, lightest first."""
    sweep, p = arm.bandwidth, arm.headline_payload_kg
    out = []
    for i, (f, w) in enumerate(zip(sweep.factors, sweep.series[p]["w_drives"], strict=True)):
        if w is not None:
            e, s = sweep.value(p, "settled_error_max_mm", i), sweep.value(p, "settled", i)
            out.append((f, w, e, bool(s and s >= 1)))
    return out


def heavy_pays(arm: ArmResult) -> bool:
    """Whether, under max_bandwidth, a link of at least twice the preset's mass is
    feasible with the headline payload and settles it closer than the preset's link (or,
    if the preset is infeasible, than the lightest feasible one)."""
    series = feasible_series(arm)
    heavy = [e for f, _, e, ok in series if f >= 2.0 - 1e-9 and ok]
    ref = [e for f, _, e, _ in series if abs(f - 1.0) < 1e-9] or [e for _, _, e, _ in series[:1]]
    return bool(heavy and ref and min(heavy) < ref[0])


def range_part(arm: ArmResult) -> str:
    """Per payload range: the heaviest link with a feasible servo and the link with the
    smallest settled error (factors of the preset's mass), with that error (mm)."""
    parts = []
    for top in arm.bandwidth.series:
        heavy, best = arm.bandwidth.heaviest_feasible_factor(top), arm.bandwidth.best(top)
        text = f"0-{top:g} kg: feasible up to " + ("none" if heavy is None else f"{heavy:g}x")
        if best is not None:
            text += f", best {best[0]:g}x ({best[1]:.2f} mm)"
        parts.append(text)
    return ", ".join(parts)


def bandwidth_part(arm: ArmResult) -> str:
    """One arm's max_bandwidth sentence: per range the feasible and best links; for the
    headline range each drive's w (waist/shoulder/elbow) and the settled error per
    feasible mass, and where no servo is."""
    lbl, p = arm.label, arm.headline_payload_kg
    series = feasible_series(arm)
    pts = ", ".join(
        f"{f:g}x: w {'/'.join(f'{x:.1f}' for x in w)} rad/s, {e:.1f} mm"
        + ("" if ok else " (not settled)")
        for f, w, e, ok in series
    )
    infeasible = [f for f in arm.bandwidth.factors if f not in {s[0] for s in series}]
    text = f"{lbl}: {range_part(arm)}; with 0-{p:g} kg {pts or 'no feasible servo at any mass'}"
    if infeasible:
        text += f", no feasible servo at {', '.join(f'{f:g}x' for f in infeasible)}"
    return text


def relative_part(arm: ArmResult) -> str:
    """One arm's relative reading at 1x and at the compared factor (nearest 2x)."""
    g = arm.relative_at_compared
    (e1, e2), (s1, s2) = g("inertia_rise_elbow"), g("inertia_rise_shoulder")
    (c1, c2), (p1, p2) = g("coupling_index_rise_max"), g("coupling_index_max_loaded_parallelogram")
    empty = g("coupling_index_max_empty_parallelogram")[0]
    return (
        f"{arm.label}: a {arm.relative_payload_kg:g} kg payload raises the elbow drive's "
        f"inertia by {100 * e1:.0f}% at 1x and {100 * e2:.0f}% at 2x (shoulder "
        f"{100 * s1:.0f}% -> {100 * s2:.0f}%), and the coupling index by at most "
        f"{c1:.3f} -> {c2:.3f} (with a parallelogram elbow: {p1:.3f} -> {p2:.3f} loaded, "
        f"{empty:.3f} empty)"
    )


def ceiling_text(r: Result) -> str:
    """What sets the ceilings: each design's own resonances, with the preset's (1x)
    ceilings for its headline range, or the one override for every design, labelled."""
    parts = []
    for arm in r.arms:
        bw, p = arm.bandwidth, arm.headline_payload_kg
        c = bw.ceilings(p, bw.factors.index(1.0))
        at_1x = "none" if c is None else " / ".join(f"{x:.3g}" for x in c) + " rad/s"
        if bw.override_rad_per_s is None:
            how = "omega_R,i the design's own first resonance with the range's heaviest payload"
        else:
            how = f"omega_R,i an ASSUMED {bw.override_rad_per_s:g} rad/s for every design"
        parts.append(
            f"{arm.label}: {how}; at 1x with 0-{p:g} kg {at_1x} (waist / shoulder / elbow)"
        )
    return "; ".join(parts)


def bandwidth_verdict(r: Result) -> str:
    """The max_bandwidth head, its rules, one part per arm, and the relative reading."""
    pays = [heavy_pays(arm) for arm in r.arms]
    ceil = ceiling_text(r)
    if all(pays):
        head = (
            "holds under max_bandwidth: a heavier, re-balanced link 3 lets the drives "
            "hold a stiffer servo and settles the unmodelled payload closer"
        )
    elif any(pays):
        head = "holds on one preset only under max_bandwidth"
    else:
        lighter = all(
            (best := arm.bandwidth.best(arm.headline_payload_kg)) is not None and best[0] < 1.0
            for arm in r.arms
        )
        heavy = any(
            (f := arm.bandwidth.heaviest_feasible_factor(top)) is not None and f >= 2.0 - 1e-9
            for arm in r.arms
            for top in arm.bandwidth.series
        )
        head = "fails under max_bandwidth on both presets: " + (
            "with the headline payload no feasible link of twice the preset's mass or more "
            "settles the payload closer than the preset's link"
            if heavy
            else "no link of twice the preset's mass has a servo that keeps the drives "
            "within their limits for any payload range swept"
        )
        if lighter:
            head += "; with the headline payload the best link is lighter than the preset's"
    rel = all(
        arm.relative_falls_with_mass("inertia_rise_elbow")
        and arm.relative_falls_with_mass("inertia_rise_shoulder")
        for arm in r.arms
    )
    rel_head = (
        "the relative reading holds"
        + ("" if any(pays) else " but buys no accuracy")
        + ": the payload is a smaller relative change of the arm's inertia and coupling as "
        "the link gets heavier"
        if rel
        else "the relative reading does not hold on every arm"
    )
    parts = "; ".join(bandwidth_part(arm) for arm in r.arms)
    rparts = "; ".join(relative_part(arm) for arm in r.arms)
    rules = RULES.format(ratio=r.resonance_ratio, ceil=ceil)
    return f"{head} ({parts}); {rel_head} ({rparts}) [{rules}]"
