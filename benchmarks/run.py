"""`make bench`: speed figures measured in one run on this machine.

Reports the median of repeated timings (perf_counter) and the ratios between
them, so the comparison is made under the same load.  The closed-loop figures compare
the compiled loop (the batch engine's only loop) with the numpy engine of the commit
``ARMOPT_BENCH_BASE`` names (e.g. 4331755, where the compiled loop's work started),
checked out in a throwaway worktree and timed in the same run; without it that row and
its ratio are absent, and the output says so.
"""

from __future__ import annotations

import platform
import statistics
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from design import load_design, paper_parameters
from design.loader import ROOT
from models import dynamics as dy
from models import paper
from models.plant import apply_design, build_arm_plant


def _median_s(fn: Callable[[], object], *, repeats: int, inner: int) -> float:
    """Median over ``repeats`` of the mean time of ``inner`` calls, in seconds."""
    samples = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(inner):
            fn()
        samples.append((time.perf_counter() - t0) / inner)
    return statistics.median(samples)


def _designs(base, n: int, rng: np.random.Generator):
    from dataclasses import replace

    from design import with_link_mass

    out = []
    for _ in range(n):
        cw = replace(
            base.counterweight,
            mass_kg=float(rng.uniform(0, 30)),
            distance_m=float(rng.uniform(0.1, 0.4)),
        )
        link3 = with_link_mass(base.link3, float(rng.uniform(4, 20)))
        out.append(replace(base, counterweight=cw, link3=link3))
    return out


def bench_design_update() -> list[tuple[str, float]]:
    rng = np.random.default_rng(0)
    base = load_design(ROOT / "studies/designs/trallfa.yaml")
    designs = _designs(base, 50, rng)
    arm = build_arm_plant(design=base)
    context = arm.plant.CreateDefaultContext()
    it = iter(range(10**9))

    def rebuild():
        d = designs[next(it) % len(designs)]
        a = build_arm_plant(design=d)
        a.plant.CreateDefaultContext()

    def update():
        apply_design(arm, context, design=designs[next(it) % len(designs)])

    t_rebuild = _median_s(rebuild, repeats=7, inner=20)
    t_update = _median_s(update, repeats=7, inner=200)
    return [
        ("rebuild plant + context per design", t_rebuild),
        ("apply_design to an existing context", t_update),
    ]


def bench_calls() -> list[tuple[str, float]]:
    rng = np.random.default_rng(1)
    design = load_design(ROOT / "studies/designs/trallfa.yaml")
    arm = build_arm_plant(design=design)
    context = arm.plant.CreateDefaultContext()
    p = paper_parameters(design)
    q, v, vdot = rng.uniform(-1, 1, (3, 3))
    dy.set_state(arm, context, q, v)
    n = 10_000
    qs, vs, vds = rng.uniform(-1, 1, (3, n, 3))

    def set_state():
        dy.set_state(arm, context, q, v)

    rows = [
        ("Drake set_state (q, v)", _median_s(set_state, repeats=7, inner=2000)),
        (
            "Drake set_state + CalcMassMatrix",
            _median_s(lambda: (set_state(), dy.mass_matrix(arm, context)), repeats=7, inner=2000),
        ),
        (
            "Drake set_state + CalcBiasTerm",
            _median_s(lambda: (set_state(), dy.bias(arm, context)), repeats=7, inner=2000),
        ),
        (
            "Drake set_state + gravity",
            _median_s(lambda: (set_state(), dy.static_torque(arm, context)), repeats=7, inner=2000),
        ),
        (
            "Drake set_state + inverse dynamics",
            _median_s(
                lambda: (set_state(), dy.inverse_dynamics(arm, context, vdot)),
                repeats=7,
                inner=2000,
            ),
        ),
        (
            "closed form mass matrix, one state",
            _median_s(lambda: paper.mass_matrix(p, q), repeats=7, inner=2000),
        ),
        (
            "closed form inverse dynamics, one state",
            _median_s(lambda: paper.inverse_dynamics(p, q, v, vdot), repeats=7, inner=2000),
        ),
        (
            f"closed form inverse dynamics, per state of {n}",
            _median_s(lambda: paper.inverse_dynamics(p, qs, vs, vds), repeats=7, inner=5) / n,
        ),
    ]
    return rows


