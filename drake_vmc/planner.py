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
from drake_vmc.virtual_interface import VirtualInterface
from drake_vmc.virtual_object import VirtualObject, core_vector, rest_lengths


class PlanningError(RuntimeError):
    """The virtual mechanism diverged; the message names the time and quantity."""


@dataclasses.dataclass(kw_only=True)
class PlannerConfig:
    """How the virtual mechanism is integrated and when a plan has converged."""

    # Integration step of the virtual mechanism (s), in (0, 0.05].
    time_step: float = 0.01
    # Virtual time cap (s), > 0.
    max_virtual_time: float = 10.0
    # Convergence is not declared before this virtual time (s), >= 0.
    min_virtual_time: float = 0.5
    # Convergence is checked every this much virtual time (s), > 0.
    check_interval: float = 0.05
    # The bounds below must hold for this long to converge (s), >= 0.
    settle_time: float = 0.2
    # Converged when every joint moves slower than this (rad/s), > 0 ...
    max_joint_speed: float = 0.01
    # ... and every terminal slides slower than this (m/s), > 0.
    max_terminal_speed: float = 5e-4
    # Trajectory samples are logged this often (s), > 0.
    log_period: float = 0.02

    def __post_init__(self):
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            if not isinstance(v, (int, float)) or not np.isfinite(v) or v < 0:
                raise ValueError(f"PlannerConfig.{f.name} must be finite and >= 0")
        if not 0 < self.time_step <= 0.05:
            raise ValueError(
                f"PlannerConfig.time_step must be in (0, 0.05] s, got {self.time_step}"
            )
        for name in ("max_virtual_time", "check_interval", "max_joint_speed",
                     "max_terminal_speed", "log_period"):  # fmt: skip
            if getattr(self, name) <= 0:
                raise ValueError(f"PlannerConfig.{name} must be > 0")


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
    virtual_duration: float
    wall_time: float
    # Per attractor: |z| − z_rest at the end (m); 0 means at its rest depth.
    attractor_depth_error: dict[str, float]
    # Deepest entry of the hand's collision geometry into the primitive (m).
    max_penetration: float
    # Replica's largest excursion beyond a joint limit (rad), >= 0.
    max_limit_violation: float

    @property
    def squeeze_depth(self) -> float:
        return self.params.squeeze_depth

    def q_final_by_name(self) -> dict[str, float]:
        return {n: float(q) for n, q in zip(self.joint_names, self.q_final)}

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
    AddShadowHand(plant, coupled=False, X_WA=X_OH)
    for i in range(plant.num_actuators()):
        plant.get_mutable_joint_actuator(
            JointActuatorIndex(i)
        ).set_default_rotor_inertia(0.0)
    if scene_graph is not None:
        shape = primitive_shape(primitive)
        plant.RegisterVisualGeometry(
            plant.world_body(), RigidTransform(), shape, "primitive",
            np.array([0.9, 0.5, 0.1, 0.35]),
        )  # fmt: skip
        plant.RegisterCollisionGeometry(
            plant.world_body(), RigidTransform(), shape, "primitive",
            ProximityProperties(),
        )  # fmt: skip
    plant.set_gravity_enabled(plant.GetModelInstanceByName("shadow_hand"), False)
    plant.Finalize()
    return plant


class TerminalVisualizer(LeafSystem):
    """Draws the interface terminals as small spheres in Meshcat."""

    def __init__(self, meshcat: Meshcat, num_terminals: int, X_WO: RigidTransform,
                 period: float = 0.04, prefix: str = "terminals"):  # fmt: skip
        super().__init__()
        self._meshcat, self._n, self._X_WO = meshcat, num_terminals, X_WO
        self._prefix = prefix
        self._port = self.DeclareVectorInputPort(
            "terminal_positions", 3 * num_terminals
        )
        self.DeclarePeriodicPublishEvent(period, 0.0, self._publish)
        self.DeclareInitializationPublishEvent(self._publish)
        from pydrake.geometry import Rgba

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
            f"primitive must be a Cylinder, Sphere or FlatBox, got {type(primitive).__name__}"
        )
    g = (
        primitive.default_grasp_type
        if grasp_type is None
        else GraspType.parse(grasp_type)
    )
    expected = {GraspType.MEDIUM_WRAP: Cylinder, GraspType.POWER_SPHERE: Sphere,
                GraspType.LATERAL_PINCH: FlatBox}[g]  # fmt: skip
    if not isinstance(primitive, expected):
        raise ValueError(
            f"grasp_type {g.value} is planned on a {expected.__name__}, "
            f"not a {type(primitive).__name__}"
        )
    if params is None:
        params = GraspParams.default(g)
    elif not isinstance(params, GraspParams):
        raise ValueError(f"params must be GraspParams, got {type(params).__name__}")
    X = default_X_OH(primitive, g, params) if X_OH is None else as_rigid_transform(
        X_OH, "X_OH")  # fmt: skip
    return g, params, X


