"""Trial scenarios: everything a validation trial is made of, as kw-only
dataclasses loadable from YAML (``load_scenario``).

A scenario names the primitive the grasp is planned on, the grasp and its
parameters, the real object and its pose error ``X_PO``, the support, where
the hand references come from, and the planner and validation configs.
``drake_vmc/scenarios/default.yaml`` is the default (the README's main job).
Frames (the package key): W world, P the primitive, O the real object.
"""

# No `from __future__ import annotations`: yaml_load_typed reads the field
# types, which must not be strings.
import dataclasses
import importlib.resources
import math
from pathlib import Path

import numpy as np
from pydrake.common.schema import Transform
from pydrake.math import RigidTransform

from drake_vmc.common.checks import YamlLoadable, check_numeric_fields, load_yaml_config
from drake_vmc.common.grasps import GraspParams, GraspType, resolve_grasp_type
from drake_vmc.common.limits import MAX_OBJECT_MASS, check_range
from drake_vmc.common.primitives import Primitive, make_primitive
from drake_vmc.station.real_objects import MeshObject, RealObject
from drake_vmc.station.tactile import TactileConfig
from drake_vmc.vmc.closure_replay import FREE_WRIST_MODES
from drake_vmc.vmc.placement import default_params
from drake_vmc.vmc.planner_config import PlannerConfig

# m; an object farther than this from its planned pose on any axis is out
# of the UR10e's reach (1.3 m from its base).
MAX_REACH = 1.3
PRIMITIVE_KINDS = ("cylinder", "sphere", "box")
HAND_REFERENCES = ("plan", "plan_file", "online", "online_tactile", "input_port")
# The hand references that the planner streams from inside the station.
ONLINE_REFERENCES = ("online", "online_tactile")
ARM_REFERENCES = ("trajectory", "input_port")
FINGER_COUPLINGS = ("rigid", "tendon")
SUPPORT_KINDS = (
    "auto",
    "table",
    "post",
    "pedestal",
    "lying",
    "pedestal_top",
    "pedestal_flat",
)


def _sizes(owner: str, kind: str, radius, length, size) -> dict:
    """The constructor arguments of a ``kind`` primitive, or ValueError
    naming the missing field."""
    if kind == "cylinder":
        if radius is None or length is None:
            raise ValueError(f"{owner}: a cylinder needs radius and length (m)")
        return dict(radius=radius, length=length)
    if kind == "sphere":
        if radius is None:
            raise ValueError(f"{owner}: a sphere needs radius (m)")
        return dict(radius=radius)
    if size is None:
        raise ValueError(f"{owner}: a box needs size [x, y, z] (m)")
    return dict(size=tuple(size))


@dataclasses.dataclass(kw_only=True)
class PrimitiveSpec:
    """A primitive in YAML: kind and sizes (m)."""

    # "cylinder", "sphere" or "box".
    kind: str = "cylinder"
    # Radius (m) of a cylinder or sphere.
    radius: float | None = 0.025
    # Length (m) of a cylinder.
    length: float | None = 0.12
    # Full edge lengths [x, y, z] (m) of a box.
    size: list[float] | None = None

    def __post_init__(self):
        if self.kind not in PRIMITIVE_KINDS:
            raise ValueError(
                f"PrimitiveSpec.kind must be one of {', '.join(PRIMITIVE_KINDS)}, "
                f"got {self.kind!r}"
            )

    def make(self) -> Primitive:
        return make_primitive(
            self.kind,
            **_sizes("PrimitiveSpec", self.kind, self.radius, self.length, self.size),
        )

    @staticmethod
    def of(primitive: Primitive) -> "PrimitiveSpec":
        if primitive.kind == "box":
            return PrimitiveSpec(
                kind="box", radius=None, length=None, size=list(primitive.size)
            )
        return PrimitiveSpec(
            kind=primitive.kind,
            radius=primitive.radius,
            length=getattr(primitive, "length", None),
        )


