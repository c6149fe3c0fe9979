# E2 pose robustness with the error in the pose estimate: each planning
# size on its own primitive, the object on its support as placed and the
# primitive the plan is made on off by the inverse of e2_pose's errors, so
# that the object is moved along or turned about three axes of that
# primitive's frame, both signs, as in e2_pose (translations m, rotations
# deg; 378 trials). Wrap: the cylinder's axis is z (vertical), x and y
# horizontal; sphere and box: y vertical, the box's thin axis x and its
# horizontal face axis z.
name: e2_pose_estimate
kind: pose
methods: [vmc]
axes:
  medium_wrap: [x, y, rx]
  power_sphere: [x, y, z]
  lateral_pinch: [z, rx, ry]
translations: [0.005, 0.01, 0.02, 0.03, 0.04, 0.05, 0.06]
rotations: [5, 10, 20, 30, 45, 60, 80]
pose_error: estimate
