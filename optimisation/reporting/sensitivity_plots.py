"""Tornado charts of a study's design sensitivities (sensitivity.csv).

One figure per case of sensitivity.csv (the knee and each objective's best), one panel per
objective: each bar is the derivative times the variable's range (its bounds' width), the
objective's linearised change across that range in the objective's own unit, longest bar
on top; a finite difference (no exact derivative: closed-loop metrics) is hatched with its
error estimate as an error bar.  A derivative that sensitivity.csv does not give (not
differentiable, not supported) is named beside an empty row instead of a bar; a metric with
no derivative at all has no panel, and the report lists it in one line.
"""

from __future__ import annotations

import csv
import html
from collections.abc import Callable
from pathlib import Path

from matplotlib.figure import Figure
from matplotlib.transforms import blended_transform_factory

from optimisation.reporting.figures import reused, save_figure
from optimisation.reporting.units import label_of

FILE_NAME = "sensitivity.csv"  # optimisation/sensitivity.py writes it


def read_sensitivities(out: Path) -> list[dict] | None:
    """The rows of ``out``/sensitivity.csv as text, or None when there is none."""
    path = Path(out) / FILE_NAME
    if not path.is_file():
        return None
    with open(path, newline="", encoding="utf-8") as fh:
        return list(csv.DictReader(fh))


def _spans(study) -> dict[str, float]:
    return {v.path: v.span[1] - v.span[0] for v in study.space.variables}


def _has_derivative(rows: list[dict], metric: str) -> bool:
    return any(r["metric"] == metric and r["derivative"] for r in rows)


def underived(rows: list[dict]) -> dict[str, str]:
    """The metrics of ``rows`` with no derivative for any variable of any case, each with
    its statuses ('not supported: ...'): listed in a line, not drawn."""
    out: dict[str, list[str]] = {}
    for metric in dict.fromkeys(r["metric"] for r in rows if r["metric"]):
        if not _has_derivative(rows, metric):
            statuses = [r["status"] for r in rows if r["metric"] == metric]
            out[metric] = list(dict.fromkeys(statuses))
    return {m: "; ".join(s) for m, s in out.items()}


def drawn_metrics(rows: list[dict]) -> list[str]:
    """The metrics of one case's rows that get a panel: those with a derivative."""
    return [m for m in dict.fromkeys(r["metric"] for r in rows) if _has_derivative(rows, m)]


def tornado_figure(study, rows: list[dict], path: Path, *, drawn: dict | None = None) -> Path:
    """One case's tornado chart (``rows``: its sensitivity.csv rows) as a PNG at ``path``:
    a panel per metric with at least one derivative.  ``drawn``: figures already drawn,
    by their number of panels, to draw on again (figures.emptied) rather than make anew."""
    spans = _spans(study)
    metrics = drawn_metrics(rows)
    fig = _figure(len(metrics), len(spans), drawn)
    for ax, metric in zip(fig.axes, metrics):
        _panel(ax, [r for r in rows if r["metric"] == metric], metric, spans)
    case, role = rows[0]["case_id"], rows[0]["role"]
    fig.suptitle(f"Sensitivities of case {case} ({role})", fontsize=10)
    return save_figure(fig, path, tight_layout=True, palette=True)


def _figure(panels: int, variables: int, drawn: dict | None) -> Figure:
    """A figure of ``panels`` panels, one above the other: one of ``drawn`` emptied, or a
    new one (then kept in ``drawn``)."""

    def new() -> Figure:
        fig = Figure(figsize=(7.5, 1.0 + 1.3 * panels * max(1, variables) / 3 + 0.6))
        for n in range(panels):
            fig.add_subplot(panels, 1, n + 1)
        return fig

    return reused(drawn, panels, new)


