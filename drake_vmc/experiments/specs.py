"""The published evaluation as data: experiment specs and the trials they
expand to.

An ``ExperimentSpec`` (YAML, ``ExperimentSpec.load``) names one experiment
of the published work's evaluation (E1 size, E2 pose, E3 parameters, E4 the
baseline on the E1 and E2 cases); ``trials(spec)`` expands it to a list of
``TrialSpec``, one per trial, each with a stable ``id``. The package ships
each experiment at full size and a ``quick`` variant
(``shipped_spec(name, quick=...)``).

Object set and planning sizes: the published 27 objects (9 per shape) and
the three planning sizes per grasp type (``primitives.planning_primitives``):
cylinder radii 1.0-4.0 cm (12 cm long), sphere radii 2.0-4.5 cm, 7.5 cm
square flat boxes of half-thickness 0.1-2.25 cm.
"""

# No `from __future__ import annotations`: yaml_load_typed reads the types.
import dataclasses
import functools
import random
from importlib import resources
from pathlib import Path

import numpy as np
from pydrake.math import RigidTransform, RollPitchYaw

from drake_vmc.common.checks import YamlLoadable
from drake_vmc.common.grasps import (
    GRASP_FOR_PRIMITIVE,
    PRIMITIVE_FOR_GRASP,
    PUBLISHED_GRASPS,
    GraspParams,
    GraspType,
)
from drake_vmc.common.primitives import Cylinder, FlatBox, Sphere, planning_primitives
from drake_vmc.experiments.object_sets import read_mass_catalog, split_of
from drake_vmc.station.scenario import SupportSpec
from drake_vmc.vmc.closure_replay import FREE_WRIST_MODES

# The published object set (m): cylinder radius, sphere radius, box
# half-thickness.
OBJECT_SET = {
    "cylinder": (0.01, 0.015, 0.02, 0.0225, 0.025, 0.0275, 0.03, 0.035, 0.04),
    "sphere": (0.02, 0.025, 0.03, 0.0325, 0.035, 0.0375, 0.04, 0.0425, 0.045),
    "box": (0.001, 0.005, 0.0075, 0.01, 0.0125, 0.015, 0.0175, 0.02, 0.0225),
}
CYLINDER_LENGTH = 0.12
BOX_FACE = 0.075
KINDS = ("size", "pose", "params", "meshes")
METHODS = ("vmc", "baseline")
AXES = ("x", "y", "z", "rx", "ry", "rz")
# Table I's stiffness and damping parameters (E3).
TABLE_I_PARAMS = ("k_s", "k0", "alpha", "beta", "c_max", "c0", "c1")
# What a pose error moves: the real object, or the plan's estimate of it
# (``ExperimentSpec.pose_error``).
POSE_ERRORS = ("object", "estimate")


def make_object(kind: str, size: float):
    """An object of the published set's shape ``kind`` and size (m)."""
    if kind == "cylinder":
        return Cylinder(radius=size, length=CYLINDER_LENGTH)
    if kind == "sphere":
        return Sphere(radius=size)
    if kind == "box":
        return FlatBox(size=(2 * size, BOX_FACE, BOX_FACE))
    raise ValueError(f"object kind {kind!r} is not one of cylinder, sphere, box")


def primitive_size(primitive) -> float:
    """The size the experiments vary: radius, or a box's half-thickness."""
    return primitive.half_thickness if primitive.kind == "box" else primitive.radius


def perturbation(axis: str, magnitude: float) -> RigidTransform:
    """X_PO: the object moved ``magnitude`` m along, or turned ``magnitude``
    degrees about, the primitive frame's ``axis``."""
    if axis == "":
        return RigidTransform()
    if axis not in AXES:
        raise ValueError(f"axis {axis!r} is not one of {', '.join(AXES)}")
    if axis.startswith("r"):
        rpy = np.zeros(3)
        rpy["xyz".index(axis[1])] = np.radians(magnitude)
        return RigidTransform(RollPitchYaw(rpy), np.zeros(3))
    p = np.zeros(3)
    p["xyz".index(axis)] = magnitude
    return RigidTransform(p)


@functools.lru_cache(maxsize=256)
def _presented(
    mesh: str,
    mass: float = 0.0,
    choice: str = "scored",
    disposition: str = "stand",
    seed: int = 0,
):
    """How a mesh of ``mass`` (kg; 0: estimated) is put before the hand, by
    the ``choice`` strategy, on stands or found on the table in the resting
    pose ``seed`` draws (``choice.present_object``; deterministic: seeded
    sampling)."""
    from drake_vmc.objects.choice import present_object

    if disposition == "stand":
        return present_object(mesh, mass=mass or None, strategy=choice)
    return present_object(
        mesh, mass=mass or None, strategy=choice, disposition=disposition, seed=seed
    )


