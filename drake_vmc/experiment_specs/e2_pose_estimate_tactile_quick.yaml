# E2 with the error in the pose estimate and the tactile online planner,
# quick: the middle plans, one axis each, one magnitude (6 trials).
name: e2_pose_estimate_tactile_quick
kind: pose
methods: [vmc]
plan_sizes: [cylinder_2.5, sphere_3.75, box_1.25]
axes:
  medium_wrap: [rx]
  power_sphere: [x]
  lateral_pinch: [rx]
translations: [0.01]
rotations: [20]
pose_error: estimate
hand_reference: online_tactile
