"""How `make test` shares the suite between pytest-xdist's workers (``--dist loadscope``).

loadscope sends each module (each class) to one worker as a unit, so a module-scoped fixture
is built once, and hands the units out in collection order.  Two things cap the wall time
on a 2-core machine: a long unit handed out last, while the other worker has nothing left,
and one worker building a session fixture that the other builds again.  So this scheduler:

* hands out the heaviest unit left first (longest-processing-time first), each unit's
  weight the sum of its tests' ``WEIGHTS`` (tests not listed weigh ``DEFAULT_WEIGHT``), so
  that the small units fill the end of both workers' queues;
* makes each test in ``OWN_UNITS`` (every parameter of it) a unit of its own, so that two
  long runs of one module (no module fixture between them) go to both workers;
* sends each test in ``SHARED`` with another module's unit, so that both run on one worker
  and a session fixture they share (``default_study_run``) is built once.

The weights only order the units; no test is timed.  They are rough CPU seconds per test
(each parameter), a module fixture's cost on its first test; with both workers busy on a
2-core machine a single-process test's wall time is about its CPU time.
"""

from __future__ import annotations

#: CPU seconds per test (each parameter), roughly: the worker's and its child processes',
#: measured with the suite on both workers; for the tests whose units are long, by module
#: under tests/.
WEIGHTS = {
    "test_optimisation/test_default_study_report.py": {
        # The default study (`make study`: two pool workers) and the browser.
        "test_the_recommendation_is_at_the_top_and_in_the_summary": 155.0,
        "test_infeasible_designs_are_drawn_and_axes_carry_units": 1.5,
        "test_the_report_is_small_and_loads_quickly": 3.0,
    },
    "test_optimisation/test_front_limits.py": {
        "test_the_shipped_default_studys_limits_are_its_fronts": 0.5,
        "test_the_default_studys_box_limits_the_proxys_front": 5.0,
    },
    "test_optimisation/test_init.py": {
        "test_init_study_runs_as_written_with_a_feasible_design": 37.0,  # trallfa 53, puma 20
    },
    "test_analyses/test_coordinated_motion.py": {
        "test_uncoordinated_plan_is_uncontrolled_and_pd_paths_move_with_gain": 28.0,
    },
    "test_analyses/test_gravity_database.py": {
        "test_gravity_table_converges_to_exact_compensation": 34.0,
    },
    "test_analyses/test_decoupled_waist.py": {
        "test_decoupling_needs_the_smallest_supply_on_the_nominal_drives": 28.0,
    },
    "test_analyses/test_model_reduction.py": {
        "test_reduced_models_are_exact_only_where_the_paper_says": 28.0,
    },
    "test_analyses/test_heavy_third_link.py": {
        "test_heavy_third_link_forbids_a_stiffer_servo": 6.0,
    },
    "test_analyses/test_rival_controllers.py": {
        "test_rival_controllers": 6.5,
    },
    "test_optimisation/test_run_memory.py": {
        "test_the_memory_estimate_covers_a_measured_run": 20.0,
    },
    "test_optimisation/test_results_integrity.py": {
        "test_ctrl_c_says_how_to_resume_and_resume_completes": 17.0,
        "test_a_torn_last_line_is_cut_and_report_ignores_it": 7.0,
        "test_a_folder_in_use_is_refused_naming_the_holder": 7.5,
        "test_dask_scheduler_that_does_not_answer_writes_nothing": 10.0,  # waits, wall not CPU
    },
    "test_design/test_study_fuzz.py": {
        "test_fuzz_a_leaf_of_the_smoke_study": 11.0,
        "test_fuzz_a_leaf_of_an_analysis_study": 14.0,
        "test_fuzz_a_leaf_of_a_study_with_every_newer_setting": 15.0,
        "test_fuzz_a_leaf_of_a_sobol_indices_study": 12.0,
    },
    "test_docs/test_errata.py": {
        "test_derivation_script_confirms_the_corrected_forms": 18.0,
    },
    "test_optimisation/test_degenerate_report.py": {
        "test_every_plot_draws_a_degenerate_set": 3.5,  # its set's report, drawn once
    },
    "test_models/test_batch_engine.py": {
        "test_the_engine_agrees_with_simulate": 1.4,  # a law's 8 Drake runs on its first
    },
    "test_models/test_batch_loop.py": {
        "test_whole_runs_agree_with_drake": 6.0,  # a cell's 2 Drake runs on its first
    },
    "test_models/test_closed_loop.py": {
        "test_computed_torque_with_the_exact_model_tracks_exactly": 6.5,
    },
    "test_optimisation/test_batch_study.py": {
        "test_the_front_is_verified_on_drake": 7.0,
        "test_no_verification_for_drake_perfect_tracking_or_none": 6.5,
        "test_evaluate_runs_on_the_batch_engine_when_asked": 4.0,
        "test_rows_are_identical_whatever_the_batch_size_and_workers": 4.0,
    },
    "test_optimisation/test_report.py": {
        "test_armopt_report_rebuilds_without_evaluating": 6.5,
        "test_browser_shows_the_report_and_its_plots": 1.5,
    },
    "test_optimisation/test_run_tables.py": {
        "test_timeseries_holds_every_run_sample_for_sample": 6.0,
    },
    "test_optimisation/test_resume_messages.py": {
        "test_a_new_description_does_not_block_a_resume": 6.0,
    },
    "test_optimisation/test_sobol_indices.py": {
        "test_a_small_real_study_writes_its_indices": 11.0,
    },
    "test_optimisation/test_tampering.py": {
        "test_a_verification_file_armopt_wrote_is_read": 7.0,
    },
    "test_optimisation/test_cli.py": {
        "test_evaluate_writes_metrics_plots_and_animation": 4.5,
    },
    "test_optimisation/test_sensitivity_fd.py": {
        "test_the_study_writes_the_status_and_error_columns": 6.5,
    },
    "test_optimisation/test_interactive_report.py": {
        "test_the_tight_fixture_has_infeasible_and_failed_cases": 6.5,
    },
    "test_optimisation/test_study.py": {
        "test_nsga2_reaches_the_grid_front_with_fewer_evaluations": 5.0,
        "test_killed_run_resumes_to_the_uninterrupted_result": 5.0,
        "test_dask_local_cluster_gives_the_same_rows": 5.0,
    },
}
DEFAULT_WEIGHT = 0.5