@dataclasses.dataclass(kw_only=True, frozen=True)
class TrialSpec:
    """One trial: a plan (method, planning size, parameter change) on one
    object (shape and size) at one pose error."""

    experiment: str
    method: str
    grasp_type: str
    # Name in primitives.planning_primitives().
    plan_size: str
    object_kind: str
    object_size: float
    # Pose error (primitives frame axis; m or degrees); "" for none.
    axis: str = ""
    magnitude: float = 0.0
    # Table I parameter scaled by factor; "" for none.
    param: str = ""
    factor: float = 1.0
    seed: int = 0
    # An everyday object's mesh file (E5): the plan is made on the primitive
    # fitted to it (plan_size "fit"), the trial on the mesh, whose collision
    # geometry is the mesh itself or ("hull") its convex hull.
    mesh: str = ""
    mesh_collision: str = "mesh"
    # A mesh's mass (kg; from the spec's mass catalog), 0: the validation's
    # density x its volume.
    mass: float = 0.0
    # The half of its set the object is in ("tune" or "test", ``split_of``;
    # "" outside a split experiment).
    split: str = ""
    # How a mesh's presentation is chosen (``choice.STRATEGIES``).
    choice: str = "scored"
    # Where a mesh is: on the published stands ("stand") or found on the
    # table in the resting pose ``seed`` draws ("table";
    # ``candidates.DISPOSITIONS``).
    disposition: str = "stand"
    # Where the hand's references come from (``ValidationScenario``) and
    # how its fingers' J1 and J2 are coupled (``ValidationConfig``).
    hand_reference: str = "plan"
    finger_coupling: str = "rigid"
    touch_hold: bool = False
    # How a replayed plan's free wrist moves (``ValidationConfig``'s).
    free_wrist: str = "replayed"
    # What a pose error moves (POSE_ERRORS): "object", the real object
    # from the plan's primitive; "estimate", the plan's primitive from the
    # object on its support (``object_placement.estimate_off_by``).
    pose_error: str = "object"

    def _shown(self):
        return _presented(
            self.mesh, self.mass, self.choice, self.disposition, self.seed
        )

    @property
    def id(self) -> str:
        if self.mesh:
            hull = "/hull" if self.mesh_collision == "hull" else ""
            return f"{self.experiment}/{self.method}/{Path(self.mesh).stem}{hull}"
        parts = [
            self.experiment,
            self.method,
            self.plan_size,
            f"{self.object_kind}_{self.object_size * 100:g}cm",
        ]
        if self.axis:
            parts.append(f"{self.axis}{self.magnitude:+g}")
        if self.param:
            parts.append(f"{self.param}x{self.factor:g}")
        return "/".join(parts)

    @property
    def plan_key(self) -> str:
        """Trials with equal keys share one plan."""
        if self.mesh:
            return f"{self.method}/fit/{Path(self.mesh).stem}"
        key = f"{self.method}/{self.plan_size}"
        return key + (f"/{self.param}x{self.factor:g}" if self.param else "")

    def fit(self):
        """The primitive fitted to ``mesh`` that its presentation plans on
        (a ``fitting.PrimitiveFit``; ``choice.present_object``)."""
        return self._shown().fit

    def primitive(self):
        if self.mesh:
            return self._shown().primitive
        return planning_primitives()[self.plan_size]

    def params(self) -> GraspParams:
        g = self.grasp_type or GRASP_FOR_PRIMITIVE[self.fit().kind].value
        p = GraspParams.default(g)
        if self.param:
            p = p.replace(**{self.param: getattr(p, self.param) * self.factor})
        return p

    def object(self):
        if self.mesh:
            from drake_vmc.station.real_objects import MeshObject

            return MeshObject(
                path=self.mesh, collision=self.mesh_collision, mass=self.mass or None
            )
        return make_object(self.object_kind, self.object_size)

    def X_PO(self) -> RigidTransform:
        if self.mesh:
            return self._shown().X_PO
        return perturbation(self.axis, self.magnitude)

    def X_WP(self) -> RigidTransform | None:
        """The planned primitive's pose in W when a mesh's presentation sets
        it (None: the grasp's placement)."""
        return self._shown().X_WP if self.mesh else None

    def presented(self):
        """A mesh's presentation (``presentation.MeshPresentation``)."""
        return self._shown()

    def presentation(self) -> str:
        """A mesh's presentation: "lying", "standing", "upright" (a ball),
        "from the top" (a large box), "by its rim" (an open container) or
        "as planned" ("" without a mesh)."""
        return self._shown().how if self.mesh else ""

    def support(self) -> SupportSpec:
        """The object's support: a mesh's from its presentation, else the
        grasp's."""
        return self._shown().support if self.mesh else SupportSpec()

    def to_dict(self) -> dict:
        d = dataclasses.asdict(self)
        # Fields added since the first records are left out at the values
        # those records had (the older records stay comparable field by
        # field): a record without "choice" was presented by the rules.
        for k, default in (
            ("mass", 0.0),
            ("split", ""),
            ("choice", "rules"),
            ("disposition", "stand"),
            ("hand_reference", "plan"),
            ("finger_coupling", "rigid"),
            ("touch_hold", False),
            ("free_wrist", "replayed"),
            ("pose_error", "object"),
        ):
            if d[k] == default:
                del d[k]
        d["id"] = self.id
        return d


