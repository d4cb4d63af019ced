# The default scene (what `binpick run` uses with no argument): 20 castings dropped into the bin,
# the light-section range finder 1 m above the floor, the arm on, and the paper's method
# (environment information from detected + possible objects).
# The bin is 0.50 x 0.40 m: in a 0.40 x 0.30 m bin twenty 70 x 40 x 110 mm castings cover the
# whole floor in one layer, and no straight-line pick was free even with ground-truth boxes (1
# pick in 6 trials, `--condition known`). fx = fy = 800 keeps the whole bin in the 640 x 480 image.
name: default
seed: 1
bin:
  inner_size: [0.50, 0.40, 0.20]
  wall_thickness: 0.01
objects:
  - model: ../models/casting/casting.yaml
    count: 20
camera:
  width: 640
  height: 480
  fx: 800
  fy: 800
  position: [0.0, 0.0, 1.0]
sensor:
  preset: light-section
drop:
  layout: heap
planning:
  condition: detected+possible
  arm: true
  # Finer turns of the approach about the jaw axis than the default (4 x 15 deg, not 2 x 20 deg):
  # 38 instead of 35 pick attempts over 16 trials in this dense bin, at 2.7 ms median planning.
  approach_rotations: 4
  approach_rotation_step: 0.26
loop:
  max_attempts: 40
  max_consecutive_failures: 3
  # A frame with no safe straight-line pick (parts tilted against a wall, standing on end) shakes
  # the bin and looks again. 16 trials at seed 1 (when shaking was added): without shaking 38 of
  # 320 castings were picked (every trial ended at such a frame), 20 shakes at 0.3 m/s 236 (1 bin
  # cleared), at 1 m/s 309 (10 bins cleared); with the later recognition, 1 m/s picks 299 in 318
  # attempts and clears 12 bins.
  max_shakes: 20
  shake_speed: 1.0
