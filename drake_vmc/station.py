"""The validation station: a second plant with hydroelastic contact in which
the Shadow Hand on a UR10e closes on the real object, lifts it and holds it.

``MakeValidationStation(scenario, meshcat)`` mirrors manipulation's
``MakeHardwareStation``: a scenario in, a Diagram out, whose default context
is ready to simulate (the arm at its approach pose, the hand at the plan's
first reference, the object resting on its support), with the arm's
approach-hold-lift-hold trajectory and the hand references (a replayed
plan, the online planner, or an input port) inside.

Frames (the package key): W world, H the hand base, P the primitive the
grasp was planned on, O the real object.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from pydrake.geometry import (
    AddCompliantHydroelasticProperties,
    AddContactMaterial,
    AddRigidHydroelasticProperties,
    Box,
    GeometryId,
    Meshcat,
    MeshcatVisualizer,
    MeshcatVisualizerParams,
    ProximityProperties,
    Role,
)
from pydrake.geometry import Cylinder as CylinderShape
from pydrake.geometry import Sphere as SphereShape
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.plant import (
    AddMultibodyPlant,
    CoulombFriction,
    MultibodyPlant,
    MultibodyPlantConfig,
)
from pydrake.multibody.tree import (
    JointActuatorIndex,
    ModelInstanceIndex,
    PdControllerGains,
)
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import MatrixGain, TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from drake_vmc.arm_ik import solve_arm_ik
from drake_vmc.grasps import GraspType
from drake_vmc.objects import (
    ObjectModel,
    half_extents_W,
    lowest_point,
    make_object_model,
    primitive_shape,
)
from drake_vmc.placement import default_X_PH, preshape_vector
from drake_vmc.plan import GraspPlan
from drake_vmc.planner import MakeGraspPlanner, plan_grasp
from drake_vmc.primitives import Primitive
from drake_vmc.robots import (
    AddUr10eWithHand,
    coupled_reference,
    coupled_reference_matrix,
)
from drake_vmc.scenario import ValidationConfig, ValidationScenario
from drake_vmc.visualization import look_at

# The support each grasp's object rests on (scenario support kind "auto").
SUPPORT_FOR_GRASP = {
    GraspType.MEDIUM_WRAP: "table",
    GraspType.POWER_SPHERE: "post",
    GraspType.LATERAL_PINCH: "pedestal",
}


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


def support_pieces(half_extents_W: np.ndarray, p_WO: np.ndarray, top: float, kind: str):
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


@dataclasses.dataclass
class TrialPhases:
    """Start times of the trial's phases (s): the hand closes from
    ``close``, the arm lifts from ``lift`` to ``hold`` and holds until
    ``end``."""

    close: float
    lift: float
    hold: float
    end: float


@dataclasses.dataclass
class Station:
    """What ``build_station`` built: the Diagram and where things are."""

    diagram: Diagram
    plant: MultibodyPlant
    arm: ModelInstanceIndex
    hand: ModelInstanceIndex
    grasp_type: GraspType
    primitive: Primitive
    # The plan whose references the hand replays (None: online or input).
    plan: GraspPlan | None
    object_model: ObjectModel
    # Collision geometries of the support pieces and the floor.
    support_ids: set[GeometryId]
    # Height of the top of the object's support (m).
    support_top: float
    X_WP: RigidTransform
    X_WH: RigidTransform
    # The object's initial pose.
    X_WO0: RigidTransform
    q_arm_approach: np.ndarray
    q_arm_lift: np.ndarray
    phases: TrialPhases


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


def build_station(
    scenario: ValidationScenario,
    meshcat: Meshcat | None = None,
    *,
    plan: GraspPlan | None = None,
    extend=None,
) -> Station:
    """Builds the station of ``scenario`` (see ``MakeValidationStation``).

    ``plan``, when given, is the plan the hand replays (or, online, whose
    primitive, grasp and parameters the streaming planner uses): it
    overrides the scenario's primitive, grasp, parameters and reference
    file. ``extend(builder, plant, scene_graph)``, when given, is called
    before the diagram is built (to add cameras or forces, say).
    """
    config: ValidationConfig = scenario.validation
    source = scenario.hand_reference
    if plan is None and source == "plan_file":
        plan = GraspPlan.load(scenario.plan_file)
    if plan is not None:
        primitive, g, params, X_PH = (
            plan.primitive,
            plan.grasp_type,
            plan.params,
            plan.X_PH,
        )
    else:
        primitive = scenario.make_primitive()
        g = scenario.make_grasp_type()
        params = scenario.make_params()
        X_PH = default_X_PH(primitive, g, params)
        if source == "plan":
            plan = plan_grasp(primitive, g, params, config=scenario.planner)
    obj = scenario.object.make(primitive)
    model = make_object_model(
        obj, density=config.object_density, mass=scenario.object.mass
    )
    shape = model.shape

    # Planned poses: the hand orientation fixes the primitive's; the
    # primitive rests on the support at its planned position.
    R_WH = hand_orientation(g)
    R_WP = R_WH @ X_PH.rotation().inverse()
    xy = scenario.support.primitive_position
    z_P = scenario.support.height + lowest_point(primitive_shape(primitive), R_WP)
    X_WP = RigidTransform(R_WP, [xy[0], xy[1], z_P])
    X_WH = X_WP @ X_PH
    X_WO = X_WP @ scenario.object.get_X_PO()
    # The real object is where X_PO puts it, resting on a support that
    # meets its lowest point (so a vertical offset raises or lowers the
    # support), 20 µm into it: a face lying exactly on compliant geometry
    # at t = 0 aborts Drake, and 0.5 mm into it (the first choice) pushed a
    # 1 cm thin box up with ~90 N at t = 0 and toppled it off its pedestal.
    p = X_WO.translation().copy()
    support_top = p[2] - lowest_point(shape, X_WO.rotation())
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
    body = plant.AddRigidBody("object", plant.AddModelInstance("object"), model.inertia)
    props = ProximityProperties()
    AddCompliantHydroelasticProperties(model.resolution, config.object_modulus, props)
    AddContactMaterial(
        dissipation=config.object_dissipation,
        friction=CoulombFriction(config.object_friction, config.object_friction),
        properties=props,
    )
    plant.RegisterCollisionGeometry(body, RigidTransform(), shape, "object", props)
    plant.RegisterVisualGeometry(
        body, RigidTransform(), shape, "object_visual", np.array([0.9, 0.55, 0.1, 1.0])
    )
    kind = scenario.support.kind
    if kind == "auto":
        kind = SUPPORT_FOR_GRASP[g]
    pieces = support_pieces(
        half_extents_W(shape, X_WO.rotation()), p, support_top, kind
    )
    support_ids = _add_support(plant, pieces)
    plant.set_gravity_enabled(arm, False)
    _set_gains(plant, arm, config)
    plant.Finalize()
    plant.SetDefaultFloatingBaseBodyPose(body, X_WO)

    # The arm: IK at the approach pose and 10 cm above it.
    q_app = solve_arm_ik(plant, arm, X_WH)
    X_lift = RigidTransform(
        X_WH.rotation(), X_WH.translation() + [0, 0, config.lift_height]
    )
    q_lift = solve_arm_ik(plant, arm, X_lift, q_app)
    close_time = config.close_time
    if source == "online":
        close_time = max(
            close_time,
            plan.closure_duration if plan is not None else config.online_close_time,
        )
    t_close = config.approach_time
    phases = TrialPhases(
        close=t_close,
        lift=t_close + close_time,
        hold=t_close + close_time + config.lift_time,
        end=t_close + close_time + config.lift_time + config.hold_time,
    )
    if scenario.arm_reference == "input_port":
        builder.ExportInput(
            plant.get_desired_state_input_port(arm), "arm_desired_state"
        )
    else:
        arm_src = builder.AddNamedSystem(
            "arm_trajectory",
            TrajectorySource(
                _arm_trajectory(q_app, q_lift, phases.lift, phases.hold, phases.end),
                1,
                True,
            ),
        )
        builder.Connect(
            arm_src.get_output_port(), plant.get_desired_state_input_port(arm)
        )
    plant.SetDefaultPositions(arm, q_app)

    # The hand: references (24, Shadow order) -> the coupled hand's desired
    # state; desired velocities zero (a position reference, as the real
    # hand's controller receives).
    act = [
        plant.get_joint_actuator(a).joint().name()
        for a in plant.GetJointActuatorIndices(hand)
    ]
    G = np.vstack([coupled_reference_matrix(act), np.zeros((len(act), 24))])
    hand_gain = builder.AddNamedSystem("hand_reference_to_desired_state", MatrixGain(G))
    builder.Connect(
        hand_gain.get_output_port(), plant.get_desired_state_input_port(hand)
    )
    if source == "input_port":
        builder.ExportInput(hand_gain.get_input_port(), "hand_position_reference")
        q_hand0 = preshape_vector(params)
    elif source == "online":
        planner = builder.AddNamedSystem(
            "planner", MakeGraspPlanner(primitive, g, params, X_PH=X_PH)
        )
        builder.Connect(
            planner.GetOutputPort("hand_position_reference"), hand_gain.get_input_port()
        )
        q_hand0 = preshape_vector(params)
    else:
        src = builder.AddNamedSystem(
            "hand_trajectory",
            TrajectorySource(_hand_trajectory(plan, phases.close, close_time)),
        )
        builder.Connect(src.get_output_port(), hand_gain.get_input_port())
        q_hand0 = plan.q_trajectory.value(plan.q_trajectory.start_time()).ravel()
    plant.SetDefaultPositions(hand, coupled_reference(q_hand0))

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
        # Look at the object from beside the robot.
        look_at(meshcat, X_WO.translation(), [-0.25, -0.75, 0.35])
    if extend is not None:
        extend(builder, plant, scene_graph)
    diagram = builder.Build()
    diagram.set_name("validation_station")
    return Station(
        diagram=diagram,
        plant=plant,
        arm=arm,
        hand=hand,
        grasp_type=g,
        primitive=primitive,
        plan=plan,
        object_model=model,
        support_ids=support_ids,
        support_top=support_top,
        X_WP=X_WP,
        X_WH=X_WH,
        X_WO0=X_WO,
        q_arm_approach=q_app,
        q_arm_lift=q_lift,
        phases=phases,
    )


def MakeValidationStation(
    scenario: ValidationScenario | None = None,
    meshcat: Meshcat | None = None,
    *,
    plan: GraspPlan | None = None,
    extend=None,
) -> Diagram:
    """The validation station of ``scenario`` (default: the shipped default
    scenario) as a Diagram whose default context is ready to simulate:
    ``Simulator(MakeValidationStation(s)).AdvanceTo(t)`` runs the trial.

    Systems (named): ``plant``, ``scene_graph``, ``arm_trajectory``,
    ``hand_reference_to_desired_state`` and, by ``hand_reference``,
    ``hand_trajectory`` (plan, plan_file) or ``planner`` (online).
    Input ports, only when the scenario asks for them:
    ``hand_position_reference`` (hand_reference "input_port"; 24, Shadow
    order) and ``arm_desired_state`` (arm_reference "input_port"; 12, UR10e
    positions then velocities). Output ports: ``plant_state``,
    ``contact_results``, ``body_poses``. Raises ValueError on a bad scenario and
    ``arm_ik.UnreachableError`` when the arm cannot reach the grasp.
    """
    if scenario is None:
        from drake_vmc.scenario import default_scenario

        scenario = default_scenario()
    return build_station(scenario, meshcat, plan=plan, extend=extend).diagram


def _add_support(plant: MultibodyPlant, pieces) -> set[GeometryId]:
    """Welds the support pieces (rigid hydroelastic) and the floor."""

    def props_for(resolution: float) -> ProximityProperties:
        props = ProximityProperties()
        AddRigidHydroelasticProperties(resolution, props)
        AddContactMaterial(
            dissipation=5.0, friction=CoulombFriction(0.5, 0.5), properties=props
        )
        return props

    sprops = props_for(0.02)
    ids = set()
    for k, (sup_shape, X_WS) in enumerate(pieces):
        # The cradle's small spheres need a mesh finer than their size.
        piece_props = (
            props_for(0.5 * sup_shape.radius())
            if isinstance(sup_shape, SphereShape)
            else sprops
        )
        ids.add(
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
    ids.add(
        plant.RegisterCollisionGeometry(
            plant.world_body(),
            RigidTransform([0, 0, -0.05]),
            Box(6.0, 6.0, 0.1),
            "ground",
            sprops,
        )
    )
    return ids


def _set_gains(plant, arm, config: ValidationConfig) -> None:
    # Iterate over every actuator explicitly: before Finalize(),
    # GetJointActuatorIndices(model) is empty and gains set through it are
    # silently skipped (measured with drake 1.58).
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
