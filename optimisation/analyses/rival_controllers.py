"""Claim 6 (report, section 2): rival control strategies for the arm.

The report reviews the alternatives to its independent-joint servo with a gravity
database: a sliding-mode (variable-structure) controller, "intrinsically insensitive to
the unit's parameter variations and interaction effects with other links", and
model-reference adaptive control, which adjusts the feedback gains so that the arm follows
a reference model despite "the inertial properties of the objects being manipulated".
Here the four laws of models/controllers.CONTROLLERS -- pd_gravity_table (the report's
scheme), computed_torque, sliding_mode and mrac -- run the machining cycle in closed loop
on the Drake plant, each with a model that knows no payload (model_payload "none").

Measured per preset and controller (decoupled-waist schedule, log at the controller's
500 Hz, so every zero-order-hold torque is in the log):

* positional error against payload: tool_error_max_mm, tool_error_rms_mm and
  settled_error_max_mm (metric registry) at each payload;
* robustness: the same with the controller's link-3 inertia 20 % too high and too low
  (ControllerSettings.link3_inertia_error = +0.2, -0.2), empty gripper, and the change
  against the exact model;
* peak power: peak_total_power_W (metric registry) and energy_per_cycle_J;
* chattering: the RMS rate of the motor torques (finite differences of motor_torque_N_m,
  N m/s) over the cycle and over the dwells once settled (from ``settle_s`` after arrival
  to departure, where an ideal servo holds a constant torque), and the high-frequency
  torque during those dwells: the RMS of the torque minus its ``smoothing_s`` moving
  average (N m).  Each is the largest over the three drives;
* adaptation: the cycle run ``cycles`` times in one simulation at the largest payload;
  the settled error at each set-point in the last cycle against the first shows whether
  a law learns the load.

Parameters: controllers, payloads_kg (a list, or a mapping preset label -> list),
inertia_errors, schedule, setpoints (first n set-points, non-cyclic; 0: the whole cycle),
dwell_s (every dwell this long; null: the task's), settle_s, smoothing_s, cycles.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from design.settings import ControllerSettings, EvaluationSettings, SimulationSettings
from models.controllers import CONTROLLERS
from optimisation.evaluation import evaluate
from optimisation.metrics import METRICS
from optimisation.metrics.error import settled_errors_m
from optimisation.analyses import Findings, analysis
from optimisation.reporting.figures import save_figure

RUN_METRICS = (
    "tool_error_max_mm",
    "tool_error_rms_mm",
    "settled_error_max_mm",
    "peak_total_power_W",
    "energy_per_cycle_J",
)
#: The adaptation runs only compare settled errors: logged at 100 Hz (cheaper).
ADAPTATION_LOG_PERIOD_S = 0.01
COLOURS = {"pd_gravity_table": "C0", "computed_torque": "C1", "sliding_mode": "C2", "mrac": "C3"}


def dwell_mask(trajectory, t_s: np.ndarray, settle_s: float, margin_s: float = 0.0) -> np.ndarray:
    """Samples inside a dwell, from settle_s after arrival to margin_s before departure."""
    mask = np.zeros(t_s.shape, dtype=bool)
    for stop in trajectory.stops:
        mask |= (t_s >= stop.t_arrive_s + settle_s) & (t_s < stop.t_leave_s - margin_s)
    return mask


def chattering(run, trajectory, *, settle_s: float, smoothing_s: float) -> dict[str, float]:
    """Torque-rate and high-frequency measures of one run (largest over the drives)."""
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


def short_task(task, n: int, dwell_s: float | None = None):
    """The task's first n set-points, not cyclic (n <= 0: all of them, as the task has
    it), each dwelling ``dwell_s`` when given."""
    if 0 < n < len(task.setpoints):
        task = replace(task, setpoints=task.setpoints[:n], cyclic=False)
    if dwell_s is not None:
        task = replace(task, setpoints=tuple(replace(sp, dwell_s=dwell_s) for sp in task.setpoints))
    return task


def repeated_task(task, cycles: int):
    """The task's set-points ``cycles`` times over, in one run."""
    return replace(task, setpoints=task.setpoints * cycles)


