"""NSGA-II over the design space (pymoo's ask and tell), each case recorded as it finishes."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from design.study import Study
from optimisation.results.recorder import CaseRecorder
from optimisation.results.rows import CaseRow
from optimisation.search.cases import Case, latin_hypercube, margin_column, objective_matrix
from optimisation.search.executors import Executor, Progress, record_cases


def free_variables(study: Study) -> np.ndarray:
    """Which variables the search moves: those with a range.  A variable of one value (a
    level variable with a single choice) is held at it, a constant of every case, since
    pymoo's operators and scipy's samplers refuse a zero-width bound."""
    return study.space.lower < study.space.upper


def full_vectors(study: Study, x: np.ndarray) -> np.ndarray:
    """The search's vectors over the free variables as vectors of every variable (the
    fixed ones at their one value)."""
    x = np.asarray(x, float).reshape(len(x), -1)
    out = np.tile(study.space.lower, (len(x), 1))
    out[:, free_variables(study)] = x
    return out


def initial_population(study: Study) -> np.ndarray:
    """NSGA-II's first generation over the free variables: the corners of the design box
    (up to half the population; fronts of sizing problems often lie on bounds, which
    random sampling and mutation reach only by chance), and a seeded Latin hypercube for
    the rest."""
    from itertools import product

    spec = study.spec.optimiser
    free = free_variables(study)
    lo, hi = study.space.lower[free], study.space.upper[free]
    corners = np.array(list(product(*zip(lo, hi))))
    if len(corners) > spec.population // 2:
        rng = np.random.default_rng(spec.seed)
        corners = corners[rng.choice(len(corners), spec.population // 2, replace=False)]
    rest = spec.population - len(corners)
    # qmc.scale's arithmetic (a free variable's bounds differ: free_variables)
    lhs = latin_hypercube(len(lo), rest, spec.seed) * (hi - lo) + lo if rest else []
    return np.vstack([corners, lhs]) if rest else corners


def nsga2(study: Study):
    """pymoo's problem (the free variables' bounds, objectives, inequality constraints) and
    NSGA-II, set up with the study's population, generations, seed and SBX/PM distribution
    indices."""
    from pymoo.algorithms.moo.nsga2 import NSGA2
    from pymoo.core.problem import Problem as PymooProblem
    from pymoo.operators.crossover.sbx import SBX
    from pymoo.operators.mutation.pm import PM

    spec = study.spec.optimiser
    free = free_variables(study)
    problem = PymooProblem(
        n_var=int(free.sum()),
        n_obj=len(study.spec.objectives),
        n_ieq_constr=len(study.spec.constraints),
        xl=study.space.lower[free],
        xu=study.space.upper[free],
    )
    algorithm = NSGA2(
        pop_size=spec.population,
        sampling=initial_population(study),
        crossover=SBX(eta=spec.crossover_eta, prob=0.9),
        mutation=PM(eta=spec.mutation_eta),
    )
    algorithm.setup(problem, termination=("n_gen", spec.generations), seed=spec.seed)
    return problem, algorithm


def generation_cases(generation: int, x: np.ndarray) -> list[Case]:
    """One generation's children as cases, ids g<generation>-<index>."""
    return [
        Case(f"g{generation:03d}-{i:03d}", "optimise", generation, tuple(float(v) for v in xi))
        for i, xi in enumerate(x)
    ]


def search_values(study: Study, rows: list[CaseRow]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(F, G, ok) for pymoo: objectives as minimisation, constraints as g <= 0 (minus the
    margins), and which rows are feasible.  A design without a feasible servo adds its
    graded ``drive_limit_violation`` (optimisation/tuning.infeasibility) to the g of every
    constraint it breaks or cannot measure (``_violation``), so the search is steered
    towards feasibility (pymoo ranks infeasible designs by their summed violation); its
    missing objectives are 1e30, which that ranking does not read.  A failed case, or one
    without every objective and no graded violation, gets 1e30 everywhere, so the search
    steers away from it without crashing on inf."""
    f, feasible = objective_matrix(study, rows)
    g = np.zeros((len(rows), len(study.spec.constraints)))
    for j, c in enumerate(study.spec.constraints):
        col = margin_column(c.metric)
        g[:, j] = [_violation(r, col) for r in rows]
    failed = np.array([r.failed for r in rows], dtype=bool)
    graded = np.array(["drive_limit_violation" in r.values for r in rows], dtype=bool)
    failed |= ~np.isfinite(f).all(axis=1) & ~graded
    f[~np.isfinite(f)] = 1e30
    f[failed] = 1e30
    g[failed] = 1e30
    return f, g, feasible & ~failed


def _violation(row: CaseRow, margin: str) -> float:
    """One constraint's g for pymoo: minus its margin; for a design without a feasible
    servo, where the margin is broken or missing, that violation (1 where missing: the 0/1
    constraints' full violation) plus the graded ``drive_limit_violation``, so that such a
    design ranks behind every design that has a servo (whose violations are the margins
    alone) and, among its kind, by how far its drives are from the plan; 1e30 for a
    missing margin otherwise."""
    graded = row.values.get("drive_limit_violation")
    value = row.values.get(margin)
    if graded is not None and (value is None or value < 0):
        return (1.0 if value is None else -value) + graded
    return 1e30 if value is None else -value


def optimise(
    study: Study,
    recorder: CaseRecorder,
    executor: Executor,
    *,
    progress: bool,
    on_generation: Callable[[int, np.ndarray, np.ndarray], None] | None = None,
) -> dict[str, CaseRow]:
    """NSGA-II over the design space (ask, evaluate and record, tell); returns every
    optimiser case's row.  Cases already recorded (a resumed run) are read back, not
    evaluated again, so a resumed search takes the same path."""
    from pymoo.core.evaluator import Evaluator
    from pymoo.problems.static import StaticProblem

    spec = study.spec.optimiser
    problem, algorithm = nsga2(study)
    rows: dict[str, CaseRow] = {}
    gen = 0
    bar = Progress(spec.population * spec.generations, "optimise", progress)
    while algorithm.has_next():
        pop = algorithm.ask()
        cases = generation_cases(gen, full_vectors(study, pop.get("X")))
        record_cases(cases, recorder, executor, bar)
        gen_rows = [recorder.done[c.case_id] for c in cases]
        rows.update({c.case_id: r for c, r in zip(cases, gen_rows)})
        f, g, ok = search_values(study, gen_rows)
        static = StaticProblem(problem, F=f, G=g) if g.shape[1] else StaticProblem(problem, F=f)
        Evaluator().eval(static, pop)
        algorithm.tell(infills=pop)
        if on_generation is not None:
            on_generation(gen, f, ok)
        gen += 1
    bar.close()
    return rows
