"""Claim 6 (paper, section 2): rival control strategies for the arm.

The paper reviews the alternatives to its independent-joint servo with a gravity
database: a sliding-mode (variable-structure) controller, "intrinsically insensitive to
the unit's parameter variations and interaction effects with other links", and
model-reference adaptive control, which adjusts the feedback gains so that the arm follows
a reference model despite "the inertial properties of the objects being manipulated".
Here the four laws of models/controllers.CONTROLLERS -- pd_gravity_table (the paper's
scheme), computed_torque, sliding_mode and mrac -- run the machining cycle in closed loop
on the Drake plant, each with a model that knows no payload (model_payload "none").

Measured per preset and controller (``controller_runs``; decoupled-waist schedule, log at
the controller's 500 Hz, so every zero-order-hold torque is in the log):

* positional error against payload (``payload_sweep``): tool_error_max_mm,
  tool_error_rms_mm and settled_error_max_mm (metric registry) at each payload;
* robustness (``robustness``): the same with the controller's link-3 inertia 20 % too
  high and too low (ControllerSettings.link3_inertia_error = +0.2, -0.2), empty gripper,
  and the change against the exact model;
* peak power: peak_total_power_W (metric registry) and energy_per_cycle_J;
* chattering (``chattering``): the RMS rate of the motor torques (finite differences of
  motor_torque_N_m, N m/s) over the cycle and over the dwells once settled (from
  ``settle_s`` after arrival to departure, where an ideal servo holds a constant torque),
  and the high-frequency torque during those dwells: the RMS of the torque minus its
  ``smoothing_s`` moving average (N m).  Each is the largest over the three drives; the
  heaviest payload's torques over the longest dwell are kept for the figure
  (``dwell_trace``);
* adaptation (``adaptation``): the cycle run ``cycles`` times in one simulation at the
  largest payload; the settled error at each set-point in the last cycle against the
  first shows whether a law learns the load.

``compute`` gathers these into a ``Result``; ``figures`` and ``verdict`` draw and judge
from it alone.

Parameters: controllers, payloads_kg (a list, or a mapping preset label -> list),
inertia_errors, schedule, setpoints (first n set-points, non-cyclic; 0: the whole cycle),
dwell_s (every dwell this long; null: the task's), settle_s, smoothing_s, cycles.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Literal

import numpy as np

from design.arm import JOINT_NAMES
from design.settings import ControllerSettings, EvaluationSettings, SimulationSettings
from models.controllers import CONTROLLERS
from optimisation.analyses import AnalysisDef, register
from optimisation.analyses.common import arm_panels, per_arm, short_task
from optimisation.evaluation import evaluate
from optimisation.metrics import METRICS
from optimisation.metrics.error import settled_errors_m
from optimisation.reporting.figures import save_figure

RUN_METRICS = (
    "tool_error_max_mm",
    "tool_error_rms_mm",
    "settled_error_max_mm",
    "peak_total_power_W",
    "energy_per_cycle_J",
)
#: The numbers of an inertia-error run that findings.json reports.
ROBUSTNESS_METRICS = ("tool_error_max_mm", "settled_error_max_mm", "peak_total_power_W")
#: The log period of the payload and inertia runs (s): the controller's period, so every
#: zero-order-hold torque is in the log.
LOG_PERIOD_S = 1.0 / ControllerSettings().rate_Hz
#: The adaptation runs only compare settled errors: logged at 100 Hz (cheaper).
ADAPTATION_LOG_PERIOD_S = 0.01
COLOURS = {"pd_gravity_table": "C0", "computed_torque": "C1", "sliding_mode": "C2", "mrac": "C3"}


@dataclass(frozen=True, kw_only=True)
class Parameters:
    """``controllers``: laws of models/controllers.CONTROLLERS; ``payloads_kg``: per
    preset label, or one list for all (kg); ``inertia_errors``: relative errors of the
    controller's link-3 inertia; ``schedule``: the motion schedule; ``setpoints``: the
    task's first n set-points (0: all); ``dwell_s``: every dwell this long (s; None: the
    task's); ``settle_s``: a dwell counts as settled this long after arrival (s);
    ``smoothing_s``: moving-average width of the high-frequency torque (s); ``cycles``:
    cycles run back to back for the adaptation check."""

    controllers: tuple[str, ...] = tuple(CONTROLLERS)
    payloads_kg: tuple[float, ...] | dict[str, tuple[float, ...]] = (0.0, 5.0, 10.0)
    inertia_errors: tuple[float, ...] = (-0.2, 0.2)
    schedule: Literal["simultaneous", "decoupled_waist", "uncoordinated"] = "decoupled_waist"
    setpoints: int = 0
    dwell_s: float | None = None
    settle_s: float = 0.5
    smoothing_s: float = 0.05
    cycles: int = 2


@dataclass(frozen=True)
class DwellTrace:
    """One run's motor torques over its longest dwell: time since arrival (s), torque less
    its mean over the settled part (n, 3; N m) and that mean per drive (N m)."""

    stop_name: str
    t_s: np.ndarray
    torque_N_m: np.ndarray
    settled_mean_N_m: tuple[float, ...]


@dataclass(frozen=True)
class Adaptation:
    """The repeated cycle: settled error (mm) at each set-point reached, in order, and the
    worst of the repeated set-points on their first and last visits (mm)."""

    stop_names: tuple[str, ...]
    settled_error_mm: np.ndarray
    first_mm: float
    last_mm: float


@dataclass(frozen=True)
class ControllerResult:
    """One preset and controller: the payload sweep's tool and settled errors (mm, per
    payload), the heaviest payload's dwell trace, the tool error (mm) with the exact model
    and with each inertia error, the adaptation (None when not run or failed), the runs
    that failed, and the controller's numbers for findings.json."""

    controller: str
    tool_error_max_mm: tuple[float, ...]
    settled_error_max_mm: tuple[float, ...]
    trace: DwellTrace
    nominal_error_mm: float
    inertia_error_mm: tuple[float, ...]
    adaptation: Adaptation | None
    failures: tuple[str, ...]
    numbers: dict