def _settings(controller, schedule, payloads, h, **controller_settings) -> EvaluationSettings:
    """Evaluation settings: the controller's model carries no payload; the log period h."""
    return EvaluationSettings(
        controller=controller,
        schedule=schedule,
        payloads_kg=tuple(payloads),
        controller_settings=ControllerSettings(model_payload="none", **controller_settings),
        simulation=SimulationSettings(log_period_s=h),
    )


def _run_numbers(ev, run, *, settle_s, smoothing_s) -> dict[str, float]:
    if run.failed:
        return {name: float("nan") for name in RUN_METRICS}
    out = {name: float(METRICS[name].run_fn(ev, run)) for name in RUN_METRICS}
    out.update(chattering(run, ev.trajectory, settle_s=settle_s, smoothing_s=smoothing_s))
    return out


@analysis("rival_controllers")
def rival_controllers(a, *, quick: bool = False) -> Findings:
    """Parameters: controllers, payloads_kg, inertia_errors, schedule, setpoints, settle_s,
    smoothing_s, cycles (see the module docstring)."""
    par = a.parameters(quick=quick)
    controllers = [str(c) for c in par.get("controllers", list(CONTROLLERS))]
    payload_par = par.get("payloads_kg", [0.0, 5.0, 10.0])
    inertia_errors = [float(x) for x in par.get("inertia_errors", [-0.2, 0.2])]
    schedule = str(par.get("schedule", "decoupled_waist"))
    n_setpoints = int(par.get("setpoints", 0))
    settle_s = float(par.get("settle_s", 0.5))
    smoothing_s = float(par.get("smoothing_s", 0.05))
    cycles = int(par.get("cycles", 2))
    dwell = par.get("dwell_s")
    dwell = None if dwell is None else float(dwell)
    h = 1.0 / ControllerSettings().rate_Hz
    opts = {"settle_s": settle_s, "smoothing_s": smoothing_s}

    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    numbers: dict = {}
    failures: list[str] = []
    n_arms = len(a.arms)
    fig_p = Figure(figsize=(6.2 * n_arms, 4.8))
    ax_p = fig_p.subplots(1, n_arms, squeeze=False)[0]
    fig_r = Figure(figsize=(6.2 * n_arms, 4.8))
    ax_r = fig_r.subplots(1, n_arms, squeeze=False)[0]
    fig_c = Figure(figsize=(6.2 * n_arms, 2.2 * len(controllers) + 1.0))
    ax_c = fig_c.subplots(len(controllers), n_arms, squeeze=False, sharex="col")
    fig_a = Figure(figsize=(6.2 * n_arms, 4.6))
    ax_a = fig_a.subplots(1, n_arms, squeeze=False)[0]
    for col, (label, design, task) in enumerate(a.arms):
        task = short_task(task, n_setpoints, dwell)
        payloads = [
            float(x) for x in (payload_par[label] if isinstance(payload_par, dict) else payload_par)
        ]
        heavy = max(payloads)
        traces = {}
        stop_names: list[str] = []
        for controller in controllers:
            key = f"{label}_{controller}"
            # Payload sweep.
            ev = evaluate(design, task, _settings(controller, schedule, payloads, h))
            rows = []
            for run in ev.runs:
                r = _run_numbers(ev, run, **opts)
                rows.append(r)
                if run.failed:
                    failures.append(f"{key} payload {run.payload_kg:g} kg: {run.reason}")
                for name, value in r.items():
                    numbers[f"{key}_payload_{run.payload_kg:g}kg_{name}"] = value
            err = [r["tool_error_max_mm"] for r in rows]
            settled = [r["settled_error_max_mm"] for r in rows]
            ax_p[col].plot(
                payloads, err, "o-", color=COLOURS.get(controller), label=f"{controller}, max"
            )
            ax_p[col].plot(
                payloads,
                settled,
                "s--",
                color=COLOURS.get(controller),
                alpha=0.7,
                label=f"{controller}, settled",
            )
            numbers[f"{key}_error_growth_mm_per_kg"] = float(np.polyfit(payloads, err, 1)[0])
            # The heaviest payload's run, for the chattering traces.
            traces[controller] = (ev.trajectory, ev.runs[payloads.index(heavy)])
            # Robustness: the controller's link-3 inertia wrong, empty gripper.
            nominal = rows[payloads.index(min(payloads))]
            robust = {0.0: nominal["tool_error_max_mm"]}
            for e in inertia_errors:
                ev_e = evaluate(
                    design,
                    task,
                    _settings(controller, schedule, [min(payloads)], h, link3_inertia_error=e),
                )
                run = ev_e.runs[0]
                if run.failed:
                    failures.append(f"{key} inertia {e:+g}: {run.reason}")
                r = _run_numbers(ev_e, run, **opts)
                for name in ("tool_error_max_mm", "settled_error_max_mm", "peak_total_power_W"):
                    numbers[f"{key}_inertia_{e:+g}_{name}"] = r[name]
                robust[e] = r["tool_error_max_mm"]
            change = max(abs(robust[e] - robust[0.0]) for e in inertia_errors)
            numbers[f"{key}_inertia_error_change_mm"] = float(change)
            numbers[f"{key}_inertia_error_sensitivity"] = float(change / robust[0.0])
            # Adaptation: the cycle several times over, heaviest payload.
            if cycles > 1:
                ev_c = evaluate(
                    design,
                    repeated_task(task, cycles),
                    _settings(controller, schedule, [heavy], ADAPTATION_LOG_PERIOD_S),
                )
                run = ev_c.runs[0]
                if run.failed:
                    failures.append(f"{key} {cycles} cycles: {run.reason}")
                    continue
                s = settled_errors_m(ev_c, run) * 1e3
                names = [stop.name for stop in ev_c.trajectory.stops]
                # Each set-point visited more than once: its first visit against its last.
                again = {m for m in names if names.count(m) > 1}
                first = max(s[names.index(m)] for m in again)
                last = max(s[len(names) - 1 - names[::-1].index(m)] for m in again)
                numbers[f"{key}_cycle1_settled_error_max_mm"] = float(first)
                numbers[f"{key}_cycle{cycles}_settled_error_max_mm"] = float(last)
                numbers[f"{key}_adaptation_ratio"] = float(last / first)
                stop_names = names
                ax_a[col].plot(
                    np.arange(1, len(s) + 1),
                    s,
                    "o-",
                    color=COLOURS.get(controller),
                    label=controller,
                )
        ax_p[col].set(
            xlabel="payload [kg] (the controllers' models carry none)",
            ylabel="tool-point error [mm]",
            title=f"{label}: positional error against payload",
        )
        ax_p[col].set_yscale("log")
        ax_p[col].set_ylim(bottom=1e-2)  # computed torque's settled error with no payload: ~1e-6
        ax_p[col].grid(True, which="major", alpha=0.3)
        ax_p[col].legend(fontsize=7, ncol=2)
        _robust_bars(ax_r[col], label, controllers, inertia_errors, numbers, min(payloads))
        _traces(ax_c[:, col], label, controllers, traces, heavy, settle_s)
        if stop_names:
            ax_a[col].set_xticks(
                np.arange(1, len(stop_names) + 1), stop_names, rotation=20, fontsize=8
            )
        ax_a[col].set(
            xlabel=f"set-point reached, in order ({cycles} cycles in one run)",
            ylabel="settled tool error [mm]",
            title=f"{label}: {heavy:g} kg, cycle after cycle",
        )
        ax_a[col].set_yscale("log")
        ax_a[col].grid(True, which="major", alpha=0.3)
        ax_a[col].legend(fontsize=7)
        numbers[f"{label}_heavy_payload_kg"] = heavy
        numbers[f"{label}_light_payload_kg"] = min(payloads)
    for f in (fig_p, fig_r, fig_a):
        f.tight_layout()
    fig_c.suptitle(
        "Motor torques at the heaviest payload over a dwell: once settled, an ideal servo "
        "holds them constant",
        fontsize=10,
    )
    fig_c.tight_layout()
    figures = [
        save_figure(fig_p, a.out_dir / "error_vs_payload.png"),
        save_figure(fig_r, a.out_dir / "robustness.png"),
        save_figure(fig_c, a.out_dir / "chattering.png"),
    ]
    if cycles > 1:
        figures.append(save_figure(fig_a, a.out_dir / "adaptation.png"))
    numbers["failed_runs"] = len(failures)
    verdict = _verdict(numbers, a.arms, controllers, payload_par, failures)
    return Findings(numbers=numbers, figures=[f.name for f in figures], verdict=verdict)


