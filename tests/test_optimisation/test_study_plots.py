"""The study plots drawn cheaply look as the plain way of drawing them does (synthetic rows
of the smoke study: no simulation)."""

import numpy as np
import pytest
from conftest import SMOKE
from helpers.synthetic import synthetic_case_row
from matplotlib.collections import LineCollection
from matplotlib.lines import TICKDOWN, TICKLEFT
from PIL import Image

from design.study import load_study
from optimisation.reporting import study_plots
from optimisation.reporting.study_results import sort_results
from optimisation.search.fronts import pareto_rows


@pytest.fixture(scope="module")
def results():
    """20 cases on a trade-off (the front), 20 worse than them, and a baseline."""
    study = load_study(SMOKE)
    rng = np.random.default_rng(3)
    rows = [synthetic_case_row(study, "baseline", (0.5, 2.0, 900.0), stage="baseline")]
    for k in range(40):
        t, worse = (k % 20) / 19, k >= 20
        f = (0.2 + 0.5 * t + 0.1 * worse, 3.0 - 2.0 * t + worse, 500.0 + 300 * rng.random())
        rows.append(synthetic_case_row(study, f"s{k:04d}", f, variables=(40 * t, 1 + k % 9)))
    return sort_results(study, rows, pareto_rows(study, rows))


def _saved_figures(monkeypatch) -> list:
    """The figures study_plots saves, kept for a look at their axes."""
    figures = []
    save = study_plots.save_figure

    def keeping(fig, path, **kw):
        figures.append(fig)
        return save(fig, path, **kw)

    monkeypatch.setattr(study_plots, "save_figure", keeping)
    return figures


def _made_figures(monkeypatch, module) -> list:
    """The figures ``module`` makes, kept as it makes them."""
    made = []
    figure = module.Figure

    def counting(*args, **kwargs):
        made.append(figure(*args, **kwargs))
        return made[-1]

    monkeypatch.setattr(module, "Figure", counting)
    return made


def _per_case_lines(ax, x, zs, *, label, **style):
    """The plain way: a Line2D per case, the first one labelled."""
    return [ax.plot(x, z, label=label if k == 0 else None, **style)[0] for k, z in enumerate(zs)][
        :1
    ]


def test_parallel_coordinates_draw_a_collection_that_looks_like_a_line_per_case(
    results, tmp_path, monkeypatch
):
    """The feasible cases' and the front's lines are one collection each, and the PNG is
    the one a Line2D per case draws, pixel for pixel (ends, corners, alpha, legend)."""
    figures = _saved_figures(monkeypatch)
    path = study_plots.plot_parallel_coordinates(results, tmp_path / "fast.png")
    (ax,) = figures[0].axes
    collections = [c for c in ax.collections if isinstance(c, LineCollection)]
    assert [len(c.get_segments()) for c in collections] == [
        len(results.feasible) - len(results.front),
        len(results.front),
    ]
    assert len(ax.lines) == 1 + ax.get_xticks().size  # the knee and the axes' verticals
    monkeypatch.setattr(study_plots, "_polylines", _per_case_lines)
    plain = study_plots.plot_parallel_coordinates(results, tmp_path / "plain.png")
    assert len(figures[1].axes[0].lines) == len(results.feasible) + 1 + ax.get_xticks().size
    with Image.open(path) as a, Image.open(plain) as b:
        assert np.array_equal(np.asarray(a.convert("RGB")), np.asarray(b.convert("RGB")))


def test_scatter_matrix_rows_and_columns_share_a_range_and_tick_marks(
    results, tmp_path, monkeypatch
):
    """Every panel of a column shows the column's range and tick marks at the bottom
    panel's ticks (each row likewise with the left panel's), though only the outer panels
    make ticks: an infeasible case without a power (outside the others' coupling range)
    does not give the panels it is missing from a range of their own."""
    from dataclasses import replace

    odd = results.feasible[0]
    values = {**odd.values, "coupling_index_max": 2.0}
    values.pop("reference_peak_total_power_W")
    odd = replace(odd, case_id="s0099", feasible=False, values=values)
    res = replace(results, infeasible=[odd], cases=[*results.cases, odd])
    figures = _saved_figures(monkeypatch)
    study_plots.plot_scatter_matrix(res, tmp_path / "scatter_matrix.png")
    n = len(res.variables) + len(res.objectives)
    axes = np.array(figures[0].axes).reshape(n, n)
    for k in range(n):
        assert {axes[i, k].get_xlim() for i in range(n)} == {axes[k, k].get_xlim()}
        assert {axes[k, j].get_ylim() for j in range(n)} == {axes[k, k].get_ylim()}
    for (i, j), ax in np.ndenumerate(axes):
        for axis, outer, kept in (("x", axes[-1, j], i == n - 1), ("y", axes[i, 0], j == 0)):
            own = getattr(ax, f"get_{axis}axis")().get_majorticklocs()
            lo, hi = sorted(getattr(outer, f"get_{axis}lim")())
            ticks = [t for t in getattr(outer, f"get_{axis}ticks")() if lo <= t <= hi]
            if kept:
                assert len(own) >= len(ticks) > 1
                continue
            assert len(own) == 0
            mark = TICKDOWN if axis == "x" else TICKLEFT
            (marks,) = [line for line in ax.lines if line.get_marker() == mark]
            drawn = marks.get_xdata() if axis == "x" else marks.get_ydata()
            assert np.allclose(drawn, ticks, rtol=0, atol=1e-12 * (hi - lo))