def MakeGraspPlanner(
    primitive: Primitive,
    grasp_type: GraspType | str | None = None,
    params: GraspParams | None = None,
    *,
    X_OH: RigidTransform | None = None,
    config: PlannerConfig | None = None,
    meshcat: Meshcat | None = None,
) -> Diagram:
    """Builds the grasp planner diagram.

    Systems (named): ``hand_dynamics``, ``virtual_object``,
    ``virtual_interface``, ``scene_graph``, ``to_geometry_pose`` (and
    ``meshcat_visualizer``, ``terminal_visualizer`` with ``meshcat``).
    Exported outputs: ``hand_position_reference`` (24, Shadow order),
    ``hand_state`` (48), ``terminal_positions`` (3 per terminal, in O).
    With ``meshcat`` the virtual hand, the primitive and the terminals are
    drawn in the primitive's world pose ``primitive.X_WO``.
    """
    g, params, X_OH = _validate_inputs(primitive, grasp_type, params, X_OH)
    config = config or PlannerConfig()
    builder = DiagramBuilder()
    scene_graph = builder.AddNamedSystem("scene_graph", SceneGraph())
    plant = make_virtual_hand_plant(primitive, X_OH, scene_graph)
    q0 = preshape_vector(params)
    hand = builder.AddNamedSystem(
        "hand_dynamics", HandDynamics(plant, g, params, q0, time_step=config.time_step)
    )
    ctx = plant.CreateDefaultContext()
    plant.SetPositions(ctx, q0)
    kin0 = HandPointKinematics(plant).Calc(ctx)
    vo = builder.AddNamedSystem("virtual_object", VirtualObject(primitive, params))
    from drake_vmc.virtual_interface import active_attractors

    p0 = kin0.p[list(active_attractors(g))]
    vi = builder.AddNamedSystem(
        "virtual_interface",
        VirtualInterface(primitive, g, params, p0, time_step=config.time_step),
    )
    builder.Connect(hand.get_point_kinematics_output_port(),
                    vo.get_point_kinematics_input_port())  # fmt: skip
    builder.Connect(hand.get_point_kinematics_output_port(),
                    vi.get_point_kinematics_input_port())  # fmt: skip
    builder.Connect(vo.get_generalized_force_output_port(),
                    hand.get_virtual_object_force_input_port())  # fmt: skip
    builder.Connect(vi.get_generalized_force_output_port(),
                    hand.get_virtual_interface_force_input_port())  # fmt: skip
    to_pose = builder.AddNamedSystem(
        "to_geometry_pose", MultibodyPositionToGeometryPose(plant)
    )
    builder.Connect(hand.get_hand_position_reference_output_port(),
                    to_pose.get_input_port())  # fmt: skip
    builder.Connect(to_pose.get_output_port(),
                    scene_graph.get_source_pose_port(plant.get_source_id()))  # fmt: skip
    if meshcat is not None:
        vis_params = MeshcatVisualizerParams(prefix="planner", role=Role.kIllustration)
        vis = MeshcatVisualizer.AddToBuilder(builder, scene_graph, meshcat, vis_params)
        vis.set_name("meshcat_visualizer")
        meshcat.SetTransform("planner", primitive.X_WO)
        tv = builder.AddNamedSystem(
            "terminal_visualizer",
            TerminalVisualizer(meshcat, vi.num_terminals, primitive.X_WO),
        )
        builder.Connect(vi.get_terminal_positions_output_port(), tv.get_input_port())
    builder.ExportOutput(hand.get_hand_position_reference_output_port(),
                         "hand_position_reference")  # fmt: skip
    builder.ExportOutput(hand.get_hand_state_output_port(), "hand_state")
    builder.ExportOutput(vi.get_terminal_positions_output_port(), "terminal_positions")
    diagram = builder.Build()
    diagram.set_name("grasp_planner")
    return diagram


def _hand_geometry_penetration(diagram: Diagram, root_context) -> float:
    """Deepest entry (m, >= 0) of any hand collision geometry into the primitive."""
    sg = diagram.GetSubsystemByName("scene_graph")
    query = sg.get_query_output_port().Eval(sg.GetMyContextFromRoot(root_context))
    inspector = query.inspector()
    prim = None
    hand = []
    for gid in inspector.GetAllGeometryIds(Role.kProximity):
        if inspector.GetName(gid).endswith("primitive"):
            prim = gid
        else:
            hand.append(gid)
    depth = 0.0
    for gid in hand:
        d = query.ComputeSignedDistancePairClosestPoints(prim, gid).distance
        depth = max(depth, -d)
    return depth


