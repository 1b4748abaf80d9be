"""The plots of a study's results folder (PNG).

pareto_<a>__<b>.png        each pair of objectives: feasible, infeasible, the front,
                           its knee and the baseline
parallel_coordinates.png   variables and objectives normalised over the feasible cases
scatter_matrix.png         variables and objectives pairwise
feasibility_map.png        feasible, infeasible and failed designs over each variable pair
hypervolume.png            hypervolume per optimiser generation (and the sweep's)
"""

from __future__ import annotations

import textwrap
from pathlib import Path

import numpy as np
from matplotlib.collections import LineCollection, PolyCollection
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.ticker import NullLocator

from optimisation.reporting.axes_window import front_window, outside
from optimisation.reporting.figures import lay_out, placeholder_figure, reused, save_figure
from optimisation.reporting.study_results import StudyResults, number_of
from optimisation.reporting.units import display_unit, fmt, shown
from optimisation.results.rows import CaseRow

_FEASIBLE = "#6baed6"
_INFEASIBLE = "0.62"  # grey: evaluated, a constraint violated
_FAILED = "black"
_FRONT = "tab:blue"
_KNEE = "tab:red"
_BASELINE = "black"


def _shown(rows: list[CaseRow], column: str) -> np.ndarray:
    """The rows' values of ``column`` in its display unit (a stress in MPa), NaN where a
    row has none."""
    return np.array([number_of(r, column) for r in rows], dtype=float) * display_unit(column)[1]


def _xy(rows: list[CaseRow], a: str, b: str) -> np.ndarray:
    """The rows' (a, b) values with both finite, in display units (a stress in MPa)."""
    pts = np.column_stack([_shown(rows, a), _shown(rows, b)])
    return pts[np.isfinite(pts).all(axis=1)]


def _direction_label(res: StudyResults, metric: str, direction: str) -> str:
    return f"{res.label(metric)}  ({'higher' if direction == 'maximize' else 'lower'} is better)"


def _clip_to_front(ax, res: StudyResults, a: str, b: str) -> None:
    """Axes on the front's window (axes_window.py), saying how many points it leaves out."""
    window = front_window(res, a, b)
    if window is None:
        return
    ax.set_xlim(*(shown(v, a) for v in window[0]))
    ax.set_ylim(*(shown(v, b) for v in window[1]))
    left_out = outside(res.feasible + res.infeasible, a, b, window)
    if left_out:
        ax.text(
            0.99,
            0.01,
            f"{left_out} points outside the front's window",
            ha="right",
            va="bottom",
            fontsize="x-small",
            color="0.3",
            transform=ax.transAxes,
        )


def _scatter_cases(ax, res: StudyResults, a: str, b: str) -> None:
    """Infeasible cases as crosses, feasible ones as grey dots, the front in blue (joined
    as a staircase when there are two objectives)."""
    pts = _xy(res.infeasible, a, b)
    if len(pts):
        ax.scatter(
            *pts.T, marker="x", s=22, color=_INFEASIBLE, label=f"infeasible ({len(pts)})", zorder=1
        )
    pts = _xy(res.feasible, a, b)
    if len(pts):
        ax.scatter(
            *pts.T, s=18, color=_FEASIBLE, alpha=0.7, label=f"feasible ({len(pts)})", zorder=2
        )
    pts = _xy(res.front, a, b)
    if len(pts):
        if len(res.objectives) == 2:  # a 2-objective front is a staircase: draw it
            order = np.argsort(pts[:, 0])
            ax.plot(*pts[order].T, color=_FRONT, lw=0.8, alpha=0.5, zorder=3)
        ax.scatter(
            *pts.T,
            s=40,
            color=_FRONT,
            edgecolor="white",
            linewidth=0.6,
            label=f"Pareto front ({len(res.front)})",
            zorder=4,
        )


def _mark_knee_and_baseline(ax, res: StudyResults, a: str, b: str) -> None:
    """The knee as a red star, the baseline as an open diamond."""
    knee = res.knee_row
    if knee is not None:
        ax.scatter(
            [shown(number_of(knee, a), a)],
            [shown(number_of(knee, b), b)],
            marker="*",
            s=260,
            color=_KNEE,
            edgecolor="black",
            linewidth=0.6,
            label=f"knee ({knee.case_id})",
            zorder=6,
        )
    base = _xy([res.baseline] if res.baseline else [], a, b)
    if len(base):
        note = "" if res.baseline.feasible else ", infeasible"
        ax.scatter(
            *base.T,
            marker="D",
            s=60,
            facecolor="none",
            edgecolor=_BASELINE,
            linewidth=1.5,
            label=f"baseline, {res.baseline_label}{note}",
            zorder=5,
        )


