# Which design is best under each controller, and does the best controller change with the
# design?  The default study's arm, task and design variables (trallfa_counterweight.yaml),
# with the servo law as a fourth, level variable: every design of the grid is run under all
# four controllers of the paper's section 2, in closed loop on the batch engine (sliding mode
# and MRAC have no perfect-tracking counterpart, so this study runs the closed loop itself).
#
# The same evaluation as the default study: each design and controller at the fastest servo
# its drives allow (max_bandwidth; for computed torque the bandwidth is its error dynamics'
# w), so the controllers are compared each tuned within the same drives.  Each drive's
# ceiling is min(2 pi 500 Hz / 20, omega_R / 2), omega_R that DESIGN'S OWN first resonance of
# the drive (models/resonance.py: the preset's oil-column stiffness in series with the tube's
# bending, over the largest inertia the drive moves on the cycle with 10 kg), so a heavier
# link or counterweight lowers its own ceiling and a heavier arm no longer gets a stiffer
# servo for free.  Before (issue 18 section 5) every design was given one assumed 100 rad/s
# resonance, a 50 rad/s ceiling.  r = 2: J. J. Craig, Introduction to Robotics: Mechanics
# and Control, 3rd ed. (2005), section 9.9 "Unmodeled flexibility" (a joint servo's natural
# frequency at or below half the lowest unmodelled structural resonance); the library
# default is 3 (Slotine and Li 1991, section 7.3).
# Objectives, each the worst case over the payload range 0-10 kg:
#   coupling_index_max     inertial coupling of the drives (0: decoupled; the same under every
#                          controller: it is the mechanics')
#   settled_error_max_mm   the tool error at the cycle's stops (the last quarter of each dwell),
#                          which is what a controller changes; the static rest pose exists for
#                          the PD-type laws only, so it cannot rank all four
#   peak_total_power_W     the peak power all drives draw in closed loop (overshoot and
#                          chattering cost power, so this also differs between controllers)
# subject to every drive within its limits without saturating, and a settled stop (a limit
# cycle, as sliding mode's switching can give, is infeasible rather than ranked).
#
# The report's "Per choice of evaluation.controller" section gives each controller's best
# design and, design by design, which controller wins each objective.
name: controllers_counterweight
description: >-
  The default study's counterweight and third-link variables under each of the four
  controllers (PD + gravity table, computed torque, sliding mode, MRAC), in closed loop.
base_design: designs/trallfa.yaml
variables:
  - path: counterweight.mass_kg
    bounds: [0.0, 60.0]
    grid_points: 4
  - path: counterweight.distance_m
    bounds: [0.10, 0.40]
    grid_points: 4
  - path: link3.mass_kg
    bounds: [4.0, 20.0]
    grid_points: 4
  - path: evaluation.controller       # a level variable: cases.csv holds the index (0-3)
    choices: [pd_gravity_table, computed_torque, sliding_mode, mrac]
task: machining_cell
evaluation:
  controller: pd_gravity_table        # the baseline case's controller
  controller_settings:
    tuning: max_bandwidth
    # no structural_resonance_rad_per_s: each design's own resonance (see the header)
    resonance_ratio: 2.0              # Craig 2005, section 9.9 (header)
    bandwidth_tolerance: 0.01         # the bracket refined to 1 % (before: null, the steps only)
    min_bandwidth_rad_per_s: 10.0
    bisection_steps: 4
    damping_ratio: 1.0
    model_payload: none
  schedule: decoupled_waist
  profile: trapezoid
  fidelity: closed_loop
  engine: batch
  payloads_kg: [0.0, 5.0, 10.0]
  workspace_grid: 25
objectives:
  - {metric: coupling_index_max, direction: minimize}
  - {metric: settled_error_max_mm, direction: minimize}
  - {metric: peak_total_power_W, direction: minimize}
constraints:
  - {metric: within_drive_limits, min: 1.0}
  - {metric: settled, min: 1.0}
sampler: {kind: grid, seed: 0}        # 4 x 4 x 4 designs x 4 controllers = 256 cases
baseline: {label: no counterweight, overrides: {counterweight.mass_kg: 0.0}}
verification: {designs: knee}         # the knee run again on the Drake engine
outputs: {plots: true, report: true, animation: false}
