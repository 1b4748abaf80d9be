"""Claim 6's two expectations, judged from its numbers (verdict.py).

Sliding mode "insensitive to parameter variations": holds on a preset when its tuned
variant settled within the drives in every run and the plant errors' largest change of
its settled error and the settled error's growth with payload are at most half the PD
servo's; a preset whose sliding mode left its drive limits or did not settle cannot credit
it.  Reported with it: how often its state left the boundary layer (inside it the bound
rule is the PD servo) and its settled error against PD's.  The old fractions beside (a thin
layer, below the ceiling) are reported with their settling and limits.

MRAC adapting to the load: it learns (the last cycle's settled error under 0.95 of the
first) and beats the PD servo at the same ceiling (under 0.75 of PD's settled error at the
heaviest payload where both settled); and whether the gain is adaptation or only
stiffness: the PD servo at MRAC's final gains against MRAC (within 1.1x of its settled
error: the same stiffness does it).
"""

from __future__ import annotations

import numpy as np

from design.arm import JOINT_NAMES
from optimisation.analyses.rival_controllers.rankings import rankable

#: MRAC beats PD when its settled error is under this fraction of PD's.
MRAC_BETTER = 0.75
#: MRAC learns when its last cycle's settled error is under this fraction of its first's.
MRAC_LEARNS = 0.95
#: An unsettled stop's oscillation is sustained when its spread over the dwell's last quarter
#: is above this fraction of the third quarter's (rival_controllers.ringing_ratio).
SUSTAINED = 0.95
#: The PD servo at MRAC's final gains matches it when within this factor of its error.
SAME_STIFFNESS = 1.1


def _n(n, label, v, name):
    return n.get(f"{label}_{v}_{name}", np.nan)


def _payloads(n, label) -> list[float]:
    prefix = f"{label}_pd_gravity_table_payload_"
    return sorted({float(k[len(prefix) :].split("kg_")[0]) for k in n if k.startswith(prefix)})


def _settled_at(n, label, v, m) -> bool:
    k = f"{label}_{v}_payload_{m:g}kg_"
    return n.get(k + "settled") == 1.0 and n.get(k + "within_drive_limits") == 1.0


def _unsettled(n, label, v) -> str:
    """'settled at every payload', or the payloads (kg) where it was not."""
    bad = [m for m in _payloads(n, label) if n.get(f"{label}_{v}_payload_{m:g}kg_settled") != 1]
    if not bad:
        return "settled at every payload"
    spread = max(n[f"{label}_{v}_payload_{m:g}kg_settling_spread_mm"] for m in bad)
    ratio = max(n.get(f"{label}_{v}_payload_{m:g}kg_ringing_ratio", np.nan) for m in bad)
    kind = "a sustained limit cycle" if ratio > SUSTAINED else "still dying out"
    return (
        f"not settled at {', '.join(f'{m:g}' for m in bad)} kg (spread up to {spread:.2g} mm; "
        f"{kind}, last-quarter spread {ratio:.2f} of the third's)"
    )


def _limits(n, label, v) -> str:
    ok = n.get(f"{label}_{v}_all_within_drive_limits") == 1.0
    return "within the drives" if ok else "outside the drive limits"