def _panel(ax, mine: list[dict], metric: str, spans: dict[str, float]) -> None:
    """One metric's bars (``mine``: its rows), longest on top."""
    bars = [
        (
            r["variable"],
            float(r["derivative"]) * spans.get(r["variable"], 0.0) if r["derivative"] else None,
            r,
        )
        for r in mine
    ]
    bars.sort(key=lambda b: -1.0 if b[1] is None else abs(b[1]))
    labels = [label_of(b[0], path=b[0]) for b in bars]  # "Counterweight mass, kg"
    widths = [0.0 if b[1] is None else b[1] for b in bars]
    colours = ["tab:red" if w > 0 else "tab:blue" for w in widths]
    drawn = ax.barh(range(len(bars)), widths, color=colours)
    _mark_differences(ax, drawn, bars, spans)
    ax.set_yticks(range(len(bars)), labels, fontsize=8)
    ax.axvline(0.0, color="black", lw=0.8)
    for i, (_, width, r) in enumerate(bars):
        if width is None:
            ax.text(0.0, i, "  " + r["status"], va="center", fontsize=7, color="dimgray")
    unit = mine[0]["metric_unit"]
    ax.set_xlabel(
        f"change of {label_of(metric, unit=False).lower()} across the variable's range, "
        f"{unit or 'dimensionless'}",
        fontsize=8,
    )
    ax.tick_params(axis="x", labelsize=8)


def _mark_differences(ax, drawn, bars, spans: dict[str, float]) -> None:
    """Hatch the finite-difference bars and draw their error estimate (times the range) as
    an error bar, with "finite difference" beside them."""
    longest = max((abs(b[1]) for b in bars if b[1] is not None), default=0.0)
    mid_axes = blended_transform_factory(ax.transAxes, ax.transData)
    for i, (patch, (variable, width, r)) in enumerate(zip(drawn, bars)):
        if width is None or r.get("status") != "finite_difference":
            continue
        patch.set_hatch("///")
        patch.set_alpha(0.6)
        error = float(r.get("derivative_error_estimate") or 0.0) * spans.get(variable, 0.0)
        ax.errorbar(width, i, xerr=error, color="black", capsize=3, lw=0.8)
        box = {"facecolor": "white", "alpha": 0.8, "lw": 0}
        label = f"finite difference ± {error:.2g}"
        if abs(width) >= 0.3 * longest:  # on its bar; a short bar's in the panel's middle
            ax.text(width / 2, i, label, ha="center", va="center", fontsize=7, bbox=box)
        else:
            ax.text(0.5, i, label, ha="center", va="center", fontsize=7, transform=mid_axes)


def write_tornado_plots(study, out: Path) -> list[tuple[str, Path]]:
    """A tornado chart per case of sensitivity.csv: (title, path) each; none without it."""
    rows = read_sensitivities(out)
    if not rows:
        return []
    figures, drawn = [], {}  # the cases' charts drawn on the same figures
    for case in dict.fromkeys(r["case_id"] for r in rows):
        mine = [r for r in rows if r["case_id"] == case and r["metric"]]
        if not any(r["derivative"] for r in mine):  # nothing to draw: listed in a line
            continue
        path = tornado_figure(study, mine, Path(out) / f"sensitivity_{case}.png", drawn=drawn)
        figures.append((f"Sensitivities of case {case} ({mine[0]['role']})", path))
    return figures


def _failures(rows: list[dict]) -> list[str]:
    return [
        f"<li>case {html.escape(r['case_id'])}: {html.escape(r['status'])}</li>"
        for r in rows
        if not r["metric"]
    ]


def sensitivity_section(study, out: Path, figure: Callable[[str, Path], str]) -> list[str]:
    """The report's section: the tornado charts (``figure`` renders one), or nothing when the
    folder has no sensitivity.csv."""
    rows = read_sensitivities(out)
    if rows is None:
        return []
    s = [
        "<h2>Design sensitivities</h2>",
        '<p class="note">Derivatives of each objective with respect to each study '
        "variable: exact ones by automatic differentiation (the settled pose by the implicit "
        "function theorem, peaks by the envelope theorem), the closed-loop metrics' by "
        "finite differences at the case's gains (hatched, with Richardson's error "
        "estimate); each bar the derivative times the "
        "variable's range; the numbers, in their units, are in sensitivity.csv "
        "(<code>armopt sensitivity</code>).</p>",
    ]
    failures = _failures(rows)
    if failures:
        s.append("<ul>" + "".join(failures) + "</ul>")
    missing = underived(rows)
    if missing:
        items = "; ".join(
            f"{html.escape(label_of(m, unit=False))} (<code>{html.escape(m)}</code>: "
            f"{html.escape(why)})"
            for m, why in missing.items()
        )
        s.append(
            f'<p class="note" id="sensitivity-underived">Without a derivative, so not '
            f"drawn: {items}.</p>"
        )
    return s + [figure(title, path) for title, path in write_tornado_plots(study, out)]
