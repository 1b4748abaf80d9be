# Machining-cell loading cycle (the paper's application, section 1): pick a part at the
# lathe chuck, show it to a measuring station, place it on a fixture, return to the chuck.
# Laid out for the trallfa preset (shoulder 0.90 m above the floor, reach 1.8 m from the
# shoulder); positions are the tool point in the world frame, with the waist axis at the origin.
name: machining_cell
description: chuck -> measuring station -> fixture -> chuck
cyclic: true
setpoints:
  - name: chuck                    # lathe chuck, in front of the arm and slightly to the right
    position_m: [1.45, -0.35, 0.85]
    elbow: up
    dwell_s: 1.0                   # close the gripper, chuck opens
  - name: measuring_station        # gauge on the left
    position_m: [0.35, 1.25, 0.75]
    elbow: up
    dwell_s: 2.0                   # probe the part
  - name: fixture                  # pallet fixture behind and to the left
    position_m: [-0.90, 0.95, 0.55]
    elbow: up
    dwell_s: 1.0                   # release
