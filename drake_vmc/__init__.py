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
- **E** the primitive where the hand's touch puts it (``station.tactile``;
  ``X_PE`` is the planner's ``primitive_pose`` input).
- **D** a depth camera (``perception``; +z forward, +x right, +y down, as
  Drake's ``RgbdSensor`` names it).

Packages by layer, each importing only from those before it:

- ``common``: shape primitives, grasp types and Table I parameters, the
  robot models and the J1/J2 coupling, Meshcat helpers.
- ``vmc``: the virtual mechanism (``virtual_object``, ``virtual_interface``,
  ``hand_dynamics`` LeafSystems), hand placement, ``MakeGraspPlanner``,
  ``plan_grasp``, the settling and the ``GraspPlan`` record.
- ``station``: scenarios, fixtures, object placement, the arm's IK and
  guarded motion, ``MakeValidationStation``, the contact sensor, the trial
  and its verdict.
- ``objects``: meshes, primitive fitting, rims, the presentation registry
  (``candidates``), the scoring terms (``scoring``) and the choice among
  a mesh's candidates (``choice``).
- ``perception``: depth cameras, the cloud they see, the choice among its
  fits (``cloud_choice``), ``grasp_unknown_object``.
- ``experiments``: experiment specs, the sweep, the baseline, the report.
- ``cli``: the ``drake-vmc`` command.

The public API is importable from here (``from drake_vmc import
plan_grasp``), each name loaded on first use.
"""

__version__ = "0.1.0"

# Public name -> the module that defines it (loaded on first use, so that
# ``import drake_vmc`` stays cheap).
_PUBLIC = {
    "Cylinder": "drake_vmc.common.primitives",
    "Sphere": "drake_vmc.common.primitives",
    "FlatBox": "drake_vmc.common.primitives",
    "GraspType": "drake_vmc.common.grasps",
    "GraspParams": "drake_vmc.common.grasps",
    "MakeGraspPlanner": "drake_vmc.vmc.planner",
    "PlanningError": "drake_vmc.vmc.planner",
    "PlannerConfig": "drake_vmc.vmc.planner_config",
    "plan_grasp": "drake_vmc.vmc.planning",
    "GraspPlan": "drake_vmc.vmc.plan",
    "ValidationScenario": "drake_vmc.station.scenario",
    "ValidationConfig": "drake_vmc.station.scenario",
    "SupportSpec": "drake_vmc.station.scenario",
    "ObjectSpec": "drake_vmc.station.scenario",
    "PrimitiveSpec": "drake_vmc.station.scenario",
    "load_scenario": "drake_vmc.station.scenario",
    "default_scenario": "drake_vmc.station.scenario",
    "MeshObject": "drake_vmc.station.real_objects",
    "resolve_station": "drake_vmc.station.setup",
    "MakeValidationStation": "drake_vmc.station.station",
    "run_trial": "drake_vmc.station.trial",
    "validate_grasp": "drake_vmc.station.trial",
    "GraspOutcome": "drake_vmc.station.verdict",
    "Reason": "drake_vmc.station.verdict",
    "judge": "drake_vmc.station.verdict",
    "fit_primitive": "drake_vmc.objects.fitting",
    "fit_mesh": "drake_vmc.objects.meshes",
    "present_object": "drake_vmc.objects.choice",
    "choose": "drake_vmc.objects.choice",
    "Presentation": "drake_vmc.objects.candidates",
    "register_presentation": "drake_vmc.objects.candidates",
    "grasp_mesh": "drake_vmc.objects.mesh_grasp",
    "CameraConfig": "drake_vmc.perception.cameras",
    "grasp_unknown_object": "drake_vmc.perception.unknown_object",
    "plan_static_grasp": "drake_vmc.experiments.baseline",
    "run_sweep": "drake_vmc.experiments.sweep",
    "write_report": "drake_vmc.experiments.report",
}

__all__ = sorted(_PUBLIC)


def __getattr__(name: str):
    if name in _PUBLIC:
        import importlib

        value = getattr(importlib.import_module(_PUBLIC[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'drake_vmc' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_PUBLIC))
