# Claim 1 (section 5): with c3 = 0 (a counterweight) the model becomes linear, decoupled and
# constant-coefficient (eqs. 13-15).  Coupling, configuration variation and the elbow's static
# torque against counterweight mass, relative and parallelogram elbow, both presets; then the
# balanced arm with other payloads; then the waist's centrifugal torque on the arm's drives
# along the task (waist velocity metrics), as given and balanced, per schedule.
# `armopt run studies/paper/counterweight_balancing.yaml`
name: counterweight_balancing
description: coupling and variation of the mass matrix against counterweight mass
analysis: counterweight_balancing
cases:
  - {design: trallfa, task: machining_cell}
  - {design: puma560, task: machining_cell_puma560}
parameters:
  grid: 21                    # workspace nodes per axis (theta2 x theta3)
  masses: 31                  # counterweight masses in the sweep
  overshoot: 1.5              # sweep up to 1.5 x the balancing mass
  balance_payload_kg: 0.0     # the counterweight balances the empty gripper
  mismatch_kg: [2.0, 5.0, 10.0]
  # The waist's centrifugal coupling, which balancing leaves: the machining cycle with
  # perfect tracking under these schedules, as given and balanced.
  schedules: [simultaneous, decoupled_waist]
quick: {grid: 7, masses: 5}
