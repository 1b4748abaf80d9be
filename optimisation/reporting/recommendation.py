"""The study's recommendation: the chosen design against the baseline, in words and numbers.

The chosen design is the front's knee (search/pareto.py ``knee_index``: the balanced
compromise).  What the recommendation says of it, each from the recorded row and the
study's DesignSpace, nothing evaluated:

- its balance: c3 (``link3_centroid_offset_m``, eqs. 13-15) and the payload its
  counterweight balances (design/mass_properties.balanced_payload_kg of its design);
- its servo: each drive's w (``bandwidth_{drive}_rad_per_s``) and what set it: the row's
  ``bandwidth_limit`` when cases.csv has one, else whether w sits at each drive's ceiling
  min(2 pi rate / N, omega_R / r) (design/settings.drive_ceilings_rad_per_s), with what
  omega_R is (each drive's own first resonance, or the study's one assumed for every
  design) and the source of r (``RESONANCE_RULES``);
- every variable bound it sits on (front_limits.py's rule, on the one design);
- what keeps its nearest infeasible or failed neighbours (in variables scaled to their
  bounds) out, the nearest named and the ``NEIGHBOURS`` nearest counted by cause: its
  reason and binding drive and limit (``binding_drive``,
  ``binding_limit``, when recorded), or the constraints it violates;
- one sentence of the numbers that make the case: c3, w and each objective, baseline
  to chosen.

``Recommendation.line()`` is the same in one line, for the run's summary.
"""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass

import numpy as np

from design.arm import JOINT_NAMES
from optimisation.reporting.study_results import StudyResults, number_of
from optimisation.reporting.units import display_unit, fmt, label_of, shown
from optimisation.results.rows import BANDWIDTH_COLUMNS, CaseRow

C3 = "link3_centroid_offset_m"
LIMIT = "bandwidth_limit"  # a column of words (CaseRow.labels) where cases.csv has one
#: What each recorded bandwidth limit means, in words (``_limit_words`` adds the rule).
LIMIT_WORDS = {
    "resonance": "the resonance: every drive at its ceiling",
    "sampling": "the sampling rate (the tuning's ceiling, 2 pi rate / N)",
    "drive_limits": "the drives' torque and speed limits",
}
#: The sources of the resonance ratios r (w_i <= omega_R,i / r) the studies use.
RESONANCE_RULES = {
    2.0: "Craig 2005, Introduction to Robotics, section 9.9: omega_n <= omega_res / 2",
    3.0: "Slotine and Li 1991, Applied Nonlinear Control, section 7.3: a third of the lowest "
    "unmodelled resonance",
}
#: |c3| below this share of link 3's length is called balanced.
BALANCED_SHARE = 0.01


@dataclass(frozen=True)
class Recommendation:
    """The sentences of the recommendation (plain text)."""

    case_id: str
    rule: str  # how it was chosen
    baseline: str  # the baseline's label
    balance: str
    servo: str
    bounds: tuple[str, ...]
    neighbour: str
    why: str
    short: str  # c3, the payload it balances, w and what set it, in a few words

    def sentences(self) -> list[tuple[str, str]]:
        """(key, sentence) in reading order, for the report's list."""
        bounds = "; ".join(self.bounds) if self.bounds else "no variable bound"
        return [
            ("balance", f"Balance: {self.balance}."),
            ("servo", f"Servo: {self.servo}."),
            ("bounds", f"Bounds it sits on: {bounds}."),
            ("neighbour", f"Nearest infeasible design: {self.neighbour}."),
            ("why", f"Why: {self.why}."),
        ]

    def line(self) -> str:
        """The recommendation in one line."""
        bounds = ", ".join(self.bounds) if self.bounds else "no variable bound"
        return f"recommended: {self.case_id} (the knee), {self.why}; {self.short}; at {bounds}"


def _x(row: CaseRow, study) -> list[float]:
    return [row.number(v.name) for v in study.space.variables]


def balance_of(study, row: CaseRow) -> tuple[float, float]:
    """(c3 in m as recorded, the payload in kg its counterweight balances; NaN without)."""
    from design.mass_properties import balanced_payload_kg

    x = _x(row, study)
    if not all(math.isfinite(v) for v in x):
        return number_of(row, C3), math.nan
    return number_of(row, C3), balanced_payload_kg(study.space.design(x))


def _balance(study, row: CaseRow, base: CaseRow | None) -> str:
    c3, payload = balance_of(study, row)
    if not math.isfinite(c3):
        return "c3 is not recorded"
    length = study.space.design(_x(row, study)).link3.length_m
    state = "balanced" if abs(c3) <= BALANCED_SHARE * length else "not balanced"
    text = f"c3 = {fmt(c3)} m without payload ({state}; its counterweight balances "
    text += f"{fmt(payload)} kg of payload)"
    if base is not None and math.isfinite(number_of(base, C3)):
        b3, b_payload = balance_of(study, base)
        text += f", against c3 = {fmt(b3)} m ({fmt(b_payload)} kg) for the baseline"
    return text