def test_scatter_matrix_labels_stay_inside_the_figure(results, tmp_path, monkeypatch):
    """Every axis label of the scatter matrix is drawn inside the figure: the smoke study's
    longest label ("Peak power of all drives along the reference, W"), slanted on the
    bottom row, ran below the figure's foot."""
    from optimisation.reporting.figures import _agg_canvas

    long = "Peak power of all drives along the reference, W"
    assert long in {results.label(m) for m, _ in results.objectives}
    figures = _saved_figures(monkeypatch)
    study_plots.plot_scatter_matrix(results, tmp_path / "scatter_matrix.png")
    (fig,) = figures
    renderer = _agg_canvas(fig).get_renderer()
    width, height = renderer.width, renderer.height
    labels = [t for ax in fig.axes for t in (ax.xaxis.label, ax.yaxis.label) if t.get_text()]
    assert long in {t.get_text().replace("\n", " ") for t in labels}
    for text in labels:
        x0, y0, x1, y1 = text.get_window_extent(renderer).extents
        assert min(x0, y0) >= 0 and x1 <= width and y1 <= height, (text.get_text(), x0, y0)


def _sensitivity_rows(case: str, role: str, scale: float) -> list[dict]:
    """sensitivity.csv rows of one case of the smoke study: an exact metric, a finite
    difference one (with its error estimate) and one variable without a derivative."""
    rows = []
    for metric, unit, status in (
        ("coupling_index_max", "", "exact"),
        ("settled_error_static_mm", "mm", "finite_difference"),
    ):
        for k, variable in enumerate(("counterweight.mass_kg", "link3.mass_kg")):
            missing = metric == "coupling_index_max" and k == 1
            rows.append(
                dict(
                    case_id=case,
                    role=role,
                    metric=metric,
                    metric_unit=unit,
                    variable=variable,
                    derivative="" if missing else str(scale * (k - 0.4) * (1 + len(unit))),
                    status="not supported: a test" if missing else status,
                    derivative_error_estimate="1e-3" if status == "finite_difference" else "",
                )
            )
    return rows


def test_tornado_charts_drawn_on_one_figure_are_the_charts_drawn_alone(tmp_path, monkeypatch):
    """The cases' tornado charts are drawn on one figure, emptied between them, and each
    PNG is, byte for byte, the one a figure of its own gives."""
    import csv

    from optimisation.reporting import sensitivity_plots

    study = load_study(SMOKE)
    cases = [_sensitivity_rows("s0001", "knee", 1.0), _sensitivity_rows("s0002", "best", -3.0)]
    with open(tmp_path / sensitivity_plots.FILE_NAME, "w", newline="", encoding="utf-8") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(cases[0][0]))
        writer.writeheader()
        writer.writerows([r for rows in cases for r in rows])
    made = _made_figures(monkeypatch, sensitivity_plots)
    charts = sensitivity_plots.write_tornado_plots(study, tmp_path)
    assert len(charts) == 2 and len(made) == 1
    for rows, (_, path) in zip(cases, charts):
        alone = sensitivity_plots.tornado_figure(study, rows, tmp_path / "alone.png")
        assert alone.read_bytes() == path.read_bytes(), path.name
    assert len(made) == 3


def test_objective_pairs_drawn_on_one_figure_are_the_pairs_drawn_alone(
    results, tmp_path, monkeypatch
):
    """The three objective pairs are drawn on one figure, emptied between them (its
    legend, limits and layout undone too), and each PNG is, byte for byte, the one a
    figure of its own gives."""
    made = _made_figures(monkeypatch, study_plots)
    plots = study_plots.write_plots_of(results, tmp_path, [])
    pairs = [path for _, path in plots if path.name.startswith("pareto_")]
    assert len(pairs) == 3
    assert [list(f.get_size_inches()) for f in made].count([7.5, 5.5]) == 1  # the pairs'
    for k, (i, j) in enumerate([(0, 1), (0, 2), (1, 2)]):
        alone = study_plots.plot_objective_pair(results, i, j, tmp_path / "alone.png")
        assert alone.read_bytes() == pairs[k].read_bytes(), pairs[k].name


def _bar_per_bin(ax, edges, tops, *, color):
    """The plain way: ``ax.bar``, a Rectangle per bin."""
    ax.bar(
        edges[:-1], tops - edges[0], np.diff(edges), edges[0], align="edge", color=color, alpha=0.8
    )


def test_scatter_matrix_histograms_are_a_collection_that_looks_like_bars(
    results, tmp_path, monkeypatch
):
    """The diagonal's histograms are one collection per group, not a Rectangle per bin,
    and the PNG is the one ``ax.bar`` draws, pixel for pixel."""
    figures = _saved_figures(monkeypatch)
    path = study_plots.plot_scatter_matrix(results, tmp_path / "fast.png")
    n = len(results.variables) + len(results.objectives)
    diagonal = [figures[0].axes[k * (n + 1)] for k in range(n)]
    assert not any(ax.patches for ax in diagonal)
    assert all(len(ax.collections) == 2 for ax in diagonal)  # the feasible cases, the front
    monkeypatch.setattr(study_plots, "_bars", _bar_per_bin)
    plain = study_plots.plot_scatter_matrix(results, tmp_path / "plain.png")
    assert all(len(figures[1].axes[k * (n + 1)].patches) > 2 for k in range(n))
    with Image.open(path) as a, Image.open(plain) as b:
        assert np.array_equal(np.asarray(a.convert("RGB")), np.asarray(b.convert("RGB")))