@dataclasses.dataclass(kw_only=True)
class ObjectSpec:
    """The real object in YAML and its pose error relative to the primitive."""

    # "primitive" (the planned primitive itself), "cylinder", "sphere", "box"
    # (of the primitive's kind, sizes below or the primitive's) or "mesh".
    kind: str = "primitive"
    # Sizes (m) of a primitive object; None: the planned primitive's.
    radius: float | None = None
    length: float | None = None
    size: list[float] | None = None
    # A mesh object's file (.obj, .stl, .ply), in metres.
    mesh: str = ""
    # Mass (kg), in (0, limits.MAX_OBJECT_MASS]; None: density x volume.
    mass: float | None = None
    # A mesh's collision geometry: "mesh" (non-convex) or "hull".
    mesh_collision: str = "mesh"
    # Pose of the object in the primitive frame (identity: the object is
    # where the planner believed).
    X_PO: Transform = dataclasses.field(default_factory=Transform)

    def __post_init__(self):
        kinds = ("primitive",) + PRIMITIVE_KINDS + ("mesh",)
        if self.kind not in kinds:
            raise ValueError(
                f"ObjectSpec.kind must be one of {', '.join(kinds)}, got {self.kind!r}"
            )
        if self.mass is not None:
            if isinstance(self.mass, bool):
                raise ValueError(f"ObjectSpec.mass must be a number, got {self.mass!r}")
            check_range(
                "ObjectSpec.mass", self.mass, 0.0, MAX_OBJECT_MASS, "kg", lo_open=True
            )
        p = self.get_X_PO().translation()
        if not np.all(np.isfinite(p)) or np.abs(p).max() > MAX_REACH:
            raise ValueError(
                f"ObjectSpec.X_PO.translation must be within ±{MAX_REACH:g} m on "
                f"each axis (the UR10e's reach), got {np.round(p, 3).tolist()}"
            )
        if self.kind == "mesh" and not self.mesh:
            raise ValueError("ObjectSpec: a mesh object needs mesh (a file)")

    def make(self, primitive: Primitive) -> RealObject:
        """The real object, given the planned primitive."""
        if self.kind == "mesh":
            return MeshObject(
                path=self.mesh, mass=self.mass, collision=self.mesh_collision
            )
        if self.kind == "primitive" and (self.radius, self.length, self.size) == (
            None,
            None,
            None,
        ):
            return primitive
        kind = primitive.kind if self.kind == "primitive" else self.kind
        base = PrimitiveSpec.of(primitive) if kind == primitive.kind else None
        pick = lambda mine, theirs: mine if mine is not None else theirs  # noqa: E731
        return make_primitive(
            kind,
            **_sizes(
                "ObjectSpec",
                kind,
                pick(self.radius, base and base.radius),
                pick(self.length, base and base.length),
                pick(self.size, base and base.size),
            ),
        )

    def get_X_PO(self) -> RigidTransform:
        return self.X_PO.GetDeterministicValue()