def bench_evaluation() -> tuple[float, dict[str, float]]:
    """One full evaluation of the default design on the default task: three payloads,
    pd_gravity_table, decoupled-waist schedule; returns the total and the stage breakdown."""
    from design.settings import EvaluationSettings
    from design.task import load_task
    from optimisation.evaluation import evaluate
    from optimisation.metrics import compute_metrics

    design = load_design(ROOT / "studies/designs/trallfa.yaml")
    task = load_task(ROOT / "studies/tasks/machining_cell.yaml")
    settings = EvaluationSettings(controller="pd_gravity_table", payloads_kg=(0.0, 5.0, 10.0))
    totals = []
    stages: dict[str, float] = {}
    for _ in range(3):
        t0 = time.perf_counter()
        ev = evaluate(design, task, settings)
        t1 = time.perf_counter()
        compute_metrics(ev)
        t2 = time.perf_counter()
        totals.append(t2 - t0)
        stages = {"plan": ev.stage_seconds["plan_s"]}
        for run in ev.runs:
            for key, value in run.extras["stages_s"].items():
                stages[key.removesuffix("_s")] = stages.get(key.removesuffix("_s"), 0.0) + value
        stages["metrics"] = t2 - t1
    return statistics.median(totals), stages


#: The default study at the perfect-tracking fidelity with a fixed 15 rad/s servo (the
#: proxy it searched before the batch engine), for the perfect-tracking figure.
PERFECT_TRACKING = {
    "evaluation.fidelity": "perfect_tracking",
    "evaluation.controller_settings.tuning": "fixed_bandwidth",
    "evaluation.controller_settings.bandwidth_rad_per_s": 15.0,
    "objectives": [
        {"metric": "coupling_index_max"},
        {"metric": "settled_error_static_mm"},
        {"metric": "reference_peak_total_power_W"},
    ],
    "constraints": [{"metric": "within_drive_limits", "min": 1.0}],
}


#: Issue 19's target for perfect tracking, designs per second per core.
PERFECT_TRACKING_TARGET = 300


def bench_study(n_cases: int = 120) -> dict:
    """Designs per second of the default study's sweep at perfect tracking (its first
    ``n_cases`` grid cases, ``PERFECT_TRACKING``), with 1 and 2 worker processes, recorded
    to a scratch cases.csv as a real run does; and the share of the time spent inside
    dynamics (Drake and closed form).  With 1 worker the cases run in this process, so its
    CPU time gives the rate per core (other processes on the machine lower the wall-clock
    rate, not this one)."""
    import tempfile

    from design.study import load_study
    from optimisation.results.recorder import CaseRecorder
    from optimisation.search.cases import columns, sweep_cases
    from optimisation.search.executors import Executor

    study = load_study(ROOT / "studies/trallfa_counterweight.yaml", overrides=PERFECT_TRACKING)
    cases = sweep_cases(study)[:n_cases]
    out: dict = {"cases": len(cases)}
    for workers in (1, 2):
        with tempfile.TemporaryDirectory() as tmp:
            executor = Executor(study, workers=workers)
            # Warm the pool (process start-up and imports) before the clock starts.
            list(executor.map(cases[:workers]))
            with CaseRecorder(Path(tmp) / "cases.csv", columns(study), resume=False) as rec:
                t0, c0 = time.perf_counter(), time.process_time()
                dyn = busy = 0.0
                failed = 0
                for rows in executor.map_batches(cases):  # recorded as record_cases does
                    rec.append_rows(rows)
                    for row in rows:
                        dyn += row["dynamics_seconds"]
                        busy += row["seconds"]
                        failed += bool(row["failed"])
                wall, cpu = time.perf_counter() - t0, time.process_time() - c0
            executor.close()
        out[workers] = {
            "wall_s": wall,
            "rate": len(cases) / wall,
            "dynamics_s": dyn,
            "case_s": busy,
        }
        if workers == 1:  # the cases ran in this process
            out[workers]["rate_per_core"] = len(cases) / cpu
    out["efficiency"] = out[2]["rate"] / (2 * out[1]["rate"])
    return out


