# Tiny study for the tests: two variables, a 3 x 3 grid and a 2-generation search on a
# two-stop task, perfect-tracking fidelity (perfect-tracking inverse dynamics + static settled error).
name: smoke
description: counterweight mass and third-link mass, tiny and fast
base_design: designs/trallfa.yaml
overrides:
  gripper.mass_kg: 4.0
variables:
  - path: counterweight.mass_kg
    bounds: [0.0, 40.0]
    grid_points: 3
  - path: link3.mass_kg
    bounds: [5.0, 15.0]
    grid_points: 3
task:
  name: two_stops
  cyclic: true
  setpoints:
    - {name: chuck, position_m: [1.45, -0.35, 0.85], dwell_s: 0.2}
    - {name: gauge, position_m: [0.9, 0.9, 0.8], dwell_s: 0.2}
evaluation:
  controller: pd_gravity_table
  schedule: decoupled_waist
  fidelity: perfect_tracking
  payloads_kg: [0.0, 5.0]
  workspace_grid: 9
objectives:
  - {metric: coupling_index_max, direction: minimize}
  - {metric: settled_error_static_mm, direction: minimize}
  - {metric: reference_peak_total_power_W, direction: minimize}
constraints:
  - {metric: reference_peak_torque_shoulder_N_m, max: 700.0}
sampler: {kind: grid, seed: 0}
optimiser: {kind: nsga2, population: 6, generations: 2, seed: 1}
outputs: {plots: true, report: true, animation: false}
