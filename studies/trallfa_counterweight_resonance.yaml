# The default study's box (studies/trallfa_counterweight.yaml) under the strict resonance
# rule: each drive's servo ceiling a third of its own first resonance (r = 3, the library's
# default; Slotine and Li 1991, Applied Nonlinear Control, section 7.3), where the default
# study uses half (r = 2; Craig 2005, section 9.9).  How heavy should the third link be, and
# where and how heavy its counterweight?  The paper's question (Hou, DeSilva and Wright 1980,
# section 5), asked of the trallfa preset on the machining-cell cycle with the decoupled-waist
# schedule, in closed loop on the batch engine, every design with the best servo its own
# drives allow.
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
# stays within its drives at every payload, found by a bisection on the batch engine
# (optimisation/tuning.py); each drive's chosen bandwidth and gains are columns of cases.csv.
# What sets w: each drive's own ceiling min(2 pi 500 Hz / 20, omega_R,i / 3), omega_R,i that
# drive's first resonance sqrt(k / J) (models/resonance.py): its oil column (the preset's
# stiffness_N_m_per_rad) in series with its link tube's bending, over the largest inertia it
# moves on the cycle with 10 kg (Slotine and Li 1991, section 7.3: a third of the lowest
# unmodelled resonance); every drive at the same share alpha of its own ceiling, alpha as
# high as the drives' limits allow.  A heavier arm has the lower resonances and so the slower
# servo: at the ceiling Kp_i = M_i w_i^2 <= k_i / r^2, bounded by the axis's own stiffness
# whatever the arm's mass, so a heavier design gets no stiffer servo for free.  No resonance
# is assumed for every design; the default study differs only in r.
#
# Under the preset's assumed oil columns the waist's resonance (16-25 rad/s) caps its w at
# 5.4-8.2 rad/s and the shoulder's and elbow's (31-55 rad/s) theirs at 10-18 rad/s.  With
# every drive at its ceiling no design stays within its drives, so the designs with a servo
# run at alpha 0.29-0.50, within their drives but settling nowhere within the dwells (settled
# errors 207-442 mm); the others (no alpha within the drives) are bound by the shoulder's
# torque or the waist's speed.  So this strict variant has no feasible design (0 of 221): its
# rows say, per design, each drive's resonance, ceiling and w, the limit that set it, and for
# a design with no servo the binding drive, payload and time (binding_*), graded
# (drive_limit_violation).  At r = 2 most of the default study's designs with a servo run at
# their ceilings and settle (121 of its 221 cases feasible); under r = 3 a stiffer drive (the
# oil columns are assumptions) is what this box asks for.
#
# Pace fixed (evaluation.pace, the default): every design runs the same planned cycle, as the
# machining cell's cycle time is a requirement, not a result; a design whose drives cannot
# make it fails the drive limits.  studies/trallfa_counterweight_pace.yaml asks the other
# question: how fast each design's own drives could run the cycle.
#
# After the search, the front's designs are run again on the Drake engine (verification.csv).
name: trallfa_counterweight_resonance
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
    # resonance_ratio: the default 3 (Slotine and Li).  The preset's oil columns put the
    # waist's ceiling near 5-8 rad/s (the softest axis with the most inertia), so every
    # drive's floor is the project's default 2 rad/s, as in the default study; the settled
    # error says what a slow servo costs.  Bisection until the bracket is within 1 %
    # (bandwidth_tolerance).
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
optimiser: {kind: nsga2, population: 32, generations: 3, seed: 4}   # 96 cases, 32 a batch
# The reference on every plot: the preset as it is, which carries no counterweight.
baseline: {label: no counterweight, overrides: {counterweight.mass_kg: 0.0}}
verification: {designs: front, tolerance: 0.01}
outputs: {plots: true, report: true, animation: true}