def plan_grasp(
    primitive: Primitive,
    grasp_type: GraspType | str | None = None,
    params: GraspParams | None = None,
    *,
    X_OH: RigidTransform | None = None,
    config: PlannerConfig | None = None,
    meshcat: Meshcat | None = None,
) -> GraspPlan:
    """Runs the planner diagram to convergence (or the time cap).

    Convergence: after ``min_virtual_time``, every joint slower than
    ``max_joint_speed`` and every terminal slower than ``max_terminal_speed``
    for ``settle_time``. Raises ``PlanningError`` if the mechanism diverges.
    """
    g, params, X_OH = _validate_inputs(primitive, grasp_type, params, X_OH)
    config = config or PlannerConfig()
    wall0 = time.perf_counter()
    diagram = MakeGraspPlanner(primitive, g, params, X_OH=X_OH, config=config,
                               meshcat=meshcat)  # fmt: skip
    hand: HandDynamics = diagram.GetSubsystemByName("hand_dynamics")
    vi: VirtualInterface = diagram.GetSubsystemByName("virtual_interface")
    # The logger lives in a second diagram level to keep the planner reusable.
    builder = DiagramBuilder()
    planner = builder.AddNamedSystem("planner", diagram)
    logger = LogVectorOutput(planner.GetOutputPort("hand_position_reference"), builder,
                             config.log_period)  # fmt: skip
    root = builder.Build()
    simulator = Simulator(root)
    context = simulator.get_mutable_context()
    simulator.Initialize()
    if meshcat is not None:
        meshcat.StartRecording(set_visualizations_while_recording=False)
    n = len(HAND_JOINT_NAMES)
    t, settled, reason = 0.0, 0.0, "time_cap"
    hand_ctx = hand.GetMyContextFromRoot(context)
    vi_ctx = vi.GetMyContextFromRoot(context)
    while t < config.max_virtual_time - 1e-9:
        t = min(t + config.check_interval, config.max_virtual_time)
        simulator.AdvanceTo(t)
        if hand.divergence is not None:
            tb, what = hand.divergence
            raise PlanningError(
                f"virtual hand diverged at t = {tb:.3f} s: {what} "
                "(check the stiffness/damping parameters)"
            )
        x = hand_ctx.get_discrete_state(0).get_value()
        xt = vi_ctx.get_discrete_state(0).get_value()
        if not np.all(np.isfinite(xt)):
            raise PlanningError(f"terminal state diverged by t = {t:.3f} s")
        qd = np.abs(x[n:]).max()
        vt = np.linalg.norm(xt[xt.size // 2 :].reshape(-1, 3), axis=1).max()
        if qd < config.max_joint_speed and vt < config.max_terminal_speed:
            settled += config.check_interval
        else:
            settled = 0.0
        if t >= config.min_virtual_time and settled >= config.settle_time - 1e-9:
            reason = "converged"
            break
    if meshcat is not None:
        meshcat.StopRecording()
        meshcat.PublishRecording()
    log = logger.FindLog(context)
    q_final = hand.get_hand_position_reference_output_port().Eval(hand_ctx).copy()
    times, samples = log.sample_times().copy(), log.data().copy()
    if times.size == 0 or times[-1] < t - 1e-9:
        times = np.append(times, t)
        samples = (
            np.column_stack([samples, q_final]) if samples.size else q_final[:, None]
        )
    if times.size == 1:
        times, samples = np.array([0.0, max(t, 1e-3)]), np.repeat(samples, 2, axis=1)
    traj = PiecewisePolynomial.FirstOrderHold(times, samples)
    x = hand_ctx.get_discrete_state(0).get_value()
    q_raw = x[:n]
    violation = float(
        np.max(
            np.maximum(hand.q_lower - q_raw, 0) + np.maximum(q_raw - hand.q_upper, 0)
        )
    )
    kin = hand.get_point_kinematics_output_port().Eval(hand_ctx)
    z_rest = rest_lengths(primitive, HAND_POINTS, params.squeeze_depth)
    r = np.linalg.norm(core_vector(primitive, kin.p), axis=1)
    depth_err = {HAND_POINTS[k].name: float(r[k] - z_rest[k]) for k in vi.point_idx}
    penetration = _hand_geometry_penetration(diagram, context)
    p_T = vi.get_terminal_positions_output_port().Eval(vi_ctx).reshape(-1, 3)
    return GraspPlan(
        grasp_type=g,
        primitive=primitive,
        params=params,
        X_OH=X_OH,
        joint_names=HAND_JOINT_NAMES,
        q_trajectory=traj,
        q_final=q_final,
        terminal_positions=p_T.copy(),
        terminal_points=tuple(HAND_POINTS[k].name for k in vi.point_idx),
        converged=reason == "converged",
        end_reason=reason,
        virtual_duration=float(t),
        wall_time=time.perf_counter() - wall0,
        attractor_depth_error=depth_err,
        max_penetration=float(penetration),
        max_limit_violation=violation,
    )
