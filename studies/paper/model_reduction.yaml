# Claim 5 (section 4): the reduced models -- gravity compensated (4)-(6), decoupled waist (7)-(9),
# X variables (10)-(12), balanced (13)-(15) -- "cut down the cost of computer simulation".
# (a) error of each model against the Drake plant under the same joint torques (logged from a
# closed-loop pd_gravity_table run): accelerations along the logged states (the primary
# measure), and open-loop replays over short fixed windows from logged states (bounded; the
# whole-stretch replay is kept as drift, context only); unbalanced and balanced (c3 = 0)
# designs, decoupled and simultaneous schedules.  The decoupled models (7)-(12) and the balanced
# (13)-(15) are scored where their assumption holds (theta1' = 0 while the arm moves alone; c3 = 0
# too for (13)-(15)), their error elsewhere reported apart.  (b) cost like for like: every model
# in numpy (models/paper.py) against the full model (1)-(3); the Drake plant as context only.
# `armopt run studies/paper/model_reduction.yaml`
name: model_reduction
description: accuracy and cost of the paper's reduced models against the Drake plant
analysis: model_reduction
cases:
  - {design: trallfa, task: machining_cell}
  - {design: puma560, task: machining_cell_puma560}
parameters:
  payload_kg: 0.0               # carried and balanced by the counterweight of the balanced variant
  schedules: [decoupled_waist, simultaneous]
  controller: pd_gravity_table  # the closed loop that supplies states and torques
  setpoints: 0                  # 0: the whole cycle
  timing_repeats: 4000          # single-state evaluations timed per model
  batch_states: 4096            # states per vectorised call
  batch_trajectories: 256       # trajectories integrated together in the batched replay
  timing_span_s: 1.0            # simulated seconds of the timed replays (from the longest move)
  waist_rate_threshold: 0.02    # theta1' = 0 holds where |theta1'| <= 2 % of the peak planned waist rate
  replay_horizon_steps: 50      # scored replay: 50 controller periods (0.1 s at 500 Hz) ...
  replay_stride_steps: 25       # ... started every 25 periods through each stretch of motion
# quick (the tests): the accuracy of the full study on two set-points; the timings only
# reported (tests never time), so their blocks are short.
quick: {setpoints: 2, timing_repeats: 100, batch_states: 128, batch_trajectories: 8, timing_span_s: 0.05}