@dataclasses.dataclass(kw_only=True)
class SupportSpec:
    """What the object rests on, and where."""

    # "auto" (by grasp: a table for the wrap, a post with a three-point
    # cradle for the sphere, a narrow pedestal for the pinch; "lying" for a
    # primitive_pose that lies, station.is_lying), "table", "post",
    # "pedestal" or "lying": the cylinder lies along y on a cradle under
    # each end (station.end_cradles) and is wrapped from the top
    # (station.hand_orientation); "pedestal_top": the pinch takes a box's
    # top edge from above, the box on edge on a pedestal narrower than it
    # (station.TOP_PINCH_SUPPORT); "pedestal_flat": the box lies flat on a
    # pedestal narrower than it, pinched at its edge, thumb on top
    # (station.FLAT_PINCH_SUPPORT). On a "table" (the tip pinch's "auto")
    # the power sphere and the tip pinch plan with it as a virtual plane
    # (setup.table_plane).
    kind: str = "auto"
    # Height of the support surface (m); the UR10e base is at z = 0.
    height: float = 0.2
    # Where the planned primitive's centre is put, (x, y) in W (m).
    primitive_position: list[float] = dataclasses.field(
        default_factory=lambda: [0.75, 0.0]
    )

    def __post_init__(self):
        if self.kind not in SUPPORT_KINDS:
            raise ValueError(
                f"SupportSpec.kind must be one of {', '.join(SUPPORT_KINDS)}, "
                f"got {self.kind!r}"
            )
        check_numeric_fields(
            self, negative_ok=("height",), skip=("kind", "primitive_position")
        )
        xy = list(self.primitive_position)
        if len(xy) != 2 or not all(
            isinstance(c, (int, float)) and abs(float(c)) < 10 for c in xy
        ):
            raise ValueError(
                "SupportSpec.primitive_position must be two finite coordinates "
                f"within 10 m (m), got {self.primitive_position!r}"
            )


