# The Shadow Hand alone, forearm welded to the world (independent J1/J2).
directives:
- add_model:
    name: shadow_hand
    file: package://drake_vmc/shadow_hand/shadow_hand_right.urdf
- add_weld:
    parent: world
    child: shadow_hand::rh_forearm
