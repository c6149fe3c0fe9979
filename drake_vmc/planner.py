"""The VMC grasp planner: a Diagram of the virtual mechanism and its runner.

Frames: O the primitive (the world of the virtual mechanism), H the hand
base (``rh_forearm``), welded at ``X_OH``.
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np
from pydrake.geometry import (
    Box,
    Meshcat,
    MeshcatVisualizer,
    MeshcatVisualizerParams,
    ProximityProperties,
    Rgba,
    Role,
    SceneGraph,
)
from pydrake.geometry import Cylinder as CylinderShape
from pydrake.geometry import Sphere as SphereShape
from pydrake.math import RigidTransform
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import JointActuatorIndex
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import Diagram, DiagramBuilder, LeafSystem
from pydrake.systems.primitives import LogVectorOutput
from pydrake.systems.rendering import MultibodyPositionToGeometryPose
from pydrake.trajectories import PiecewisePolynomial

from drake_vmc.checks import check_numeric_fields
from drake_vmc.grasps import GraspParams, GraspType
from drake_vmc.hand_dynamics import HandDynamics
from drake_vmc.hand_points import HAND_POINTS, HandPointKinematics
from drake_vmc.models import COUPLED_JOINTS, HAND_JOINT_NAMES, AddShadowHand
from drake_vmc.placement import default_X_OH, preshape_vector
from drake_vmc.primitives import (
    Cylinder,
    FlatBox,
    Primitive,
    Sphere,
    as_rigid_transform,
)
from drake_vmc.virtual_interface import VirtualInterface, active_attractors
from drake_vmc.virtual_object import VirtualObject, core_vector, rest_lengths


class PlanningError(RuntimeError):
    """The virtual mechanism diverged; the message names the time and quantity."""


@dataclasses.dataclass(kw_only=True)
class PlannerConfig:
    """How the virtual mechanism is integrated and when a plan has converged.

    A plan runs in two phases of the same mechanism. The *closure* is
    integrated at ``time_step``: the fingers move, arrive in the order α and
    the Eq. (5) dampers set, and the trajectory is recorded in virtual time.
    It ends once every joint is slower than ``closure_joint_speed``. What
    follows is the *settling*: with Table I's parameters the last
    millimetres of each phalanx creep in over hundreds of virtual seconds, a
    quasi-static motion through which inertia no longer matters. It is
    integrated with the same linearly implicit step at ``settle_time_step``
    until every joint is slower than ``max_joint_speed`` and every terminal
    slower than ``max_terminal_speed``. At the default 1 s the settling is
    passive and agrees with 0.25 s steps within 0.02 rad (on a sphere, where
    a thumb tip can roll on the ball, in its contacts within 1 mm:
    tests/test_planner.py); at 2-5 s steps a box grasp fell into a period-2
    cycle, hence the 5 s cap and the default.
    """

    # Closure-phase integration step (s), in (0, 0.05]. 20 ms (a choice):
    # q_final agrees with 5 ms steps within 0.017 rad on the test cases, as
    # with 10 ms steps (what differs is where the settling ends, not the
    # closure's integration error), and the closure runs twice as fast; at
    # 30 ms the sphere's 10 s closure differs from 7.5 ms steps by 0.024 rad.
    time_step: float = 0.02
    # Settling-phase integration step (s), in [time_step, 5].
    settle_time_step: float = 1.0
    # The closure lasts at least this long (s), >= 0 ...
    min_closure_time: float = 1.0
    # ... and at most this long (s), > 0.
    max_closure_time: float = 20.0
    # The closure ends when every joint is slower than this (rad/s), > 0.
    closure_joint_speed: float = 0.05
    # Virtual time cap of the settling phase (s), > 0.
    max_settle_time: float = 5000.0
    # Converged when every joint moves slower than this (rad/s), > 0 ...
    # (bounds 2.5x tighter change no finger's contact depth by more than
    # 0.3 mm on the planning sizes and cost up to 2x the settling time).
    max_joint_speed: float = 5e-4
    # ... and every terminal slides slower than this (m/s), > 0.
    max_terminal_speed: float = 1.25e-5
    # Closure convergence is checked every this much virtual time (s), > 0.
    check_interval: float = 0.05
    # Closure trajectory samples are logged this often (s), > 0.
    log_period: float = 0.02
    # In q_trajectory, the settling phase is compressed into this duration
    # (s), > 0: its path is quasi-static, its virtual duration meaningless to
    # a hand that tracks the references.
    settle_display_time: float = 0.5

    def __post_init__(self):
        check_numeric_fields(self, zero_ok=("min_closure_time",))
        if not 0 < self.time_step <= 0.05:
            raise ValueError(
                f"PlannerConfig.time_step must be in (0, 0.05] s, got {self.time_step}"
            )
        if not self.time_step <= self.settle_time_step <= 5.0:
            raise ValueError(
                "PlannerConfig.settle_time_step must be in [time_step, 5] s, "
                f"got {self.settle_time_step}"
            )


@dataclasses.dataclass
class GraspPlan:
    """The result of ``plan_grasp``: references for the real hand and diagnostics."""

    grasp_type: GraspType
    primitive: Primitive
    params: GraspParams
    X_OH: RigidTransform
    joint_names: tuple[str, ...]
    # Joint positions (24, Shadow order) over virtual time, first-order hold.
    q_trajectory: PiecewisePolynomial
    q_final: np.ndarray
    # Terminal positions at the end, in O (n, 3), and the points they attract.
    terminal_positions: np.ndarray
    terminal_points: tuple[str, ...]
    converged: bool
    # "converged" or "time_cap".
    end_reason: str
    # Virtual time of the closure phase and of the settling phase (s).
    closure_duration: float
    settle_duration: float
    wall_time: float
    # Wall time of the closure phase's integration alone (s).
    closure_wall_time: float
    # Per attractor: |z| − z_rest at the end (m); 0 means at its rest depth.
    attractor_depth_error: dict[str, float]
    # Deepest entry of the hand's collision geometry into the primitive (m).
    max_penetration: float
    # Entry depth of each hand collision geometry into the primitive (m).
    penetrations: dict[str, float]
    # Replica's largest excursion beyond a joint limit (rad), >= 0.
    max_limit_violation: float

    @property
    def squeeze_depth(self) -> float:
        return self.params.squeeze_depth

    @property
    def virtual_duration(self) -> float:
        """Virtual time to convergence, closure plus settling (s)."""
        return self.closure_duration + self.settle_duration

    def q_final_by_name(self) -> dict[str, float]:
        return {
            n: float(q) for n, q in zip(self.joint_names, self.q_final, strict=True)
        }

    def coupled_reference(self, q: np.ndarray | None = None) -> np.ndarray:
        """References for the real hand, whose J1 and J2 are driven together:
        J1 = J2 = (J1 + J2)/2, which keeps the commanded J0 = J1 + J2."""
        q = np.array(self.q_final if q is None else q, dtype=float)
        for j1, j2 in COUPLED_JOINTS:
            a, b = HAND_JOINT_NAMES.index(j1), HAND_JOINT_NAMES.index(j2)
            q[a] = q[b] = 0.5 * (q[a] + q[b])
        return q

    def to_dict(self) -> dict:
        return dict(
            grasp_type=self.grasp_type.value,
            converged=self.converged,
            end_reason=self.end_reason,
            plan_virtual_s=self.virtual_duration,
            plan_closure_virtual_s=self.closure_duration,
            plan_settle_virtual_s=self.settle_duration,
            plan_wall_s=self.wall_time,
            q_final=self.q_final_by_name(),
            squeeze_depth_m=self.squeeze_depth,
            max_penetration_m=self.max_penetration,
            attractor_depth_error_m=self.attractor_depth_error,
            max_limit_violation_rad=self.max_limit_violation,
        )

    def save(self, path) -> None:
        """Writes the trajectory samples and final values to an .npz file."""
        times = np.array(self.q_trajectory.get_segment_times())
        samples = np.column_stack([self.q_trajectory.value(t) for t in times])
        np.savez(
            path,
            grasp_type=self.grasp_type.value,
            joint_names=np.array(self.joint_names),
            t=times,
            q=samples.T,
            q_final=self.q_final,
            terminal_positions=self.terminal_positions,
            X_OH=self.X_OH.GetAsMatrix4(),
            converged=self.converged,
        )


def primitive_shape(primitive: Primitive):
    """The Drake shape of a primitive (finite cylinder, sphere, box)."""
    if isinstance(primitive, Cylinder):
        return CylinderShape(primitive.radius, primitive.length)
    if isinstance(primitive, Sphere):
        return SphereShape(primitive.radius)
    return Box(*primitive.size)


def make_virtual_hand_plant(
    primitive: Primitive, X_OH: RigidTransform, scene_graph: SceneGraph | None = None
) -> MultibodyPlant:
    """The independent-J1/J2 hand welded at X_OH, with the primitive's shape
    registered (anchored at O) for visualisation and penetration queries."""
    plant = MultibodyPlant(0.0)
    if scene_graph is not None:
        plant.RegisterAsSourceForSceneGraph(scene_graph)
    AddShadowHand(plant, coupled=False, X_WA=X_OH, hydroelastic=False)
    for i in range(plant.num_actuators()):
        plant.get_mutable_joint_actuator(
            JointActuatorIndex(i)
        ).set_default_rotor_inertia(0.0)
    if scene_graph is not None:
        shape = primitive_shape(primitive)
        plant.RegisterVisualGeometry(
            plant.world_body(),
            RigidTransform(),
            shape,
            "primitive",
            np.array([0.9, 0.5, 0.1, 0.35]),
        )
        plant.RegisterCollisionGeometry(
            plant.world_body(),
            RigidTransform(),
            shape,
            "primitive",
            ProximityProperties(),
        )
    plant.set_gravity_enabled(plant.GetModelInstanceByName("shadow_hand"), False)
    plant.Finalize()
    return plant


class TerminalVisualizer(LeafSystem):
    """Draws the interface terminals as small spheres in Meshcat."""

    def __init__(
        self,
        meshcat: Meshcat,
        num_terminals: int,
        X_WO: RigidTransform,
        period: float = 0.04,
        prefix: str = "terminals",
    ):
        super().__init__()
        self._meshcat, self._n, self._X_WO = meshcat, num_terminals, X_WO
        self._prefix = prefix
        self._port = self.DeclareVectorInputPort(
            "terminal_positions", 3 * num_terminals
        )
        self.DeclarePeriodicPublishEvent(period, 0.0, self._publish)
        self.DeclareInitializationPublishEvent(self._publish)
        for k in range(num_terminals):
            meshcat.SetObject(
                f"{prefix}/{k}", SphereShape(0.004), Rgba(0.1, 0.8, 0.2, 1)
            )

    def _publish(self, context):
        p = self._port.Eval(context).reshape(self._n, 3)
        t = context.get_time()
        for k in range(self._n):
            X = self._X_WO @ RigidTransform(p[k])
            self._meshcat.SetTransform(f"{self._prefix}/{k}", X, t)


def _validate_inputs(primitive, grasp_type, params, X_OH):
    if not isinstance(primitive, (Cylinder, Sphere, FlatBox)):
        raise ValueError(
            "primitive must be a Cylinder, Sphere or FlatBox, got "
            f"{type(primitive).__name__}"
        )
    g = (
        primitive.default_grasp_type
        if grasp_type is None
        else GraspType.parse(grasp_type)
    )
    expected = {
        GraspType.MEDIUM_WRAP: Cylinder,
        GraspType.POWER_SPHERE: Sphere,
        GraspType.LATERAL_PINCH: FlatBox,
    }[g]
    if not isinstance(primitive, expected):
        raise ValueError(
            f"grasp_type {g.value} is planned on a {expected.__name__}, "
            f"not a {type(primitive).__name__}"
        )
    if params is None:
        params = GraspParams.default(g)
    elif not isinstance(params, GraspParams):
        raise ValueError(f"params must be GraspParams, got {type(params).__name__}")
    X = (
        default_X_OH(primitive, g, params)
        if X_OH is None
        else as_rigid_transform(X_OH, "X_OH")
    )
    return g, params, X


def MakeGraspPlanner(
    primitive: Primitive,
    grasp_type: GraspType | str | None = None,
    params: GraspParams | None = None,
    *,
    X_OH: RigidTransform | None = None,
    config: PlannerConfig | None = None,
    meshcat: Meshcat | None = None,
    settle: bool = False,
) -> Diagram:
    """Builds the grasp planner diagram.

    Systems (named): ``hand_dynamics``, ``virtual_object``,
    ``virtual_interface``, ``scene_graph``, ``to_geometry_pose`` (and
    ``meshcat_visualizer``, ``terminal_visualizer`` with ``meshcat``).
    Exported outputs: ``hand_position_reference`` (24, Shadow order),
    ``hand_state`` (48), ``terminal_positions`` (3 per terminal, in O).
    With ``meshcat`` the virtual hand, the primitive and the terminals are
    drawn in the primitive's world pose ``primitive.X_WO``. ``settle=True``
    integrates at ``config.settle_time_step`` instead of ``config.time_step``.
    """
    g, params, X_OH = _validate_inputs(primitive, grasp_type, params, X_OH)
    config = config or PlannerConfig()
    h = config.settle_time_step if settle else config.time_step
    builder = DiagramBuilder()
    scene_graph = builder.AddNamedSystem("scene_graph", SceneGraph())
    plant = make_virtual_hand_plant(primitive, X_OH, scene_graph)
    q0 = preshape_vector(params)
    hand = builder.AddNamedSystem(
        "hand_dynamics",
        HandDynamics(plant, g, params, q0, time_step=h),
    )
    vo = builder.AddNamedSystem("virtual_object", VirtualObject(primitive, params))
    # Terminals start at the projections of their points at the preshape.
    p0 = hand.CalcPointKinematics(q0).p[list(active_attractors(g))]
    vi = builder.AddNamedSystem(
        "virtual_interface",
        VirtualInterface(primitive, g, params, p0, time_step=h),
    )
    builder.Connect(
        hand.get_point_kinematics_output_port(), vo.get_point_kinematics_input_port()
    )
    builder.Connect(
        hand.get_point_kinematics_output_port(), vi.get_point_kinematics_input_port()
    )
    builder.Connect(
        vo.get_generalized_force_output_port(),
        hand.get_virtual_object_force_input_port(),
    )
    builder.Connect(
        vi.get_generalized_force_output_port(),
        hand.get_virtual_interface_force_input_port(),
    )
    to_pose = builder.AddNamedSystem(
        "to_geometry_pose", MultibodyPositionToGeometryPose(plant)
    )
    builder.Connect(
        hand.get_hand_position_reference_output_port(), to_pose.get_input_port()
    )
    builder.Connect(
        to_pose.get_output_port(),
        scene_graph.get_source_pose_port(plant.get_source_id()),
    )
    if meshcat is not None:
        vis_params = MeshcatVisualizerParams(prefix="planner", role=Role.kIllustration)
        vis = MeshcatVisualizer.AddToBuilder(builder, scene_graph, meshcat, vis_params)
        vis.set_name("meshcat_visualizer")
        meshcat.SetTransform("planner", primitive.X_WO)
        target = primitive.X_WO.translation()
        meshcat.SetCameraPose(target + np.array([0.3, -0.3, 0.25]), target)
        tv = builder.AddNamedSystem(
            "terminal_visualizer",
            TerminalVisualizer(meshcat, vi.num_terminals, primitive.X_WO),
        )
        builder.Connect(vi.get_terminal_positions_output_port(), tv.get_input_port())
    builder.ExportOutput(
        hand.get_hand_position_reference_output_port(), "hand_position_reference"
    )
    builder.ExportOutput(hand.get_hand_state_output_port(), "hand_state")
    builder.ExportOutput(vi.get_terminal_positions_output_port(), "terminal_positions")
    diagram = builder.Build()
    diagram.set_name("grasp_planner")
    return diagram


def hand_geometry_penetrations(diagram: Diagram, root_context) -> dict[str, float]:
    """Depth (m, >= 0) to which each hand collision geometry enters the
    primitive, by SceneGraph signed distance, in a planner diagram."""
    sg = diagram.GetSubsystemByName("scene_graph")
    query = sg.get_query_output_port().Eval(sg.GetMyContextFromRoot(root_context))
    inspector = query.inspector()
    ids = inspector.GetAllGeometryIds(Role.kProximity)
    prim = next(g for g in ids if inspector.GetName(g).endswith("primitive"))
    depths = {}
    for gid in ids:
        if gid == prim:
            continue
        d = query.ComputeSignedDistancePairClosestPoints(prim, gid).distance
        name = inspector.GetName(gid).split("::")[-1]
        depths[name] = max(0.0, -d)
    return depths


def _planner_states(diagram: Diagram, context) -> tuple[np.ndarray, np.ndarray]:
    hand = diagram.GetSubsystemByName("hand_dynamics")
    vi = diagram.GetSubsystemByName("virtual_interface")
    return (
        hand.GetMyContextFromRoot(context).get_discrete_state(0).get_value().copy(),
        vi.GetMyContextFromRoot(context).get_discrete_state(0).get_value().copy(),
    )


def _speeds(x: np.ndarray, x_T: np.ndarray) -> tuple[float, float]:
    n = len(HAND_JOINT_NAMES)
    v_T = x_T[x_T.size // 2 :].reshape(-1, 3)
    return float(np.abs(x[n:]).max()), float(np.sqrt((v_T * v_T).sum(axis=1)).max())


def _check_divergence(diagram: Diagram, x_T: np.ndarray, t: float) -> None:
    hand = diagram.GetSubsystemByName("hand_dynamics")
    if hand.divergence is not None:
        tb, what = hand.divergence
        raise PlanningError(
            f"virtual hand diverged at t = {tb:.3f} s: {what} "
            "(check the stiffness and damping parameters)"
        )
    if not np.all(np.isfinite(x_T)):
        raise PlanningError(f"virtual interface terminals diverged by t = {t:.3f} s")


def plan_grasp(
    primitive: Primitive,
    grasp_type: GraspType | str | None = None,
    params: GraspParams | None = None,
    *,
    X_OH: RigidTransform | None = None,
    config: PlannerConfig | None = None,
    meshcat: Meshcat | None = None,
) -> GraspPlan:
    """Plans a grasp: runs the planner diagram to its equilibrium.

    The closure phase is recorded in ``q_trajectory`` (and in ``meshcat``
    when given); the settling phase continues the same mechanism with a
    longer step (see ``PlannerConfig``). Raises ``PlanningError`` naming the
    time and quantity if the mechanism diverges, and ``ValueError`` on bad
    input.
    """
    g, params, X_OH = _validate_inputs(primitive, grasp_type, params, X_OH)
    config = config or PlannerConfig()
    wall0 = time.perf_counter()
    # Closure: dynamics at time_step, logged.
    builder = DiagramBuilder()
    diagram = builder.AddNamedSystem(
        "planner",
        MakeGraspPlanner(
            primitive, g, params, X_OH=X_OH, config=config, meshcat=meshcat
        ),
    )
    logger = LogVectorOutput(
        diagram.GetOutputPort("hand_position_reference"), builder, config.log_period
    )
    root = builder.Build()
    simulator = Simulator(root)
    context = simulator.get_mutable_context()
    simulator.Initialize()
    if meshcat is not None:
        meshcat.StartRecording(set_visualizations_while_recording=False)
    dctx = diagram.GetMyContextFromRoot(context)
    setup_wall = time.perf_counter() - wall0
    t = 0.0
    while t < config.max_closure_time - 1e-9:
        t = min(t + config.check_interval, config.max_closure_time)
        simulator.AdvanceTo(t)
        x, x_T = _planner_states(diagram, context)
        _check_divergence(diagram, x_T, t)
        if (
            t >= config.min_closure_time
            and _speeds(x, x_T)[0] < config.closure_joint_speed
        ):
            break
    if meshcat is not None:
        meshcat.StopRecording()
        meshcat.PublishRecording()
    t_closure = t
    closure_wall = time.perf_counter() - wall0 - setup_wall
    log = logger.FindLog(context)
    times, samples = log.sample_times().copy(), log.data().copy()
    # Settling: the same mechanism, state carried over, a longer step.
    settle = MakeGraspPlanner(
        primitive, g, params, X_OH=X_OH, config=config, settle=True
    )
    s_sim = Simulator(settle)
    s_ctx = s_sim.get_mutable_context()
    hand2 = settle.GetSubsystemByName("hand_dynamics")
    vi2 = settle.GetSubsystemByName("virtual_interface")
    hand2.GetMyMutableContextFromRoot(s_ctx).SetDiscreteState(0, x)
    vi2.GetMyMutableContextFromRoot(s_ctx).SetDiscreteState(0, x_T)
    s_ctx.SetTime(t_closure)
    s_sim.Initialize()
    reason = "time_cap"
    h2 = config.settle_time_step
    t_end = t_closure + config.max_settle_time
    while t < t_end - 1e-9:
        t = min(t + 10 * h2, t_end)
        s_sim.AdvanceTo(t)
        x, x_T = _planner_states(settle, s_ctx)
        _check_divergence(settle, x_T, t)
        qd, vt = _speeds(x, x_T)
        if qd < config.max_joint_speed and vt < config.max_terminal_speed:
            reason = "converged"
            break
    hand_ctx = hand2.GetMyContextFromRoot(s_ctx)
    vi_ctx = vi2.GetMyContextFromRoot(s_ctx)
    q_final = hand2.get_hand_position_reference_output_port().Eval(hand_ctx).copy()
    # The trajectory: the closure in virtual time, then the settling phase
    # compressed into settle_display_time, ending at q_final.
    if times.size == 0 or times[-1] < t_closure - 1e-9:
        q_c = diagram.GetOutputPort("hand_position_reference").Eval(dctx)
        times = np.append(times, t_closure)
        samples = np.column_stack([samples, q_c]) if samples.size else q_c[:, None]
    times = np.append(times, times[-1] + config.settle_display_time)
    samples = np.column_stack([samples, q_final])
    traj = PiecewisePolynomial.FirstOrderHold(times, samples)
    n = len(HAND_JOINT_NAMES)
    q_raw = x[:n]
    violation = float(
        np.max(
            np.maximum(hand2.q_lower - q_raw, 0) + np.maximum(q_raw - hand2.q_upper, 0)
        )
    )
    kin = hand2.get_point_kinematics_output_port().Eval(hand_ctx)
    z_rest = rest_lengths(primitive, HAND_POINTS, params.squeeze_depth)
    r = np.linalg.norm(core_vector(primitive, kin.p), axis=1)
    depth_err = {HAND_POINTS[k].name: float(r[k] - z_rest[k]) for k in vi2.point_idx}
    depths = hand_geometry_penetrations(settle, s_ctx)
    p_T = vi2.get_terminal_positions_output_port().Eval(vi_ctx).reshape(-1, 3)
    return GraspPlan(
        grasp_type=g,
        primitive=primitive,
        params=params,
        X_OH=X_OH,
        joint_names=HAND_JOINT_NAMES,
        q_trajectory=traj,
        q_final=q_final,
        terminal_positions=p_T.copy(),
        terminal_points=tuple(HAND_POINTS[k].name for k in vi2.point_idx),
        converged=reason == "converged",
        end_reason=reason,
        closure_duration=float(t_closure),
        settle_duration=float(t - t_closure),
        wall_time=time.perf_counter() - wall0,
        closure_wall_time=closure_wall,
        attractor_depth_error=depth_err,
        max_penetration=float(max(depths.values())),
        penetrations=depths,
        max_limit_violation=violation,
    )


def attractor_depth_history(
    plan: GraspPlan,
) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """|z| − z_rest of each attractor over the recorded closure (m).

    Returns the sample times and, per attractor name, its depth error at
    those times (forward kinematics of ``plan.q_trajectory``).
    """
    plant = make_virtual_hand_plant(plan.primitive, plan.X_OH)
    kin = HandPointKinematics(plant)
    times = np.array(plan.q_trajectory.get_segment_times())[:-1]  # closure only
    z_rest = rest_lengths(plan.primitive, HAND_POINTS, plan.params.squeeze_depth)
    idx = [k for k, p in enumerate(HAND_POINTS) if p.name in plan.terminal_points]
    out = np.empty((times.size, len(idx)))
    zero = np.zeros(len(HAND_JOINT_NAMES))
    for s, t in enumerate(times):
        p = kin.CalcFromState(plan.q_trajectory.value(t).ravel(), zero).p
        r = np.linalg.norm(core_vector(plan.primitive, p[idx]), axis=1)
        out[s] = r - z_rest[idx]
    return times, {HAND_POINTS[k].name: out[:, i] for i, k in enumerate(idx)}


def attractor_arrival_times(
    plan: GraspPlan, threshold: float | None = None
) -> dict[str, float]:
    """First virtual time each attractor comes within ``threshold`` of its
    rest depth during the closure (inf if it never does). The default,
    the squeeze depth, is the time its pad reaches the primitive surface."""
    if threshold is None:
        threshold = plan.squeeze_depth
    times, hist = attractor_depth_history(plan)
    return {
        name: float(times[np.argmax(e < threshold)])
        if np.any(e < threshold)
        else np.inf
        for name, e in hist.items()
    }
