# Claim 6 (section 2): rival control strategies -- the paper's PD servo with a gravity table,
# computed torque, sliding mode ("intrinsically insensitive to the unit's parameter variations")
# and model-reference adaptive control (adapting to "the inertial properties of the objects being
# manipulated").  Closed-loop machining cycle on the batch engine (Drake re-runs a subset),
# controllers' models without payload.  Every law tuned by max_bandwidth within the same drives;
# robustness to errors of the simulated arm (the controller's model nominal), the old belief
# error beside it; sliding mode's switching gain from the disturbance bound, the old fractions
# beside; MRAC against the PD servo at its final adapted gains; runs that did not settle (a
# limit cycle, or still approaching) or left their drive limits are listed, not ranked.
# `armopt run studies/paper/rival_controllers.yaml`
name: rival_controllers
description: four controllers tuned within the same drives - error, plant errors, power, chattering
analysis: rival_controllers
cases:
  - {design: trallfa, task: machining_cell}
  - {design: puma560, task: machining_cell_puma560}
parameters:
  controllers: [pd_gravity_table, computed_torque, sliding_mode, mrac]
  payloads_kg:                  # per preset (the label is the design file's name)
    trallfa: [0.0, 2.5, 5.0, 10.0]
    puma560: [0.0, 1.0, 2.0, 4.0]
  # max_bandwidth's ceiling, per drive: min(2 pi 500 Hz / 20 = 157 rad/s, omega_R,i / r),
  # omega_R,i the preset's OWN first resonance of drive i (models/resonance.py: the drive
  # stiffness the preset gives, in series with the link's bending, over the largest inertia
  # it moves on the cycle with the heaviest payload).  r = 2: J. J. Craig, Introduction to
  # Robotics: Mechanics and Control, 3rd ed. (2005), section 9.9 "Unmodeled flexibility":
  # a joint servo's natural frequency at or below half the lowest unmodelled structural
  # resonance (the library default is 3, Slotine and Li 1991 section 7.3).  null: no one
  # assumed resonance (before: 100 rad/s on both presets, a 50 rad/s ceiling for every
  # drive); a number here is that labelled override, one resonance for every drive.
  resonance_ratio: 2.0
  structural_resonance_rad_per_s: null
  bandwidth_tolerance: 0.01     # the search's bracket within 1 % (the library default)
  link3_mass_scales: [0.8, 1.2]     # plant errors: link-3 mass (its inertia scales with it)
  friction_scales: [0.5, 1.5]       # every drive's viscous and Coulomb friction
  gripper_mass_scales: [0.8, 1.2]
  inertia_errors: [-0.2, 0.2]       # belief errors of the model's link-3 inertia (beside)
  sliding_room_fraction: 0.7071067811865476   # sliding mode beside: each drive at ceiling / sqrt 2
  sliding_fractions: [0.02, 0.005]  # the old switching fractions ("before")
  adaptation_controllers: [pd_gravity_table, mrac]
  drake_check: [mrac]          # re-run on the Drake diagram at the heaviest payload
  schedule: decoupled_waist
  setpoints: 0                  # 0: the whole cycle
  dwell_s: null                 # null: the task's dwell times
  settle_s: 0.5                 # chattering: a dwell counts as settled this long after arrival
  smoothing_s: 0.05             # high-frequency torque: torque minus its 50 ms moving average
  cycles: 2                     # cycles run back to back for the adaptation check
  log_period_s: 0.002           # the controller's period: every zero-order-hold torque logged
quick:
  dwell_s: 1.0                  # shorter dwells
  inertia_errors: [0.2]
  setpoints: 2                  # one move and its dwell
  payloads_kg: {trallfa: [0.0, 10.0], puma560: [0.0, 4.0]}
  drake_check: []
