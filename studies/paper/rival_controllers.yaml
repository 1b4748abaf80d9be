# Claim 6 (section 2): rival control strategies -- the paper's PD servo with a gravity database,
# computed torque, sliding mode ("intrinsically insensitive to the unit's parameter variations")
# and model-reference adaptive control (adapting to "the inertial properties of the objects being
# manipulated").  Closed-loop machining cycle on the Drake plant, controllers' models without
# payload: positional error against payload, robustness to a 20 % error in the controller's
# link-3 inertia, peak power, chattering, and adaptation over repeated cycles.
# `armopt run studies/paper/rival_controllers.yaml`
name: rival_controllers
description: four controllers on the machining cycle - error, robustness, power, chattering
analysis: rival_controllers
cases:
  - {design: trallfa, task: machining_cell}
  - {design: puma560, task: machining_cell_puma560}
parameters:
  controllers: [pd_gravity_table, computed_torque, sliding_mode, mrac]
  payloads_kg:                  # per preset (the label is the design file's name)
    trallfa: [0.0, 2.5, 5.0, 10.0]
    puma560: [0.0, 1.0, 2.0, 4.0]
  inertia_errors: [-0.2, 0.2]   # relative error of the controller's link-3 inertia
  schedule: decoupled_waist
  setpoints: 0                  # 0: the whole cycle
  dwell_s: null                 # null: the task's dwell times
  settle_s: 0.5                 # a dwell counts as settled this long after arrival
  smoothing_s: 0.05             # high-frequency torque: torque minus its 50 ms moving average
  cycles: 2                     # cycles run back to back for the adaptation check
quick:
  dwell_s: 1.0                  # shorter dwells
  inertia_errors: [0.2]
  setpoints: 2                  # one move and its dwell
  payloads_kg: {trallfa: [0.0, 10.0], puma560: [0.0, 4.0]}