#: Tests each parameter of which is a unit of its own (no module fixture between them).
OWN_UNITS = {
    "test_design/test_study_fuzz.py": (
        "test_fuzz_a_leaf_of_a_sobol_indices_study",
        "test_fuzz_a_leaf_of_a_study_with_every_newer_setting",
        "test_fuzz_a_leaf_of_an_analysis_study",
        "test_fuzz_a_leaf_of_the_smoke_study",
    ),
    "test_optimisation/test_init.py": ("test_init_study_runs_as_written_with_a_feasible_design",),
    "test_optimisation/test_results_integrity.py": (
        "test_ctrl_c_says_how_to_resume_and_resume_completes",
    ),
    "test_optimisation/test_run_memory.py": ("test_the_memory_estimate_covers_a_measured_run",),
}

#: Test -> the unit (module under tests/) it runs in: the tests that read
#: ``default_study_run``.
SHARED = {
    (
        "test_optimisation/test_front_limits.py",
        "test_the_shipped_default_studys_limits_are_its_fronts",
    ): "test_optimisation/test_default_study_report.py",
}


def _key(nodeid: str) -> tuple[str, str]:
    """(module under tests/, test function) of a node id, without its parameters."""
    module, _, name = nodeid.split("[", 1)[0].removeprefix("tests/").partition("::")
    return module, name


def weight(nodeid: str) -> float:
    """One test's weight (rough seconds)."""
    module, name = _key(nodeid)
    return WEIGHTS.get(module, {}).get(name, DEFAULT_WEIGHT)


def make_scheduler(config, log):
    """loadscope with the units weighed, split and shared as above."""
    from xdist.scheduler import LoadScopeScheduling

    class BalancedLoadScope(LoadScopeScheduling):
        def _split_scope(self, nodeid: str) -> str:
            module, name = _key(nodeid)
            if (module, name) in SHARED:
                return "tests/" + SHARED[module, name]
            if name in OWN_UNITS.get(module, ()):
                return nodeid
            return super()._split_scope(nodeid)

        def _assign_work_unit(self, node) -> None:
            # The heaviest unit left goes first; ties keep the collection order.
            heaviest = max(self.workqueue, key=lambda s: sum(map(weight, self.workqueue[s])))
            self.workqueue.move_to_end(heaviest, last=False)
            super()._assign_work_unit(node)

    return BalancedLoadScope(config, log)
