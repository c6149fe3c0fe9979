"""Grasp validation: a second plant with hydroelastic contact in which the
Shadow Hand on a UR10e closes on the object, lifts it and holds it.

Frames: W world, B the UR10e base, H the hand base (``rh_forearm``), P the
primitive the grasp was planned on (the frame the planner calls O), O the
real object, C the palm (``rh_palm``). ``X_PO`` is the pose error between
the primitive used to plan and the real object (identity: the object is
where and as the planner believed).
"""

import dataclasses
import time
from pathlib import Path

import numpy as np
from pydrake.geometry import (
    AddCompliantHydroelasticProperties,
    AddContactMaterial,
    AddRigidHydroelasticProperties,
    Box,
    Convex,
    Meshcat,
    MeshcatVisualizer,
    MeshcatVisualizerParams,
    ProximityProperties,
    Role,
)
from pydrake.geometry import Cylinder as CylinderShape
from pydrake.geometry import Sphere as SphereShape
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.inverse_kinematics import InverseKinematics
from pydrake.multibody.plant import (
    AddMultibodyPlant,
    CoulombFriction,
    MultibodyPlant,
    MultibodyPlantConfig,
)
from pydrake.multibody.tree import (
    JointActuatorIndex,
    PdControllerGains,
    SpatialInertia,
)
from pydrake.solvers import Solve
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import MatrixGain, TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from drake_vmc.checks import check_numeric_fields
from drake_vmc.grasps import GraspType
from drake_vmc.models import (
    COUPLED_JOINTS,
    HAND_JOINT_NAMES,
    UR10E_JOINT_NAMES,
    AddUr10eWithHand,
)
from drake_vmc.planner import GraspPlan, primitive_shape
from drake_vmc.primitives import (
    Cylinder,
    FlatBox,
    Primitive,
    Sphere,
    as_rigid_transform,
)


class ValidationError(ValueError):
    """A trial that cannot be set up (bad object, unreachable pose, ...)."""


@dataclasses.dataclass(kw_only=True)
class MeshObject:
    """A real object given as a triangle mesh (OBJ; STL with trimesh).

    Its collision geometry is the mesh's convex hull, compliant
    hydroelastic; the mesh frame is the object frame O, centred as the file
    is. It rests on the support of the grasp it is validated with.
    """

    # Path to an .obj (or .stl / .ply, converted with trimesh) file, metres.
    path: str
    # Mass (kg), > 0.
    mass: float

    def __post_init__(self):
        p = Path(self.path)
        if not p.is_file():
            raise ValidationError(f"object mesh file {self.path!r} does not exist")
        if not np.isfinite(self.mass) or self.mass <= 0:
            raise ValidationError(f"MeshObject.mass must be > 0 kg, got {self.mass!r}")


