# Claim 7 (sections 1-2, Figure 1): with independent joint servos moving point to point
# (uncoordinated), the tool path between set-points is not controlled and changes with the
# servo gains; coordinated motion follows a predictable path.  One move of the machining
# cell, uncoordinated and simultaneous (coordinated in time) schedules, closed loop with the
# paper's PD servos + gravity table at several gains; tool paths against the Cartesian
# straight line.  `armopt run studies/paper/coordinated_motion.yaml`
name: coordinated_motion
description: tool paths of one move against servo gain, uncoordinated and time-coordinated
analysis: coordinated_motion
cases:
  - {design: trallfa, task: machining_cell}
  - {design: puma560, task: machining_cell_puma560}
parameters:
  move: [chuck, measuring_station]      # set-point names in each preset's task
  settle_s: 2.0                         # dwell at the end of the move (the low gains settle)
  payload_kg: 0.0                       # empty gripper: the gravity table is exact
  profile: trapezoid
  gains_rad_per_s: [3.0, 6.0, 15.0]     # uniform servo natural frequencies (damping ratio 1)
  mixed_gains_rad_per_s:                # waist / shoulder / elbow: Figure 1's unequal gains
    - [3.0, 15.0, 15.0]
    - [15.0, 3.0, 3.0]
  comparison_controller: computed_torque   # model-based: the path no longer depends on gain
  waist_limit_scales: [0.5, 2.0]        # the waist's speed x k, acceleration x k^2 (plan only)
  arc_points: 400                       # arc-length resampling for the RMS distance
quick: {gains_rad_per_s: [3.0, 15.0], mixed_gains_rad_per_s: [[3.0, 15.0, 15.0]], waist_limit_scales: [0.5]}
