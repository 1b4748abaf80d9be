# The default study's question (studies/trallfa_counterweight.yaml) at the other pace: not
# "which design best holds the machining cell's required cycle" but "how fast can each design
# run it".  The box, task, servo tuning (max_bandwidth), payloads, constraints, sampler and
# optimiser are the default study's; only the pace and one objective differ.
#
# Pace drive_limited (evaluation.pace, models/pacing.py): each move of the decoupled-waist
# schedule (the waist alone, then shoulder and elbow together) follows its straight joint path
# at the time-optimal speed Drake's Toppra finds within this design's drives at the heaviest
# payload (10 kg): each drive's planning speed (90 % of its speed limit, below the
# torque-speed envelope's corner, so its full torque is there), its acceleration limit, and
# 70 % of its torque limit less its friction's largest value on the move; the other 30 % is
# left to the servo (the lighter payloads the plan does not hold, the feedback transients).
# Why: at the fixed pace every design is planned with the same accelerations, so a design
# that needs more torque than its drives have (the shoulder, at the start of the arm's moves
# into the fixture and the chuck) fails; here it runs a slower cycle instead, and the cycle
# time it costs is an objective, cycle_time_s (the planned cycle's duration, per design).  The
# drives' acceleration limits still hold, so no design runs faster than the fixed plan's
# cycle; and a design whose drives cannot hold a move still within 70 % of their torque at
# 10 kg is infeasible, not failed: graded by its worst holding demand over that budget,
# minus 1 (binding_limit pace_torque; the reason names the joint, the move and the pose), so
# NSGA-II is steered back towards designs it can pace.  The servo is then tuned
# on each design's own plan, so the front shows what each pace costs in accuracy and power.
#
# The servo's ceiling is the default study's: each drive's own first resonance on this design
# (models/resonance.py: the preset's oil column in series with its link's bending, over the
# largest inertia it moves with 10 kg) over r = 2, the rule of thumb omega_n <= omega_res / 2
# for a manipulator joint servo (J. J. Craig, Introduction to Robotics: Mechanics and Control,
# 3rd ed., 2005, section 9.9), so a heavier arm gets the slower servo; no resonance is assumed
# for every design.
#
# Objectives, each the worst case over the payload range 0-10 kg:
#   coupling_index_max     inertial coupling of the drives (0: decoupled)
#   settled_error_max_mm   the closed-loop tool error at the cycle's stops
#   peak_total_power_W     the peak power all drives draw in closed loop, motoring only
#   cycle_time_s           the design's own planned cycle, moves and dwells (s)
# subject to the default study's constraints (drive limits met in closed loop, a settled stop).
name: trallfa_counterweight_pace
description: >-
  The default study's box (counterweight mass and distance, third-link mass of the trallfa
  arm on the machining-cell cycle) with each design's moves as fast as its own drives allow
  (pace drive_limited): cycle time an objective beside coupling, settled error and peak power.
base_design: designs/trallfa.yaml
variables:
  - path: counterweight.mass_kg
    bounds: [0.0, 60.0]
    grid_points: 5
  - path: counterweight.distance_m
    bounds: [0.10, 0.40]
    grid_points: 5
  - path: link3.mass_kg             # a density change of the steel tube (c3 stays, I ~ m)
    bounds: [4.0, 20.0]
    grid_points: 5
task: machining_cell
evaluation:
  controller: pd_gravity_table
  controller_settings:
    tuning: max_bandwidth
    # Each drive's ceiling is half of its own first resonance (Craig 2005, section 9.9), as
    # in the default study; no resonance assumed for every design.
    resonance_ratio: 2.0
    # The default study's floor, 2 rad/s (the preset's waist ceiling is near 8-12 rad/s);
    # bisection until the bracket is within 1 % (bandwidth_tolerance, the default).
    min_bandwidth_rad_per_s: 2.0
    bisection_steps: 4
    damping_ratio: 1.0
    model_payload: none             # the controller's model carries no payload
  schedule: decoupled_waist
  profile: trapezoid                # not used at drive_limited pace (the plan is Toppra's)
  pace: drive_limited
  pace_torque_margin: 0.3           # of each drive's torque left to the servo (the default)
  fidelity: closed_loop
  engine: batch
  payloads_kg: [0.0, 5.0, 10.0]
  workspace_grid: 25
objectives:
  - {metric: coupling_index_max, direction: minimize}
  - {metric: settled_error_max_mm, direction: minimize}
  - {metric: peak_total_power_W, direction: minimize}
  - {metric: cycle_time_s, direction: minimize}
constraints:
  - {metric: within_drive_limits, min: 1.0}
  - {metric: settled, min: 1.0}
sampler: {kind: grid, seed: 0}       # 5 x 5 x 5 = 125 cases
optimiser: {kind: nsga2, population: 32, generations: 3, seed: 4}   # 96 cases, 32 a batch
# The reference on every plot: the preset as it is, which carries no counterweight.
baseline: {label: no counterweight, overrides: {counterweight.mass_kg: 0.0}}
verification: {designs: front, tolerance: 0.01}
outputs: {plots: true, report: true, animation: true}
