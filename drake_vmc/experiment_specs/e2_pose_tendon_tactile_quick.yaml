# E2, quick, with both hand options: the middle plans, one axis each (6 trials).
name: e2_pose_tendon_tactile_quick
kind: pose
methods: [vmc]
plan_sizes: [cylinder_2.5, sphere_3.75, box_1.25]
axes:
  medium_wrap: [x]
  power_sphere: [x]
  lateral_pinch: [rx]
translations: [0.01]
rotations: [10]
hand_reference: online_tactile
finger_coupling: tendon