@dataclass(frozen=True)
class ArmResult:
    label: str
    payloads_kg: tuple[float, ...]
    controllers: tuple[ControllerResult, ...]


@dataclass(frozen=True)
class Result:
    controllers: tuple[str, ...]
    inertia_errors: tuple[float, ...]
    settle_s: float
    cycles: int
    arms: tuple[ArmResult, ...]
    failures: tuple[str, ...]
    numbers: dict = field(default_factory=dict)


def dwell_mask(trajectory, t_s: np.ndarray, settle_s: float, margin_s: float = 0.0) -> np.ndarray:
    """Samples inside a dwell, from settle_s after arrival to margin_s before departure (s)."""
    mask = np.zeros(t_s.shape, dtype=bool)
    for stop in trajectory.stops:
        mask |= (t_s >= stop.t_arrive_s + settle_s) & (t_s < stop.t_leave_s - margin_s)
    return mask


def chattering(run, trajectory, *, settle_s: float, smoothing_s: float) -> dict[str, float]:
    """Torque-rate (N m/s) and high-frequency (N m) measures of one run (largest over the
    drives)."""
    u, t = run.motor_torque_N_m, run.t_s
    rate = np.diff(u, axis=0) / np.diff(t)[:, None]
    dwell = dwell_mask(trajectory, t, settle_s)
    both = dwell[1:] & dwell[:-1]
    inner = dwell_mask(trajectory, t, settle_s, smoothing_s)
    width = max(1, round(smoothing_s / float(np.median(np.diff(t)))))
    kernel = np.ones(width) / width
    smooth = np.stack(
        [
            np.convolve(np.pad(u[:, j], width, mode="edge"), kernel, "same")[width:-width]
            for j in range(3)
        ],
        -1,
    )
    return {
        "torque_rate_rms_N_m_per_s": float(np.sqrt(np.mean(rate**2, axis=0)).max()),
        "dwell_torque_rate_rms_N_m_per_s": float(np.sqrt(np.mean(rate[both] ** 2, axis=0)).max()),
        # Away from the departure, whose torque step the centred average would smear in.
        "dwell_hf_torque_rms_N_m": float(np.sqrt(np.mean((u - smooth)[inner] ** 2, axis=0)).max()),
    }


