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
  and a session fixture they share (``default_study_run``) is built once;
* hands out ``WARMER`` first, when it is in the run, and while the first unit handed out
  that uses numba's kernels has not finished its first test (on a cold cache it compiles
  them: a fresh clone, CI), hands the other workers only units in ``NUMBA_FREE`` (while any
  are left), so that no two processes compile the same kernels at once; they load them from
  numba's cache once it is written.

The weights only order the units; no test is timed.  With both workers busy on a 2-core
machine a single-process test's wall time is about its CPU time.  They also choose what
`make test-fast` leaves out: a test weighing ``SLOW_CPU_S`` or more, or using one of
``SLOW_FIXTURES``, is marked ``slow`` (conftest.py), as is every test marked so in its file.
"""

from __future__ import annotations

#: CPU seconds per test (its setup and teardown included: a module fixture's build on the
#: module's first test), the worker's and its child processes', measured with
#: tests/helpers/cputime.py (``-p helpers.cputime``) on a full run on both workers (warm
#: numba cache, pool workers spawned: a forkserver's workers are not the test's children, so
#: a run with it undercounts the pool tests); listed from 0.5 s, by test function or by one
#: parameter of it (``name[id]``).
WEIGHTS = {
    "test_analyses/test_coordinated_motion.py": {
        "test_uncoordinated_plan_is_uncontrolled_and_pd_paths_move_with_gain": 9.1,
    },
    "test_analyses/test_counterweight_balancing.py": {
        "test_balancing_decouples_the_parallelogram_arm": 0.6,
    },
    "test_analyses/test_decoupled_waist.py": {
        "test_decoupling_needs_the_smallest_supply_on_the_nominal_drives": 9.7,
    },
    "test_analyses/test_gravity_database.py": {
        "test_gravity_table_converges_to_exact_compensation": 11.3,
    },
    "test_analyses/test_heavy_third_link.py": {
        "test_heavy_third_link_forbids_a_stiffer_servo": 3.9,
    },
    "test_analyses/test_model_reduction.py": {
        "test_reduced_models_are_exact_only_where_the_paper_says": 14.5,
    },
    "test_analyses/test_rival_controllers.py": {
        "test_rival_controllers": 5.4,
    },
    "test_architecture.py": {
        "test_functions_stay_short": 1.2,
        "test_no_import_circle_in_any_package": 0.8,
        "test_no_module_imports_a_package_above_its_own": 0.8,
    },
    "test_armopt/test_api.py": {
        "test_an_evaluation_gives_the_numbers_of_the_matching_study_rows": 0.5,
    },
    "test_armopt/test_entry_points.py": {
        "test_python_dash_m_runs_the_command_line[armopt]": 1.0,
        "test_python_dash_m_runs_the_command_line[optimisation.cli]": 0.9,
    },
    "test_design/test_file_hardening.py": {
        "test_a_document_of_too_many_values_is_refused_while_composing": 0.8,
        "test_a_study_naming_a_fifo_as_its_task_is_refused": 1.3,
        "test_deep_nesting_is_refused": 0.9,
        "test_fuzz_a_leaf_of_the_shipped_design": 3.6,
    },
    "test_design/test_study_checks.py": {
        "test_a_crawling_integrator_is_stopped_by_its_step_budget": 0.6,
    },
    "test_design/test_study_fuzz.py": {
        "test_fuzz_a_leaf_of_a_sobol_indices_study": 2.8,
        "test_fuzz_a_leaf_of_a_study_with_every_newer_setting": 5.1,
        "test_fuzz_a_leaf_of_an_analysis_study": 2.4,
        "test_fuzz_a_leaf_of_the_smoke_study": 2.3,
    },
    "test_docs/test_errata.py": {
        "test_derivation_script_confirms_the_corrected_forms": 4.8,
    },
    "test_models/test_animation.py": {
        "test_meshcat_server_is_shut_down": 0.7,
    },
    "test_models/test_batch_engine.py": {
        "test_the_engine_agrees_with_simulate[computed_torque-trallfa]": 1.4,
        "test_the_engine_agrees_with_simulate[mrac-trallfa]": 1.3,
        "test_the_engine_agrees_with_simulate[pd_gravity_table-trallfa]": 0.9,
        "test_the_engine_agrees_with_simulate[sliding_mode-trallfa]": 1.2,
        "test_the_metric_registry_reads_engine_runs_as_it_reads_simulate_runs": 0.6,
    },
    "test_models/test_batch_loop.py": {
        "test_whole_runs_agree_with_drake[paired0]": 0.6,
        "test_whole_runs_agree_with_drake[paired1]": 0.7,
        "test_whole_runs_agree_with_drake[paired6]": 0.7,
        "test_whole_runs_agree_with_drake[paired7]": 0.7,
        "test_whole_runs_agree_with_drake[paired8]": 0.8,
    },
    "test_models/test_closed_loop.py": {
        "test_computed_torque_with_the_exact_model_tracks_exactly[puma560-quintic]": 3.1,
        "test_computed_torque_with_the_exact_model_tracks_exactly": 3.4,
        "test_computed_torque_with_the_exact_model_tracks_exactly[trallfa-relative-quintic]": 4.4,
    },
    "test_models/test_energy.py": {
        "test_work_is_energy_gain_plus_viscous_and_coulomb_loss[puma560]": 0.6,
        "test_work_is_energy_gain_plus_viscous_and_coulomb_loss[trallfa]": 1.1,
    },
    "test_optimisation/test_batch_study.py": {
        "test_a_capped_front_verifies_its_knee_and_ends_in_the_fronts_order": 0.6,
        "test_a_finished_study_run_again_is_not_verified_again": 0.9,
        "test_evaluate_runs_on_the_batch_engine_when_asked": 1.3,
        "test_the_front_is_verified_on_drake": 2.5,
    },
    "test_optimisation/test_cli.py": {
        "test_evaluate_writes_metrics_plots_and_animation": 2.7,
    },
    "test_optimisation/test_cli_reliability.py": {
        "test_a_closed_pipe_ends_metrics_quietly[1]": 0.8,
        "test_a_closed_pipe_ends_metrics_quietly[]": 0.8,
    },
    "test_optimisation/test_default_study_report.py": {
        "test_the_recommendation_is_at_the_top_and_in_the_summary": 9.8,
        "test_the_report_is_small_and_loads_quickly": 1.1,
    },
    "test_optimisation/test_degenerate_report.py": {
        "test_armopt_report_on_a_header_only_cases_file": 0.6,
        "test_every_plot_draws_a_degenerate_set[all on the front]": 1.9,
        "test_every_plot_draws_a_degenerate_set[every objective constant]": 1.9,
        "test_every_plot_draws_a_degenerate_set[no case, no baseline]": 0.6,
        "test_every_plot_draws_a_degenerate_set[no case]": 0.7,
        "test_every_plot_draws_a_degenerate_set[no feasible case]": 1.7,
        "test_every_plot_draws_a_degenerate_set[one feasible, no baseline]": 1.8,
        "test_every_plot_draws_a_degenerate_set[one feasible]": 1.8,
        "test_every_plot_draws_a_degenerate_set[one objective constant]": 2.1,
        "test_every_plot_draws_a_degenerate_set[optimiser only, all on the front]": 1.8,
        "test_every_plot_draws_a_degenerate_set[two feasible, both on the front]": 1.5,
        "test_every_plot_draws_a_degenerate_set[two feasible, one dominated]": 2.0,
    },
    "test_optimisation/test_designer_metrics.py": {
        "test_reading_the_metric_registry_loads_no_compiled_code": 0.8,
    },
    "test_optimisation/test_figures.py": {
        "test_lay_out_is_tight_layout_measuring_each_axes_once[2 x 3-a foot kept]": 0.6,
        "test_lay_out_is_tight_layout_measuring_each_axes_once[2 x 3-whole]": 0.5,
    },
    "test_optimisation/test_front_limits.py": {
        "test_the_default_studys_box_limits_the_proxys_front": 1.8,
    },
    "test_optimisation/test_init.py": {
        "test_init_study_runs_as_written_with_a_feasible_design[puma560]": 8.3,
        "test_init_study_runs_as_written_with_a_feasible_design[trallfa]": 7.1,
    },
    "test_optimisation/test_interactive_report.py": {
        "test_hover_click_and_brush_in_chromium": 1.1,
        "test_plotly_is_a_sidecar_loaded_once_and_nothing_is_fetched": 3.4,
        "test_recommendation_block_and_summary_line": 0.8,
        "test_report_size_and_load_time": 0.9,
        "test_the_tight_fixture_has_infeasible_and_failed_cases": 2.8,
        "test_without_the_hook_the_page_runs_no_self_test": 1.0,
    },
    "test_optimisation/test_interrupts.py": {
        "test_a_real_sigint_during_evaluate_is_one_line": 3.2,
    },
    "test_optimisation/test_latin_hypercube.py": {
        "test_a_study_run_does_not_import_scipy_stats": 0.9,
    },
    "test_optimisation/test_level_variables.py": {
        "test_a_level_study_runs_and_reports_per_choice": 0.7,
    },
    "test_optimisation/test_plots.py": {
        "test_plot_tool_paths": 0.5,
    },
    "test_optimisation/test_recommendation.py": {
        "test_report_figures_are_palette_pngs": 0.6,
    },
    "test_optimisation/test_report.py": {
        "test_armopt_report_rebuilds_without_evaluating": 2.4,
        "test_browser_shows_the_report_and_its_plots": 1.5,
        "test_every_plot_is_a_valid_png": 2.1,
    },
    "test_optimisation/test_results_integrity.py": {
        "test_a_run_killed_outright_leaves_no_process_behind": 1.0,
        "test_a_torn_last_line_is_cut_and_report_ignores_it": 2.9,
        "test_a_worker_killed_midway_ends_the_run_in_one_line": 1.4,
        "test_ctrl_c_says_how_to_resume_and_resume_completes": 2.5,
        "test_sigterm_ends_the_workers_with_one_line": 1.1,
    },
    "test_optimisation/test_resume_messages.py": {
        "test_a_new_description_does_not_block_a_resume": 2.6,
    },
    "test_optimisation/test_run_memory.py": {
        "test_the_memory_estimate_covers_a_measured_run": 24.3,
    },
    "test_optimisation/test_run_tables.py": {
        "test_timeseries_holds_every_run_sample_for_sample": 4.6,
    },
    "test_optimisation/test_sensitivity_fd.py": {
        "test_the_study_writes_the_status_and_error_columns": 1.6,
    },
    "test_optimisation/test_sobol_indices.py": {
        "test_a_small_real_study_writes_its_indices": 4.3,
        "test_at_the_minimum_sample_the_intervals_hold_their_95_percent": 1.4,
        "test_the_estimator_recovers_ishigamis_indices_through_the_study": 0.7,
    },
    "test_optimisation/test_study.py": {
        "test_a_pool_that_refuses_new_work_is_an_executor_error": 1.1,
        "test_dask_local_cluster_gives_the_same_rows": 4.8,
        "test_killed_run_resumes_to_the_uninterrupted_result": 3.1,
        "test_nsga2_reaches_the_grid_front_with_fewer_evaluations": 1.5,
        "test_recorder_memory_does_not_grow_with_sweep_cases": 3.8,
        "test_serial_run_writes_every_case": 3.5,
    },
    "test_optimisation/test_study_plots.py": {
        "test_objective_pairs_drawn_on_one_figure_are_the_pairs_drawn_alone": 2.6,
        "test_parallel_coordinates_draw_a_collection_that_looks_like_a_line_per_case": 0.7,
        "test_scatter_matrix_histograms_are_a_collection_that_looks_like_bars": 1.9,
        "test_scatter_matrix_rows_and_columns_share_a_range_and_tick_marks": 1.0,
        "test_tornado_charts_drawn_on_one_figure_are_the_charts_drawn_alone": 1.6,
    },
    "test_optimisation/test_tampering.py": {
        "test_a_verification_file_armopt_wrote_is_read": 2.3,
    },
}
#: Tests not listed: most cost some 0.01-0.1 s.
DEFAULT_WEIGHT = 0.05
#: CPU seconds from which a test is ``slow`` (`make test-fast` leaves it out).
SLOW_CPU_S = 1.0

#: Fixtures (by module under tests/, or ``*`` for conftest's) whose build weighs
#: ``SLOW_CPU_S`` or more: a whole study, or Drake closed loops over full cycles.  Every test
#: that uses one is ``slow``, whichever of them builds it (marking only the first would move
#: the build to the next).
SLOW_FIXTURES = {
    "*": ("smoke_run", "default_study_run"),
    "test_armopt/test_api.py": ("tiny",),
    "test_models/test_batch_engine.py": ("paired",),
    "test_models/test_closed_loop.py": ("exact_run",),
    "test_optimisation/test_degenerate_report.py": ("report",),
    "test_optimisation/test_interactive_report.py": ("tight",),
    "test_optimisation/test_run_tables.py": ("written",),
}

#: Units (modules, or folders under tests/) that neither compile nor load a numba kernel:
#: checked by running them on a cold cache, no dispatcher in models/ gaining a signature.
#: test_design/test_study_checks.py runs closed loops, so it is not one.
NUMBA_FREE = (
    "test_design/test_study_fuzz.py",
    "test_design/test_file_hardening.py",
    "test_design/test_loader.py",
    "test_design/test_law_settings.py",
    "test_design/test_mass_properties.py",
    "test_design/test_study_file.py",
    "test_design/test_study_limits.py",
    "test_docs/",
    "test_architecture.py",
    "test_armopt/test_entry_points.py",
    "test_armopt/test_readme.py",
)

#: The unit handed out first when it is in the run: on a cold cache its closed loop
#: compiles the kernels into numba's shared cache (test_run_memory.py's
#: ``_cold_cache_env``), so it is the first unit using numba, and the one compile.
WARMER = "test_optimisation/test_run_memory.py::test_the_memory_estimate_covers_a_measured_run"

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
    """One test's weight (CPU seconds): its parameter's, else its function's, else the
    default."""
    module, _, full = nodeid.removeprefix("tests/").partition("::")
    listed = WEIGHTS.get(module, {})
    return listed.get(full, listed.get(full.split("[", 1)[0], DEFAULT_WEIGHT))


def is_slow(nodeid: str, fixtures: tuple[str, ...] = ()) -> bool:
    """Whether `make test-fast` leaves a test out: it weighs ``SLOW_CPU_S`` or more, or it
    uses one of ``SLOW_FIXTURES`` (``fixtures``: the names it uses)."""
    module = nodeid.removeprefix("tests/").split("::", 1)[0]
    slow = (*SLOW_FIXTURES["*"], *SLOW_FIXTURES.get(module, ()))
    return weight(nodeid) >= SLOW_CPU_S or any(f in slow for f in fixtures)


def numba_free(scope: str) -> bool:
    """Whether a unit (its scope: a module, or one test) is in ``NUMBA_FREE``."""
    module = scope.removeprefix("tests/").split("::", 1)[0]
    return any(module == u or (u.endswith("/") and module.startswith(u)) for u in NUMBA_FREE)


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

        warmer: tuple | None = None  # (node, scope) of the first unit using numba

        def _compiling_elsewhere(self, node) -> bool:
            """Whether another node runs the first numba unit and it has not finished its
            first test (where, on a cold cache, the kernels compile)."""
            if self.warmer is None or self.warmer[0] is node:
                return False
            warm_node, scope = self.warmer
            return not any(self.assigned_work.get(warm_node, {}).get(scope, {}).values())

        def _weight(self, scope: str) -> float:
            return sum(map(weight, self.workqueue[scope]))

        def _assign_work_unit(self, node) -> None:
            # The heaviest unit left goes first (ties keep the collection order), a
            # numba-free one while another worker compiles, if any is left.
            units = list(self.workqueue)
            if self._compiling_elsewhere(node):
                units = [s for s in units if numba_free(s)] or units
            first = [s for s in units if self.warmer is None and s.endswith(WARMER)]
            heaviest = first[0] if first else max(units, key=self._weight)
            self.workqueue.move_to_end(heaviest, last=False)
            if self.warmer is None and not numba_free(heaviest):
                self.warmer = (node, heaviest)
            super()._assign_work_unit(node)

    return BalancedLoadScope(config, log)