def _word(row: CaseRow, column: str) -> str | None:
    """The row's word in a column of words (``CaseRow.labels``: bandwidth_limit,
    binding_drive, binding_limit), when cases.csv has the column and the row a word."""
    value = row.labels.get(column)
    return value if isinstance(value, str) and value else None


def resonance_rule(controller) -> str:
    """What omega_R and r of the tuning's ceiling are, in words: each drive's own first
    resonance, or the study's one assumed for every design; r and its source
    (``RESONANCE_RULES``)."""
    r = controller.resonance_ratio
    source = RESONANCE_RULES.get(r, "the study's own ratio")
    given = controller.structural_resonance_rad_per_s
    what = (
        "its own first resonance (this design's stiffness over the inertia it moves)"
        if given is None
        else f"one resonance assumed for every design, {fmt(given)} rad/s"
    )
    return f"omega_R {what}, r = {r:g} ({source})"


def _limit_words(limit: str, controller, row: CaseRow) -> str:
    """A recorded bandwidth limit in words, with the ceiling's rule where the resonance
    sets it, and the share alpha of each drive's ceiling where the drives' limits do."""
    words = LIMIT_WORDS.get(limit, limit)
    if controller.tuning != "max_bandwidth":
        return words
    ceiling = f"min(2 pi rate / N, omega_R / r), {resonance_rule(controller)}"
    if limit == "resonance":
        return f"{words} {ceiling}"
    alpha = number_of(row, "bandwidth_scale")
    if limit == "drive_limits" and math.isfinite(alpha):
        return f"{words}, at {fmt(alpha)} of each drive's ceiling {ceiling}"
    return words


def _what_set(study, row: CaseRow, w: tuple[float, float, float]) -> str:
    """What set w: the recorded limit, else the ceiling when every drive's w sits at it
    (each drive's recorded ceiling, else the study's one)."""
    from design.settings import bandwidth_ceiling_rad_per_s

    controller = study.space.settings(_x(row, study), study.spec.evaluation).controller_settings
    limit = _word(row, LIMIT)
    if limit is not None:
        return f"set by {_limit_words(limit, controller, row)}"
    if controller.tuning != "max_bandwidth":
        return f"the study's (tuning {controller.tuning})"
    recorded = [number_of(row, f"bandwidth_ceiling_{j}_rad_per_s") for j in JOINT_NAMES]
    if all(math.isfinite(x) for x in recorded):
        ceilings = tuple(recorded)
    else:
        ceilings = (bandwidth_ceiling_rad_per_s(controller),) * 3
    shown_ceiling = bandwidths_text(ceilings)
    if all(x >= c * (1 - 1e-6) for x, c in zip(w, ceilings)):
        rule = f"min(2 pi rate / N, omega_R / r), {resonance_rule(controller)}"
        return f"at the tuning's ceiling {shown_ceiling}: {rule}"
    return f"below the tuning's ceiling of {shown_ceiling}: the drives' limits set it"


def bandwidths_text(w: tuple[float, float, float]) -> str:
    """'12.3 rad/s (every drive)' or '8.1, 14.2, 16.0 rad/s (waist, shoulder, elbow)'."""
    if w[0] == w[1] == w[2]:
        return f"{fmt(w[0])} rad/s (every drive)"
    return f"{', '.join(fmt(x) for x in w)} rad/s (waist, shoulder, elbow)"


def _servo(study, row: CaseRow, base: CaseRow | None) -> str:
    w = row.bandwidths()
    if w is None:
        return "no servo bandwidth recorded"
    text = f"w = {bandwidths_text(w)}, {_what_set(study, row, w)}"
    before = None if base is None else base.bandwidths()
    if before is not None:
        text += f" (baseline {bandwidths_text(before)})"
    return text


def _bounds(study, row: CaseRow) -> tuple[str, ...]:
    """The variable bounds the design sits on (front_limits.py's rule on this one design)."""
    from optimisation.reporting.front_limits import variable_limits

    return tuple(
        f"{lim.name} at its {lim.side} bound {lim.bound:g} {display_unit(lim.unit_name)[0]}".strip()
        for lim in variable_limits(study, [row])
        if lim.at_bound
    )


def _binding(row: CaseRow) -> str:
    """The drive and limit that stopped a design without a servo ('shoulder torque'), when
    cases.csv records them; '' otherwise."""
    return " ".join(w for w in (_word(row, "binding_drive"), _word(row, "binding_limit")) if w)


def _violations(res: StudyResults, row: CaseRow) -> str:
    """Why a row is out: its failure reason, or the constraints it violates, each with the
    drive and limit that bind when recorded."""
    binding = _binding(row)
    if row.failed:
        return row.reason + (f" (binding: {binding})" if binding else "")
    broken = res.violated(row)
    text = "violates " + ", ".join(broken) if broken else "infeasible"
    return text + (f" (binding: {binding})" if binding else "")


