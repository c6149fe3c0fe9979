# E4: the static-pose baseline on the E1 and E2 cases (the same
# object sets, axes and magnitudes; 459 trials); the report compares it
# with the VMC records of the E1 and E2 results given beside it.
name: e4_baseline
kind: size
also: pose
methods: [baseline]
axes:
  medium_wrap: [x, y, rx]
  power_sphere: [x, y, z]
  lateral_pinch: [z, rx, ry]
translations: [0.005, 0.01, 0.02, 0.03, 0.04, 0.05, 0.06]
rotations: [5, 10, 20, 30, 45, 60, 80]
