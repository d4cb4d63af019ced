# A small gripper: opens to 50 mm, stiffer pads.
max_opening: 0.05
finger_half_extents: [0.008, 0.005, 0.03]
finger_friction: 0.3
clearance: 0.005