def _sliding_preset(n, label) -> tuple[str, str]:
    """(grade, text) of sliding mode on one preset."""
    sm, pd = "sliding_mode", "pd_gravity_table"
    change, pd_change = (_n(n, label, v, "plant_error_settled_change_mm") for v in (sm, pd))
    grow, pd_grow = (_n(n, label, v, "settled_error_growth_mm_per_kg") for v in (sm, pd))
    heavy = n[f"{label}_heavy_payload_kg"]
    settled, pd_settled = (
        _n(n, label, v, f"payload_{heavy:g}kg_settled_error_max_mm") for v in (sm, pd)
    )
    outside = max(
        _n(n, label, sm, f"payload_{m:g}kg_outside_layer_fraction") for m in _payloads(n, label)
    )
    why = rankable(n, label, sm, None)
    layer = max(_n(n, label, sm, f"boundary_layer_{j}_rad") for j in ("shoulder", "elbow"))
    bound = max(_n(n, label, sm, f"disturbance_bound_{j}_N_m") for j in JOINT_NAMES)
    w = _n(n, label, sm, "bandwidth_rad_per_s")  # the fastest drive's
    tuning = (
        f"tuned to w up to {w:.3g} rad/s"
        if n.get(f"{label}_{sm}_tuned") == 1.0
        else f"no w within the drives (run at its ceilings, up to {w:.3g} rad/s)"
    )
    text = (
        f"{label}: {tuning}, disturbance bound up to {bound:.3g} N m, boundary layer up to "
        f"{layer:.3g} rad, the state outside it in {100 * outside:.3g} % of the samples at "
        f"most; settled error at {heavy:g} kg {settled:.3g} mm (PD {pd_settled:.3g}), plant "
        f"errors change it by up to {change:.3g} mm (PD {pd_change:.3g}), it grows "
        f"{grow:.3g} mm/kg with payload (PD {pd_grow:.3g}), {_unsettled(n, label, sm)}, "
        f"{_limits(n, label, sm)}"
    )
    if why:
        return "not credited", text
    ok = change <= 0.5 * pd_change and grow <= 0.5 * pd_grow
    return ("holds" if ok else "does not hold"), text


def _beside(n, label, v) -> str:
    w = _n(n, label, v, "bandwidth_rad_per_s")
    u1 = max(_n(n, label, v, f"switching_torque_{j}_N_m") for j in ("shoulder", "elbow"))
    heavy = n[f"{label}_heavy_payload_kg"]
    rate = n[f"{label}_{v}_payload_{heavy:g}kg_dwell_torque_rate_rms_N_m_per_s"]
    outside = _n(n, label, v, f"payload_{heavy:g}kg_outside_layer_fraction")
    settled = _n(n, label, v, f"payload_{heavy:g}kg_settled_error_max_mm")
    pd = _n(n, label, "pd_room", f"payload_{heavy:g}kg_settled_error_max_mm")
    change, pd_change = (_n(n, label, x, "plant_error_settled_change_mm") for x in (v, "pd_room"))
    return (
        f"{label} {v} at w up to {w:.3g} rad/s (U1 up to {u1:.3g} N m, outside its layer in "
        f"{100 * outside:.3g} % of the samples at {heavy:g} kg): {_unsettled(n, label, v)}, "
        f"{_limits(n, label, v)}, settled error {settled:.3g} mm (PD at the same w "
        f"{pd:.3g}) and dwell torque rate {rate:.3g} N m/s at {heavy:g} kg, plant errors "
        f"change its settled error by up to {change:.3g} mm (PD at the same w {pd_change:.3g})"
    )


def _without_feedforward(n, label) -> str:
    """The PD-equivalent sliding mode (no feed-forward, D the whole inertial torque) on one
    preset, beside the headline law."""
    v = "sliding_mode_pd"
    heavy = n[f"{label}_heavy_payload_kg"]
    bound = max(_n(n, label, v, f"disturbance_bound_{j}_N_m") for j in JOINT_NAMES)
    outside = max(
        _n(n, label, v, f"payload_{m:g}kg_outside_layer_fraction") for m in _payloads(n, label)
    )
    return (
        f"{label} at w up to {_n(n, label, v, 'bandwidth_rad_per_s'):.3g} rad/s: disturbance "
        f"bound up to {bound:.3g} N m, outside its layer in {100 * outside:.3g} % of the "
        f"samples at most, settled error at {heavy:g} kg "
        f"{_n(n, label, v, f'payload_{heavy:g}kg_settled_error_max_mm'):.3g} mm, plant errors "
        f"change it by up to {_n(n, label, v, 'plant_error_settled_change_mm'):.3g} mm, "
        f"{_unsettled(n, label, v)}, {_limits(n, label, v)}"
    )