def bench_search() -> list[dict]:
    """The default study end to end with 2 workers (no report): the grid's front and
    NSGA-II's hypervolume per generation on the same normalisation."""
    import tempfile

    from design.study import load_study
    from optimisation.study_run import run_study

    study = load_study(ROOT / "studies/trallfa_counterweight.yaml")
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        summary = run_study(study, workers=2, out_dir=Path(tmp), progress=False, report=False)
        seconds = time.perf_counter() - t0
    print(
        f"\ndefault study (closed loop, batch engine, max_bandwidth) end to end, 2 workers, "
        f"no report: {summary.cases} cases in {seconds:.1f} s"
    )
    print(
        "| stage | generation | evaluations | hypervolume | share of the grid's |\n|---|---|---|---|---|"
    )
    grid = next(
        (h["hypervolume"] for h in summary.hypervolume_history if h["stage"] == "sweep"), None
    )
    for h in summary.hypervolume_history:
        share = f"{h['hypervolume'] / grid:.1%}" if grid else "-"
        print(
            f"| {h['stage']} | {h['generation']} | {h['evaluations']} | {h['hypervolume']:.4f} | {share} |"
        )
    return summary.hypervolume_history


def bench_closed_loop_engines(batch_sizes=(1, 8, 32, 96)) -> dict:
    """Closed loop at the default study's settings (trallfa, machining cell, payloads
    0/5/10 kg, 500 Hz pd_gravity_table): designs per second on the Drake diagram and on the
    batched engine at several batch sizes (designs per simulate_batch call), one process,
    measured in the same run; and the ratio."""
    from design.study import load_study
    from models.batch.engine import Run, simulate_batch
    from models.simulation import simulate
    from models.trajectory import plan

    study = load_study(ROOT / "studies/trallfa_counterweight.yaml")
    ev = study.spec.evaluation
    rng = np.random.default_rng(3)
    designs = _designs(study.space.base, max(batch_sizes), rng)
    plans = [plan(d, study.task, schedule=ev.schedule, profile=ev.profile) for d in designs]
    t0 = time.perf_counter()
    for payload in ev.payloads_kg:
        simulate(
            design=designs[0],
            trajectory=plans[0],
            controller=ev.controller,
            payload_kg=payload,
            controller_settings=ev.controller_settings,
        )
    drake = 1.0 / (time.perf_counter() - t0)
    # Load (or, on a fresh checkout, compile: a few seconds, once per machine) the numba
    # kernel before timing.
    simulate_batch(
        [Run(designs[0], plans[0], 0.0)],
        controller=ev.controller,
        controller_settings=ev.controller_settings,
    )
    rates = {}
    for n in batch_sizes:
        runs = [Run(d, t, p) for d, t in zip(designs[:n], plans[:n]) for p in ev.payloads_kg]
        t0 = time.perf_counter()
        simulate_batch(runs, controller=ev.controller, controller_settings=ev.controller_settings)
        rates[n] = n / (time.perf_counter() - t0)
    print("\nclosed loop, default study settings (3 payloads, 11.05 s cycle, 500 Hz), one process:")
    print("| engine | designs per call | designs/s | vs drake |\n|---|---|---|---|")
    print(f"| drake | 1 | {drake:.2f} | 1.0 |")
    for k, r in rates.items():
        print(f"| batch | {k} | {r:.2f} | {r / drake:.1f} |")
    return {"drake": drake, "batch": rates}


