# UR10e on the world origin with the coupled Shadow Hand on its flange.
# Flange -> forearm rpy (pi/2, pi, pi/2), no offset, as the published setup.
directives:
- add_model:
    name: ur10e
    file: package://drake_vmc/ur10e/ur10e.urdf
- add_weld:
    parent: world
    child: ur10e::base_link
- add_model:
    name: shadow_hand
    file: package://drake_vmc/shadow_hand/shadow_hand_right_coupled.urdf
- add_weld:
    parent: ur10e::flange
    child: shadow_hand::rh_forearm
    X_PC:
      rotation: !Rpy { deg: [90.0, 180.0, 90.0] }
