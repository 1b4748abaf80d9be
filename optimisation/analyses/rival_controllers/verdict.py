"""Claim 6's verdict (optimisation/analyses/rival_controllers/), from its numbers alone:
the rankings (rankings.py), the paper's two expectations (claims.py) and the rules."""

from __future__ import annotations

from optimisation.analyses.rival_controllers.claims import mrac_text, sliding_mode_text
from optimisation.analyses.rival_controllers.rankings import CRITERIA, RULES, _criterion_text


def ceiling_text(r) -> str:
    """Per preset its drives' ceilings and the resonance they are a fraction of: its own
    first resonances (models/resonance.py) or the study's one override, labelled."""
    from optimisation.analyses.common import per_arm

    parts = []
    for arm in r.arms:
        c = " / ".join(f"{x:.3g}" for x in arm.ceiling_rad_per_s)
        given = per_arm(r.resonance_override, arm.label)
        if given is None:
            omega = " / ".join(f"{x:.3g}" for x in arm.resonance_rad_per_s)
            why = f"omega_R its own first resonances {omega} rad/s"
        else:
            why = f"omega_R an ASSUMED {given:g} rad/s for every drive (the override)"
        parts.append(f"{arm.label} {c} rad/s, {why}")
    return "; ".join(parts)


def verdict(r) -> str:
    """Rankings, the two expectations, and the rules."""

    n, labels, controllers = r.numbers, [a.label for a in r.arms], r.controllers
    left: dict = {}
    text = "Rankings (settled runs within drive limits only): " + "; ".join(
        _criterion_text(n, labels, controllers, *c, left) for c in CRITERIA
    )
    if left:
        text += "; not ranked: " + ", ".join(
            f"{label} {v} ({why}: {', '.join(sorted(where))})"
            for (label, v, why), where in left.items()
        )
    text += "."
    if {"sliding_mode", "pd_gravity_table"} <= set(controllers):
        text += " " + sliding_mode_text(n, labels)
    if {"mrac", "pd_gravity_table"} <= set(controllers):
        text += " " + mrac_text(n, labels)
    text += " " + RULES.format(ratio=r.resonance_ratio, ceilings=ceiling_text(r))
    if r.failures:
        text += f" {len(r.failures)} run(s) failed: " + "; ".join(r.failures[:3]) + "."
    return text
