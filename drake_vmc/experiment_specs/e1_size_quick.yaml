# E1, quick: the middle plans on three objects each (9 trials).
name: e1_size_quick
kind: size
methods: [vmc]
plan_sizes: [cylinder_2.5, sphere_3.75, box_1.25]
object_sizes:
  cylinder: [0.015, 0.025, 0.035]
  sphere: [0.03, 0.0375, 0.045]
  box: [0.0075, 0.0125, 0.0175]
