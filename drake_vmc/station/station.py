"""The validation station: a second plant with hydroelastic contact in which
the Shadow Hand on a UR10e closes on the real object, lifts it and holds it.

``MakeValidationStation(scenario, meshcat)`` mirrors manipulation's
``MakeHardwareStation``: a scenario in, a Diagram out, whose default context
is ready to simulate (the arm at its pre-grasp pose, the hand at its first
reference, the object resting on its fixture). It only assembles: the plan,
the placement and the arm's IK are resolved before it (``setup``).

A trial runs as a real robot runs it: the hand waits at a pre-grasp pose
while the object settles, moves to the grasp pose along a straight
Cartesian path (guarded: it stops where the hand first presses on the
object), closes its fingers, and the arm lifts from there and holds. Where
the real object differs from the primitive the hand may touch it on the
way, and push it: that is physics, not a verdict.

Frames (the package key): W world, H the hand base, P the primitive the
grasp was planned on, O the real object.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from pydrake.geometry import (
    GeometryId,
    Meshcat,
    MeshcatVisualizer,
    MeshcatVisualizerParams,
    Rgba,
    Role,
)
from pydrake.math import RigidTransform
from pydrake.multibody.meshcat import ContactVisualizer, ContactVisualizerParams
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlant
from pydrake.multibody.tree import ModelInstanceIndex
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import Adder, MatrixGain, TrajectorySource

from drake_vmc.common.grasps import GraspType
from drake_vmc.common.meshcat_view import look_at_grasp
from drake_vmc.common.primitives import Primitive, primitive_shape
from drake_vmc.common.robots import (
    TENDON_SPLIT,
    AddUr10eWithHand,
    coupled_reference,
    coupled_reference_matrix,
    tendon_reference_matrices,
)
from drake_vmc.station.arm_motion import GuardedArmTrajectory, TrialPhases
from drake_vmc.station.contact_sensor import ObjectContactSensor, digit_of
from drake_vmc.station.plant_parts import (
    add_object,
    add_support,
    filter_arm_contacts,
    plant_config,
    set_gains,
)
from drake_vmc.station.reach import (
    raise_if_too_close,
    robot_geometries,
    support_clearance,
)
from drake_vmc.station.real_objects import ObjectModel
from drake_vmc.station.scenario import ONLINE_REFERENCES, ValidationScenario
from drake_vmc.station.setup import StationSetup, resolve_station
from drake_vmc.station.tactile import TactilePrimitiveEstimator
from drake_vmc.station.touch_hold import TouchHold
from drake_vmc.station.wrist_latch import WristLatch
from drake_vmc.vmc.closure_replay import replay_trajectory
from drake_vmc.vmc.placement import preshape_vector
from drake_vmc.vmc.plan import GraspPlan
from drake_vmc.vmc.planner import MakeGraspPlanner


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
    # The hand base at the grasp and at the pre-grasp.
    X_WH: RigidTransform
    X_WH_pregrasp: RigidTransform
    # The object's initial pose.
    X_WO0: RigidTransform
    # Arm postures along the approach (pre-grasp first, grasp last).
    q_arm_path: list[np.ndarray]
    phases: TrialPhases
    arm_trajectory: GuardedArmTrajectory
    # Least signed distance between the robot and the support along the
    # approach and the lift (m); NaN until ``check_approach``.
    approach_clearance: float = float("nan")
    # Deepest overlap of the hand at its grasp pose (preshaped) with the
    # object at its start (m): > 0 means the approach will touch it.
    approach_overlap: float = 0.0

    @property
    def q_arm_grasp(self) -> np.ndarray:
        return self.q_arm_path[-1]


def _add_arm_reference(builder, plant, arm, setup: StationSetup):
    """The arm's guarded trajectory (or, ``arm_reference`` "input_port", an
    exported ``arm_desired_state``)."""
    config = setup.scenario.validation
    m = setup.arm
    arm_traj = m.trajectory(
        setup.phases, stop_force=config.approach_stop_force, period=config.time_step
    )
    arm_src = None
    if setup.scenario.arm_reference == "input_port":
        builder.ExportInput(
            plant.get_desired_state_input_port(arm), "arm_desired_state"
        )
    else:
        arm_src = builder.AddNamedSystem("arm_trajectory", arm_traj)
        builder.Connect(
            arm_src.get_arm_desired_state_output_port(),
            plant.get_desired_state_input_port(arm),
        )
    plant.SetDefaultPositions(arm, m.q_path[0])
    return arm_traj, arm_src


def _add_hand_reference(builder, plant, arm, hand, setup: StationSetup, support_ids):
    """The hand's references (24, Shadow order) into the coupled hand's
    desired state (velocities zero: a position reference, as the real
    hand's controller receives), from the replayed plan, the online planner
    or an exported input port."""
    scenario, grasp = setup.scenario, setup.grasp
    act = [
        plant.get_joint_actuator(a).joint().name()
        for a in plant.GetJointActuatorIndices(hand)
    ]
    n = len(act)
    if scenario.validation.finger_coupling == "tendon":
        G_r, G_q = tendon_reference_matrices(act, TENDON_SPLIT)
        G = np.vstack([G_r, np.zeros((n, 24))])
        hand_gain = builder.AddNamedSystem(
            "hand_reference_to_desired_state", MatrixGain(G)
        )
        # The tendon's split feeds back the hand's measured joints.
        G_x = np.zeros((2 * n, 48))
        G_x[:n, :24] = G_q
        state_gain = builder.AddNamedSystem("tendon_split", MatrixGain(G_x))
        add = builder.AddNamedSystem("hand_desired_state", Adder(2, 2 * n))
        builder.Connect(plant.get_state_output_port(hand), state_gain.get_input_port())
        builder.Connect(hand_gain.get_output_port(), add.get_input_port(0))
        builder.Connect(state_gain.get_output_port(), add.get_input_port(1))
        builder.Connect(add.get_output_port(), plant.get_desired_state_input_port(hand))
    else:
        G = np.vstack([coupled_reference_matrix(act), np.zeros((n, 24))])
        hand_gain = builder.AddNamedSystem(
            "hand_reference_to_desired_state", MatrixGain(G)
        )
        builder.Connect(
            hand_gain.get_output_port(), plant.get_desired_state_input_port(hand)
        )
    target, hold = _add_reference_filters(
        builder, plant, hand, setup, hand_gain.get_input_port()
    )
    source = scenario.hand_reference
    if source == "input_port":
        builder.ExportInput(target, "hand_position_reference")
        q_hand0 = preshape_vector(grasp.params)
    elif source in ONLINE_REFERENCES:
        # The virtual hand starts closing when the approach ends.
        tactile = source == "online_tactile"
        planner = builder.AddNamedSystem(
            "planner",
            MakeGraspPlanner(
                grasp.primitive,
                grasp.grasp_type,
                grasp.params,
                X_PH=grasp.X_PH,
                start_time=setup.phases.close,
                support_plane=grasp.support_plane,
                primitive_pose_input=tactile,
            ),
        )
        builder.Connect(planner.GetOutputPort("hand_position_reference"), target)
        if tactile:
            _add_tactile_estimator(
                builder, plant, arm, hand, planner, setup, support_ids
            )
        q_hand0 = preshape_vector(grasp.params)
    else:
        plan = grasp.plan
        replay = replay_trajectory(
            plan,
            setup.phases.close,
            setup.close_time,
            scenario.validation.synchronous_closure,
            scenario.validation.free_wrist,
        )
        src = builder.AddNamedSystem(
            "hand_trajectory",
            TrajectorySource(replay),
        )
        builder.Connect(src.get_output_port(), target)
        q_hand0 = replay.value(replay.start_time()).ravel()
    plant.SetDefaultPositions(hand, coupled_reference(q_hand0))
    return hold


def _add_reference_filters(builder, plant, hand, setup: StationSetup, target):
    """(the port the hand's references go into, the touch hold or None):
    the touch reflex (``touch_hold.TouchHold``, with ``touch_hold``) and the
    free wrist's latch (``wrist_latch.WristLatch``, with ``free_wrist``
    "latched" on a free wrist), each in front of ``target``."""
    config, grasp = setup.scenario.validation, setup.grasp

    def insert(name, system):
        # ``system`` between the references and ``target``, fed the hand's
        # state; its reference input is the new target.
        system = builder.AddNamedSystem(name, system)
        builder.Connect(system.get_output_port(), target)
        builder.Connect(
            plant.get_state_output_port(hand), system.get_hand_state_input_port()
        )
        return system, system.get_hand_position_reference_input_port()

    hold = None
    if config.touch_hold:
        hold, target = insert(
            "touch_hold", TouchHold(config.time_step, end_time=setup.phases.lift)
        )
    if config.free_wrist == "latched" and grasp.params.wrist_stiffness == 0:
        _, target = insert(
            "wrist_latch", WristLatch(config.time_step, setup.phases.lift)
        )
    return target, hold


def _add_tactile_estimator(
    builder, plant, arm, hand, planner, setup, support_ids
) -> None:
    """The touch's estimate of the primitive (``tactile``) into the online
    planner's ``primitive_pose``: from the hand's contacts with what is
    neither the robot nor the scene the robot knows (the support pieces
    and the floor, ``support_ids``)."""
    hand_ids = robot_geometries(plant, hand)
    robot = robot_geometries(plant, arm, hand)
    estimator = builder.AddNamedSystem(
        "tactile_estimator",
        TactilePrimitiveEstimator(
            setup.grasp.primitive,
            setup.grasp.X_PH.inverse(),
            plant.GetBodyByName("rh_forearm", hand).index(),
            hand_ids,
            robot | set(support_ids),
            setup.scenario.tactile,
            end_time=setup.phases.lift,
            touch_offset=setup.scenario.tactile.soft_touch
            * setup.grasp.params.squeeze_depth,
        ),
    )
    builder.Connect(
        plant.get_contact_results_output_port(),
        estimator.get_contact_results_input_port(),
    )
    builder.Connect(
        plant.get_body_poses_output_port(), estimator.get_body_poses_input_port()
    )
    builder.Connect(
        estimator.get_primitive_pose_output_port(),
        planner.GetInputPort("primitive_pose"),
    )


def _add_contact_sensor(builder, plant, hand, body, support_ids, arm_src):
    """The object's contact sensor, its outputs exported and fed to the
    arm's guard."""
    sensor = builder.AddNamedSystem(
        "object_contact_sensor",
        ObjectContactSensor(
            set(plant.GetCollisionGeometriesForBody(body)),
            support_ids,
            {
                g: d
                for b in plant.GetBodyIndices(hand)
                if (d := digit_of(plant.get_body(b).name())) is not None
                for g in plant.GetCollisionGeometriesForBody(plant.get_body(b))
            },
        ),
    )
    builder.Connect(
        plant.get_contact_results_output_port(),
        sensor.get_contact_results_input_port(),
    )
    builder.ExportOutput(sensor.get_object_contact_output_port(), "object_contact")
    builder.ExportOutput(sensor.get_digit_forces_output_port(), "digit_forces")
    if arm_src is not None:
        builder.Connect(
            sensor.get_object_contact_output_port(),
            arm_src.get_object_contact_input_port(),
        )
    return sensor


def _add_meshcat(builder, scene_graph, plant, meshcat, setup: StationSetup) -> None:
    """The station drawn in ``meshcat``: the scene, the primitive the plan
    believes in (translucent, where it was planned: the real object may lie
    elsewhere), the contact forces, the view framed on the grasp."""
    MeshcatVisualizer.AddToBuilder(
        builder,
        scene_graph,
        meshcat,
        MeshcatVisualizerParams(role=Role.kIllustration, prefix="station"),
    )
    meshcat.SetObject(
        "planned_primitive",
        primitive_shape(setup.grasp.primitive),
        Rgba(0.2, 0.55, 1.0, 0.3),
    )
    meshcat.SetTransform("planned_primitive", setup.placement.X_WP)
    ContactVisualizer.AddToBuilder(
        builder,
        plant,
        meshcat,
        ContactVisualizerParams(
            prefix="station/contact_forces", newtons_per_meter=200.0
        ),
    )
    look_at_grasp(meshcat, setup.placement.X_WO.translation())


def assemble_station(
    setup: StationSetup, meshcat: Meshcat | None = None, *, extend=None
) -> Station:
    """The station Diagram of a resolved ``setup``: plant (arm, hand,
    object, fixture, floor), arm and hand references, contact sensor, and
    Meshcat when given. ``extend(builder, plant, scene_graph)``, when given,
    is called before the diagram is built (to add cameras or forces, say)."""
    config = setup.scenario.validation
    placed = setup.placement
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlant(plant_config(config), builder)
    plant.set_name("plant")
    scene_graph.set_name("scene_graph")
    arm, hand = AddUr10eWithHand(plant, coupled=config.finger_coupling == "rigid")
    body = add_object(plant, setup.object_model, config)
    support_ids = add_support(plant, placed.support_pieces, config)
    # The arm and the hand carry their own links' weight (their controllers
    # compensate gravity); the object does not.
    plant.set_gravity_enabled(arm, False)
    plant.set_gravity_enabled(hand, False)
    set_gains(plant, arm, config)
    plant.Finalize()
    filter_arm_contacts(plant, scene_graph, arm, hand)
    plant.SetDefaultFloatingBaseBodyPose(body, placed.X_WO)
    arm_traj, arm_src = _add_arm_reference(builder, plant, arm, setup)
    hold = _add_hand_reference(builder, plant, arm, hand, setup, support_ids)
    builder.ExportOutput(plant.get_state_output_port(), "plant_state")
    builder.ExportOutput(plant.get_contact_results_output_port(), "contact_results")
    builder.ExportOutput(plant.get_body_poses_output_port(), "body_poses")
    sensor = _add_contact_sensor(builder, plant, hand, body, support_ids, arm_src)
    if hold is not None:
        builder.Connect(
            sensor.get_digit_forces_output_port(), hold.get_digit_forces_input_port()
        )
    builder.ExportOutput(
        plant.get_net_actuation_output_port(hand), "hand_net_actuation"
    )
    if meshcat is not None:
        _add_meshcat(builder, scene_graph, plant, meshcat, setup)
    if extend is not None:
        extend(builder, plant, scene_graph)
    diagram = builder.Build()
    diagram.set_name("validation_station")
    return Station(
        diagram=diagram,
        plant=plant,
        arm=arm,
        hand=hand,
        grasp_type=setup.grasp.grasp_type,
        primitive=setup.grasp.primitive,
        plan=setup.grasp.plan,
        object_model=setup.object_model,
        support_ids=support_ids,
        support_top=placed.support_top,
        X_WP=placed.X_WP,
        X_WH=setup.X_WH,
        X_WH_pregrasp=setup.X_WH_pregrasp,
        X_WO0=placed.X_WO,
        q_arm_path=setup.arm.q_path,
        phases=setup.phases,
        arm_trajectory=arm_traj,
    )


def approach_geometry(station: Station) -> tuple[float, float]:
    """(clearance, overlap): the least signed distance between the robot and
    the support along the approach and the lift (``reach.support_clearance``),
    and the deepest overlap of the hand at its grasp pose with the object at
    its start."""
    plant, phases, arm_traj = station.plant, station.phases, station.arm_trajectory
    ctx = station.diagram.CreateDefaultContext()
    pctx = plant.GetMyMutableContextFromRoot(ctx)
    robot = robot_geometries(plant, station.arm, station.hand)
    hand_ids = robot_geometries(plant, station.hand)
    obj = set(plant.GetCollisionGeometriesForBody(plant.GetBodyByName("object")))
    clearance = support_clearance(
        plant, pctx, station.arm, robot, station.support_ids, arm_traj, phases
    )
    overlap = 0.0
    plant.SetPositions(pctx, station.arm, arm_traj.q_at(phases.close))
    query = plant.get_geometry_query_input_port().Eval(pctx)
    for pair in query.ComputePointPairPenetration():
        a, b = pair.id_A, pair.id_B
        if (a in obj and b in hand_ids) or (b in obj and a in hand_ids):
            overlap = max(overlap, pair.depth)
    return clearance, float(overlap)


def check_approach(station: Station, support_clearance: float) -> Station:
    """``station`` with its approach geometry measured; raises
    ``arm_ik.UnreachableError`` when the path comes closer to the support
    than ``support_clearance`` (``reach.check_reach`` measures it without
    assembling a station)."""
    clearance, overlap = approach_geometry(station)
    raise_if_too_close(clearance, support_clearance)
    return dataclasses.replace(
        station, approach_clearance=clearance, approach_overlap=overlap
    )


def build_station(
    scenario: ValidationScenario | StationSetup,
    meshcat: Meshcat | None = None,
    *,
    plan: GraspPlan | None = None,
    extend=None,
) -> Station:
    """The station of ``scenario`` (resolved with ``plan`` first when it is
    not a ``StationSetup``), assembled and its approach checked (see
    ``MakeValidationStation``)."""
    setup = (
        scenario
        if isinstance(scenario, StationSetup)
        else resolve_station(scenario, plan)
    )
    station = assemble_station(setup, meshcat, extend=extend)
    return check_approach(station, setup.scenario.validation.support_clearance)


def MakeValidationStation(
    scenario: ValidationScenario | StationSetup | None = None,
    meshcat: Meshcat | None = None,
    *,
    plan: GraspPlan | None = None,
    extend=None,
) -> Diagram:
    """The validation station of ``scenario`` (default: the shipped default
    scenario; a ``setup.StationSetup`` is assembled as resolved) as a Diagram
    whose default context is ready to simulate:
    ``Simulator(MakeValidationStation(s)).AdvanceTo(t)`` runs the trial.

    Systems (named): ``plant``, ``scene_graph``, ``arm_trajectory`` (a
    ``GuardedArmTrajectory``), ``object_contact_sensor``,
    ``hand_reference_to_desired_state`` and, by ``hand_reference``,
    ``hand_trajectory`` (plan, plan_file) or ``planner`` (online).
    Input ports, only when the scenario asks for them:
    ``hand_position_reference`` (hand_reference "input_port"; 24, Shadow
    order) and ``arm_desired_state`` (arm_reference "input_port"; 12, UR10e
    positions then velocities). Output ports: ``plant_state``,
    ``contact_results``, ``body_poses``, ``object_contact`` (hand force,
    hand contacts, support contact), ``digit_forces`` (the hand force by
    digit: ff, mf, rf, lf, th, palm) and ``hand_net_actuation`` (the hand's
    joint torques, actuator order). Raises ValueError on a bad scenario and
    ``arm_ik.UnreachableError`` when the arm cannot reach the pre-grasp,
    the path or the lift, or the path would come closer to the support
    than ``support_clearance``.
    """
    if scenario is None:
        from drake_vmc.station.scenario import default_scenario

        scenario = default_scenario()
    return build_station(scenario, meshcat, plan=plan, extend=extend).diagram
