"""drake_vmc: robust dexterous grasps by virtual model control, on Drake.

Frame key, followed by every module (Drake's monogram notation: ``X_AB`` is
the pose of frame B in frame A, ``p_AQ`` the position of point Q in A):

- **W** the world of the validation station (z up; the UR10e base on z = 0).
- **B** the UR10e base (``ur10e::base_link``); **F** its flange.
- **H** the hand base, ``rh_forearm``: the root frame of the Shadow Hand
  model (the palm faces H's −y, the fingers point along H's +z, the thumb
  is on H's +x side).
- **C** the palm body, ``rh_palm`` (slip is measured relative to it).
- **P** the primitive the grasp is planned on (its centre; a cylinder's axis
  is P's z; a flat box's edges are along P's x, y, z). P is the world of
  the virtual mechanism: the virtual hand is welded at ``X_PH``.
- **O** the real object being grasped. ``X_PO`` is the error between what
  the planner believed and what is there (identity: the object is the
  primitive, where it was believed to be).
- **Q** an interconnection point of the virtual hand; **T** its terminal on
  the primitive surface.
- **D** a depth camera (``perception``; +z forward, +x right, +y down, as
  Drake's ``RgbdSensor`` names it).

Modules: ``primitives``, ``grasps`` (grasp types, Table I parameters, the
primitive-grasp pairing), ``robots`` (models, joint order, the J1/J2
coupling rule), ``hand_points``, ``forces``, ``virtual_object``,
``virtual_interface``, ``hand_dynamics``, ``placement``, ``planner``,
``settling`` (the settling as an energy minimum), ``plan`` (the plan
record), ``plan_diagnostics``, ``visualization``, ``plots``, ``objects``
(real objects), ``station`` (``MakeValidationStation``), ``scenario``,
``arm_ik``, ``arm_motion``, ``object_contact``, ``verdict`` (``judge``),
``trial`` (``validate_grasp``), ``fitting`` (``fit_primitive``),
``mesh_grasp``, ``perception`` (depth cameras, ``grasp_unknown_object``),
``baseline``, ``experiments``, ``sweep``, ``report``, ``cli``.
"""

__version__ = "0.1.0"
