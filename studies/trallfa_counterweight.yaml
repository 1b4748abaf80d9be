# The default study (`make study`): how heavy should the third link be, and where and how
# heavy its counterweight?  The paper's question (Hou, DeSilva and Wright 1980, section 5),
# asked of the trallfa preset on the machining-cell cycle with the decoupled-waist schedule.
#
# Objectives, each the worst case over the payload range 0-10 kg:
#   coupling_index_max            inertial coupling of the drives (0: decoupled)
#   settled_error_static_mm       tool error where the PD + gravity-table servo comes to rest
#                                 carrying a payload its model does not know
#   reference_peak_total_power_W  peak power all drives draw along the cycle
# subject to every drive staying within its torque and speed limits.
#
# Fidelity "model": perfect-tracking inverse dynamics and the servo's static balance, fast
# enough for a dense grid; `armopt evaluate` re-checks any design in closed loop.
name: trallfa_counterweight
description: >-
  Counterweight mass and distance and third-link mass for the trallfa arm on the
  machining-cell cycle: coupling, positional error under a 0-10 kg payload, peak power.
base_design: designs/trallfa.yaml
variables:
  - path: counterweight.mass_kg
    bounds: [0.0, 60.0]
    grid_points: 10
  - path: counterweight.distance_m
    bounds: [0.10, 0.40]
    grid_points: 10
  - path: link3.mass_kg             # a density change of the steel tube (c3 stays, I ~ m)
    bounds: [4.0, 20.0]
    grid_points: 10
task: machining_cell
evaluation:
  controller: pd_gravity_table
  controller_settings:
    natural_frequency_rad_per_s: 15.0
    damping_ratio: 1.0
    model_payload: none             # the controller's model carries no payload
  schedule: decoupled_waist
  profile: trapezoid
  fidelity: perfect_tracking
  payloads_kg: [0.0, 5.0, 10.0]
  workspace_grid: 25
objectives:
  - {metric: coupling_index_max, direction: minimize}
  - {metric: settled_error_static_mm, direction: minimize}
  - {metric: reference_peak_total_power_W, direction: minimize}
constraints:
  - {metric: within_drive_limits, min: 1.0}
sampler: {kind: grid, seed: 0}       # 10 x 10 x 10 = 1,000 cases
optimiser: {kind: nsga2, population: 16, generations: 12, seed: 4}   # 192 cases: < 1/5 of the grid
# The reference on every plot: the preset as it is, which carries no counterweight.
baseline: {label: no counterweight, overrides: {counterweight.mass_kg: 0.0}}
outputs: {plots: true, report: true, animation: true}
