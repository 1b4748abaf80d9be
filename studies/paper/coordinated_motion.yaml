# Claim 7 (sections 1-2, Figure 1): with independent joint servos moving point to point
# (uncoordinated), the tool path between set-points is not controlled and changes with the
# servo gains; coordinated motion follows a predictable path.  One move of the machining
# cell, uncoordinated and simultaneous (coordinated in time) schedules, closed loop with the
# paper's PD servos + gravity table at several gains; tool paths against the Cartesian
# straight line.  Beside it, Figure 1's own mechanism: step commands (each servo handed its
# set-point at once) against the time-coordinated planned profile, uniform and unequal
# per-axis gains, on the batch engine.  `armopt run studies/paper/coordinated_motion.yaml`
name: coordinated_motion
description: tool paths of one move against servo gain, uncoordinated, time-coordinated and step-commanded
analysis: coordinated_motion
cases:
  - {design: trallfa, task: machining_cell}
  - {design: puma560, task: machining_cell_puma560}
parameters:
  move: [chuck, measuring_station]      # set-point names in each preset's task
  settle_s: 2.0                         # dwell at the end of the move (the low gains settle)
  payload_kg: 0.0                       # empty gripper: the gravity table is exact
  profile: trapezoid                    # the planned profile (step commands run beside it)
  gains_rad_per_s: [3.0, 6.0, 15.0]     # uniform servo natural frequencies (damping ratio 1)
  mixed_gains_rad_per_s:                # waist / shoulder / elbow: Figure 1's unequal gains
    - [3.0, 15.0, 15.0]
    - [15.0, 3.0, 3.0]
  comparison_controller: computed_torque   # model-based: the path no longer depends on gain
  waist_limit_scales: [0.5, 2.0]        # the waist's speed x k, acceleration x k^2 (plan only)
  arc_points: 400                       # arc-length resampling for the RMS distance
  # Step commands against the planned profile (batch engine): uniform gains, and unequal
  # gains among servos stiff enough to track the plan (>= 9 rad/s)
  step_gains_rad_per_s: [3.0, 4.5, 6.0, 9.0, 12.0, 15.0]
  step_mixed_gains_rad_per_s:
    - [9.0, 15.0, 15.0]
    - [15.0, 9.0, 9.0]
    - [15.0, 15.0, 9.0]
    - [15.0, 9.0, 15.0]
quick:
  gains_rad_per_s: [3.0, 15.0]
  mixed_gains_rad_per_s: [[3.0, 15.0, 15.0]]
  waist_limit_scales: [0.5]
  step_gains_rad_per_s: [3.0, 12.0, 15.0]
  step_mixed_gains_rad_per_s: [[15.0, 15.0, 9.0]]