@dataclasses.dataclass(kw_only=True)
class ValidationConfig(YamlLoadable):
    """The trial: physics, hand and arm control, phases and success criterion.

    Object: a 3D-printed part (PLA at ~20 % infill), density 400 kg/m³
    unless its mass is given, friction 0.6 against the pads' 1.0 (Drake
    combines them to 0.75). It is rigid hydroelastic (PLA is three orders of
    magnitude stiffer than the finger pads; a rigid mesh also needs no
    volume mesh, so any surface mesh works) and its supports and the floor
    are compliant (``support_modulus``). The finger pads are compliant at
    3e6 Pa, meshed at 16 mm (tools/generate_models.py): softer pads press
    the fingers into each other and into the object over many more contact
    polygons, at twice the cost, with the same verdicts.

    Hand control: joint PD (computed implicitly by SAP) as the reference's
    MuJoCo twin for the fingers, kp 2 N·m/rad (within its 1.2-2.5), kd 0.1,
    torque limit 0.9 N·m (our capsule-hand calibration: lower limits let
    larger objects slip). The arm and the hand carry their own links'
    weight, as the UR10e's controller and a gravity-compensated hand
    controller do (gravity off for their bodies; the object keeps it). The
    wrist, 30 N·m/rad, yields to the object: a stiff wrist lets the closing
    palm preload the object into its support, a preload that the lift
    releases as slip. The arm is position controlled with stiff gains.

    Grip margin (measured across the published object sizes, each middle
    plan on objects 1 cm smaller and larger): a position-controlled hand
    has only the plan's squeeze depth (``GraspParams.squeeze_depth``) as
    margin for a smaller object, and the squeeze turns into grip force
    through kp. The grasps' squeeze depths (``GraspParams.default``) were
    chosen from 9-26 mm sweeps: see there.
    """

    # Plant step (s), in (0, 0.02]: 8.5 ms, the largest at which the
    # planning sizes end as at a 4x finer step (larger steps change
    # verdicts of marginal objects).
    time_step: float = 0.0085
    # Finger / thumb joint PD gains (N·m/rad, N·m·s/rad), > 0.
    finger_kp: float = 2.0
    finger_kd: float = 0.1
    # Finger / thumb torque limit (N·m), > 0.
    finger_effort: float = 0.9
    # How a finger's J1 and J2 follow their one reference: "rigid" (J1
    # mimics J2, a coupler constraint: the published simulation's hand) or
    # "tendon" (the real hand's: one tendon drives J0 = J1 + J2 and a
    # spring splits it, so that a middle phalanx stopped on the object lets
    # the distal curl on round it: ``robots.tendon_reference_matrices``).
    finger_coupling: str = "rigid"
    # A digit that touches the object before it is caught holds where it
    # touched until the thumb (or the palm) and a finger both touch it
    # (``touch_hold.TouchHold``): a reflex of a hand that feels.
    touch_hold: bool = False
    # Wrist PD gains, > 0.
    wrist_kp: float = 30.0
    wrist_kd: float = 1.0
    # Arm joint PD gains, > 0.
    arm_kp: float = 2.0e4
    arm_kd: float = 1.0e3
    # Object density when no mass is given (kg/m³), > 0.
    object_density: float = 400.0
    # Object Coulomb friction (-), > 0.
    object_friction: float = 0.6
    # Hydroelastic modulus of the support (Pa), > 0: a rubber mat's 3 MPa
    # (a choice; the published setup does not say). On a stiffer support a
    # cylinder that the fingers draw towards the palm tips on its rim
    # instead of sliding, and turns in the hand as the lift takes it off.
    support_modulus: float = 3.0e6
    # Hunt-Crossley dissipation of the object (s/m), >= 0.
    object_dissipation: float = 5.0
    # Phases (s): the object settles on its support with the hand at its
    # pre-grasp pose, the arm moves the hand to the grasp pose, the fingers
    # close, the arm lifts, and holds. The object is placed at rest, so a
    # short settling is enough; a shorter approach or closure pushes light
    # objects harder.
    settle_time: float = 0.1
    approach_time: float = 1.0
    close_time: float = 2.0
    # Online references (the planner streams them in real time): the lift
    # starts after this long (s), > 0, when no plan tells how long the
    # closure lasts (the middle sizes' closures take 3.9-7.8 s).
    online_close_time: float = 10.0
    # A plan's closure is replayed with its digits re-timed to reach the
    # object together (closure_replay.closure_samples; the online planner
    # streams its references as computed).
    synchronous_closure: bool = True
    # How a replayed plan's free wrist (the power sphere's) moves
    # (closure_replay.FREE_WRIST_MODES): "replayed", as planned; "held", at
    # its preshape angle (the replica's turn, its way to settle about the
    # primitive, would press a supported object into its support and swing
    # it at the lift); "settled_first", at its settled angle from the start
    # (the palm turned first meets some balls with its open fingers before
    # they close: results/choice/README.md); "latched", replayed and, from
    # the lift on, held where the closure left it (wrist_latch.WristLatch).
    free_wrist: str = "replayed"
    # The references reach the settled grasp at the end of close_time; the
    # arm lifts this long (s), >= 0, later, when the fingers have closed:
    # position controlled through contact they lag their references and are
    # still closing when these stop. The slip is measured from the lift on.
    grip_settle_time: float = 0.25
    lift_time: float = 0.8
    hold_time: float = 5.0
    # The pre-grasp pose is this far (m), > 0, back from the grasp pose
    # along the approach direction ...
    approach_distance: float = 0.12
    # ... the direction (in the hand base frame H, normalised) in which the
    # hand moves to the grasp; empty: the grasp's (station.APPROACH_H).
    approach_direction: list[float] = dataclasses.field(default_factory=list)
    # The approach stops where the hand first presses on the object with
    # more than this force (N), > 0 (see arm_motion.GuardedArmTrajectory; a
    # large value makes the approach unguarded).
    approach_stop_force: float = 2.0
    # The robot (arm and hand) must stay at least this far (m), >= 0, from
    # the support along the approach and the lift, or the trial is
    # "unreachable".
    support_clearance: float = 0.002
    # Lift height (m), > 0.
    lift_height: float = 0.10
    # Success: the object rises by at least this fraction of the lift, in
    # (0, 1] ...
    rise_fraction: float = 0.9
    # ... moves at most this much relative to the palm from the end of the
    # closure to the end of the hold (m), and at the end does not touch its
    # support.
    slip_bound: float = 0.01
    # A failed trial whose object the approach moved by more than this (m)
    # is "pushed_away".
    push_tolerance: float = 0.01

    def __post_init__(self):
        check_numeric_fields(
            self,
            zero_ok=(
                "object_dissipation",
                "settle_time",
                "support_clearance",
                "grip_settle_time",
            ),
            skip=(
                "approach_direction",
                "synchronous_closure",
                "free_wrist",
                "finger_coupling",
                "touch_hold",
            ),
        )
        if self.finger_coupling not in FINGER_COUPLINGS:
            raise ValueError(
                "ValidationConfig.finger_coupling must be one of "
                f"{', '.join(FINGER_COUPLINGS)}, got {self.finger_coupling!r}"
            )
        if self.free_wrist not in FREE_WRIST_MODES:
            raise ValueError(
                "ValidationConfig.free_wrist must be one of "
                f"{', '.join(FREE_WRIST_MODES)}, got {self.free_wrist!r}"
            )
        for name in ("synchronous_closure", "touch_hold"):
            if not isinstance(getattr(self, name), bool):
                raise ValueError(
                    f"ValidationConfig.{name} must be true or false, "
                    f"got {getattr(self, name)!r}"
                )
        if self.rise_fraction > 1:
            raise ValueError(
                f"ValidationConfig.rise_fraction must be in (0, 1], got "
                f"{self.rise_fraction!r}"
            )
        d = self.approach_direction
        if d and not (
            len(d) == 3
            and all(isinstance(c, (int, float)) and math.isfinite(c) for c in d)
            and math.hypot(*d) > 1e-6
        ):
            raise ValueError(
                "ValidationConfig.approach_direction must be empty or three "
                "finite numbers, not all zero (a direction in the hand frame), "
                f"got {d!r}"
            )
        if self.time_step > 0.02:
            raise ValueError(
                f"ValidationConfig.time_step must be in (0, 0.02] s, got "
                f"{self.time_step!r}"
            )