def bench_fused_loop(batch_sizes=(96, 960), other_laws=96) -> dict:
    """The closed loop at the default study's settings (trallfa, machining cell, payloads
    0/5/10 kg, 500 Hz) in models/batch/loop.py's compiled loop: PD designs per second at
    96 and 960 designs a call, each other law at ``other_laws`` designs a call, and with
    ``ARMOPT_BENCH_BASE`` set the numpy engine of that commit with PD in the same run
    (``bench_base_numpy``).  One process; per core: designs per second of this process's
    CPU time (the kernel runs on one thread), beside the wall-clock rate, which other
    processes on the machine lower; each the best of a few calls (three at 96 designs,
    one at 960, two for the base's numpy engine)."""
    from design.settings import settings_for
    from design.study import load_study
    from models.batch.engine import EngineSettings, Run, simulate_batch
    from models.batch.loop import LAWS
    from models.trajectory import plan

    study = load_study(ROOT / "studies/trallfa_counterweight.yaml")
    ev = study.spec.evaluation
    designs = _designs(study.space.base, max(batch_sizes), np.random.default_rng(5))
    plans = [plan(d, study.task, schedule=ev.schedule, profile=ev.profile) for d in designs]

    def rate(n: int, law: str, engine: EngineSettings, repeats: int = 1) -> tuple[float, float]:
        """The best of ``repeats`` calls (other processes on a shared machine only slow a
        call down)."""
        runs = [Run(d, t, p) for d, t in zip(designs[:n], plans[:n]) for p in ev.payloads_kg]
        own = settings_for(law, ev.controller_settings)  # the study's tuning, law's own keys
        best = (0.0, 0.0)
        for _ in range(repeats):
            t0, c0 = time.perf_counter(), time.process_time()
            simulate_batch(runs, controller=law, controller_settings=own, engine=engine)
            cpu, wall = n / (time.process_time() - c0), n / (time.perf_counter() - t0)
            best = (max(best[0], cpu), max(best[1], wall))
        return best

    # As a study's cases run it: every metric reads the summary (its reaction peaks and
    # what it folds at the log's samples), so no log and no reaction series are built
    # (EngineSettings.log, EngineSettings.reaction_series).
    fused = EngineSettings(reaction_series=False, log=False)
    for law in LAWS:  # load (or compile, once per machine) the kernels before timing
        rate(1, law, fused)
    rows = [
        (f"compiled loop, {ev.controller}", n, rate(n, ev.controller, fused, 3 if n < 500 else 1))
        for n in batch_sizes
    ]
    series = rate(min(batch_sizes), ev.controller, EngineSettings(), 3)
    rows.append((f"compiled loop with reaction series, {ev.controller}", min(batch_sizes), series))
    rows += [
        (f"compiled loop, {law}", other_laws, rate(other_laws, law, fused, 3))
        for law in LAWS
        if law != ev.controller
    ]
    base = min(batch_sizes)
    before = bench_base_numpy(base)
    if before:
        name = f"numpy engine of ARMOPT_BENCH_BASE={before[0]} (run now), {ev.controller}"
        rows.append((name, base, (before[1], float("nan"))))
    print("\nclosed loop, default study settings (3 payloads, 11.05 s cycle, 500 Hz), one process:")
    print(
        "| engine, law | designs per call | designs/s per core | designs/s wall |\n|---|---|---|---|"
    )
    for name, n, (cpu, wall) in rows:  # the base's engine is timed per core only
        print(f"| {name} | {n} | {cpu:.1f} | {'n/a' if np.isnan(wall) else f'{wall:.1f}'} |")
    print(
        f"compiled loop (as a study's cases run it) over the numpy engine of "
        f"ARMOPT_BENCH_BASE={before[0]}, {ev.controller}, {base} designs a call: "
        f"{rows[0][2][0] / before[1]:.1f}x per core"
        if before
        else "compiled loop over a base commit's numpy engine: row absent "
        "(set ARMOPT_BENCH_BASE=<commit>, e.g. 4331755, to time it in this run)"
    )
    return {"rows": rows, "base_numpy": before and before[1]}


#: Times the numpy engine (EngineSettings(fused=False, compiled=False)) on ``n`` designs
#: of the default study in the checkout it runs in, a base commit that still has it
#: (``bench_base_numpy``); prints designs/s per core.
_NUMPY_RATE = """
import sys, time
import numpy as np
from benchmarks.run import _designs, ROOT
from design.study import load_study
from models.batch.engine import EngineSettings, Run, simulate_batch
from models.trajectory import plan
n = int(sys.argv[1])
study = load_study(ROOT / "studies/trallfa_counterweight.yaml")
ev = study.spec.evaluation
designs = _designs(study.space.base, n, np.random.default_rng(5))
plans = [plan(d, study.task, schedule=ev.schedule, profile=ev.profile) for d in designs]
runs = [Run(d, t, p) for d, t in zip(designs, plans) for p in ev.payloads_kg]
engine = EngineSettings(fused=False, compiled=False)
simulate_batch(runs[:1], controller=ev.controller, controller_settings=ev.controller_settings)
best = 0.0
for _ in range(2):  # the best of two calls, as bench_fused_loop takes its rates
    c0 = time.process_time()
    simulate_batch(
        runs, controller=ev.controller, controller_settings=ev.controller_settings, engine=engine
    )
    best = max(best, n / (time.process_time() - c0))
print(best)
"""


