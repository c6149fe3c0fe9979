# E2 with the error in the pose estimate (e2_pose_estimate) and the
# references streamed by the online planner whose primitive moves to where
# the hand touches the object (hand_reference online_tactile; 378 trials).
name: e2_pose_estimate_tactile
kind: pose
methods: [vmc]
axes:
  medium_wrap: [x, y, rx]
  power_sphere: [x, y, z]
  lateral_pinch: [z, rx, ry]
translations: [0.005, 0.01, 0.02, 0.03, 0.04, 0.05, 0.06]
rotations: [5, 10, 20, 30, 45, 60, 80]
pose_error: estimate
hand_reference: online_tactile