@dataclasses.dataclass(kw_only=True)
class ExperimentSpec(YamlLoadable):
    """One experiment of the evaluation, expanded by ``trials``.

    kind "size" (E1): every plan on every object of its shape in
    ``object_sizes`` (empty: the published set). kind "pose" (E2): every plan
    on its own primitive moved or turned along each of its grasp's ``axes``
    by each magnitude, both signs (translations in m, rotations in degrees).
    kind "params" (E3): each of ``params`` scaled by each of ``factors``,
    re-planned, on its own primitive. ``methods`` lists "vmc" and/or
    "baseline" (E4 runs both on the E1 and E2 cases: kinds "size" and
    "pose" together, in ``also``).
    """

    name: str = "experiment"
    kind: str = "size"
    # A second kind expanded into the same sweep ("" for none): E4 is
    # "size" + "pose".
    also: str = ""
    methods: list[str] = dataclasses.field(default_factory=lambda: ["vmc"])
    grasp_types: list[str] = dataclasses.field(
        default_factory=lambda: [g.value for g in PUBLISHED_GRASPS]
    )
    # Names in primitives.planning_primitives(); empty: the three of each
    # grasp type.
    plan_sizes: list[str] = dataclasses.field(default_factory=list)
    # Object sizes by shape (m); a shape not given: the published set.
    object_sizes: dict[str, list[float]] = dataclasses.field(default_factory=dict)
    # Pose axes by grasp type (x, y, z, rx, ry, rz of the primitive frame).
    axes: dict[str, list[str]] = dataclasses.field(default_factory=dict)
    translations: list[float] = dataclasses.field(default_factory=list)
    rotations: list[float] = dataclasses.field(default_factory=list)
    params: list[str] = dataclasses.field(default_factory=list)
    factors: list[float] = dataclasses.field(default_factory=list)
    # kind "meshes" (E5): every mesh file (.obj, .stl, .ply) in this folder
    # (relative paths: to the working directory), the primitive fitted.
    mesh_dir: str = ""
    # At most this many of them, in name order (0: all).
    mesh_limit: int = 0
    # A CSV file with columns ``id`` (the mesh file's stem) and
    # ``mass_guess_kg``: each object weighs its catalog mass ("": the
    # validation's density x its volume; an object not in it, likewise).
    mass_catalog: str = ""
    # Which half of the meshes to run: "tune", "test" (``split_of``) or "all".
    split: str = "all"
    # Their collision geometry: "mesh" (non-convex), "hull", or "both" (each
    # object twice, to measure what the hull changes).
    mesh_collision: str = "mesh"
    # How each mesh's presentation is chosen: "rules" or "scored"
    # (``objects.choice.STRATEGIES``).
    choice: str = "scored"
    # Where each mesh is: "stand" (the published evaluation's fixtures) or
    # "table" (found on a plain table in a resting pose drawn by ``seed``
    # with the poses' probabilities; the choice there is scored).
    disposition: str = "stand"
    # The hand's options: its references, "plan", "online" or
    # "online_tactile" (``ValidationScenario.hand_reference``), its fingers'
    # J1/J2 coupling, "rigid" or "tendon", and whether a digit that touches
    # first waits for the others (``ValidationConfig``'s).
    hand_reference: str = "plan"
    finger_coupling: str = "rigid"
    touch_hold: bool = False
    # How a replayed plan's free wrist moves (``ValidationConfig``'s,
    # ``closure_replay.FREE_WRIST_MODES``).
    free_wrist: str = "replayed"
    # What E2's pose errors move (POSE_ERRORS): "object" (the real object
    # moved and turned from the primitive the plan is made on, its
    # fixture under it: a turned cylinder stands on a post turned with
    # it) or "estimate" (the object on its support as placed, the plan's
    # primitive off by the inverse: a sensing error, the same relative
    # pose with gravity along the object as it stands).
    pose_error: str = "object"
    # Shuffles the order the trials run in (the records do not depend on
    # it: a trial is deterministic); a shuffled order keeps the ETA honest.
    seed: int = 0

    def __post_init__(self):
        for k in (self.kind, self.also or self.kind):
            if k not in KINDS:
                raise ValueError(
                    f"ExperimentSpec.kind/also must be one of {', '.join(KINDS)}, "
                    f"got {k!r}"
                )
        bad = [m for m in self.methods if m not in METHODS]
        if bad or not self.methods:
            raise ValueError(
                f"ExperimentSpec.methods must be a non-empty list of "
                f"{', '.join(METHODS)}, got {self.methods!r}"
            )
        for g in self.grasp_types:
            GraspType.parse(g)
        names = planning_primitives()
        for n in self.plan_sizes:
            if n not in names:
                raise ValueError(
                    f"ExperimentSpec.plan_sizes: {n!r} is not one of {', '.join(names)}"
                )
        for shape, sizes in self.object_sizes.items():
            if shape not in OBJECT_SET:
                raise ValueError(
                    f"ExperimentSpec.object_sizes: shape {shape!r} is not one of "
                    "cylinder, sphere, box"
                )
            for s in sizes:
                make_object(shape, s)  # raises on a bad size
        for g, axes in self.axes.items():
            GraspType.parse(g)
            for a in axes:
                if a not in AXES:
                    raise ValueError(
                        f"ExperimentSpec.axes[{g}]: {a!r} is not one of "
                        f"{', '.join(AXES)}"
                    )
        for name, values in (
            ("translations", self.translations),
            ("rotations", self.rotations),
            ("factors", self.factors),
        ):
            if any(not np.isfinite(v) or v <= 0 for v in values):
                raise ValueError(
                    f"ExperimentSpec.{name} must be positive numbers, got {values!r}"
                )
        bad = [p for p in self.params if p not in TABLE_I_PARAMS]
        if bad:
            raise ValueError(
                f"ExperimentSpec.params: {bad} not among Table I's "
                f"{', '.join(TABLE_I_PARAMS)}"
            )
        if "pose" in (self.kind, self.also) and not self.axes:
            raise ValueError("ExperimentSpec: a pose experiment needs axes")
        for name, allowed in (
            ("mesh_collision", ("mesh", "hull", "both")),
            ("disposition", ("stand", "table")),
            ("hand_reference", ("plan", "online", "online_tactile")),
            ("finger_coupling", ("rigid", "tendon")),
            ("free_wrist", FREE_WRIST_MODES),
            ("pose_error", POSE_ERRORS),
            ("choice", ("rules", "scored")),
            ("split", ("all", "tune", "test")),
        ):
            if getattr(self, name) not in allowed:
                raise ValueError(
                    f"ExperimentSpec.{name} must be one of {', '.join(allowed)}, "
                    f"got {getattr(self, name)!r}"
                )
        if self.kind == "meshes" and not self.mesh_dir:
            raise ValueError("ExperimentSpec: a meshes experiment needs mesh_dir")
        if self.kind == "params" and not (self.params and self.factors):
            raise ValueError(
                "ExperimentSpec: a params experiment needs params and factors"
            )

    def plans(self) -> list[tuple[str, str]]:
        """(grasp type, planning size name) of every plan of the spec."""
        out = []
        for g in self.grasp_types:
            g = GraspType.parse(g)
            shape = PRIMITIVE_FOR_GRASP[g]
            for name, prim in planning_primitives().items():
                if prim.kind != shape:
                    continue
                if self.plan_sizes and name not in self.plan_sizes:
                    continue
                out.append((g.value, name))
        return out


