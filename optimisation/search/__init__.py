"""The search: a study's cases (sweep samplers, case ids, columns, margins,
``evaluate_case``), the executors that run them, NSGA-II, the Pareto front and
hypervolume, and the run/sweep/optimise/report flow that ties them together."""