def _robust_bars(ax, label, controllers, inertia_errors, n, light):
    cases = sorted({0.0, *inertia_errors})
    width = 0.8 / len(cases)
    xs = np.arange(len(controllers))
    for i, e in enumerate(cases):
        vals = [
            n[f"{label}_{c}_payload_{light:g}kg_tool_error_max_mm"]
            if e == 0.0
            else n[f"{label}_{c}_inertia_{e:+g}_tool_error_max_mm"]
            for c in controllers
        ]
        ax.bar(
            xs + (i - len(cases) / 2 + 0.5) * width,
            vals,
            width,
            label="exact model" if e == 0.0 else f"link-3 inertia {e:+.0%}",
        )
    ax.set_xticks(xs, controllers, fontsize=8)
    ax.set(
        ylabel="max tool-point error [mm]",
        title=f"{label}: controller's link-3 inertia wrong, {light:g} kg",
    )
    ax.grid(True, axis="y", alpha=0.3)
    ax.legend(fontsize=8)


def _traces(axes, label, controllers, traces, heavy, settle_s):
    """Each controller's motor torques over the longest dwell, less their mean over its
    settled part (from settle_s after arrival, shaded)."""
    for ax, controller in zip(axes, controllers):
        trajectory, run = traces[controller]
        stop = max(trajectory.stops, key=lambda s: s.t_leave_s - s.t_arrive_s)
        sel = (run.t_s >= stop.t_arrive_s) & (run.t_s < stop.t_leave_s)
        settled = sel & (run.t_s >= stop.t_arrive_s + settle_s)
        t = run.t_s[sel] - stop.t_arrive_s
        for j, joint in enumerate(("waist", "shoulder", "elbow")):
            mean = run.motor_torque_N_m[settled, j].mean()
            ax.plot(
                t,
                run.motor_torque_N_m[sel, j] - mean,
                lw=0.9,
                label=f"{joint} (settled mean {mean:.1f} N m)",
            )
        ax.axvspan(settle_s, t[-1], color="0.93", zorder=0)
        ax.set(
            ylabel="u - settled mean [N m]",
            title=f"{label}, {controller}, {heavy:g} kg, at {stop.name}",
        )
        ax.title.set_fontsize(9)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7, loc="lower right")
    axes[-1].set_xlabel("time since arrival [s] (shaded: settled part of the dwell)")


