# E4, quick: both methods on the middle primitives, exact and 1 cm / 10 deg
# off (18 trials).
name: e4_baseline_quick
kind: size
also: pose
methods: [baseline, vmc]
plan_sizes: [cylinder_2.5, sphere_3.75, box_1.25]
object_sizes:
  cylinder: [0.025]
  sphere: [0.0375]
  box: [0.0125]
axes:
  medium_wrap: [x]
  power_sphere: [x]
  lateral_pinch: [rx]
translations: [0.01]
rotations: [10]
