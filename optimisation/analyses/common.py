"""Helpers the analyses share: per-arm parameters, shortened tasks and an elbow actuation
changed."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import replace

from design.task import Task


def per_arm[T](value: T | dict[str, T], label: str) -> T:
    """A parameter given as one value for every arm, or as {arm label: value}: its value
    for the arm ``label`` (declare it in a Parameters class as ``X | dict[str, X]``)."""
    return value[label] if isinstance(value, dict) else value


def short_task(task: Task, n: int, dwell_s: float | None = None) -> Task:
    """The task's first ``n`` set-points, not cyclic (n <= 0 or n >= all of them: the task
    as it is), each dwelling ``dwell_s`` seconds when given."""
    if 0 < n < len(task.setpoints):
        task = replace(task, setpoints=task.setpoints[:n], cyclic=False)
    if dwell_s is not None:
        task = replace(task, setpoints=tuple(replace(sp, dwell_s=dwell_s) for sp in task.setpoints))
    return task


def arm_rows(arms: Sequence, *draws: Callable, width_in: float, row_height_in: float):
    """A Figure with one row per arm and one panel per ``draw(ax, arm)`` across it (not yet
    laid out, so a caller may add a note before ``tight_layout``)."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width_in, row_height_in * len(arms)))
    axes = fig.subplots(len(arms), len(draws), squeeze=False)
    for row, arm in zip(axes, arms):
        for ax, draw in zip(row, draws):
            draw(ax, arm)
    return fig


def arm_panels(arms: Sequence, draw: Callable, *, panel_width_in: float, height_in: float):
    """A Figure with one panel per arm side by side, ``draw(ax, arm)`` in each (not yet
    laid out, so a caller may add a note before ``tight_layout``)."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(panel_width_in * len(arms), height_in))
    axes = fig.subplots(1, len(arms), squeeze=False)[0]
    for ax, arm in zip(axes, arms):
        draw(ax, arm)
    return fig


def as_actuation(design, actuation: str):
    """The design with the given elbow actuation.  A parallelogram elbow motor sits at the
    shoulder and drives phi; its rotor's reflected inertia (which would couple theta2 and
    theta3) is not modelled, so the elbow rotor inertia is set to 0 for that variant."""
    if actuation == design.elbow_actuation:
        return design
    if actuation == "parallelogram":
        elbow = replace(design.drives.elbow, rotor_inertia_kg_m2=0.0)
        design = replace(design, drives=replace(design.drives, elbow=elbow))
    return replace(design, elbow_actuation=actuation)


def ceiling_problems(arms, p) -> list[tuple[str, str]]:
    """(key, reason) for each of the max_bandwidth ceiling's parameters of ``p`` no run can
    use: ``resonance_ratio`` r > 0, ``structural_resonance_rad_per_s`` (the override: one
    resonance for every design, per arm label or one; None: each design's own) positive
    and naming every arm of ``arms`` (label, design, task) when a mapping,
    ``bandwidth_tolerance`` positive or None.  Each design's own resonance needs its
    drives' stiffnesses (design/stiffness.missing_stiffness_keys): a drive without one is
    refused here, before any run, naming the key."""
    from design.settings import ControllerSettings
    from design.stiffness import missing_stiffness_keys

    out = []
    if not p.resonance_ratio > 0:
        out.append(("resonance_ratio", "must be positive"))
    if p.bandwidth_tolerance is not None and not p.bandwidth_tolerance > 0:
        out.append(("bandwidth_tolerance", "must be positive (or null: the steps only)"))
    key, given = "structural_resonance_rad_per_s", p.structural_resonance_rad_per_s
    for label, design, _ in arms:
        if isinstance(given, dict) and label not in given:
            out.append((key, f"names no value for the case {label!r} (null: its own)"))
            continue
        resonance = per_arm(given, label)
        if resonance is not None and not resonance > 0:
            out.append((key, f"{label}: must be positive (or null: the design's own)"))
            continue
        c = ControllerSettings(tuning="max_bandwidth", structural_resonance_rad_per_s=resonance)
        missing = missing_stiffness_keys(design, c)
        if missing:
            why = f"{label}: null (each design's own resonance) needs {', '.join(missing)}"
            out.append((key, why + " in the design, or give one resonance"))
    return out


def no_servo(ev) -> bool:
    """Whether an evaluation has no servo to show: a design max_bandwidth found none for
    (infeasible, its runs perfect tracking's) or one that could not be planned."""
    return ev.infeasibility is not None or (ev.failed and not ev.runs)


def refuse(a, problems: list[tuple[str, str]]) -> None:
    """ConfigError naming each (key, reason) of ``problems`` as the analysis ``a``'s
    ``parameters.key``; nothing when there are none (called before any work)."""
    from design.schema import ConfigError, Problem

    if problems:
        raise ConfigError([Problem(a.source, f"parameters.{k}", why) for k, why in problems])