def dwell_trace(run, trajectory, settle_s: float) -> DwellTrace:
    """The run's motor torques over the longest dwell, less their mean over its settled
    part (from settle_s after arrival)."""
    stop = max(trajectory.stops, key=lambda s: s.t_leave_s - s.t_arrive_s)
    sel = (run.t_s >= stop.t_arrive_s) & (run.t_s < stop.t_leave_s)
    settled = sel & (run.t_s >= stop.t_arrive_s + settle_s)
    means = tuple(run.motor_torque_N_m[settled, j].mean() for j in range(len(JOINT_NAMES)))
    torque = np.stack(
        [run.motor_torque_N_m[sel, j] - means[j] for j in range(len(JOINT_NAMES))], -1
    )
    return DwellTrace(stop.name, run.t_s[sel] - stop.t_arrive_s, torque, means)


def repeated_task(task, cycles: int):
    """The task's set-points ``cycles`` times over, in one run."""
    return replace(task, setpoints=task.setpoints * cycles)


def _settings(controller, schedule, payloads, h, **controller_settings) -> EvaluationSettings:
    """Evaluation settings: the controller's model carries no payload; the log period h (s)."""
    return EvaluationSettings(
        controller=controller,
        schedule=schedule,
        payloads_kg=tuple(payloads),
        controller_settings=ControllerSettings(model_payload="none", **controller_settings),
        simulation=SimulationSettings(log_period_s=h),
    )


def _run_numbers(ev, run, p: Parameters) -> dict[str, float]:
    """RUN_METRICS and the chattering measures of one run (NaN for a failed run)."""
    if run.failed:
        return {name: float("nan") for name in RUN_METRICS}
    out = {name: float(METRICS[name].run_fn(ev, run)) for name in RUN_METRICS}
    out.update(chattering(run, ev.trajectory, settle_s=p.settle_s, smoothing_s=p.smoothing_s))
    return out


def payload_sweep(key, design, task, controller, payloads, p: Parameters):
    """The controller at every payload: (the evaluation, each run's numbers, failures,
    numbers for findings.json)."""
    ev = evaluate(design, task, _settings(controller, p.schedule, payloads, LOG_PERIOD_S))
    rows, failures, numbers = [], [], {}
    for run in ev.runs:
        r = _run_numbers(ev, run, p)
        rows.append(r)
        if run.failed:
            failures.append(f"{key} payload {run.payload_kg:g} kg: {run.reason}")
        for name, value in r.items():
            numbers[f"{key}_payload_{run.payload_kg:g}kg_{name}"] = value
    err = [r["tool_error_max_mm"] for r in rows]
    numbers[f"{key}_error_growth_mm_per_kg"] = float(np.polyfit(payloads, err, 1)[0])
    return ev, rows, failures, numbers


