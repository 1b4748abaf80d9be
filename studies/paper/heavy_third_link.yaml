# Claim 2 (abstract, section 5): "the third link should be heavily built to offset the gripper
# loading effect".  Link-3 mass swept (uniform density change) with its counterweight
# re-balanced for the empty gripper; each design carries several payloads that the
# controller's model does not hold (pd_gravity_table, model_payload none).  Settled error
# (static rest pose; closed loop at a few masses), error along the task, trallfa's tube
# deflection, peak power and energy per cycle, the drives' torque limits; with gains tuned
# per design (Kp = M omega^2) and with the base design's gains fixed: the confound (with fixed
# gains a balanced link cannot change the payload's static torque; with a fixed bandwidth the
# error falls as 1/Kp whether or not the drives can deliver it).  The test: each design's own
# max_bandwidth servo (the largest w, up to the ceiling, whose closed loop stays within every
# drive's limits for every payload of its range; batch engine) and the payload's closed-loop
# error at it; and the relative reading (the payload's relative change of the arm's inertia
# and coupling, closed form).
# `armopt run studies/paper/heavy_third_link.yaml`
name: heavy_third_link
description: link-3 mass against the payload's positional error, power and energy
analysis: heavy_third_link
cases:
  - {design: trallfa, task: machining_cell}
  - {design: puma560, task: machining_cell_puma560}
parameters:
  # multiples of the preset's link-3 mass (trallfa 7.4 kg, PUMA 6.05 kg): dense, perfect-tracking fidelity
  mass_factors: [0.25, 0.5, 0.75, 1.0, 1.25, 1.5, 1.75, 2.0, 2.25, 2.5, 2.75, 3.0, 3.25, 3.5, 3.75, 4.0]
  closed_loop_factors: [0.5, 1.0, 1.5, 2.0, 3.0]   # confirmed by closed-loop simulation
  payloads_kg:                     # the gripper loads (kg); the PUMA's scaled to its size
    trallfa: [0.0, 2.5, 5.0, 10.0]
    puma560: [0.0, 1.0, 2.0, 4.0]
  balance_payload_kg: 0.0          # the counterweight balances the empty gripper (c3 = 0)
  # "stops paying": adding step_factor x the preset mass cuts the settled error by less than
  # min_error_reduction while the peak power rises by more than max_power_rise
  step_factor: 1.0
  min_error_reduction: 0.10
  max_power_rise: 0.10
  # max_bandwidth: link-3 masses (x preset) and payload ranges 0..P, each range tuned on its own
  bandwidth_factors: [0.5, 0.75, 1.0, 1.25, 1.5, 1.75, 2.0, 2.25, 2.5]
  bandwidth_payloads_kg:
    trallfa: [0.0, 2.5, 5.0, 10.0]
    puma560: [0.0, 1.0, 2.5, 4.0]      # 2.5 kg: the PUMA 560's rated payload
  headline_payload_kg: {trallfa: 10.0, puma560: 2.5}
  # Each drive's ceiling = min(2 pi 500 Hz / 20 = 157 rad/s, omega_R,i / r), omega_R,i each
  # design's OWN first resonance of drive i (models/resonance.py: its drive stiffness, from
  # the preset, in series with the link's bending, over the largest inertia it moves on the
  # task with the range's heaviest payload), so a heavier link 3 lowers its own ceiling.
  # r = 2: J. J. Craig, Introduction to Robotics: Mechanics and Control, 3rd ed. (2005),
  # section 9.9 "Unmodeled flexibility": keep a joint servo's natural frequency at or below
  # half the lowest unmodelled structural resonance (the library default is 3, Slotine and
  # Li 1991 section 7.3).  null: no one assumed resonance (before: 100 rad/s for every
  # design and both presets, a 50 rad/s ceiling); a number here is that labelled override.
  resonance_ratio: 2.0
  structural_resonance_rad_per_s: null
  bandwidth_tolerance: 0.01        # the search's bracket within 1 % (the library default)
  relative_payload_kg: {trallfa: 10.0, puma560: 2.5}
  relative_grid: 25
quick:
  mass_factors: [0.5, 1.0, 2.0]
  closed_loop_factors: [1.0, 2.0]
  payloads_kg: {trallfa: [0.0, 10.0], puma560: [0.0, 4.0]}
  bandwidth_factors: [0.5, 1.0, 2.0]
  bandwidth_payloads_kg: {trallfa: [0.0, 5.0], puma560: [0.0, 2.5]}
  headline_payload_kg: {trallfa: 5.0, puma560: 2.5}
  relative_grid: 9