def bench_base_numpy(n: int = 96) -> tuple[str, float] | None:
    """The commit named by the environment variable ``ARMOPT_BENCH_BASE`` (any git
    revision) and its numpy engine's designs/s per core (as ``bench_fused_loop`` times
    it), checked out in a throwaway worktree and run in its own process during this run:
    the engine a change started from, which the shared formulas' changes would otherwise
    speed up too.  Explicit, since no commit can be guessed (on main, the merge base
    with main is HEAD itself).  None when the variable is unset or names no commit; the
    primary ratio (over this checkout's own numpy engine) is printed either way."""
    import os
    import subprocess
    import tempfile

    def git(*args: str) -> str:
        out = subprocess.run(["git", *args], cwd=ROOT, capture_output=True, text=True)
        return out.stdout.strip() if out.returncode == 0 else ""

    wanted = os.environ.get("ARMOPT_BENCH_BASE", "").strip()
    base = git("rev-parse", "--verify", "--quiet", f"{wanted}^{{commit}}") if wanted else ""
    if not base:
        return None
    with tempfile.TemporaryDirectory() as tmp:
        tree = str(Path(tmp) / "base")
        if not git("worktree", "add", "--detach", tree, base) and not Path(tree).exists():
            return None
        try:
            out = subprocess.run(
                [sys.executable, "-c", _NUMPY_RATE, str(n)],
                cwd=tree,
                capture_output=True,
                text=True,
            )
        finally:
            git("worktree", "remove", "--force", tree)
    if out.returncode != 0 or not out.stdout:
        return None
    return wanted, float(out.stdout.split()[-1])


def bench_tuning(n: int = 32) -> dict:
    """Designs tuned per second by the default study's ``max_bandwidth`` search
    (optimisation/tuning.max_bandwidths: every bisection round of every design one
    simulate_batch call), ``n`` random designs of its box with its payload cases, one
    process; per core (CPU time) and wall."""
    from design.study import load_study
    from models.trajectory import plan
    from optimisation.tuning import TuningCase, max_bandwidths

    study = load_study(ROOT / "studies/trallfa_counterweight.yaml")
    ev = study.spec.evaluation
    designs = _designs(study.space.base, n, np.random.default_rng(7))
    cases = [
        TuningCase(
            d,
            plan(d, study.task, schedule=ev.schedule, profile=ev.profile),
            ev.controller_settings,
            tuple((d, m) for m in ev.payloads_kg),
        )
        for d in designs
    ]
    max_bandwidths(cases[:1], settings=ev)  # load the kernels before timing
    t0, c0 = time.perf_counter(), time.process_time()
    found = max_bandwidths(cases, settings=ev)
    cpu, wall = time.process_time() - c0, time.perf_counter() - t0
    feasible = sum(b.bandwidth_rad_per_s is not None for b in found)
    print(
        f"\nmax_bandwidth tuning, default study ({ev.controller}, 3 payloads), {n} designs in "
        f"one process: {n / cpu:.2f} designs/s per core, {n / wall:.2f} wall ({feasible} with "
        "a feasible servo)"
    )
    return {"per_core": n / cpu, "wall": n / wall, "feasible": feasible}