def plot_objective_pair(
    res: StudyResults, i: int, j: int, path: Path, *, drawn: dict | None = None
) -> Path:
    """Objectives i (x) and j (y): every evaluated case, the front, its knee, the baseline.
    ``drawn``: the figure of another pair to draw on again (figures.reused)."""
    (a, da), (b, db) = res.objectives[i], res.objectives[j]
    fig = reused(drawn, "pair", lambda: Figure(figsize=(7.5, 5.5)))
    (ax,) = fig.axes or [fig.subplots()]
    _scatter_cases(ax, res, a, b)
    _mark_knee_and_baseline(ax, res, a, b)
    if not ax.collections:
        ax.text(0.5, 0.5, "no evaluated case", ha="center", va="center", transform=ax.transAxes)
    _clip_to_front(ax, res, a, b)
    ax.set_xlabel(_direction_label(res, a, da))
    ax.set_ylabel(_direction_label(res, b, db))
    ax.set_title(f"{res.label(b, unit=False)} vs {res.label(a, unit=False)}", fontsize="medium")
    ax.grid(alpha=0.3)
    if ax.collections:
        ax.legend(loc="best", fontsize="small", framealpha=0.85)
    return save_figure(fig, path, tight_layout=True, palette=True)


def _columns(res: StudyResults) -> list[str]:
    return [*res.variables, *(m for m, _ in res.objectives)]


def _polylines(ax, x: np.ndarray, zs: np.ndarray, *, label: str, **style) -> list[Line2D]:
    """One line per row of ``zs`` over ``x``, drawn one after another as lines of their
    own would be (each line's alpha over the ones before, a Line2D's projecting ends and
    round corners), as one collection: a Line2D per case costs more to make and draw than
    its pixels.  Returns the legend's handle: a line of that style (a collection's handle
    would have butt ends); none without rows."""
    if not len(zs):
        return []
    segments = np.stack([np.broadcast_to(x, zs.shape), zs], axis=2)
    lines = LineCollection(segments, capstyle="projecting", joinstyle="round", **style)
    ax.add_collection(lines, autolim=False)
    return [Line2D([], [], label=label, **style)]


def plot_parallel_coordinates(res: StudyResults, path: Path) -> Path:
    """Variables then objectives, each scaled to [0, 1] over the feasible cases."""
    cols = _columns(res)
    title = "Parallel coordinates (feasible cases; Pareto front highlighted)"
    if not res.feasible:
        return placeholder_figure(path, title, "no feasible case to draw")
    data = np.array([[number_of(r, c) for c in cols] for r in res.feasible], dtype=float)
    lo, hi = np.nanmin(data, axis=0), np.nanmax(data, axis=0)
    lo = np.where(np.isfinite(lo), lo, 0.0)
    hi = np.where(np.isfinite(hi), hi, 1.0)
    span = np.where(hi - lo > 0, hi - lo, 1.0)

    def scaled(rows):
        # Shaped (rows, columns) before scaling: no rows (every feasible case on the
        # front) is an empty (0, columns) array, not one numpy cannot broadcast.
        # A column constant over the feasible cases (one case, a flat objective) is drawn
        # at mid-height, not pinned to its lower edge.
        z = np.array([[number_of(r, c) for c in cols] for r in rows], float)
        return np.where(hi > lo, (z.reshape(len(rows), len(cols)) - lo) / span, 0.5)

    x = np.arange(len(cols))
    fig = Figure(figsize=(max(7.0, 1.25 * len(cols) + 2.0), 5.5))
    ax = fig.subplots()
    front_ids = {r.case_id for r in res.front}
    others = [r for r in res.feasible if r.case_id not in front_ids]
    handles = _polylines(
        ax, x, scaled(others), color=_FEASIBLE, lw=0.7, alpha=0.45, label="feasible"
    )
    handles += _polylines(
        ax, x, scaled(res.front), color=_FRONT, lw=1.3, alpha=0.85, label="Pareto front"
    )
    if res.knee_row is not None:
        handles += ax.plot(x, scaled([res.knee_row])[0], color=_KNEE, lw=2.6, label="knee")
    for k in x:
        ax.axvline(k, color="0.2", lw=0.8)
        ax.text(k, -0.04, fmt(lo[k]), ha="center", va="top", fontsize="x-small")
        ax.text(k, 1.04, fmt(hi[k]), ha="center", va="bottom", fontsize="x-small")
    n_var = len(res.variables)
    if 0 < n_var < len(cols):
        ax.axvspan(n_var - 0.5, len(cols) - 0.5, color="tab:blue", alpha=0.05)
    labels = [res.label(v) for v in res.variables]
    for m, d in res.objectives:
        labels.append(f"{res.label(m)} {'↑' if d == 'maximize' else '↓'}")
    ax.set_xticks(x, labels, rotation=25, ha="right", fontsize="small")
    ax.set_yticks([])
    ax.set_ylim(-0.12, 1.12)
    ax.set_xlim(-0.3, len(cols) - 0.7)
    ax.set_title(title + "; arrows: better direction", fontsize="medium")
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.0, 1.0), fontsize="small")
    return save_figure(fig, path, tight_layout=True, palette=True)