def robustness(key, design, task, controller, light, nominal_mm, p: Parameters):
    """The controller with its link-3 inertia wrong by each of p.inertia_errors, at the
    light payload (kg): (max tool error per error, mm; failures; numbers)."""
    robust = {0.0: nominal_mm}
    failures, numbers = [], {}
    for e in p.inertia_errors:
        settings = _settings(controller, p.schedule, [light], LOG_PERIOD_S, link3_inertia_error=e)
        ev = evaluate(design, task, settings)
        run = ev.runs[0]
        if run.failed:
            failures.append(f"{key} inertia {e:+g}: {run.reason}")
        r = _run_numbers(ev, run, p)
        for name in ROBUSTNESS_METRICS:
            numbers[f"{key}_inertia_{e:+g}_{name}"] = r[name]
        robust[e] = r["tool_error_max_mm"]
    change = max(abs(robust[e] - robust[0.0]) for e in p.inertia_errors)
    numbers[f"{key}_inertia_error_change_mm"] = float(change)
    numbers[f"{key}_inertia_error_sensitivity"] = float(change / robust[0.0])
    return tuple(robust[e] for e in p.inertia_errors), failures, numbers


def adaptation(key, design, task, controller, heavy, p: Parameters):
    """The cycle p.cycles times over at the heavy payload (kg): (Adaptation, or None when
    the run failed; failures; numbers)."""
    ev = evaluate(
        design,
        repeated_task(task, p.cycles),
        _settings(controller, p.schedule, [heavy], ADAPTATION_LOG_PERIOD_S),
    )
    run = ev.runs[0]
    if run.failed:
        return None, [f"{key} {p.cycles} cycles: {run.reason}"], {}
    s = settled_errors_m(ev, run) * 1e3
    names = [stop.name for stop in ev.trajectory.stops]
    # Each set-point visited more than once: its first visit against its last.
    again = {m for m in names if names.count(m) > 1}
    first = max(s[names.index(m)] for m in again)
    last = max(s[len(names) - 1 - names[::-1].index(m)] for m in again)
    numbers = {
        f"{key}_cycle1_settled_error_max_mm": float(first),
        f"{key}_cycle{p.cycles}_settled_error_max_mm": float(last),
        f"{key}_adaptation_ratio": float(last / first),
    }
    return Adaptation(tuple(names), s, float(first), float(last)), [], numbers


def controller_runs(label, design, task, controller, payloads, p: Parameters):
    """One preset and controller: payload sweep, robustness and adaptation."""
    key = f"{label}_{controller}"
    ev, rows, failures, numbers = payload_sweep(key, design, task, controller, payloads, p)
    heavy, light = max(payloads), min(payloads)
    nominal = rows[payloads.index(light)]["tool_error_max_mm"]
    inertia, fail_r, num_r = robustness(key, design, task, controller, light, nominal, p)
    adapted, fail_a, num_a = None, [], {}
    if p.cycles > 1:
        adapted, fail_a, num_a = adaptation(key, design, task, controller, heavy, p)
    return ControllerResult(
        controller=controller,
        tool_error_max_mm=tuple(r["tool_error_max_mm"] for r in rows),
        settled_error_max_mm=tuple(r["settled_error_max_mm"] for r in rows),
        trace=dwell_trace(ev.runs[payloads.index(heavy)], ev.trajectory, p.settle_s),
        nominal_error_mm=nominal,
        inertia_error_mm=inertia,
        adaptation=adapted,
        failures=tuple(failures + fail_r + fail_a),
        numbers={**numbers, **num_r, **num_a},
    )


def compute(a, p: Parameters) -> Result:
    """Every preset's controllers, and the headline numbers."""
    numbers: dict = {}
    arms, failures = [], []
    for label, design, base_task in a.arms:
        task = short_task(base_task, p.setpoints, p.dwell_s)
        payloads = per_arm(p.payloads_kg, label)
        results = []
        for controller in p.controllers:
            c = controller_runs(label, design, task, controller, payloads, p)
            numbers.update(c.numbers)
            failures += c.failures
            results.append(c)
        numbers[f"{label}_heavy_payload_kg"] = max(payloads)
        numbers[f"{label}_light_payload_kg"] = min(payloads)
        arms.append(ArmResult(label, payloads, tuple(results)))
    numbers["failed_runs"] = len(failures)
    return Result(
        controllers=p.controllers,
        inertia_errors=p.inertia_errors,
        settle_s=p.settle_s,
        cycles=p.cycles,
        arms=tuple(arms),
        failures=tuple(failures),
        numbers=numbers,
    )