@dataclasses.dataclass(kw_only=True)
class ValidationConfig:
    """The trial: physics, hand and arm control, phases and success criterion.

    Object material: a 3D-printed part (PLA at ~20 % infill): density 400
    kg/m³ unless ``object_mass`` is given, friction 0.6 against the pads'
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
    Finger torque limit 0.9 N·m, the limit of the capsule-hand calibration in
    DESIGN.md 5 (the reference's twin used 0.35 N·m; not compared here). The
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
    # Object mass (kg); None: density x volume.
    object_mass: float | None = None
    # Object Coulomb friction (-), > 0.
    object_friction: float = 0.6
    # Object hydroelastic modulus (Pa), > 0.
    object_modulus: float = 1.0e6
    # Hunt-Crossley dissipation of the object (s/m), >= 0.
    object_dissipation: float = 5.0
    # Where the planned primitive's centre is put, in world (m).
    primitive_position: tuple[float, float] = (0.75, 0.0)
    # Height of the support surface (m); the UR10e base is at z = 0.
    support_height: float = 0.2
    # Phases (s): settle on the support, close the hand, lift, hold.
    approach_time: float = 0.2
    close_time: float = 2.0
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
            negative_ok=("support_height",),
            skip=("object_mass", "primitive_position"),
        )
        xy = tuple(self.primitive_position)
        if len(xy) != 2 or not all(np.isfinite(float(c)) for c in xy):
            raise ValueError(
                "ValidationConfig.primitive_position must be two finite "
                f"coordinates (m), got {self.primitive_position!r}"
            )
        if self.object_mass is not None and not (
            np.isfinite(self.object_mass) and self.object_mass > 0
        ):
            raise ValueError(
                f"ValidationConfig.object_mass must be > 0 kg, got {self.object_mass!r}"
            )
        if self.time_step > 0.02:
            raise ValueError("ValidationConfig.time_step must be <= 0.02 s")


@dataclasses.dataclass
class GraspOutcome:
    """The verdict of one trial."""

    success: bool
    # "held", or why not: "dropped", "slipped", "touching_support",
    # "not_lifted", "approach_collision" (the hand at its approach pose
    # already overlaps the object: a real hand would have struck it),
    # "diverged" (the physics simulation failed; ``detail`` says how).
    reason: str
    # Largest displacement of the object relative to the palm during the
    # hold (m); NaN when the simulation diverged.
    slip: float
    # Final rotation of the object relative to its planned orientation (deg):
    # the axis tilt for a cylinder, the full rotation angle otherwise.
    tilt_deg: float
    # Height the object rose from its start (m).
    lift: float
    # Hydroelastic contact surfaces with the object at the end, per digit
    # (ff, mf, rf, lf, th) and the palm.
    contacts: dict[str, int]
    # Magnitude of the summed contact forces of all hand contacts on the
    # object at the end (N).
    grip_force: float
    # Hand-object contacts at the end: hydroelastic surfaces and point pairs
    # (point contact is only the fallback where a pair cannot be
    # hydroelastic).
    hydroelastic_contacts: int
    point_contacts: int
    object_mass: float
    sim_time: float
    wall_time: float
    plan_wall_time: float = 0.0
    # Deepest overlap of hand and object at the approach pose (m).
    approach_overlap: float = 0.0
    # Object position relative to the palm over the hold (samples, m).
    slip_history: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(0))
    # For "diverged": the simulator's message and the time it failed at.
    detail: str = ""

    def to_dict(self) -> dict:
        return dict(
            success=self.success,
            reason=self.reason,
            # NaN (no slip measured: the simulation diverged) -> null.
            slip_m=self.slip if np.isfinite(self.slip) else None,
            tilt_deg=self.tilt_deg,
            lift_m=self.lift,
            contacts=self.contacts,
            grip_force_n=self.grip_force,
            hydroelastic_contacts=self.hydroelastic_contacts,
            point_contacts=self.point_contacts,
            object_mass_kg=self.object_mass,
            validation_sim_s=self.sim_time,
            validation_wall_s=self.wall_time,
            approach_overlap_m=self.approach_overlap,
            detail=self.detail,
        )


# --- Scene geometry --------------------------------------------------------


def hand_orientation(grasp_type: GraspType) -> RotationMatrix:
    """R_WH: the hand base's orientation in world for each grasp.

    Fingers (H's z) point away from the robot (+x); medium wrap: side grasp,
    thumb up (H's x = +z), palm facing +y; power sphere and lateral pinch:
    palm down (H's y = +z), thumb side +y.
    """
    if grasp_type is GraspType.MEDIUM_WRAP:
        x, y, z = [0, 0, 1], [0, -1, 0], [1, 0, 0]
    else:
        x, y, z = [0, 1, 0], [0, 0, 1], [1, 0, 0]
    return RotationMatrix(np.array([x, y, z], dtype=float).T)


def _support_for(half_extents_W: np.ndarray, p_WO: np.ndarray, top: float, kind: str):
    """[(shape, X_WS)] of the support on which the object rests at ``top``.

    ``half_extents_W`` are the object's half extents along the world axes.
    Power sphere: a thin post, narrow enough for the fingers to wrap under
    the object's equator. Lateral pinch: a pedestal narrower than the object,
    so that index and thumb pass beside it. Otherwise a table.
    """
    x, y = p_WO[0], p_WO[1]
    h = 0.15
    if kind == "post":
        # A post ending in a three-point cradle that centres the object (a
        # ball on a flat post top rolls off at the first sideways touch).
        R = float(min(half_extents_W[:2]))
        rc, rho = 0.006, 0.45 * R
        zc = top + float(half_extents_W[2])  # the object's centre height
        d = R + rc - 5e-4
        dz = np.sqrt(d * d - rho * rho)
        pieces = [(CylinderShape(0.4 * R, h), RigidTransform([x, y, zc - dz - h / 2]))]
        for k in range(3):
            ang = 2 * np.pi * k / 3
            pieces.append(
                (
                    SphereShape(rc),
                    RigidTransform(
                        [x + rho * np.cos(ang), y + rho * np.sin(ang), zc - dz]
                    ),
                )
            )
        return pieces
    if kind == "pedestal":
        # 60 % of the object along its thin horizontal side, 80 % along the
        # other.
        thin_first = half_extents_W[0] < half_extents_W[1]
        w = (
            2
            * half_extents_W[:2]
            * (np.array([0.6, 0.8]) if thin_first else np.array([0.8, 0.6]))
        )
        return [(Box(w[0], w[1], h), RigidTransform([x, y, top - h / 2]))]
    return [(Box(0.5, 0.6, 0.05), RigidTransform([x, y, top - 0.025]))]


def _half_extents_W(shape, R_WO: RotationMatrix) -> np.ndarray:
    """Half extents of the shape's bounding box along the world axes."""
    R = R_WO.matrix()
    if isinstance(shape, Convex):
        hull = shape.GetConvexHull()
        V = np.array([hull.vertex(i) for i in range(hull.num_vertices())]) @ R.T
        return 0.5 * (V.max(axis=0) - V.min(axis=0))
    if isinstance(shape, SphereShape):
        return np.full(3, shape.radius())
    if isinstance(shape, CylinderShape):
        a = np.abs(R[:, 2])
        r, L = shape.radius(), 0.5 * shape.length()
        return a * L + r * np.sqrt(np.maximum(0.0, 1.0 - a * a))
    return np.abs(R) @ (0.5 * np.array([shape.width(), shape.depth(), shape.height()]))


def _lowest_point(shape, R_WO: RotationMatrix) -> float:
    """Distance from O's origin down to the shape's lowest point."""
    if isinstance(shape, Convex):
        hull = shape.GetConvexHull()
        V = np.array([hull.vertex(i) for i in range(hull.num_vertices())])
        return float(-(V @ R_WO.matrix().T)[:, 2].min())
    # The primitives are centred on O: half their world-aligned extent.
    return float(_half_extents_W(shape, R_WO)[2])


def _convex_from_mesh(path: str) -> tuple[Convex, SpatialInertia]:
    """A Convex hull shape from a mesh file and its spatial inertia at unit
    density (its mass is the volume, m³)."""
    p = Path(path)
    suffix = p.suffix.lower()
    if suffix not in (".obj", ".stl", ".ply", ".vtk", ".gltf"):
        raise ValidationError(
            f"object mesh {path!r}: unsupported format {suffix!r} (use .obj or .stl)"
        )
    if suffix in (".stl", ".ply"):
        try:
            import trimesh
        except ImportError:
            raise ValidationError(
                f"object mesh {path!r}: reading {suffix} needs trimesh; "
                "convert it to .obj or pip install trimesh"
            ) from None
        import tempfile

        mesh = trimesh.load(path, force="mesh")
        out = Path(tempfile.mkdtemp()) / (p.stem + ".obj")
        mesh.export(out)
        p = out
    try:
        shape = Convex(str(p))
        from pydrake.multibody.tree import CalcSpatialInertia

        M = CalcSpatialInertia(shape, 1.0)
        volume = float(M.get_mass())
    except Exception as e:  # noqa: BLE001 - Drake raises RuntimeError variants
        raise ValidationError(f"object mesh {path!r} could not be read: {e}") from None
    if not np.isfinite(volume) or volume <= 0:
        raise ValidationError(f"object mesh {path!r} has no volume (is it closed?)")
    return shape, M


def _object_inertia(
    shape, mass: float, mesh_unit: SpatialInertia | None
) -> SpatialInertia:
    """The object's inertia; a mesh's from its unit-density inertia."""
    if mesh_unit is not None:
        return SpatialInertia(mass, mesh_unit.get_com(), mesh_unit.get_unit_inertia())
    if isinstance(shape, SphereShape):
        return SpatialInertia.SolidSphereWithMass(mass, shape.radius())
    if isinstance(shape, CylinderShape):
        return SpatialInertia.SolidCylinderWithMass(
            mass, shape.radius(), shape.length(), [0, 0, 1]
        )
    return SpatialInertia.SolidBoxWithMass(
        mass, shape.width(), shape.depth(), shape.height()
    )


def _shape_volume(shape) -> float:
    if isinstance(shape, SphereShape):
        return 4.0 / 3.0 * np.pi * shape.radius() ** 3
    if isinstance(shape, CylinderShape):
        return np.pi * shape.radius() ** 2 * shape.length()
    return shape.width() * shape.depth() * shape.height()


@dataclasses.dataclass
class Scene:
    """What MakeValidationStation built, for the trial sequence."""

    plant: MultibodyPlant
    arm: object
    hand: object
    object_body: object
    object_shape: object
    object_mass: float
    support_ids: set
    X_WO0: RigidTransform
    # Height of the top of the object's support (m).
    support_top: float
    X_WP: RigidTransform
    X_WH: RigidTransform
    hand_matrix: np.ndarray


def _hand_reference_matrix(plant: MultibodyPlant, hand) -> np.ndarray:
    """(2 n_act, 24): Shadow-order references -> the hand's desired state.

    The coupled joints J1 and J2 take their mean, which keeps the commanded
    J0 = J1 + J2 of the real hand; desired velocities are zero (a position
    reference, as the real hand's controller receives).
    """
    act = [
        plant.get_joint_actuator(a).joint().name()
        for a in plant.GetJointActuatorIndices(hand)
    ]
    n = len(act)
    G = np.zeros((2 * n, len(HAND_JOINT_NAMES)))
    pair = {j2: j1 for j1, j2 in COUPLED_JOINTS}
    for row, name in enumerate(act):
        if name in pair:
            G[row, HAND_JOINT_NAMES.index(name)] = 0.5
            G[row, HAND_JOINT_NAMES.index(pair[name])] = 0.5
        else:
            G[row, HAND_JOINT_NAMES.index(name)] = 1.0
    return G


def MakeValidationStation(
    plan_or_primitive: GraspPlan | Primitive,
    obj: Primitive | MeshObject | None = None,
    *,
    X_PO: RigidTransform | None = None,
    config: ValidationConfig | None = None,
    grasp_type: GraspType | None = None,
    X_OH: RigidTransform | None = None,
    meshcat: Meshcat | None = None,
    extend=None,
) -> tuple[Diagram, Scene]:
    """Builds the validation station diagram.

    Input ports: ``hand_position_reference`` (24, Shadow order) and
    ``arm_desired_state`` (12: UR10e joint positions then velocities).
    Output ports: ``plant_state``, ``contact_results``, ``body_poses``.
    ``obj`` is the real object (a primitive of any size, or a MeshObject);
    None means the primitive the grasp was planned on. The planned primitive
    is placed at ``config.primitive_position`` with the hand's orientation
    of ``hand_orientation``; the real object at X_WP · X_PO, resting on its
    support (a table for cylinders and meshes, a post for spheres, a narrow
    pedestal for flat boxes). ``extend(builder, plant, scene_graph)``, when
    given, is called before the diagram is built (to add cameras, say).
    """
    config = config or ValidationConfig()
    if isinstance(plan_or_primitive, GraspPlan):
        primitive = plan_or_primitive.primitive
        grasp_type = plan_or_primitive.grasp_type
        X_OH = plan_or_primitive.X_OH
    else:
        primitive = plan_or_primitive
        if grasp_type is None or X_OH is None:
            raise ValueError("MakeValidationStation(primitive) needs grasp_type, X_OH")
    X_PO = RigidTransform() if X_PO is None else as_rigid_transform(X_PO, "X_PO")
    obj = primitive if obj is None else obj
    mesh_unit = None
    if isinstance(obj, MeshObject):
        shape, mesh_unit = _convex_from_mesh(obj.path)
        mass = obj.mass
    elif isinstance(obj, (Cylinder, Sphere, FlatBox)):
        shape = primitive_shape(obj)
        mass = config.object_mass or config.object_density * _shape_volume(shape)
    else:
        raise ValidationError(
            f"obj must be a Cylinder, Sphere, FlatBox or MeshObject, got "
            f"{type(obj).__name__}"
        )
    # Planned poses: the hand orientation fixes the primitive's; the
    # primitive rests on the support at its planned position.
    R_WH = hand_orientation(grasp_type)
    R_WP = R_WH @ X_OH.rotation().inverse()
    prim_shape = primitive_shape(primitive)
    xy = config.primitive_position
    z_P = config.support_height + _lowest_point(prim_shape, R_WP)
    X_WP = RigidTransform(R_WP, [xy[0], xy[1], z_P])
    X_WH = X_WP @ X_OH
    X_WO = X_WP @ X_PO
    # The real object is where X_PO puts it, resting on a support that
    # meets its lowest point (so a vertical offset raises or lowers the
    # support), 20 µm into it: a face lying exactly on compliant geometry
    # at t = 0 aborts Drake, and 0.5 mm into it (the first choice) pushed a
    # 1 cm thin box up with ~90 N at t = 0 and toppled it off its pedestal.
    lowest = _lowest_point(shape, X_WO.rotation())
    p = X_WO.translation().copy()
    support_top = p[2] - lowest
    p[2] -= 2e-5
    X_WO = RigidTransform(X_WO.rotation(), p)

    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlant(
        MultibodyPlantConfig(
            time_step=config.time_step,
            discrete_contact_approximation="sap",
            contact_model="hydroelastic_with_fallback",
        ),
        builder,
    )
    plant.set_name("plant")
    scene_graph.set_name("scene_graph")
    arm, hand = AddUr10eWithHand(plant)
    # Object.
    obj_model = plant.AddModelInstance("object")
    body = plant.AddRigidBody(
        "object", obj_model, _object_inertia(shape, mass, mesh_unit)
    )
    props = ProximityProperties()
    # Resolution of the object's tetrahedral mesh: half its smallest
    # dimension; for a ball half its radius (meshed coarser, a ball is a
    # polyhedron that rolls off its cradle: seen at R = 3 cm with 2.5 cm).
    if mesh_unit is not None:
        res = 0.01
    elif isinstance(shape, SphereShape):
        res = 0.5 * shape.radius()
    else:
        res = 0.5 * min(_shape_dims(shape))
    AddCompliantHydroelasticProperties(res, config.object_modulus, props)
    AddContactMaterial(
        dissipation=config.object_dissipation,
        friction=CoulombFriction(config.object_friction, config.object_friction),
        properties=props,
    )
    plant.RegisterCollisionGeometry(body, RigidTransform(), shape, "object", props)
    plant.RegisterVisualGeometry(
        body, RigidTransform(), shape, "object_visual", np.array([0.9, 0.55, 0.1, 1.0])
    )
    # Support: rigid hydroelastic, welded; chosen by the grasp.
    kind = {GraspType.POWER_SPHERE: "post", GraspType.LATERAL_PINCH: "pedestal"}.get(
        grasp_type, "table"
    )
    pieces = _support_for(_half_extents_W(shape, X_WO.rotation()), p, support_top, kind)
    sprops = ProximityProperties()
    AddRigidHydroelasticProperties(0.02, sprops)
    AddContactMaterial(
        dissipation=5.0, friction=CoulombFriction(0.5, 0.5), properties=sprops
    )
    support_ids = set()
    for k, (sup_shape, X_WS) in enumerate(pieces):
        piece_props = sprops
        if isinstance(sup_shape, SphereShape):
            # The cradle's small spheres need a mesh finer than their size.
            piece_props = ProximityProperties()
            AddRigidHydroelasticProperties(0.5 * sup_shape.radius(), piece_props)
            AddContactMaterial(
                dissipation=5.0,
                friction=CoulombFriction(0.5, 0.5),
                properties=piece_props,
            )
        support_ids.add(
            plant.RegisterCollisionGeometry(
                plant.world_body(), X_WS, sup_shape, f"support_{k}", piece_props
            )
        )
        plant.RegisterVisualGeometry(
            plant.world_body(),
            X_WS,
            sup_shape,
            f"support_visual_{k}",
            np.array([0.55, 0.45, 0.35, 1.0]),
        )
    # The floor, so that a dropped object comes to rest (the UR10e base is
    # on it at z = 0): a thin box, since Drake warns on rigid half-spaces.
    support_ids.add(
        plant.RegisterCollisionGeometry(
            plant.world_body(),
            RigidTransform([0, 0, -0.05]),
            Box(6.0, 6.0, 0.1),
            "ground",
            sprops,
        )
    )
    plant.set_gravity_enabled(arm, False)
    _set_gains(plant, arm, hand, config)
    plant.Finalize()
    plant.SetDefaultFloatingBaseBodyPose(body, X_WO)

    G = _hand_reference_matrix(plant, hand)
    hand_gain = builder.AddNamedSystem("hand_reference_to_desired_state", MatrixGain(G))
    builder.Connect(
        hand_gain.get_output_port(), plant.get_desired_state_input_port(hand)
    )
    builder.ExportInput(hand_gain.get_input_port(), "hand_position_reference")
    builder.ExportInput(plant.get_desired_state_input_port(arm), "arm_desired_state")
    builder.ExportOutput(plant.get_state_output_port(), "plant_state")
    builder.ExportOutput(plant.get_contact_results_output_port(), "contact_results")
    builder.ExportOutput(plant.get_body_poses_output_port(), "body_poses")
    if meshcat is not None:
        MeshcatVisualizer.AddToBuilder(
            builder,
            scene_graph,
            meshcat,
            MeshcatVisualizerParams(role=Role.kIllustration, prefix="station"),
        )
    if extend is not None:
        # A hook to add systems (e.g. cameras) that need the builder.
        extend(builder, plant, scene_graph)
    diagram = builder.Build()
    diagram.set_name("validation_station")
    scene = Scene(
        plant=plant,
        arm=arm,
        hand=hand,
        object_body=body,
        object_shape=shape,
        object_mass=mass,
        support_ids=support_ids,
        X_WO0=X_WO,
        support_top=support_top,
        X_WP=X_WP,
        X_WH=X_WH,
        hand_matrix=G,
    )
    return diagram, scene


def _shape_dims(shape) -> list[float]:
    if isinstance(shape, SphereShape):
        return [2 * shape.radius()]
    if isinstance(shape, CylinderShape):
        return [2 * shape.radius(), shape.length()]
    return [shape.width(), shape.depth(), shape.height()]


def _set_gains(plant, arm, hand, config: ValidationConfig) -> None:
    # Iterate over every actuator explicitly: before Finalize(),
    # GetJointActuatorIndices(model) is empty and gains set through it are
    # silently skipped (DESIGN.md 5).
    for i in range(plant.num_actuators()):
        a = plant.get_mutable_joint_actuator(JointActuatorIndex(i))
        name = a.joint().name()
        if a.model_instance() == arm:
            a.set_controller_gains(PdControllerGains(p=config.arm_kp, d=config.arm_kd))
        elif name.startswith("rh_WR"):
            a.set_controller_gains(
                PdControllerGains(p=config.wrist_kp, d=config.wrist_kd)
            )
        else:
            a.set_controller_gains(
                PdControllerGains(p=config.finger_kp, d=config.finger_kd)
            )
            a.set_effort_limit(config.finger_effort)


# --- Inverse kinematics ----------------------------------------------------

# A nominal UR10e posture (elbow up, wrist down) that seeds and regularises
# IK so that neighbouring poses get neighbouring solutions.
Q_ARM_NOMINAL = np.array([0.0, -1.9, 2.0, -1.7, -1.57, 0.0])


def _arm_seeds(p_WH: np.ndarray) -> list[np.ndarray]:
    """IK seeds: the nominal posture turned towards the target, elbow up and
    down, wrist either way."""
    pan = float(np.arctan2(p_WH[1], p_WH[0]))
    seeds = []
    for lift, elbow in ((-1.9, 2.0), (-1.2, 1.6), (-2.4, 2.4), (-0.6, -1.6)):
        for w1, w3 in ((-1.7, 0.0), (-1.7, np.pi / 2), (-0.2, -np.pi / 2)):
            seeds.append(np.array([pan, lift, elbow, w1, -1.57, w3]))
    return seeds


def solve_arm_ik(
    plant: MultibodyPlant,
    arm,
    X_WH: RigidTransform,
    q_seed: np.ndarray | None = None,
    *,
    position_tolerance: float = 1e-4,
    angle_tolerance: float = 2e-4,
) -> np.ndarray:
    """UR10e joint positions that put the hand base at X_WH (Drake IK),
    with the upper arm above the base plane and close to the seed (the
    previous posture when given, so that a lift stays on the same branch).

    Tries ``q_seed`` first, then a fixed set of postures turned towards the
    target; raises ValidationError when none converges within tolerance.
    """
    idx = np.array(
        [plant.GetJointByName(n, arm).position_start() for n in UR10E_JOINT_NAMES]
    )
    seeds = ([np.asarray(q_seed)] if q_seed is not None else []) + _arm_seeds(
        X_WH.translation()
    )
    last = None
    for seed in seeds:
        result, q = _solve_ik_once(
            plant, idx, X_WH, seed, position_tolerance, angle_tolerance
        )
        if result.is_success():
            return result.GetSolution(q)[idx]
        last = result
    p = X_WH.translation()
    raise ValidationError(
        "the approach pose is unreachable for the UR10e: no IK solution puts "
        f"the hand base at p_WH = {np.round(p, 3).tolist()} with the grasp's "
        f"orientation and the upper arm above the floor ({len(seeds)} seeds; "
        f"{last.get_solver_id().name()}: {last.get_solution_result()})"
    )


def _solve_ik_once(plant, idx, X_WH, seed, position_tolerance, angle_tolerance):
    ik = InverseKinematics(plant, with_joint_limits=True)
    frame_H = plant.GetFrameByName("rh_forearm")
    p = X_WH.translation()
    tol = np.full(3, position_tolerance)
    ik.AddPositionConstraint(
        frame_H, np.zeros(3), plant.world_frame(), p - tol, p + tol
    )
    ik.AddOrientationConstraint(
        frame_H, RotationMatrix(), plant.world_frame(), X_WH.rotation(), angle_tolerance
    )
    q = ik.q()
    q0 = plant.GetPositions(plant.CreateDefaultContext())
    q0[idx] = seed
    prog = ik.get_mutable_prog()
    # Only the arm moves: hold every other joint at its default.
    for k in np.setdiff1d(np.arange(plant.num_positions()), idx):
        prog.AddBoundingBoxConstraint(q0[k], q0[k], q[k])
    # The arm stands on the floor: its upper arm must stay above the base
    # plane (shoulder lift in [-pi, 0]); otherwise IK may return a posture
    # that passes through the floor.
    k_lift = idx[UR10E_JOINT_NAMES.index("shoulder_lift_joint")]
    prog.AddBoundingBoxConstraint(-np.pi, 0.0, q[k_lift])
    prog.AddQuadraticErrorCost(np.eye(6) * 0.1, seed, q[idx])
    prog.SetInitialGuess(q, q0)
    return Solve(prog), q


# --- The trial -------------------------------------------------------------


def _digit_of(name: str) -> str | None:
    for digit in ("ff", "mf", "rf", "lf", "th"):
        if f"rh_{digit}" in name:
            return digit
    if "palm" in name or "lfmetacarpal" in name:
        return "palm"
    return None


def _contact_summary(plant, scene: Scene, plant_context):
    results = plant.get_contact_results_output_port().Eval(plant_context)
    inspector = plant.get_geometry_query_input_port().Eval(plant_context).inspector()
    obj_geoms = set(plant.GetCollisionGeometriesForBody(scene.object_body))
    counts = {d: 0 for d in ("ff", "mf", "rf", "lf", "th", "palm")}
    grip = 0.0
    touching_support = False
    n_hydro = n_point = 0
    for i in range(results.num_hydroelastic_contacts()):
        info = results.hydroelastic_contact_info(i)
        s = info.contact_surface()
        a, b = s.id_M(), s.id_N()
        if a not in obj_geoms and b not in obj_geoms:
            continue
        other = b if a in obj_geoms else a
        if other in scene.support_ids:
            touching_support = True
            continue
        n_hydro += 1
        d = _digit_of(inspector.GetName(other))
        if d is not None:
            counts[d] += 1
        grip += float(np.linalg.norm(info.F_Ac_W().translational()))
    for i in range(results.num_point_pair_contacts()):
        info = results.point_pair_contact_info(i)
        a, b = info.point_pair().id_A, info.point_pair().id_B
        if a in obj_geoms or b in obj_geoms:
            other = b if a in obj_geoms else a
            if other in scene.support_ids:
                touching_support = True
            else:
                n_point += 1
    return counts, grip, touching_support, n_hydro, n_point


def _approach_overlap(plant, scene: Scene, plant_context) -> float:
    """Deepest penetration (m) between the hand's geometry and the object."""
    query = plant.get_geometry_query_input_port().Eval(plant_context)
    obj = set(plant.GetCollisionGeometriesForBody(scene.object_body))
    hand = set()
    for b in plant.GetBodyIndices(scene.hand):
        hand.update(plant.GetCollisionGeometriesForBody(plant.get_body(b)))
    depth = 0.0
    for pair in query.ComputePointPairPenetration():
        if (pair.id_A in obj and pair.id_B in hand) or (
            pair.id_B in obj and pair.id_A in hand
        ):
            depth = max(depth, pair.depth)
    return depth


def _tilt_deg(scene: Scene, R_WO: RotationMatrix) -> float:
    R0 = scene.X_WO0.rotation()
    if isinstance(scene.object_shape, CylinderShape):
        a0, a1 = R0.matrix()[:, 2], R_WO.matrix()[:, 2]
        return float(np.degrees(np.arccos(np.clip(abs(a0 @ a1), -1, 1))))
    R = R0.inverse() @ R_WO
    return float(np.degrees(R.ToAngleAxis().angle()))


def _arm_trajectory(q_approach, q_lift, t_lift0, t_lift1, t_end):
    """Hold, a smooth (zero end velocity) move to q_lift, hold."""
    breaks = [0.0, t_lift0, t_lift1, t_end]
    samples = np.column_stack([q_approach, q_approach, q_lift, q_lift])
    return PiecewisePolynomial.CubicShapePreserving(breaks, samples, True)


def _hand_trajectory(plan: GraspPlan, t0: float, close_time: float):
    """The plan's references held until t0, then replayed over close_time
    (its own breakpoints, time-scaled), then held."""
    traj = plan.q_trajectory
    breaks = np.array(traj.get_segment_times())
    T = breaks[-1] - breaks[0]
    times = np.concatenate([[0.0], t0 + (breaks - breaks[0]) * (close_time / T)])
    samples = np.column_stack([traj.value(breaks[0])] + [traj.value(b) for b in breaks])
    return PiecewisePolynomial.FirstOrderHold(times, samples)


def validate_grasp(
    plan: GraspPlan,
    obj: Primitive | MeshObject | None = None,
    *,
    X_PO: RigidTransform | None = None,
    config: ValidationConfig | None = None,
    meshcat: Meshcat | None = None,
    online: bool = False,
    extend=None,
) -> GraspOutcome:
    """Runs one trial: approach pose, close, lift, hold; returns the verdict.

    The arm holds the hand at the planned approach pose (IK) while the object
    settles on its support, the hand tracks the plan's references over
    ``close_time`` (offline: the recorded closure, time-scaled; online: the
    planner diagram streams them, in real time), the arm lifts the object by
    ``lift_height`` in ``lift_time`` and holds it for ``hold_time``.

    Success: during the hold the object moves less than ``slip_bound``
    relative to the palm, and at the end it is at least ``clearance`` above
    its support and not touching it. A hand that at its approach pose already
    enters the object deeper than ``approach_tolerance`` fails at once
    ("approach_collision"). ``extend`` is passed to MakeValidationStation.
    """
    config = config or ValidationConfig()
    wall0 = time.perf_counter()
    diagram, scene = MakeValidationStation(
        plan, obj, X_PO=X_PO, config=config, meshcat=meshcat, extend=extend
    )
    plant, arm = scene.plant, scene.arm
    q_app = solve_arm_ik(plant, arm, scene.X_WH)
    X_lift = RigidTransform(
        scene.X_WH.rotation(), scene.X_WH.translation() + [0, 0, config.lift_height]
    )
    q_lift = solve_arm_ik(plant, arm, X_lift, q_app)
    close_time = config.close_time
    if online:
        close_time = max(close_time, plan.closure_duration)
    t_close0 = config.approach_time
    t_lift0 = t_close0 + close_time
    t_lift1 = t_lift0 + config.lift_time
    t_end = t_lift1 + config.hold_time

    builder = DiagramBuilder()
    station = builder.AddNamedSystem("station", diagram)
    arm_traj = _arm_trajectory(q_app, q_lift, t_lift0, t_lift1, t_end)
    arm_src = builder.AddNamedSystem(
        "arm_trajectory", TrajectorySource(arm_traj, 1, True)
    )
    builder.Connect(
        arm_src.get_output_port(), station.GetInputPort("arm_desired_state")
    )
    if online:
        from drake_vmc.planner import MakeGraspPlanner

        planner = builder.AddNamedSystem(
            "planner",
            MakeGraspPlanner(
                plan.primitive, plan.grasp_type, plan.params, X_OH=plan.X_OH
            ),
        )
        builder.Connect(
            planner.GetOutputPort("hand_position_reference"),
            station.GetInputPort("hand_position_reference"),
        )
    else:
        hand_src = builder.AddNamedSystem(
            "hand_trajectory",
            TrajectorySource(_hand_trajectory(plan, t_close0, close_time)),
        )
        builder.Connect(
            hand_src.get_output_port(), station.GetInputPort("hand_position_reference")
        )
    root = builder.Build()
    simulator = Simulator(root)
    ctx = simulator.get_mutable_context()
    pctx = plant.GetMyMutableContextFromRoot(ctx)
    plant.SetPositions(pctx, arm, q_app)
    q_hand0 = plan.coupled_reference(
        plan.q_trajectory.value(plan.q_trajectory.start_time()).ravel()
    )
    plant.SetPositions(pctx, scene.hand, q_hand0)
    plant.SetFreeBodyPose(pctx, scene.object_body, scene.X_WO0)
    simulator.Initialize()
    overlap = _approach_overlap(plant, scene, pctx)

    def failed(reason: str, sim_time: float, detail: str = "") -> GraspOutcome:
        return GraspOutcome(
            success=False,
            reason=reason,
            slip=0.0 if reason == "approach_collision" else float("nan"),
            tilt_deg=0.0,
            lift=0.0,
            contacts={d: 0 for d in ("ff", "mf", "rf", "lf", "th", "palm")},
            grip_force=0.0,
            hydroelastic_contacts=0,
            point_contacts=0,
            object_mass=scene.object_mass,
            sim_time=sim_time,
            wall_time=time.perf_counter() - wall0,
            plan_wall_time=plan.wall_time,
            approach_overlap=overlap,
            detail=detail,
        )

    if overlap > config.approach_tolerance:
        return failed("approach_collision", 0.0)
    if meshcat is not None:
        # Look at the object from beside the robot.
        target = scene.X_WO0.translation()
        meshcat.SetCameraPose(target + np.array([-0.25, -0.75, 0.35]), target)
        meshcat.StartRecording(set_visualizations_while_recording=False)
    palm = plant.GetBodyByName("rh_palm")

    def rel_position():
        X_WC = plant.EvalBodyPoseInWorld(pctx, palm)
        X_WO = plant.EvalBodyPoseInWorld(pctx, scene.object_body)
        return (X_WC.inverse() @ X_WO).translation(), X_WO

    z0 = scene.X_WO0.translation()[2]
    hist = []
    dt = 0.05
    t = t_lift1
    try:
        simulator.AdvanceTo(t_lift1)
        p_rel0, X_WO = rel_position()
        while t < t_end - 1e-9:
            t = min(t + dt, t_end)
            simulator.AdvanceTo(t)
            p_rel, X_WO = rel_position()
            hist.append(p_rel - p_rel0)
    except RuntimeError as e:
        # A NaN pose or a contact solver that gives up: the trial has no
        # verdict from physics; record it as failed, with the message.
        t_fail = ctx.get_time()
        return failed("diverged", t_fail, f"at t = {t_fail:.3f} s: {e}")
    finally:
        if meshcat is not None:
            meshcat.StopRecording()
            meshcat.PublishRecording()
    hist = np.array(hist)
    slip = float(np.linalg.norm(hist, axis=1).max()) if hist.size else 0.0
    lift = float(X_WO.translation()[2] - z0)
    counts, grip, touching, n_hydro, n_point = _contact_summary(plant, scene, pctx)
    lowest = _lowest_point(scene.object_shape, X_WO.rotation())
    above = X_WO.translation()[2] - lowest - scene.support_top
    if lift < 0.5 * config.lift_height:
        reason = "dropped" if sum(counts.values()) == 0 else "not_lifted"
    elif touching or above < config.clearance:
        reason = "touching_support"
    elif slip >= config.slip_bound:
        reason = "slipped"
    else:
        reason = "held"
    return GraspOutcome(
        success=reason == "held",
        reason=reason,
        slip=slip,
        tilt_deg=_tilt_deg(scene, X_WO.rotation()),
        lift=lift,
        contacts=counts,
        grip_force=grip,
        hydroelastic_contacts=n_hydro,
        point_contacts=n_point,
        object_mass=scene.object_mass,
        sim_time=t_end,
        wall_time=time.perf_counter() - wall0,
        plan_wall_time=plan.wall_time,
        approach_overlap=overlap,
        slip_history=hist,
    )