def _why_out(res: StudyResults, row: CaseRow) -> str:
    """A short key of why a row is out, for counting neighbours alike: the binding drive and
    limit, else the constraints it violates, else 'failed'."""
    binding = _binding(row)
    if binding:
        return f"bound by {binding}"
    if row.failed:
        return "failed"
    broken = res.violated(row)
    return "violate " + ", ".join(broken) if broken else "infeasible"


#: How many of the nearest infeasible or failed designs the recommendation groups by what
#: keeps them out (the binding drive and limit, or the constraint), beside the nearest one.
NEIGHBOURS = 5


def _neighbour(study, res: StudyResults, row: CaseRow) -> str:
    """The nearest infeasible or failed case in variables scaled to their bounds, and what
    keeps the ``NEIGHBOURS`` nearest out, counted."""
    others = res.infeasible + res.failed
    if not others:
        return "none: every evaluated design is feasible"
    span = np.where(study.space.upper > study.space.lower, study.space.upper - study.space.lower, 1)
    here = np.array(_x(row, study), float)
    distance = np.array(
        [float(np.linalg.norm((np.array(_x(r, study), float) - here) / span)) for r in others]
    )
    distance[~np.isfinite(distance)] = np.inf
    order = np.argsort(distance, kind="stable")
    near = others[int(order[0])]
    values = ", ".join(f"{v.path} {fmt(near.number(v.name), 4)}" for v in study.space.variables)
    text = f"{near.case_id} ({values}): {_violations(res, near)}"
    nearest = [others[int(i)] for i in order[:NEIGHBOURS]]
    if len(nearest) > 1:
        counts = Counter(_why_out(res, r) for r in nearest)
        parts = ", ".join(f"{n} {why}" for why, n in counts.most_common())
        text += f"; of the {len(nearest)} nearest infeasible designs, {parts}"
    return text


def change(name: str, before: float, after: float) -> str:
    """'Settled error at the stops 6.87 -> 5.04 mm (-27 %)' in the column's display unit."""
    text, unit = label_of(name, unit=False), display_unit(name)[0]
    b, a = shown(before, name), shown(after, name)
    out = f"{text[:1].lower()}{text[1:]} {fmt(b)} -> {fmt(a)}" + (f" {unit}" if unit else "")
    if math.isfinite(b) and b != 0 and math.isfinite(a):
        out += f" ({(a - b) / abs(b) * 100:+.0f} %)"
    return out


def _why(res: StudyResults, row: CaseRow, base: CaseRow | None) -> str:
    """The numbers that make the case, baseline to chosen: c3 and w when recorded, then
    each objective."""
    if base is None:
        values = ", ".join(
            f"{label_of(m, unit=False)} {fmt(shown(number_of(row, m), m))} {display_unit(m)[0]}"
            for m, _ in res.objectives
        )
        return f"no baseline recorded; on its own it has {values}"
    mechanism = [
        f"{name} {fmt(number_of(base, col))} -> {fmt(number_of(row, col))} {unit}"
        for col, name, unit in (
            (C3, "c3", "m"),
            *((c, f"w {c.split('_')[1]}", "rad/s") for c in BANDWIDTH_COLUMNS),
        )
        if math.isfinite(number_of(row, col))
        and math.isfinite(number_of(base, col))
        and number_of(row, col) != number_of(base, col)
    ]
    outcomes = [change(m, number_of(base, m), number_of(row, m)) for m, _ in res.objectives]
    lead = f"against the baseline ({res.baseline_label})"
    if mechanism:
        lead = f"with {' and '.join(mechanism)} {lead}"
    return f"{lead}: {', '.join(outcomes)}"


def recommend(study, res: StudyResults) -> Recommendation | None:
    """The recommendation of the front's knee; None without a front."""
    row = res.knee_row
    if row is None:
        return None
    base = res.baseline
    return Recommendation(
        case_id=row.case_id,
        rule="the front's knee, its balanced compromise",
        baseline=res.baseline_label,
        balance=_balance(study, row, base),
        servo=_servo(study, row, base),
        bounds=_bounds(study, row),
        neighbour=_neighbour(study, res, row),
        why=_why(res, row, base),
        short=_short(study, row),
    )


def _short(study, row: CaseRow) -> str:
    """'c3 0.00417 m (balances 0 kg), w 50.0 rad/s at the tuning's ceiling ...'."""
    c3, payload = balance_of(study, row)
    w = row.bandwidths()
    parts = [f"c3 {fmt(c3)} m (balances {fmt(payload)} kg)"] if math.isfinite(c3) else []
    if w is not None:
        parts.append(f"w {bandwidths_text(w)} {_what_set(study, row, w)}")
    return ", ".join(parts) or "no balance or servo recorded"