@dataclasses.dataclass(kw_only=True)
class ValidationScenario:
    """One trial, everything in it. ``MakeValidationStation(scenario)``
    builds it; ``run_trial(scenario)`` runs it and judges it."""

    # The primitive the grasp is planned on.
    primitive: PrimitiveSpec = dataclasses.field(default_factory=PrimitiveSpec)
    # "medium_wrap", "power_sphere", "lateral_pinch" or "tip_pinch" (a
    # box's); "": the primitive's pairing.
    grasp_type: str = ""
    # The virtual mechanism's parameters; None: the grasp's defaults (in
    # YAML, the fields given override the grasp's Table I row).
    params: GraspParams | None = None
    # The real object.
    object: ObjectSpec = dataclasses.field(default_factory=ObjectSpec)
    # Its support.
    support: SupportSpec = dataclasses.field(default_factory=SupportSpec)
    # The planned primitive's pose in W, when it is known from sensing (a
    # fitted primitive: perception.grasp_unknown_object); None: the grasp's
    # canonical placement (the hand's orientation for the grasp, the
    # support's primitive_position and height). The object is at
    # primitive_pose · object.X_PO either way, and the hand's grasp pose
    # follows the primitive.
    primitive_pose: Transform | None = None
    # Where the hand references come from: "plan" (planned when the station
    # is built, replayed over close_time), "plan_file" (a GraspPlan .npz),
    # "online" (the planner diagram streams them), "online_tactile" (so,
    # with its primitive moved to where the hand touches the object:
    # ``tactile.TactilePrimitiveEstimator``) or "input_port" (the
    # station's ``hand_position_reference`` input, for user diagrams).
    hand_reference: str = "plan"
    # The plan file of hand_reference "plan_file".
    plan_file: str = ""
    # The arm's desired state: "trajectory" (wait at the pre-grasp, the
    # guarded approach, hold, lift, hold: arm_motion.GuardedArmTrajectory)
    # or "input_port" (the station's ``arm_desired_state`` input: 6 UR10e
    # joint positions then 6 velocities).
    arm_reference: str = "trajectory"
    planner: PlannerConfig = dataclasses.field(default_factory=PlannerConfig)
    # The touch's estimator of hand_reference "online_tactile".
    tactile: TactileConfig = dataclasses.field(default_factory=TactileConfig)
    validation: ValidationConfig = dataclasses.field(default_factory=ValidationConfig)

    def __post_init__(self):
        if self.hand_reference not in HAND_REFERENCES:
            raise ValueError(
                "ValidationScenario.hand_reference must be one of "
                f"{', '.join(HAND_REFERENCES)}, got {self.hand_reference!r}"
            )
        if self.arm_reference not in ARM_REFERENCES:
            raise ValueError(
                "ValidationScenario.arm_reference must be one of "
                f"{', '.join(ARM_REFERENCES)}, got {self.arm_reference!r}"
            )
        if self.hand_reference == "plan_file" and not self.plan_file:
            raise ValueError(
                "ValidationScenario.plan_file is required with hand_reference plan_file"
            )
        self.make_grasp_type()

    def make_primitive(self) -> Primitive:
        return self.primitive.make()

    def get_primitive_pose(self) -> RigidTransform | None:
        p = self.primitive_pose
        return None if p is None else p.GetDeterministicValue()

    def make_grasp_type(self) -> GraspType:
        """``grasp_type``, or the primitive's pairing when empty."""
        return resolve_grasp_type(self.make_primitive(), self.grasp_type or None)

    def make_params(self) -> GraspParams:
        """``params``, or the grasp's defaults for the primitive
        (``placement.default_params``: the tip pinch opened for its box)."""
        if self.params is not None:
            return self.params
        return default_params(self.make_primitive(), self.make_grasp_type())