def draw_error_vs_payload(ax, arm: ArmResult) -> None:
    """Max and settled tool error (mm) against payload (kg), every controller."""
    for c in arm.controllers:
        colour = COLOURS.get(c.controller)
        ax.plot(
            arm.payloads_kg, c.tool_error_max_mm, "o-", color=colour, label=f"{c.controller}, max"
        )
        ax.plot(
            arm.payloads_kg,
            c.settled_error_max_mm,
            "s--",
            color=colour,
            alpha=0.7,
            label=f"{c.controller}, settled",
        )
    ax.set(
        xlabel="payload [kg] (the controllers' models carry none)",
        ylabel="tool-point error [mm]",
        title=f"{arm.label}: positional error against payload",
    )
    ax.set_yscale("log")
    ax.set_ylim(bottom=1e-2)  # computed torque's settled error with no payload: ~1e-6
    ax.grid(True, which="major", alpha=0.3)
    ax.legend(fontsize=7, ncol=2)


def draw_robustness(ax, arm: ArmResult, inertia_errors) -> None:
    """Max tool error (mm) at the light payload, exact model and each inertia error."""
    cases = sorted({0.0, *inertia_errors})
    width = 0.8 / len(cases)
    names = [c.controller for c in arm.controllers]
    xs = np.arange(len(names))
    for i, e in enumerate(cases):
        vals = [
            c.nominal_error_mm if e == 0.0 else c.inertia_error_mm[inertia_errors.index(e)]
            for c in arm.controllers
        ]
        ax.bar(
            xs + (i - len(cases) / 2 + 0.5) * width,
            vals,
            width,
            label="exact model" if e == 0.0 else f"link-3 inertia {e:+.0%}",
        )
    ax.set_xticks(xs, names, fontsize=8)
    ax.set(
        ylabel="max tool-point error [mm]",
        title=f"{arm.label}: controller's link-3 inertia wrong, {min(arm.payloads_kg):g} kg",
    )
    ax.grid(True, axis="y", alpha=0.3)
    ax.legend(fontsize=8)


def draw_traces(axes, arm: ArmResult, settle_s: float) -> None:
    """Each controller's motor torques over the longest dwell, less their mean over its
    settled part (from settle_s after arrival, shaded)."""
    heavy = max(arm.payloads_kg)
    for ax, c in zip(axes, arm.controllers):
        tr = c.trace
        for j, joint in enumerate(JOINT_NAMES):
            ax.plot(
                tr.t_s,
                tr.torque_N_m[:, j],
                lw=0.9,
                label=f"{joint} (settled mean {tr.settled_mean_N_m[j]:.1f} N m)",
            )
        ax.axvspan(settle_s, tr.t_s[-1], color="0.93", zorder=0)
        ax.set(
            ylabel="u - settled mean [N m]",
            title=f"{arm.label}, {c.controller}, {heavy:g} kg, at {tr.stop_name}",
        )
        ax.title.set_fontsize(9)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7, loc="lower right")
    axes[-1].set_xlabel("time since arrival [s] (shaded: settled part of the dwell)")


def draw_adaptation(ax, arm: ArmResult, cycles: int) -> None:
    """Settled error (mm) at each set-point reached over the repeated cycles."""
    stop_names: tuple[str, ...] = ()
    for c in arm.controllers:
        if c.adaptation is None:
            continue
        s = c.adaptation.settled_error_mm
        ax.plot(
            np.arange(1, len(s) + 1), s, "o-", color=COLOURS.get(c.controller), label=c.controller
        )
        stop_names = c.adaptation.stop_names
    if stop_names:
        ax.set_xticks(np.arange(1, len(stop_names) + 1), stop_names, rotation=20, fontsize=8)
    ax.set(
        xlabel=f"set-point reached, in order ({cycles} cycles in one run)",
        ylabel="settled tool error [mm]",
        title=f"{arm.label}: {max(arm.payloads_kg):g} kg, cycle after cycle",
    )
    ax.set_yscale("log")
    ax.grid(True, which="major", alpha=0.3)
    ax.legend(fontsize=7)