def bench_cheap_search(grid: int = 15, population: int = 8, generations: int = 20) -> dict:
    """The smoke study's two variables and two objectives: a 15 x 15 grid against NSGA-II
    (population 8, 20 generations), as the share of the grid front's hypervolume that the
    search's cases reach after each generation, on the same normalisation.  The tests
    assert the shares at 36% and 71% of the grid's evaluations; the share at a fifth
    (40 of 225) is a measurement, reported here per seed."""
    import tempfile

    from design.study import load_study
    from optimisation.results.rows import read_cases
    from optimisation.search.cases import objective_matrix
    from optimisation.search.pareto import hypervolume
    from optimisation.study_run import run_study

    shares = {}
    for seed in (1, 2, 3, 4):
        overrides = {
            "outputs.report": False,
            "outputs.plots": False,
            "variables": [
                {"path": "counterweight.mass_kg", "bounds": [0.0, 40.0], "grid_points": grid},
                {"path": "link3.mass_kg", "bounds": [5.0, 15.0], "grid_points": grid},
            ],
            "objectives": [
                {"metric": "coupling_index_max"},
                {"metric": "reference_peak_total_power_W"},
            ],
            "optimiser": {"population": population, "generations": generations, "seed": seed},
        }
        study = load_study(ROOT / "studies/smoke.yaml", overrides=overrides)
        with tempfile.TemporaryDirectory() as tmp:
            run_study(study, out_dir=Path(tmp), progress=False, report=False)
            rows = [r for r in read_cases(tmp) if r.stage != "baseline"]
        f, ok = objective_matrix(study, rows)
        sweep = np.array([r.stage == "sweep" for r in rows])
        gen = np.array([r.generation if r.stage == "optimise" else -1 for r in rows])
        lower, upper = f[ok].min(0), f[ok].max(0)
        grid_hv = hypervolume(f[sweep & ok], lower=lower, upper=upper)
        budget = grid**2 // 5 // population  # generations within a fifth of the grid
        upto = (gen >= 0) & (gen < budget) & ok
        shares[seed] = hypervolume(f[upto], lower=lower, upper=upper) / grid_hv
    print(
        f"\ncheap study: NSGA-II with a fifth of the {grid}x{grid} grid's evaluations "
        f"({budget * population}) reaches, by seed: "
        + ", ".join(f"{k}: {v:.3f}" for k, v in shares.items())
        + " of the grid front's hypervolume"
    )
    return shares


def main() -> None:
    if sys.argv[1:] == ["closed-loop"]:  # the closed-loop throughput figures only
        bench_fused_loop()
        bench_tuning()
        return
    print(
        f"armopt benchmarks on {platform.processor() or platform.machine()}, Python {platform.python_version()}"
    )
    update = bench_design_update()
    calls = bench_calls()
    print("\n| what | time |\n|---|---|")
    for name, t in update + calls:
        print(f"| {name} | {t * 1e6:,.1f} us |")
    (_, rebuild), (_, upd) = update
    print(f"\ndesign update is {rebuild / upd:,.0f}x cheaper than a rebuild")
    total, stages = bench_evaluation()
    print(
        f"\none design evaluated (trallfa, machining_cell, 3 payloads, pd_gravity_table): {total * 1e3:,.0f} ms"
    )
    print("| stage | ms |\n|---|---|")
    for name, t in stages.items():
        print(f"| {name} | {t * 1e3:,.1f} |")
    st = bench_study()
    one = st[1]
    print(f"\ndefault study's box at perfect tracking (15 rad/s servo), {st['cases']} grid cases:")
    print("| workers | wall s | designs/s | time in dynamics / wall |\n|---|---|---|---|")
    for w in (1, 2):
        r = st[w]
        print(
            f"| {w} | {r['wall_s']:.2f} | {r['rate']:.1f} | {r['dynamics_s'] / (w * r['wall_s']):.2f} |"
        )
    print(f"parallel efficiency (2 workers): {st['efficiency']:.2f}")
    print(
        f"perfect tracking, 1 worker: {one['rate_per_core']:.1f} designs/s per core "
        f"(CPU time; target >= {PERFECT_TRACKING_TARGET})"
    )
    print(
        f"total study time / time inside dynamics (1 worker): {one['wall_s'] / one['dynamics_s']:.2f} "
        f"(our overhead {1 - one['dynamics_s'] / one['wall_s']:.0%})"
    )
    bench_search()
    bench_closed_loop_engines()
    bench_fused_loop()
    bench_tuning()
    bench_cheap_search()
    drake_id = calls[4][1]
    vec_id = calls[-1][1]
    print(
        f"vectorised closed-form inverse dynamics is {drake_id / vec_id:,.0f}x cheaper per state than Drake's"
    )


if __name__ == "__main__":
    main()
