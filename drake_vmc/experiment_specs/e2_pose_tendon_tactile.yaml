# E2 pose robustness with both hand options: the tendon-coupled fingers
# (finger_coupling tendon) and the grasp that feels (hand_reference
# online_tactile): each planning size on its own primitive moved along or turned
# about three axes of the primitive frame, both signs, to past the
# published ranges (translations m, rotations deg; 378 trials). Wrap: the
# cylinder's axis is z (vertical), x and y horizontal; sphere and box: y
# vertical, the box's thin axis x and its horizontal face axis z.
name: e2_pose_tendon_tactile
kind: pose
methods: [vmc]
axes:
  medium_wrap: [x, y, rx]
  power_sphere: [x, y, z]
  lateral_pinch: [z, rx, ry]
translations: [0.005, 0.01, 0.02, 0.03, 0.04, 0.05, 0.06]
rotations: [5, 10, 20, 30, 45, 60, 80]
hand_reference: online_tactile
finger_coupling: tendon
