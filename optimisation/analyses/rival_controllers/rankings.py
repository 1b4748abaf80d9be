"""Claim 6's rankings (its verdict's first part, verdict.py), from its numbers alone.

Rankings are over the tuned laws (``Result.controllers``) and only over runs that settled
(the ``settled`` metric) within their drive limits (``within_drive_limits``); the others
are listed as such, never ranked.  Then the paper's two expectations: sliding mode
"insensitive to parameter variations" (the plant errors' and the payload's effect on its
settled error against the PD servo's, with the switching gain above the disturbance
bound), and MRAC adapting to the load (against the PD servo at the same ceiling and at
MRAC's own final gains).
"""

from __future__ import annotations

import numpy as np

#: The rankings: (what, payload "light" / "heavy" or None, number, unit).
CRITERIA = (
    ("least max error, lightest payload", "light", "tool_error_max_mm", "mm"),
    ("least max error, heaviest payload", "heavy", "tool_error_max_mm", "mm"),
    ("least settled error, heaviest payload", "heavy", "settled_error_max_mm", "mm"),
    ("smallest change of the settled error under plant errors", None,
     "plant_error_settled_change_mm", "mm"),
    ("lowest peak power, heaviest payload", "heavy", "peak_total_power_W", "W"),
    ("least torque rate in dwells, heaviest payload", "heavy",
     "dwell_torque_rate_rms_N_m_per_s", "N m/s"),
)  # fmt: skip
RULES = (
    "Rules: tuning max_bandwidth per controller (each drive's ceiling min(2 pi 500 Hz / 20, "
    "omega_R / {ratio:g}), waist / shoulder / elbow, {ceilings}); plant errors link-3 mass "
    "and inertia x0.8/x1.2, friction x0.5/x1.5, gripper mass x0.8/x1.2 with the "
    "controllers' models nominal and without payload; drives as in the presets "
    "(torque-speed envelope, Coulomb friction, planning margin), a number counted only "
    "from a run within them that settled."
)


def key_of(n: dict, label: str, v: str, payload: str | None, name: str) -> str:
    """The findings key of number ``name`` of variant ``v`` (at its light/heavy payload)."""
    if payload is None:
        return f"{label}_{v}_{name}"
    return f"{label}_{v}_payload_{n[f'{label}_{payload}_payload_kg']:g}kg_{name}"


def rankable(n: dict, label: str, v: str, payload: str | None) -> str:
    """'' when the variant's run(s) settled within the drive limits, else why not."""
    if payload is None:
        ok_s = n.get(f"{label}_{v}_all_settled") == 1.0
        ok_l = n.get(f"{label}_{v}_all_within_drive_limits") == 1.0
    else:
        ok_s = n.get(key_of(n, label, v, payload, "settled")) == 1.0
        ok_l = n.get(key_of(n, label, v, payload, "within_drive_limits")) == 1.0
    if n.get(f"{label}_{v}_tuned") == 0.0 or not ok_l:
        return "outside drive limits"
    return "" if ok_s else "not settled"


def ranking(n: dict, label: str, controllers, payload, name: str):
    """(ranked [(variant, value)] best first, {variant: why not ranked})."""
    ranked, left = [], {}
    for v in controllers:
        why = rankable(n, label, v, payload)
        if why:
            left[v] = why
        else:
            ranked.append((v, n[key_of(n, label, v, payload, name)]))
    return sorted(ranked, key=lambda x: x[1]), left


def winners(ranked: list) -> list[str]:
    """The variants tied with the best of ``ranked`` (best first), in ranking order: equal
    values (optimisation/reporting/study_levels.tied, 1e-9) are a tie, so sliding mode inside
    its boundary layer, which is the PD servo, does not win on rounding."""
    from optimisation.reporting.study_levels import tied

    return [ranked[i][0] for i in tied([x for _, x in ranked])]


def _criterion_text(n, labels, controllers, what, payload, name, unit, left: dict) -> str:
    """The criterion's winner per preset (ties named together, in the controllers' order);
    the variants it could not rank go into ``left`` ({(label, variant, why): {where}})."""
    parts = []
    for label in labels:
        ranked, out = ranking(n, label, controllers, payload, name)
        if ranked:
            tied = [v for v in controllers if v in winners(ranked)]
            tie = " (a tie)" if len(tied) > 1 else ""
            parts.append(f"{label} {' = '.join(tied)} {ranked[0][1]:.3g} {unit}{tie}")
        else:
            parts.append("none")
        for v, why in out.items():
            where = {"light": "lightest payload", "heavy": "heaviest payload"}.get(
                payload, "plant errors"
            )
            left.setdefault((label, v, why), set()).add(where)
    return f"{what}: " + ", ".join(parts)


def finite(x) -> bool:
    return x is not None and bool(np.isfinite(x))