def load_scenario(path: str | Path) -> ValidationScenario:
    """A scenario from YAML. ``params`` fields override the grasp's Table I
    defaults (not the medium wrap's). Raises ValueError naming the file and
    the field on any problem."""
    scenario = load_yaml_config(ValidationScenario, path)
    if scenario.params is not None:
        params = load_yaml_config(
            GraspParams,
            path,
            child_name="params",
            defaults=GraspParams.default(scenario.make_grasp_type()),
        )
        scenario = dataclasses.replace(scenario, params=params)
    return scenario


def default_scenario_path() -> Path:
    return Path(str(importlib.resources.files("drake_vmc.scenarios"))) / "default.yaml"


def default_scenario() -> ValidationScenario:
    """The shipped default: a medium wrap planned on a 2.5 cm cylinder and
    validated on that cylinder (lift 10 cm, hold 5 s)."""
    return load_scenario(default_scenario_path())


# m; the lever of a finger's force about its knuckle (MCP) joint: the
# Shadow finger's proximal, middle and distal phalanges, 45 + 25 + 26 mm.
FINGER_LEVER = 0.096
# Digits that press on the object (four fingers and the thumb).
GRIP_DIGITS = 5
# The object-pad friction Drake combines from the object's 0.6 and the
# pads' 1.0.
GRIP_FRICTION = 0.75


def grip_capacity(config: ValidationConfig) -> float:
    """An estimate (N) of the weight the grip can hold by friction: each
    digit presses with at most its torque limit over FINGER_LEVER, and
    friction carries GRIP_FRICTION of the digits' sum. A wrap that cradles
    the object in the palm holds more; a pinch of two digits less."""
    return GRIP_FRICTION * GRIP_DIGITS * config.finger_effort / FINGER_LEVER


def weight_warning(mass: float, config: ValidationConfig) -> str | None:
    """A warning when an object of ``mass`` (kg) weighs more than the grip's
    estimated capacity (``grip_capacity``), else None."""
    weight, cap = 9.81 * mass, grip_capacity(config)
    if weight <= cap:
        return None
    return (
        f"the object weighs {weight:.0f} N ({mass:.2f} kg), more than the grip's "
        f"estimated {cap:.0f} N ({GRIP_DIGITS} digits x {config.finger_effort:g} "
        f"N·m over {FINGER_LEVER * 100:.1f} cm x friction {GRIP_FRICTION:g}): "
        "expect it to slip or drop"
    )
