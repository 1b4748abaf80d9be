# Claim 5 (section 4): the reduced models -- gravity compensated (4)-(6), decoupled waist (7)-(9),
# X variables (10)-(12), balanced (13)-(15) -- "cut down the cost of computer simulation".
# (a) error of each model against the Drake plant under the same joint torques (logged from a
# closed-loop pd_gravity_table run): accelerations along the logged states, and an open-loop
# replay of each move from its logged start; unbalanced and balanced (c3 = 0) designs, decoupled
# and simultaneous schedules.  (b) time per derivative evaluation and per simulated second.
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
quick: {setpoints: 2, timing_repeats: 500, batch_states: 512, batch_trajectories: 32, timing_span_s: 0.2}
