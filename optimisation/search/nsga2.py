"""NSGA-II over the design space (pymoo's ask and tell), each case recorded as it finishes."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from design.study import Study
from optimisation.results.recorder import CaseRecorder
from optimisation.results.rows import CaseRow
from optimisation.search.cases import Case, margin_column, objective_matrix
from optimisation.search.executors import Executor, Progress


def initial_population(study: Study) -> np.ndarray:
    """NSGA-II's first generation: the corners of the design box (up to half the
    population; fronts of sizing problems often lie on bounds, which random sampling
    and mutation reach only by chance), and a seeded Latin hypercube for the rest."""
    from itertools import product

    from scipy.stats import qmc

    spec = study.spec.optimiser
    lo, hi = study.space.lower, study.space.upper
    corners = np.array(list(product(*zip(lo, hi))))
    if len(corners) > spec.population // 2:
        rng = np.random.default_rng(spec.seed)
        corners = corners[rng.choice(len(corners), spec.population // 2, replace=False)]
    rest = spec.population - len(corners)
    lhs = (
        qmc.scale(qmc.LatinHypercube(len(lo), seed=spec.seed).random(rest), lo, hi) if rest else []
    )
    return np.vstack([corners, lhs]) if rest else corners


def optimise(
    study: Study,
    recorder: CaseRecorder,
    executor: Executor,
    *,
    progress: bool,
    on_generation: Callable[[int, np.ndarray, np.ndarray], None] | None = None,
) -> dict[str, CaseRow]:
    """NSGA-II over the design space; returns every optimiser case's row."""
    from pymoo.algorithms.moo.nsga2 import NSGA2
    from pymoo.core.evaluator import Evaluator
    from pymoo.core.problem import Problem as PymooProblem
    from pymoo.problems.static import StaticProblem

    spec = study.spec.optimiser
    n_obj = len(study.spec.objectives)
    n_con = len(study.spec.constraints)
    problem = PymooProblem(
        n_var=len(study.space.variables),
        n_obj=n_obj,
        n_ieq_constr=n_con,
        xl=study.space.lower,
        xu=study.space.upper,
    )
    from pymoo.operators.crossover.sbx import SBX
    from pymoo.operators.mutation.pm import PM

    algorithm = NSGA2(
        pop_size=spec.population,
        sampling=initial_population(study),
        crossover=SBX(eta=spec.crossover_eta, prob=0.9),
        mutation=PM(eta=spec.mutation_eta),
    )
    algorithm.setup(problem, termination=("n_gen", spec.generations), seed=spec.seed)
    rows: dict[str, CaseRow] = {}
    gen = 0
    bar = Progress(spec.population * spec.generations, "optimise", progress)
    while algorithm.has_next():
        pop = algorithm.ask()
        x = pop.get("X")
        cases = [
            Case(f"g{gen:03d}-{i:03d}", "optimise", gen, tuple(float(v) for v in xi))
            for i, xi in enumerate(x)
        ]
        todo = [c for c in cases if c.case_id not in recorder.done_ids]
        bar.update(len(cases) - len(todo))
        for row in executor.map(todo):
            recorder.append(row)
            bar.update()
        gen_rows = [recorder.done[c.case_id] for c in cases]
        rows.update({c.case_id: r for c, r in zip(cases, gen_rows)})
        f, feasible = objective_matrix(study, gen_rows)
        g = np.zeros((len(cases), n_con))
        for j, c in enumerate(study.spec.constraints):
            col = margin_column(c.metric)
            g[:, j] = [-r.values[col] if col in r.values else 1e30 for r in gen_rows]
        failed = ~np.isfinite(f).all(axis=1) | np.array([r.failed for r in gen_rows])
        f[failed] = 1e30
        g[failed] = 1e30
        Evaluator().eval(
            StaticProblem(problem, F=f, G=g) if n_con else StaticProblem(problem, F=f), pop
        )
        algorithm.tell(infills=pop)
        if on_generation is not None:
            on_generation(gen, f, feasible & ~failed)
        gen += 1
    bar.close()
    return rows