def _verdict(n, arms, controllers, payload_par, failures) -> str:
    """One paragraph: who wins on what (values per preset, in the order of the cases), and
    whether the report's expectations of sliding mode and MRAC hold."""
    labels = [lbl for lbl, *_ in arms]

    def at(lbl, c, payload, name):
        return n[f"{lbl}_{c}_payload_{n[f'{lbl}_{payload}_payload_kg']:g}kg_{name}"]

    def values(fn, c, fmt=".3g"):
        return " / ".join(f"{fn(lbl, c):{fmt}}" for lbl in labels)

    def winner(what, fn, unit, fmt=".3g"):
        won = [min(controllers, key=lambda c, lbl=lbl: fn(lbl, c)) for lbl in labels]
        if len(set(won)) == 1:
            return f"{what}: {won[0]} ({values(fn, won[0], fmt)} {unit})"
        return f"{what}: " + ", ".join(f"{w} on {lbl}" for w, lbl in zip(won, labels))

    criteria = [
        (
            "least error, lightest payload",
            lambda lbl, c: at(lbl, c, "light", "tool_error_max_mm"),
            "mm",
        ),
        (
            "least error, heaviest payload",
            lambda lbl, c: at(lbl, c, "heavy", "tool_error_max_mm"),
            "mm",
        ),
        (
            "least settled error, heaviest payload",
            lambda lbl, c: at(lbl, c, "heavy", "settled_error_max_mm"),
            "mm",
        ),
        (
            "smallest change under a 20 % link-3 inertia error",
            lambda lbl, c: n[f"{lbl}_{c}_inertia_error_change_mm"],
            "mm",
        ),
        (
            "lowest peak power, heaviest payload",
            lambda lbl, c: at(lbl, c, "heavy", "peak_total_power_W"),
            "W",
        ),
        (
            "least torque ripple in dwells",
            lambda lbl, c: at(lbl, c, "heavy", "dwell_torque_rate_rms_N_m_per_s"),
            "N m/s",
        ),
    ]
    text = f"Winners ({' / '.join(labels)}): " + "; ".join(winner(*c) for c in criteria) + "."
    if {"sliding_mode", "pd_gravity_table"} <= set(controllers):
        sens = lambda lbl, c: n[f"{lbl}_{c}_inertia_error_sensitivity"]  # noqa: E731
        grow = lambda lbl, c: n[f"{lbl}_{c}_error_growth_mm_per_kg"]  # noqa: E731
        chat = lambda lbl, c: at(lbl, c, "heavy", "dwell_torque_rate_rms_N_m_per_s")  # noqa: E731
        # "Insensitive": at most half the change the plain PD servo shows, on every preset.
        insensitive_inertia = all(
            sens(lbl, "sliding_mode") <= 0.5 * sens(lbl, "pd_gravity_table") for lbl in labels
        )
        insensitive_load = all(
            grow(lbl, "sliding_mode") <= 0.5 * grow(lbl, "pd_gravity_table") for lbl in labels
        )
        verdict = (
            "holds"
            if insensitive_inertia and insensitive_load
            else "holds partly"
            if insensitive_inertia or insensitive_load
            else "does not hold"
        )
        text += (
            f" Sliding mode 'insensitive to parameter variations' {verdict}: a 20 % inertia "
            f"error changes its max error by {values(sens, 'sliding_mode', '.1%')} (PD "
            f"{values(sens, 'pd_gravity_table', '.1%')}), its error grows "
            f"{values(grow, 'sliding_mode')} mm/kg with payload (PD "
            f"{values(grow, 'pd_gravity_table')}), and it chatters in dwells "
            f"({values(chat, 'sliding_mode', '.0f')} N m/s, PD "
            f"{values(chat, 'pd_gravity_table', '.0f')})."
        )
    if {"mrac", "pd_gravity_table"} <= set(controllers):
        settled = lambda lbl, c: at(lbl, c, "heavy", "settled_error_max_mm")  # noqa: E731
        adapt = lambda lbl, c: n.get(f"{lbl}_{c}_adaptation_ratio", np.nan)  # noqa: E731
        better = all(
            settled(lbl, "mrac") < 0.5 * settled(lbl, "pd_gravity_table") for lbl in labels
        )
        learns = all(adapt(lbl, "mrac") < 0.95 for lbl in labels)
        verdict = "holds" if better and learns else "holds partly" if better or learns else "fails"
        text += (
            f" MRAC adapting to the load {verdict}: at the heaviest payload its settled error is "
            f"{values(settled, 'mrac')} mm against PD's {values(settled, 'pd_gravity_table')} mm"
        )
        if not np.isnan(adapt(labels[0], "mrac")):
            text += (
                f", and it falls to {values(adapt, 'mrac', '.2f')} of the first cycle's in the "
                f"last (PD {values(adapt, 'pd_gravity_table', '.2f')})"
            )
        text += "."
    if failures:
        text += f" {len(failures)} run(s) failed: " + "; ".join(failures[:3]) + "."
    return text