def _padded_range(values: np.ndarray) -> tuple[float, float] | None:
    """The finite ``values``' range with 5% of it on each side (a constant: 0.5 on each
    side), the range a scatter matrix' row and column show; None without a finite value."""
    values = values[np.isfinite(values)]
    if not len(values):
        return None
    lo, hi = values.min(), values.max()
    pad = 0.05 * (hi - lo) if hi > lo else 0.5
    return lo - pad, hi + pad


def _diagonal_panel(
    ax, res: StudyResults, column: str, values: np.ndarray, span: tuple[float, float] | None
) -> None:
    """A diagonal panel of the scatter matrix: histograms of ``column`` over the feasible
    cases and the front, drawn within the panel's own axes, which keep the column's scale
    (``span``: its row's and column's range, ``_padded_range`` of the evaluated cases'
    ``values``)."""
    if span is None:
        return
    bins = np.linspace(*span, min(15, max(4, int(np.isfinite(values).sum()) // 2)) + 1)
    counts = []
    for rows, colour in ((res.feasible, "0.75"), (res.front, _FRONT)):
        v = _shown(rows, column)
        v = v[np.isfinite(v)]
        if len(v):
            counts.append((np.histogram(v, bins)[0], colour))
    tallest = max((c.max() for c, _ in counts), default=0)
    if not tallest:
        return
    # Scaled as a histogram's own axes would show it (its tallest bar under the axes'
    # 5% margin), without the cost of a twin axes in every diagonal panel.
    scale = (bins[-1] - bins[0]) / (1.05 * tallest)
    for c, colour in counts:
        _bars(ax, bins, bins[0] + c * scale, color=colour)


def _bars(ax, edges: np.ndarray, tops: np.ndarray, *, color) -> None:
    """Bars between ``edges`` from the first edge up to ``tops``, as ``ax.bar`` draws
    them (alpha 0.8, no edge), as one collection: a Rectangle per bar costs more to make
    than its pixels."""
    x0, x1 = edges[:-1], edges[1:]
    base = np.full_like(x0, edges[0])
    corners = ((x0, base), (x0, tops), (x1, tops), (x1, base))
    verts = np.stack([np.column_stack(c) for c in corners], axis=1)
    bars = PolyCollection(verts, facecolors=color, edgecolors="none", alpha=0.8)
    ax.add_collection(bars, autolim=False)  # the panel's limits are its variable's range


def _markers(ax, x: np.ndarray, y: np.ndarray, *, s: float, color, marker: str = "o") -> None:
    """Markers of one size and colour as a line of markers only: what
    ``ax.scatter(x, y, s=s, color=color, marker=marker, linewidths=0.8)`` shows (an area of
    ``s`` pt², an edge of 0.8 pt in the same colour) at a fraction of a collection's cost;
    each marker is placed on the nearest pixel."""
    ax.plot(x, y, ls="", marker=marker, ms=np.sqrt(s), mew=0.8, color=color)


def _inner_ticks_off(axes: np.ndarray) -> None:
    """Ticks only where their labels are, the bottom row's x and the left column's y: a
    matrix' axes would otherwise make and lay out a dozen ticks each (most of its cost)
    for tick marks alone; ``_inner_tick_marks`` draws those once the layout is done."""
    n = len(axes)
    for (i, j), ax in np.ndenumerate(axes):
        if i < n - 1:
            ax.xaxis.set_major_locator(NullLocator())
        if j > 0:
            ax.yaxis.set_major_locator(NullLocator())


def _inner_tick_marks(axes: np.ndarray) -> None:
    """Each panel without ticks gets its column's (x) and row's (y) tick marks, where the
    bottom row's and left column's ticks are once laid out: their lines' style, one line
    of tick markers per axis, on the same range and size so at the same places."""
    n = len(axes)
    for (i, j), ax in np.ndenumerate(axes):
        for axis, source, keeps in (("x", axes[n - 1, j], i == n - 1), ("y", axes[i, 0], j == 0)):
            if keeps:
                continue
            ticks = source.xaxis if axis == "x" else source.yaxis
            lo, hi = sorted(ticks.get_view_interval())
            close = 1e-10 * (hi - lo)  # the tolerance matplotlib keeps a tick at an end by
            locs = [t for t in ticks.get_majorticklocs() if lo - close <= t <= hi + close]
            if not locs:
                continue
            edge = np.zeros(len(locs))
            xy = (locs, edge) if axis == "x" else (edge, locs)
            line = Line2D(*xy)
            line.update_from(ticks.get_major_ticks(1)[0].tick1line)
            line.set(
                transform=ax.get_xaxis_transform() if axis == "x" else ax.get_yaxis_transform(),
                clip_on=False,
                zorder=ticks.get_zorder(),
            )
            ax.add_artist(line)


#: Characters a line of the scatter matrix's slanted row labels holds.
YLABEL_CHARS = 30


def plot_scatter_matrix(res: StudyResults, path: Path) -> Path:
    """Every pair of variables and objectives; diagonal: histograms of the feasible cases.
    A row and a column show their variable's range; tick labels on the outer panels."""
    cols = _columns(res)
    title = "Scatter matrix (light blue feasible, blue Pareto front, red knee, grey × infeasible)"
    evaluated = res.feasible + res.infeasible
    if not evaluated:
        return placeholder_figure(path, title, "no evaluated case to draw")
    n = len(cols)
    size = min(16.0, max(6.0, 1.9 * n))
    fig = Figure(figsize=(size, size))
    axes = np.atleast_2d(fig.subplots(n, n, squeeze=False))
    _inner_ticks_off(axes)
    front_ids = {r.case_id for r in res.front}
    groups = [
        (res.infeasible, dict(marker="x", s=10, color=_INFEASIBLE)),
        ([r for r in res.feasible if r.case_id not in front_ids], dict(s=8, color=_FEASIBLE)),
        (res.front, dict(s=14, color=_FRONT)),
        ([res.knee_row] if res.knee_row else [], dict(marker="*", s=90, color=_KNEE)),
    ]
    # Each group's columns once, not once per panel.
    shown_groups = [({c: _shown(rows, c) for c in cols}, style) for rows, style in groups]
    evaluated_values = {c: _shown(evaluated, c) for c in cols}
    spans = {c: _padded_range(v) for c, v in evaluated_values.items()}
    for i, yc in enumerate(cols):
        for j, xc in enumerate(cols):
            ax = axes[i, j]
            if i == j:
                _diagonal_panel(ax, res, xc, evaluated_values[xc], spans[xc])
            else:
                for values, style in shown_groups:
                    x, y = values[xc], values[yc]
                    ok = np.isfinite(x) & np.isfinite(y)
                    if ok.any():
                        _markers(ax, x[ok], y[ok], **style)
            if spans[xc] is not None:
                ax.set_xlim(*spans[xc])
            if spans[yc] is not None:
                ax.set_ylim(*spans[yc])
            ax.tick_params(labelsize=6, labelbottom=i == n - 1, labelleft=j == 0)
            if i == n - 1:
                ax.set_xlabel(res.label(xc), fontsize=7, rotation=20, ha="right")
            if j == 0:
                # Wrapped: a long label slanted at 70 degrees runs past its panel's height,
                # and the bottom row's then below the figure, where the layout leaves no room.
                # Its lines stand on the anchor (matplotlib turns a y label about its
                # anchor), so that, turned, they all stay left of the tick labels.
                label = textwrap.fill(res.label(yc), YLABEL_CHARS)
                ax.set_ylabel(label, fontsize=7, rotation=70, ha="right", va="bottom")
    fig.suptitle(title, fontsize="medium")
    lay_out(fig)
    _inner_tick_marks(axes)
    return save_figure(fig, path, palette=True)


def _map_panel(ax, res: StudyResults, xc: str, yc: str | None) -> None:
    """One panel of the feasibility map: variables xc (x) and yc (y; None: the cases in
    order along y, for a one-variable study)."""
    groups = [
        (res.failed, dict(marker="x", s=16, color=_FAILED, label=f"failed ({len(res.failed)})")),
        (
            res.infeasible,
            dict(marker="x", s=16, color=_INFEASIBLE, label=f"infeasible ({len(res.infeasible)})"),
        ),
        (res.feasible, dict(s=14, color=_FEASIBLE, label=f"feasible ({len(res.feasible)})")),
        (
            [res.knee_row] if res.knee_row else [],
            dict(marker="*", s=120, color=_KNEE, edgecolor="black", label="knee"),
        ),
    ]
    for rows, style in groups:
        x = np.array([number_of(r, xc) for r in rows], float)
        y = (
            np.arange(len(rows), dtype=float)
            if yc is None
            else np.array([number_of(r, yc) for r in rows], float)
        )
        ok = np.isfinite(x) & np.isfinite(y)
        if ok.any():
            ax.scatter(x[ok], y[ok], linewidths=0.8, **style)
    ax.set_xlabel(res.label(xc), fontsize=8)
    ax.set_ylabel("case" if yc is None else res.label(yc), fontsize=8)
    ax.tick_params(labelsize=7)
    ax.grid(alpha=0.3)


def plot_feasibility_map(res: StudyResults, path: Path) -> Path:
    """Where in the variables the feasible, infeasible and failed designs lie: one panel
    per pair of variables (a failed case has its variables though no result)."""
    title = "Feasibility map over the study's variables"
    if not res.cases or not res.variables:
        return placeholder_figure(path, title, "no case to draw")
    pairs = [(x, y) for i, x in enumerate(res.variables) for y in res.variables[i + 1 :]]
    pairs = pairs or [(res.variables[0], None)]
    cols = min(3, len(pairs))
    rows = -(-len(pairs) // cols)
    fig = Figure(figsize=(4.2 * cols + 0.6, 3.6 * rows + 0.6))
    axes = np.atleast_1d(fig.subplots(rows, cols, squeeze=False)).ravel()
    for ax, (xc, yc) in zip(axes, pairs):
        _map_panel(ax, res, xc, yc)
    for ax in axes[len(pairs) :]:
        ax.axis("off")
    axes[0].legend(loc="best", fontsize="x-small", framealpha=0.85)
    fig.suptitle(title + " (black × failed, grey × infeasible, blue feasible)", fontsize=10)
    return save_figure(fig, path, tight_layout=True, palette=True)


def plot_hypervolume(history: list[dict], path: Path) -> Path:
    """Hypervolume of the optimiser's front after each generation; the sweep's as a line."""
    title = "Hypervolume of the feasible front (normalised objectives, reference 1.1)"
    sweep = [h for h in history if h["stage"] == "sweep"]
    gens = [h for h in history if h["stage"] == "optimise"]
    if not sweep and not gens:
        return placeholder_figure(path, title, "no feasible case: no hypervolume")
    fig = Figure(figsize=(7.5, 4.0))
    ax = fig.subplots()
    if gens:
        g = [int(h["generation"]) for h in gens]
        hv = [float(h["hypervolume"]) for h in gens]
        ax.plot(g, hv, "o-", color=_FRONT, label="optimiser (cumulative)")
        for gi, hi, h in zip(g, hv, gens):
            ax.annotate(
                f"{h['evaluations']}",
                (gi, hi),
                textcoords="offset points",
                xytext=(0, 6),
                ha="center",
                fontsize="x-small",
                color="0.35",
            )
        ax.set_xticks(g)
    if sweep:
        s = sweep[-1]
        ax.axhline(
            float(s["hypervolume"]),
            color="0.3",
            ls="--",
            label=f"sweep ({s['evaluations']} cases)",
        )
    ax.set_xlabel("generation (labels: optimiser cases so far)")
    ax.set_ylabel("hypervolume")
    ax.set_title(title, fontsize="medium")
    ax.grid(alpha=0.3)
    ax.legend(loc="best", fontsize="small")
    if not gens:
        ax.set_xticks([])
    return save_figure(fig, path, tight_layout=True, palette=True)


def pair_plot_name(a: str, b: str) -> str:
    return f"pareto_{a}__{b}.png"


def write_plots_of(res: StudyResults, out: Path, history: list[dict]) -> list[tuple[str, Path]]:
    """Every PNG of the report into ``out``; returns [(title, path)] in report order."""
    plots, drawn = [], {}  # the pairs drawn on one figure
    m = len(res.objectives)
    for i in range(m):
        for j in range(i + 1, m):
            a, b = res.objectives[i][0], res.objectives[j][0]
            path = plot_objective_pair(res, i, j, out / pair_plot_name(a, b), drawn=drawn)
            plots.append((f"{b} vs {a}", path))
    plots.append(
        ("Parallel coordinates", plot_parallel_coordinates(res, out / "parallel_coordinates.png"))
    )
    plots.append(("Scatter matrix", plot_scatter_matrix(res, out / "scatter_matrix.png")))
    plots.append(("Feasibility map", plot_feasibility_map(res, out / "feasibility_map.png")))
    plots.append(("Hypervolume", plot_hypervolume(history, out / "hypervolume.png")))
    return plots