def panel_figure(r: Result, draw: Callable, height: float):
    """One panel per preset, ``draw(ax, arm)`` in each."""
    fig = arm_panels(r.arms, draw, panel_width_in=6.2, height_in=height)
    fig.tight_layout()
    return fig


def chattering_figure(r: Result):
    """chattering.png: one row per controller, one column per preset."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(6.2 * len(r.arms), 2.2 * len(r.controllers) + 1.0))
    axes = fig.subplots(len(r.controllers), len(r.arms), squeeze=False, sharex="col")
    for col, arm in enumerate(r.arms):
        draw_traces(axes[:, col], arm, r.settle_s)
    fig.suptitle(
        "Motor torques at the heaviest payload over a dwell: once settled, an ideal servo "
        "holds them constant",
        fontsize=10,
    )
    fig.tight_layout()
    return fig


def figures(r: Result, out_dir: Path) -> list[Path]:
    """error_vs_payload.png, robustness.png, chattering.png and, with more than one
    cycle, adaptation.png."""
    paths = [
        save_figure(panel_figure(r, draw_error_vs_payload, 4.8), out_dir / "error_vs_payload.png"),
        save_figure(
            panel_figure(r, lambda ax, arm: draw_robustness(ax, arm, r.inertia_errors), 4.8),
            out_dir / "robustness.png",
        ),
        save_figure(chattering_figure(r), out_dir / "chattering.png"),
    ]
    if r.cycles > 1:
        fig = panel_figure(r, lambda ax, arm: draw_adaptation(ax, arm, r.cycles), 4.6)
        paths.append(save_figure(fig, out_dir / "adaptation.png"))
    return paths


#: The verdict's criteria: (what, payload "light" / "heavy" or None, number, unit).
CRITERIA = (
    ("least error, lightest payload", "light", "tool_error_max_mm", "mm"),
    ("least error, heaviest payload", "heavy", "tool_error_max_mm", "mm"),
    ("least settled error, heaviest payload", "heavy", "settled_error_max_mm", "mm"),
    ("smallest change under a 20 % link-3 inertia error", None, "inertia_error_change_mm", "mm"),
    ("lowest peak power, heaviest payload", "heavy", "peak_total_power_W", "W"),
    ("least torque ripple in dwells", "heavy", "dwell_torque_rate_rms_N_m_per_s", "N m/s"),
)


def _number(n: dict, payload: str | None, name: str) -> Callable[[str, str], float]:
    """fn(label, controller) -> the number ``name`` of the controller on the preset, at its
    light or heavy payload (None: a number of the controller, not of a payload)."""
    if payload is None:
        return lambda lbl, c: n[f"{lbl}_{c}_{name}"]
    return lambda lbl, c: n[f"{lbl}_{c}_payload_{n[f'{lbl}_{payload}_payload_kg']:g}kg_{name}"]


def _values(fn, labels, c: str, fmt: str = ".3g") -> str:
    """fn(label, c) for every preset, "a / b"."""
    return " / ".join(f"{fn(lbl, c):{fmt}}" for lbl in labels)


def _winner(what, fn, unit, labels, controllers, fmt: str = ".3g") -> str:
    """The controller with the least fn on each preset, with its values if the same."""
    won = [min(controllers, key=lambda c, lbl=lbl: fn(lbl, c)) for lbl in labels]
    if len(set(won)) == 1:
        return f"{what}: {won[0]} ({_values(fn, labels, won[0], fmt)} {unit})"
    return f"{what}: " + ", ".join(f"{w} on {lbl}" for w, lbl in zip(won, labels))


def _grade(both: bool, either: bool, words: tuple[str, str, str]) -> str:
    """words[0] when both tests pass, words[1] when one does, words[2] when none."""
    return words[0] if both else words[1] if either else words[2]


def _sliding_mode_text(n, labels) -> str:
    """Whether sliding mode is 'insensitive to parameter variations': at most half the
    change the plain PD servo shows (inertia error, payload), on every preset."""
    sens = _number(n, None, "inertia_error_sensitivity")
    grow = _number(n, None, "error_growth_mm_per_kg")
    chat = _number(n, "heavy", "dwell_torque_rate_rms_N_m_per_s")
    inertia = all(
        sens(lbl, "sliding_mode") <= 0.5 * sens(lbl, "pd_gravity_table") for lbl in labels
    )
    load = all(grow(lbl, "sliding_mode") <= 0.5 * grow(lbl, "pd_gravity_table") for lbl in labels)
    verdict = _grade(inertia and load, inertia or load, ("holds", "holds partly", "does not hold"))
    return (
        f" Sliding mode 'insensitive to parameter variations' {verdict}: a 20 % inertia "
        f"error changes its max error by {_values(sens, labels, 'sliding_mode', '.1%')} (PD "
        f"{_values(sens, labels, 'pd_gravity_table', '.1%')}), its error grows "
        f"{_values(grow, labels, 'sliding_mode')} mm/kg with payload (PD "
        f"{_values(grow, labels, 'pd_gravity_table')}), and it chatters in dwells "
        f"({_values(chat, labels, 'sliding_mode', '.0f')} N m/s, PD "
        f"{_values(chat, labels, 'pd_gravity_table', '.0f')})."
    )


def _mrac_text(n, labels) -> str:
    """Whether MRAC adapts to the load: under half PD's settled error at the heaviest
    payload, and less settled error on the last cycle than on the first, on every preset."""
    settled = _number(n, "heavy", "settled_error_max_mm")

    def adapt(lbl, c):
        return n.get(f"{lbl}_{c}_adaptation_ratio", np.nan)

    better = all(settled(lbl, "mrac") < 0.5 * settled(lbl, "pd_gravity_table") for lbl in labels)
    learns = all(adapt(lbl, "mrac") < 0.95 for lbl in labels)
    verdict = _grade(better and learns, better or learns, ("holds", "holds partly", "fails"))
    text = (
        f" MRAC adapting to the load {verdict}: at the heaviest payload its settled error is "
        f"{_values(settled, labels, 'mrac')} mm against PD's "
        f"{_values(settled, labels, 'pd_gravity_table')} mm"
    )
    if not np.isnan(adapt(labels[0], "mrac")):
        text += (
            f", and it falls to {_values(adapt, labels, 'mrac', '.2f')} of the first cycle's "
            f"in the last (PD {_values(adapt, labels, 'pd_gravity_table', '.2f')})"
        )
    return text + "."


def verdict(r: Result) -> str:
    """One paragraph: who wins on what (values per preset, in the order of the cases), and
    whether the paper's expectations of sliding mode and MRAC hold."""
    n, labels, controllers = r.numbers, [arm.label for arm in r.arms], r.controllers
    winners = (
        _winner(what, _number(n, payload, name), unit, labels, controllers)
        for what, payload, name, unit in CRITERIA
    )
    text = f"Winners ({' / '.join(labels)}): " + "; ".join(winners) + "."
    if {"sliding_mode", "pd_gravity_table"} <= set(controllers):
        text += _sliding_mode_text(n, labels)
    if {"mrac", "pd_gravity_table"} <= set(controllers):
        text += _mrac_text(n, labels)
    if r.failures:
        text += f" {len(r.failures)} run(s) failed: " + "; ".join(r.failures[:3]) + "."
    return text


register(
    AnalysisDef(
        name="rival_controllers",
        parameters=Parameters,
        compute=compute,
        figures=figures,
        verdict=verdict,
    )
)
