# The default study (`make study`): how heavy should the third link be, and where and how
# heavy its counterweight?  The paper's question (Hou, DeSilva and Wright 1980, section 5),
# asked of the trallfa preset on the machining-cell cycle with the decoupled-waist schedule,
# in closed loop on the batch engine, every design with the best servo its own drives allow.
#
# Objectives, each the worst case over the payload range 0-10 kg (the controller's model
# carries none, so every payload is a load it does not know):
#   coupling_index_max     inertial coupling of the drives (0: decoupled)
#   settled_error_max_mm   the closed-loop tool error at the cycle's stops, averaged over the
#                          last quarter of each dwell (at most 0.5 s): where the arm loads the
#                          chuck and the fixture, the positional error the paper means.  The
#                          error while the arm moves between stops (tool_error_max_mm, in
#                          cases.csv) is in free space and does not decide the part's position,
#                          so it is not an objective.
#   peak_total_power_W     the peak power all drives draw in closed loop (servo transients and
#                          overshoot included), motoring power only
# subject to the drive limits as the closed loop meets them (every drive within its
# torque-speed envelope without saturating, and within its speed limit, at every payload)
# and to a settled stop (`settled`: the tool error no longer moving at the end of each dwell,
# no limit cycle).
#
# Servo tuning max_bandwidth: for each design the fastest servo at which the closed loop
# stays within its drives at every payload, found by a search on the batch engine
# (optimisation/tuning.py); each drive's chosen bandwidth, ceiling, resonance and gains, and
# the limit that set w (bandwidth_limit), are columns of cases.csv.
#
# What sets w: each design's own physics, not an assumption.  Each drive's ceiling is
# min(2 pi 500 Hz / 20, omega_R,i / r) with omega_R,i that drive's own first resonance
# sqrt(k / J) on this design (models/resonance.py: the preset's oil column,
# stiffness_N_m_per_rad, in series with its link tube's bending, over the largest inertia the
# drive moves on the cycle with 10 kg), and every drive runs at the same share alpha <= 1 of
# its own ceiling, alpha as high as the drives' limits allow.  A heavier arm has the lower
# resonances and so the slower servo: at the ceiling Kp_i = M_i w_i^2 <= J_i omega_R,i^2 / r^2
# = k_i / r^2 (M_i, the model's inertia without payload, is at most J_i), bounded by the
# axis's own stiffness k_i whatever the arm's mass, so a heavier design gets no stiffer servo
# for free (Kp_i still rises with the arm's mass as the payload's share of J_i falls: across
# this box's designs at their ceilings by 1.4-1.5x, where one assumed resonance gave 1.8-2.3x).
# No assumption that is the same for every design sets an objective: r is a rule applied to
# each design's own resonances.
#
# r = 2: J. J. Craig, Introduction to Robotics: Mechanics and Control, 3rd ed. (2005), section
# 9.9 "Unmodeled flexibility": the rule of thumb for a manipulator joint servo, closed-loop
# natural frequency omega_n <= omega_res / 2.  (The library's default, r = 3, is Slotine and
# Li's stricter third, 1991, section 7.3; studies/trallfa_counterweight_resonance.yaml runs
# this box with it and finds no feasible design.)  Under the preset's oil columns the waist's
# resonance is 16-25 rad/s, the shoulder's 31-55 and the elbow's 31-44, so the ceilings are
# 8.1-12.3, 15.7-27.3 and 15.3-21.8 rad/s; most designs with a servo run at their ceilings
# (bandwidth_limit resonance), the others at alpha 0.22-0.92 (drive_limits), and the settled
# errors on the front are 24-35 mm (a stiffer drive, the oil columns being assumptions, is
# what would buy accuracy).  A few designs with a servo do not settle in the dwells; a design
# without one is infeasible, not failed: here every one is bound by the shoulder's torque
# (binding_*, graded by drive_limit_violation).
#
# Pace fixed (evaluation.pace, the default): every design runs the same planned cycle, as the
# machining cell's cycle time is a requirement, not a result; a design whose drives cannot
# make it fails the drive limits.  studies/trallfa_counterweight_pace.yaml asks the other
# question: how fast each design's own drives could run the cycle.
#
# Search: the 125-case grid, then NSGA-II for 20 generations of 32 (640 cases), seeded.
# After the search, 10 of the front's designs are run again on the Drake engine, the
# reference physics (verification.csv): the knee, each objective's best and the designs
# farthest from those, spread along the front (verification.max_designs).  A front of
# 100-200 designs verified whole would cost 5-10 minutes of Drake for a check whose answer
# (agreement to about 1e-9) does not change along the front.
name: trallfa_counterweight
description: >-
  Counterweight mass and distance and third-link mass for the trallfa arm on the
  machining-cell cycle, in closed loop at the best servo each design's drives allow:
  coupling, settled positional error under a 0-10 kg payload, peak power.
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
    # Each drive's ceiling is half of its own first resonance (Craig 2005, section 9.9); no
    # resonance assumed for every design (structural_resonance_rad_per_s is not given).
    resonance_ratio: 2.0
    # The preset's oil columns put the waist's ceiling near 8-12 rad/s, so a 10 rad/s floor
    # would leave some designs no servo at all: the floor is the project's default 2 rad/s,
    # and the settled error says what a slow servo costs.  Bisection until the bracket is
    # within 1 % (bandwidth_tolerance, the default).
    min_bandwidth_rad_per_s: 2.0
    bisection_steps: 4
    damping_ratio: 1.0
    model_payload: none             # the controller's model carries no payload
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
sampler: {kind: grid, seed: 0}       # 5 x 5 x 5 = 125 cases
optimiser: {kind: nsga2, population: 32, generations: 20, seed: 4}   # 640 cases, 32 a batch
# The reference on every plot: the preset as it is, which carries no counterweight.
baseline: {label: no counterweight, overrides: {counterweight.mass_kg: 0.0}}
verification: {designs: front, max_designs: 10, tolerance: 0.01}
outputs: {plots: true, report: true, animation: true}