def _expand_meshes(spec: ExperimentSpec, method: str) -> list[TrialSpec]:
    folder = Path(spec.mesh_dir)
    if not folder.is_dir():
        raise ValueError(
            f"ExperimentSpec.mesh_dir {spec.mesh_dir!r} is not a folder (give the "
            "folder of your object meshes)"
        )
    files = sorted(
        f for f in folder.iterdir() if f.suffix.lower() in (".obj", ".stl", ".ply")
    )
    if not files:
        raise ValueError(f"ExperimentSpec.mesh_dir {spec.mesh_dir!r} has no meshes")
    if spec.split != "all":
        files = [f for f in files if split_of(f.stem) == spec.split]
    if spec.mesh_limit > 0:
        files = files[: spec.mesh_limit]
    masses = read_mass_catalog(spec.mass_catalog) if spec.mass_catalog else {}
    collisions = (
        ("mesh", "hull") if spec.mesh_collision == "both" else (spec.mesh_collision,)
    )
    return [
        TrialSpec(
            experiment=spec.name,
            method=method,
            grasp_type="",
            plan_size="fit",
            object_kind="mesh",
            object_size=0.0,
            seed=spec.seed,
            mesh=str(f.resolve()),
            mesh_collision=c,
            mass=masses.get(f.stem, 0.0),
            split=split_of(f.stem),
            choice=spec.choice,
            disposition=spec.disposition,
            hand_reference=spec.hand_reference,
            finger_coupling=spec.finger_coupling,
            touch_hold=spec.touch_hold,
            free_wrist=spec.free_wrist,
        )
        for f in files
        for c in collisions
    ]