def sliding_mode_text(n, labels) -> str:
    """Sliding mode's expectation, per preset, and the old fractions beside."""
    graded = [_sliding_preset(n, label) for label in labels]
    grades = {g for g, _ in graded}
    overall = grades.pop() if len(grades) == 1 else " / ".join(g for g, _ in graded)
    text = (
        f"Sliding mode 'insensitive to parameter variations' {overall} (Slotine and Li's "
        "law with the model's feed-forward, switching gain from the disturbance bound of the "
        "model's uncertainty, layer by the balance condition): "
        + "; ".join(t for _, t in graded)
        + "."
    )
    beside = [
        _without_feedforward(n, label) for label in labels if f"{label}_sliding_mode_pd_tuned" in n
    ]
    if beside:
        text += (
            " The report's law without feed-forward (the gravity table only; PD-equivalent, "
            "labelled): " + "; ".join(beside) + "."
        )
    for v, what in (
        ("sliding_mode_room", "The bound rule with room for its switching term (a thinner layer) "),
        ("sliding_mode_fractions", "The old fractions (a thin layer, U1 below the bound) "),
    ):
        beside = [_beside(n, label, v) for label in labels if f"{label}_{v}_tuned" in n]
        if beside:
            text += f" {what}below the ceiling: " + "; ".join(beside) + "."
    return text


def _both_settled(n, label) -> float | None:
    """The heaviest payload at which MRAC and PD both settled within the drives."""
    ok = [
        m
        for m in _payloads(n, label)
        if _settled_at(n, label, "mrac", m) and _settled_at(n, label, "pd_gravity_table", m)
    ]
    return max(ok) if ok else None


def _mrac_preset(n, label) -> tuple[bool, bool, bool, str]:
    """(better than PD, learns, PD at its final gains matches it, text) on one preset."""
    m = _both_settled(n, label)
    settled = lambda v, at: n[f"{label}_{v}_payload_{at:g}kg_settled_error_max_mm"]  # noqa: E731
    ratio = settled("mrac", m) / settled("pd_gravity_table", m) if m is not None else np.nan
    adapt = _n(n, label, "mrac", "adaptation_ratio")
    heavy = n[f"{label}_heavy_payload_kg"]
    same = _n(n, label, "pd_mrac_gains", f"payload_{heavy:g}kg_settled_error_max_mm")
    own = settled("mrac", heavy)
    # the drive (shoulder or elbow) whose final bandwidth is furthest past its own ceiling
    past = {
        j: _n(n, label, "mrac", f"final_bandwidth_{j}_rad_per_s")
        / n[f"{label}_bandwidth_ceiling_{j}_rad_per_s"]
        for j in ("shoulder", "elbow")
    }
    j = max(past, key=past.get)
    bw = _n(n, label, "mrac", f"final_bandwidth_{j}_rad_per_s")
    text = (
        f"{label}: settled error {ratio:.2f} of PD's at {m:g} kg (the heaviest payload both "
        f"settled), {adapt:.2f} of the first cycle's in the second, at {heavy:g} kg "
        f"{own:.3g} mm ({_unsettled(n, label, 'mrac')}) against {same:.3g} mm for PD at "
        f"MRAC's final gains ({_limits(n, label, 'pd_mrac_gains')}), whose {j} bandwidth "
        f"reaches {bw:.3g} rad/s against that drive's "
        f"{n[f'{label}_bandwidth_ceiling_{j}_rad_per_s']:.3g} rad/s ceiling"
    )
    matches = same <= SAME_STIFFNESS * own
    return ratio < MRAC_BETTER, adapt < MRAC_LEARNS, matches, text


def mrac_text(n, labels) -> str:
    """MRAC's expectation: it learns and beats PD; whether that is only stiffness."""
    graded = [_mrac_preset(n, label) for label in labels]
    better = all(g[0] for g in graded)
    learns = all(g[1] for g in graded)
    stiffness = all(g[2] for g in graded)
    if better and learns and not stiffness:
        grade = "holds"
    elif better or learns:
        grade = "holds partly"
    else:
        grade = "fails"
    text = f"MRAC adapting to the load {grade}: " + "; ".join(g[3] for g in graded) + "."
    if stiffness:
        text += (
            " The PD servo at MRAC's final gains settles as well (within "
            f"{SAME_STIFFNESS:.1f}x): what MRAC adapts is its stiffness, past the bandwidth "
            "ceiling the other laws are held to, not a model of the load."
        )
    return text
