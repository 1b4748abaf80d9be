"""Many closed-loop runs in one compiled call (the batched engine).

* ``arm.py``: ``ArmDynamics``, the closed form with the drives (models/closed_form.py)
  with its coefficients precomputed, for one design or stacked over runs.
* ``gravity.py``: ``GravityTables``, controllers' gravity tables stacked over runs,
  looked up as ``GravityTable.at`` does.
* ``control.py``: ``BatchedControllerModel``, controller models stacked over runs, which
  the laws of models/controllers.py accept as they accept one ``ControllerModel``.
* ``scalar.py``: the closed form's, the watchdog's and the laws' arithmetic as plain
  scalar functions, which numpy runs on arrays and numba compiles.
* ``grid.py``, ``integrate.py``, ``watchdog.py``: the event grid, the fixed-step schemes
  (and a numpy integrator of them) and the divergence checks' reasons; ``kernel.py``: the
  plant's step compiled.
* ``loop.py``: the whole sampled-data loop compiled, one kernel per chunk of runs.
* ``engine.py``: ``simulate_batch``, that loop's inputs and results; ``results.py``: its
  logs and the ``SimulationResult`` of each run.

Nothing is imported here: models/controllers.py imports ``arm``, and ``engine`` imports
models/controllers.py.
"""
