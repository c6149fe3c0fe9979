# The default trial (the README's main job): a medium wrap planned on a
# 2.5 cm x 12 cm cylinder and validated on that cylinder, standing on a
# table; the UR10e brings the Shadow Hand from a pre-grasp 12 cm back to
# the grasp along a guarded straight path, the hand closes on it, the arm
# lifts it 10 cm and holds it for 5 s. Every field not given keeps its default
# (drake_vmc.station.scenario.ValidationScenario).
primitive:
  kind: cylinder
  radius: 0.025
  length: 0.12
grasp_type: medium_wrap
object:
  kind: primitive
  X_PO:
    translation: [0.0, 0.0, 0.0]
    rotation: !Rpy { deg: [0.0, 0.0, 0.0] }
support:
  kind: auto
  height: 0.2
  primitive_position: [0.75, 0.0]
hand_reference: plan
validation:
  time_step: 0.0085
  lift_height: 0.10
  hold_time: 5.0