def _expand(spec: ExperimentSpec, kind: str, method: str) -> list[TrialSpec]:
    if kind == "meshes":
        return _expand_meshes(spec, method)
    out = []
    for g, plan_size in spec.plans():
        prim = planning_primitives()[plan_size]
        shape, own = prim.kind, primitive_size(prim)
        base = dict(
            experiment=spec.name,
            method=method,
            grasp_type=g,
            plan_size=plan_size,
            object_kind=shape,
            seed=spec.seed,
            hand_reference=spec.hand_reference,
            finger_coupling=spec.finger_coupling,
            touch_hold=spec.touch_hold,
            free_wrist=spec.free_wrist,
            pose_error=spec.pose_error,
        )
        if kind == "size":
            for s in spec.object_sizes.get(shape, OBJECT_SET[shape]):
                out.append(TrialSpec(**base, object_size=float(s)))
        elif kind == "pose":
            for axis in spec.axes.get(g, []):
                mags = spec.rotations if axis.startswith("r") else spec.translations
                for m in mags:
                    for sign in (1.0, -1.0):
                        out.append(
                            TrialSpec(
                                **base,
                                object_size=own,
                                axis=axis,
                                magnitude=sign * float(m),
                            )
                        )
        else:
            for p in spec.params:
                for f in spec.factors:
                    out.append(
                        TrialSpec(**base, object_size=own, param=p, factor=float(f))
                    )
    return out


def trials(spec: ExperimentSpec) -> list[TrialSpec]:
    """Every trial of ``spec``, in a seeded shuffled order, ids unique."""
    kinds = [spec.kind] + ([spec.also] if spec.also else [])
    out, seen = [], set()
    for method in spec.methods:
        for kind in kinds:
            for t in _expand(spec, kind, method):
                if t.id not in seen:
                    seen.add(t.id)
                    out.append(t)
    random.Random(spec.seed).shuffle(out)
    return out


SHIPPED = (
    "e1_size",
    "e2_pose",
    # E2 with the hand's options (``ValidationScenario.hand_reference``,
    # ``ValidationConfig.finger_coupling``).
    "e2_pose_online",
    "e2_pose_tactile",
    "e2_pose_tendon",
    "e2_pose_tendon_tactile",
    # E2 with the error in the pose estimate, the object on its support.
    "e2_pose_estimate",
    "e2_pose_estimate_tactile",
    "e3_params",
    "e4_baseline",
    "e5_everyday",
    "e5_procedural",
    "e5_everyday_rules",
    "e5_procedural_rules",
    "e5_everyday_table",
    "e5_procedural_table",
)


def shipped_spec(name: str, *, quick: bool = False) -> Path:
    """Path of a spec shipped with the package: ``e1_size``, ``e2_pose``,
    ``e3_params`` or ``e4_baseline`` (``quick``: its short variant)."""
    if name not in SHIPPED:
        raise ValueError(f"experiment {name!r} is not one of {', '.join(SHIPPED)}")
    stem = f"{name}_quick" if quick else name
    return Path(str(resources.files("drake_vmc.experiment_specs") / f"{stem}.yaml"))


def resolve_spec(arg: str, *, quick: bool = False) -> Path:
    """A spec path from a shipped name or a file; ``quick`` picks the
    file's ``*_quick.yaml`` sibling (or the shipped quick variant)."""
    if arg in SHIPPED:
        return shipped_spec(arg, quick=quick)
    path = Path(arg)
    if not path.is_file():
        raise ValueError(
            f"spec {arg!r} is neither a file nor one of {', '.join(SHIPPED)}"
        )
    if quick and not path.stem.endswith("_quick"):
        sibling = path.with_name(f"{path.stem}_quick{path.suffix}")
        if not sibling.is_file():
            raise ValueError(f"--quick: no quick variant {sibling} beside {path}")
        return sibling
    return path
