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

from pydrake.common.schema import Transform
from pydrake.math import RigidTransform

from drake_vmc.checks import YamlLoadable, check_numeric_fields, load_yaml_config
from drake_vmc.grasps import GraspParams, GraspType, resolve_grasp_type
from drake_vmc.objects import MeshObject, RealObject
from drake_vmc.planner import PlannerConfig
from drake_vmc.primitives import Primitive, make_primitive

PRIMITIVE_KINDS = ("cylinder", "sphere", "box")
HAND_REFERENCES = ("plan", "plan_file", "online", "input_port")
ARM_REFERENCES = ("trajectory", "input_port")
SUPPORT_KINDS = ("auto", "table", "post", "pedestal")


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
    # Mass (kg), > 0; None: density x volume (required for a mesh).
    mass: float | None = None
    # Pose of the object in the primitive frame (identity: the object is
    # where the planner believed).
    X_PO: Transform = dataclasses.field(default_factory=Transform)

    def __post_init__(self):
        kinds = ("primitive",) + PRIMITIVE_KINDS + ("mesh",)
        if self.kind not in kinds:
            raise ValueError(
                f"ObjectSpec.kind must be one of {', '.join(kinds)}, got {self.kind!r}"
            )
        if self.mass is not None and not (
            isinstance(self.mass, (int, float))
            and math.isfinite(self.mass)
            and self.mass > 0
        ):
            raise ValueError(f"ObjectSpec.mass must be > 0 kg, got {self.mass!r}")
        if self.kind == "mesh" and (not self.mesh or self.mass is None):
            raise ValueError("ObjectSpec: a mesh object needs mesh (a file) and mass")

    def make(self, primitive: Primitive) -> RealObject:
        """The real object, given the planned primitive."""
        if self.kind == "mesh":
            return MeshObject(path=self.mesh, mass=self.mass)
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
    # cradle for the sphere, a narrow pedestal for the pinch), "table",
    # "post" or "pedestal".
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

    Object material: a 3D-printed part (PLA at ~20 % infill): density 400
    kg/m³ unless the object's mass is given, friction 0.6 against the pads'
    1.0 (Drake combines them to 0.75), compliant hydroelastic modulus 1e6 Pa
    (stiffer than the 3e5 Pa finger pads). The modulus is a modelling
    choice: a hydroelastic body's surface stiffness goes as modulus / size,
    so large objects are the softer. At 1e7 Pa the 4.5 cm ball, which
    creeps out of the hand at 1e6, holds, but a 1.5 cm cylinder squeezed by
    the closing fingers pops out at 15 ms steps (not at 3.75 ms); at 3e6
    Pa the 1.5 cm cylinder and the 1 cm box fail at 15 ms steps only. At
    1e6 every planning size's verdict is the same at both steps. Hand
    control: joint PD as the
    reference's MuJoCo twin (kp 2 N·m/rad for the fingers, within its
    1.2-2.5; 10 for the wrist; kd 0.1 / 0.5), computed implicitly by SAP.
    Finger torque limit 0.9 N·m, from our capsule-hand calibration (it held
    a 0.15 kg, r = 3 cm cylinder at every step from 1 to 20 ms; the
    reference's twin used 0.35 N·m, not compared here). The
    arm is position controlled with stiff gains and, as the UR10e's own
    controller does, carries its own links' weight (gravity off for the
    arm's bodies only).
    """

    # Discrete time step (s), in (0, 0.02]. 15 ms (a choice): on the nine
    # planning sizes the verdicts match 3.75 ms steps (seven held, the 4.5 cm
    # ball and the 4 cm box dropped), slips of the held within 0.2 mm, tilts
    # within 1° (tools/bench_validation.py, tests); at 20 ms a 1 cm box
    # slipped 1.7 mm against 0.4 mm at 5 ms and a 4 cm box's trial diverged;
    # at 10 ms a trial costs 1.5x as much.
    time_step: float = 0.015
    # Finger / thumb joint PD gains (N·m/rad, N·m·s/rad), > 0.
    finger_kp: float = 2.0
    finger_kd: float = 0.1
    # Finger / thumb torque limit (N·m), > 0.
    finger_effort: float = 0.9
    # Wrist PD gains, > 0.
    wrist_kp: float = 10.0
    wrist_kd: float = 0.5
    # Arm joint PD gains, > 0.
    arm_kp: float = 2.0e4
    arm_kd: float = 1.0e3
    # Object density when no mass is given (kg/m³), > 0.
    object_density: float = 400.0
    # Object Coulomb friction (-), > 0.
    object_friction: float = 0.6
    # Object hydroelastic modulus (Pa), > 0.
    object_modulus: float = 1.0e6
    # Hunt-Crossley dissipation of the object (s/m), >= 0.
    object_dissipation: float = 5.0
    # Phases (s): settle on the support, close the hand, lift, hold.
    approach_time: float = 0.2
    close_time: float = 2.0
    # Online references (the planner streams them in real time): the lift
    # starts after this long (s), > 0, when no plan tells how long the
    # closure lasts (the middle sizes' closures take 3.9-7.8 s).
    online_close_time: float = 10.0
    lift_time: float = 1.0
    hold_time: float = 5.0
    # Lift height (m), > 0.
    lift_height: float = 0.10
    # Success: the object moves less than this relative to the palm during
    # the hold (m) ...
    slip_bound: float = 0.02
    # ... and ends at least this far above its support (m), not touching it.
    clearance: float = 0.01
    # The trial fails at once if the hand at its approach pose enters the
    # object deeper than this (m), >= 0.
    approach_tolerance: float = 0.001

    def __post_init__(self):
        check_numeric_fields(
            self,
            zero_ok=("object_dissipation", "approach_time", "approach_tolerance"),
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
    # "medium_wrap", "power_sphere", "lateral_pinch"; "": the primitive's
    # pairing.
    grasp_type: str = ""
    # The virtual mechanism's parameters; None: the grasp's defaults (in
    # YAML, the fields given override the grasp's Table I row).
    params: GraspParams | None = None
    # The real object.
    object: ObjectSpec = dataclasses.field(default_factory=ObjectSpec)
    # Its support.
    support: SupportSpec = dataclasses.field(default_factory=SupportSpec)
    # Where the hand references come from: "plan" (planned when the station
    # is built, replayed over close_time), "plan_file" (a GraspPlan .npz),
    # "online" (the planner diagram streams them) or "input_port" (the
    # station's ``hand_position_reference`` input, for user diagrams).
    hand_reference: str = "plan"
    # The plan file of hand_reference "plan_file".
    plan_file: str = ""
    # The arm's desired state: "trajectory" (hold the approach pose, lift,
    # hold) or "input_port" (the station's ``arm_desired_state`` input: 6
    # UR10e joint positions then 6 velocities).
    arm_reference: str = "trajectory"
    planner: PlannerConfig = dataclasses.field(default_factory=PlannerConfig)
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

    def make_grasp_type(self) -> GraspType:
        """``grasp_type``, or the primitive's pairing when empty."""
        return resolve_grasp_type(self.make_primitive(), self.grasp_type or None)

    def make_params(self) -> GraspParams:
        if self.params is not None:
            return self.params
        return GraspParams.default(self.make_grasp_type())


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
