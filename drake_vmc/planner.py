"""The VMC grasp planner: a Diagram of the virtual mechanism and its runner.

Frames (the package key): P the primitive (the world of the virtual
mechanism), H the hand base (``rh_forearm``), welded at ``X_PH``.

Runs are stopped the Drake way: a ``Simulator`` monitor reports divergence
as a failure status and convergence as a termination. (The failure names
the Diagram, a C++ system: in pydrake 1.58 a Failed status naming a Python
LeafSystem crashes the process when the Simulator formats its message, the
type-name lookup running without the GIL.)
"""

# No `from __future__ import annotations`: PlannerConfig is loaded from YAML
# by yaml_load_typed, which reads its field types.

import dataclasses
import re
import time
from collections.abc import Callable

import numpy as np
from pydrake.geometry import (
    Meshcat,
    MeshcatVisualizer,
    MeshcatVisualizerParams,
    Role,
    SceneGraph,
)
from pydrake.math import RigidTransform
from pydrake.systems.analysis import Simulator, SimulatorStatus
from pydrake.systems.framework import Context, Diagram, DiagramBuilder, EventStatus
from pydrake.systems.primitives import LogVectorOutput
from pydrake.systems.rendering import MultibodyPositionToGeometryPose
from pydrake.trajectories import PiecewisePolynomial

from drake_vmc.checks import YamlLoadable, check_numeric_fields
from drake_vmc.grasps import GraspParams, GraspType, resolve_grasp_type
from drake_vmc.hand_dynamics import HandDynamics, make_virtual_hand_plant
from drake_vmc.hand_points import HAND_POINTS
from drake_vmc.placement import default_X_PH, preshape_vector
from drake_vmc.plan import GraspPlan
from drake_vmc.plan_diagnostics import hand_geometry_penetrations
from drake_vmc.primitives import Primitive, as_rigid_transform
from drake_vmc.robots import HAND_JOINT_NAMES
from drake_vmc.settling import settle_to_equilibrium
from drake_vmc.virtual_interface import VirtualInterface, active_attractors
from drake_vmc.virtual_object import VirtualObject, core_vector, rest_lengths
from drake_vmc.visualization import TerminalVisualizer, look_at_grasp


class PlanningError(RuntimeError):
    """The virtual mechanism diverged; the message names the time and quantity."""


@dataclasses.dataclass(kw_only=True)
class PlannerConfig(YamlLoadable):
    """How the virtual mechanism is integrated and when a plan has converged.

    A plan runs in two phases of the same mechanism. The *closure* is
    integrated at ``time_step``: the fingers move, arrive in the order α and
    the Eq. (5) dampers set, and the trajectory is recorded in virtual time.
    It ends once every joint is slower than ``closure_joint_speed``. What
    follows is the *settling*: with Table I's parameters the last
    millimetres of each phalanx creep in over hundreds of virtual seconds, a
    quasi-static motion into the minimum of the mechanism's potential
    energy. By default (``settle_method="energy"``) that minimum is solved
    for directly from the end of the closure (``drake_vmc.settling``: a
    damped Newton method whose first step is the settling integrator's step
    at ``settle_time_step``), in 13-81 Newton steps on the planning sizes
    instead of 220-760 integrator steps; it equals the integrated settling,
    run to a 100x tighter bound, within 0.007 rad and 0.04 mm
    (tests/test_settling.py). ``settle_method="integrate"`` integrates the
    settling with the closure's linearly implicit step at
    ``settle_time_step`` until every joint is slower than
    ``max_joint_speed`` and every terminal slower than
    ``max_terminal_speed``; at the default bounds that stops the creep
    early (0.2-0.6 rad short on the spheres' flat directions). At 2-5 s
    steps a box grasp fell into a period-2 cycle, hence the 5 s cap.
    """

    # Closure-phase integration step (s), in (0, 0.05]. 20 ms (a choice):
    # q_final agrees with 5 ms steps within 0.017 rad on the test cases at a
    # 6 mm squeeze, as with 10 ms steps (what differs is where the settling
    # ends, not the closure's integration error), and the closure runs twice
    # as fast; at the 15 mm squeeze the sphere's 10 s closure differs from 5
    # ms steps by 0.026 rad (tests/test_planner.py).
    time_step: float = 0.02
    # How the settling is reached: "energy" (the minimum of the potential
    # energy, solved from the end of the closure: drake_vmc.settling) or
    # "integrate" (the dynamics continued at settle_time_step; the
    # reference the energy solve is tested against).
    settle_method: str = "energy"
    # Settling-phase integration step (s), in [time_step, 5]; the energy
    # solve's first step is this integrator step, and its stopping rule
    # max_joint_speed / max_terminal_speed times this step.
    settle_time_step: float = 1.0
    # Newton steps of the energy solve at most, > 0.
    max_settle_iterations: int = 200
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
        check_numeric_fields(
            self, zero_ok=("min_closure_time",), skip=("settle_method",)
        )
        if self.settle_method not in ("energy", "integrate"):
            raise ValueError(
                "PlannerConfig.settle_method must be 'energy' or 'integrate', "
                f"got {self.settle_method!r}"
            )
        if not 0 < self.time_step <= 0.05:
            raise ValueError(
                f"PlannerConfig.time_step must be in (0, 0.05] s, got {self.time_step}"
            )
        if not self.time_step <= self.settle_time_step <= 5.0:
            raise ValueError(
                "PlannerConfig.settle_time_step must be in [time_step, 5] s, "
                f"got {self.settle_time_step}"
            )


def _validate_inputs(primitive, grasp_type, params, X_PH):
    g = resolve_grasp_type(primitive, grasp_type)
    if params is None:
        params = GraspParams.default(g)
    elif not isinstance(params, GraspParams):
        raise ValueError(f"params must be GraspParams, got {type(params).__name__}")
    X = (
        default_X_PH(primitive, g, params)
        if X_PH is None
        else as_rigid_transform(X_PH, "X_PH")
    )
    return g, params, X


def MakeGraspPlanner(
    primitive: Primitive,
    grasp_type: GraspType | str | None = None,
    params: GraspParams | None = None,
    *,
    X_PH: RigidTransform | None = None,
    config: PlannerConfig | None = None,
    meshcat: Meshcat | None = None,
    settle: bool = False,
    draw_springs: bool = False,
    start_time: float = 0.0,
    hold_positions: np.ndarray | None = None,
) -> Diagram:
    """Builds the grasp planner diagram.

    Systems (named): ``hand_dynamics``, ``virtual_object``,
    ``virtual_interface``, ``scene_graph``, ``to_geometry_pose`` (and
    ``meshcat_visualizer``, ``terminal_visualizer`` with ``meshcat``).
    Exported outputs: ``hand_position_reference`` (24, Shadow order),
    ``hand_state`` (48), ``terminal_positions`` (3 per terminal, in P).
    With ``meshcat`` the virtual hand, the primitive and the terminals are
    drawn in the primitive's world pose ``primitive.X_WP``, and with
    ``draw_springs`` the interface springs (attractor to terminal) too.
    ``settle=True``
    integrates at ``config.settle_time_step`` instead of ``config.time_step``.
    The virtual hand holds its preshape until ``start_time`` (s), when it
    takes its first step (a station streaming it starts it when the
    approach ends). ``hold_positions`` (n, 3, in P) are where the settling
    holds the terminals (``GraspParams.settle_hold_spring``).
    """
    g, params, X_PH = _validate_inputs(primitive, grasp_type, params, X_PH)
    config = config or PlannerConfig()
    h = config.settle_time_step if settle else config.time_step
    builder = DiagramBuilder()
    scene_graph = builder.AddNamedSystem("scene_graph", SceneGraph())
    plant = make_virtual_hand_plant(primitive, X_PH, scene_graph)
    q0 = preshape_vector(params)
    hand = builder.AddNamedSystem(
        "hand_dynamics",
        HandDynamics(plant, g, params, q0, time_step=h, start_time=start_time),
    )
    vo = builder.AddNamedSystem("virtual_object", VirtualObject(primitive, params))
    # Terminals start at the projections of their points at the preshape.
    p0 = hand.CalcPointKinematics(q0).p[list(active_attractors(g))]
    vi = builder.AddNamedSystem(
        "virtual_interface",
        VirtualInterface(
            primitive,
            g,
            params,
            p0,
            time_step=h,
            start_time=start_time,
            hold_positions=hold_positions,
        ),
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
        meshcat.SetTransform("planner", primitive.X_WP)
        # From the far side of the primitive from the forearm.
        look_at_grasp(
            meshcat,
            primitive.X_WP.translation(),
            (primitive.X_WP @ X_PH).translation(),
            distance=0.2,
            height=0.08,
            rise=0.0,
        )
        tv = builder.AddNamedSystem(
            "terminal_visualizer",
            TerminalVisualizer(
                meshcat,
                vi.num_terminals,
                primitive.X_WP,
                attractor_idx=list(vi.point_idx) if draw_springs else None,
            ),
        )
        builder.Connect(
            vi.get_terminal_positions_output_port(),
            tv.get_terminal_positions_input_port(),
        )
        if draw_springs:
            builder.Connect(
                hand.get_point_kinematics_output_port(),
                tv.get_point_kinematics_input_port(),
            )
    builder.ExportOutput(
        hand.get_hand_position_reference_output_port(), "hand_position_reference"
    )
    builder.ExportOutput(hand.get_hand_state_output_port(), "hand_state")
    builder.ExportOutput(vi.get_terminal_positions_output_port(), "terminal_positions")
    diagram = builder.Build()
    diagram.set_name("grasp_planner")
    return diagram


def planner_divergence(planner: Diagram, root_context: Context) -> Callable:
    """A function of no arguments that describes what diverged in the
    planner diagram ``planner`` (a subsystem of the root of
    ``root_context``), or returns None while it is healthy."""
    hand = planner.GetSubsystemByName("hand_dynamics")
    vi = planner.GetSubsystemByName("virtual_interface")
    hand_ctx = hand.GetMyContextFromRoot(root_context)
    vi_ctx = vi.GetMyContextFromRoot(root_context)

    def describe() -> str | None:
        what = hand.DescribeDivergence(hand_ctx)
        if (
            what is None
            and not np.isfinite(vi_ctx.get_discrete_state(0).get_value()).all()
        ):
            what = (
                f"virtual interface terminals diverged at t = {vi_ctx.get_time():.3f} s"
            )
        return what

    return describe


def MakePlannerMonitor(
    root: Diagram,
    planner: Diagram,
    root_context: Context,
    *,
    converged: Callable[[np.ndarray, np.ndarray], bool] | None = None,
    first_check: float = 0.0,
    check_interval: float = 1.0,
) -> Callable[[Context], EventStatus]:
    """A ``Simulator`` monitor for a diagram ``root`` holding ``planner``.

    Every step: a diverged virtual mechanism is a failure status (the
    Simulator raises RuntimeError with the message, naming the time and
    joint). At the first step at or after each ``first_check + k ·
    check_interval`` of virtual time: ``converged(x_hand, x_terminals)``
    true is a termination status.
    """
    describe = planner_divergence(planner, root_context)
    hand = planner.GetSubsystemByName("hand_dynamics")
    vi = planner.GetSubsystemByName("virtual_interface")
    hand_ctx = hand.GetMyContextFromRoot(root_context)
    vi_ctx = vi.GetMyContextFromRoot(root_context)
    next_check = [first_check]

    def monitor(context: Context) -> EventStatus:
        what = describe()
        if what is not None:
            return EventStatus.Failed(root, what)
        if converged is None:
            return EventStatus.DidNothing()
        t = context.get_time()
        if t < next_check[0] - 1e-9:
            return EventStatus.DidNothing()
        while next_check[0] <= t + 1e-9:
            next_check[0] += check_interval
        x = hand_ctx.get_discrete_state(0).get_value()
        x_T = vi_ctx.get_discrete_state(0).get_value()
        if converged(x, x_T):
            return EventStatus.ReachedTermination(root, "the mechanism settled")
        return EventStatus.DidNothing()

    return monitor


def _speeds(x: np.ndarray, x_T: np.ndarray) -> tuple[float, float]:
    """Fastest joint (rad/s) and fastest terminal (m/s)."""
    n = len(HAND_JOINT_NAMES)
    v_T = x_T[x_T.size // 2 :].reshape(-1, 3)
    return float(np.abs(x[n:]).max()), float(np.sqrt((v_T * v_T).sum(axis=1)).max())


def _settled(x: np.ndarray, x_T: np.ndarray, config: PlannerConfig) -> bool:
    qd, vt = _speeds(x, x_T)
    return qd < config.max_joint_speed and vt < config.max_terminal_speed


def monitor_message(error: RuntimeError) -> str:
    """The message a monitor's failure status carried, from the Simulator's
    RuntimeError (its own text when it is not one)."""
    m = re.search(r'failed with message: "(.*)"', str(error), re.S)
    return m.group(1) if m else str(error)


def _advance(simulator: Simulator, t: float) -> SimulatorStatus:
    try:
        return simulator.AdvanceTo(t)
    except RuntimeError as e:
        raise PlanningError(
            f"{monitor_message(e)} (check the stiffness and damping parameters)"
        ) from None


@dataclasses.dataclass
class _Settled:
    x: np.ndarray
    q_final: np.ndarray
    p_T: np.ndarray
    reason: str
    kin: object
    penetrations: dict
    time: float
    iterations: int = 0


def _settle_by_energy(
    diagram: Diagram, root_context: Context, x: np.ndarray, config: PlannerConfig
) -> _Settled:
    """Settles the closure's end state ``x`` as an energy minimum
    (``settling.settle_to_equilibrium``), in the closure diagram's context
    (left holding the settled state, at rest)."""
    hand = diagram.GetSubsystemByName("hand_dynamics")
    vo = diagram.GetSubsystemByName("virtual_object")
    vi = diagram.GetSubsystemByName("virtual_interface")
    n = len(HAND_JOINT_NAMES)
    h = config.settle_time_step
    # The interface as it settles: the closure's, with its terminals held
    # where the closure left them.
    p_T = vi.get_terminal_positions_output_port().Eval(
        vi.GetMyContextFromRoot(root_context)
    )
    vi_settle = VirtualInterface(
        vo.primitive,
        hand.grasp_type,
        vo.params,
        hand.CalcPointKinematics(hand.q0).p[vi.point_idx],
        time_step=h,
        hold_positions=p_T.reshape(-1, 3),
    )
    res = settle_to_equilibrium(
        hand,
        vo,
        vi_settle,
        x[:n],
        h=h,
        max_joint_step=config.max_joint_speed * h,
        max_terminal_step=config.max_terminal_speed * h,
        max_iterations=config.max_settle_iterations,
    )
    x_eq = np.concatenate([res.q, np.zeros(n)])
    hand_ctx = hand.GetMyMutableContextFromRoot(root_context)
    hand_ctx.SetDiscreteState(0, x_eq)
    vi.GetMyMutableContextFromRoot(root_context).SetDiscreteState(
        0, np.concatenate([res.p_T.ravel(), np.zeros(res.p_T.size)])
    )
    return _Settled(
        x=x_eq,
        q_final=hand.get_hand_position_reference_output_port().Eval(hand_ctx).copy(),
        p_T=res.p_T,
        reason="converged" if res.converged else "iteration_cap",
        kin=hand.CalcPointKinematics(res.q),
        penetrations=hand_geometry_penetrations(diagram, root_context),
        time=root_context.get_time(),
        iterations=res.iterations,
    )


def _settle_by_integration(primitive, g, params, X_PH, x, x_T, t_closure, config):
    """Settles by integrating the same mechanism at ``settle_time_step``
    from the closure's end state (the reference the energy solve is tested
    against)."""
    settle = MakeGraspPlanner(
        primitive,
        g,
        params,
        X_PH=X_PH,
        config=config,
        settle=True,
        hold_positions=x_T[: x_T.size // 2].reshape(-1, 3),
    )
    s_sim = Simulator(settle)
    s_ctx = s_sim.get_mutable_context()
    hand2 = settle.GetSubsystemByName("hand_dynamics")
    vi2 = settle.GetSubsystemByName("virtual_interface")
    hand2.GetMyMutableContextFromRoot(s_ctx).SetDiscreteState(0, x)
    vi2.GetMyMutableContextFromRoot(s_ctx).SetDiscreteState(0, x_T)
    s_ctx.SetTime(t_closure)
    h2 = config.settle_time_step
    s_sim.set_monitor(
        MakePlannerMonitor(
            settle,
            settle,
            s_ctx,
            converged=lambda x, x_T: _settled(x, x_T, config),
            first_check=t_closure + 10 * h2,
            check_interval=10 * h2,
        )
    )
    s_sim.Initialize()
    status = _advance(s_sim, t_closure + config.max_settle_time)
    reason = (
        "converged"
        if status.reason() == SimulatorStatus.ReturnReason.kReachedTerminationCondition
        else "time_cap"
    )
    hand_ctx = hand2.GetMyContextFromRoot(s_ctx)
    vi_ctx = vi2.GetMyContextFromRoot(s_ctx)
    return _Settled(
        x=hand_ctx.get_discrete_state(0).get_value().copy(),
        q_final=hand2.get_hand_position_reference_output_port().Eval(hand_ctx).copy(),
        p_T=vi2.get_terminal_positions_output_port().Eval(vi_ctx).reshape(-1, 3).copy(),
        reason=reason,
        kin=hand2.get_point_kinematics_output_port().Eval(hand_ctx),
        penetrations=hand_geometry_penetrations(settle, s_ctx),
        time=s_ctx.get_time(),
    )


def plan_grasp(
    primitive: Primitive,
    grasp_type: GraspType | str | None = None,
    params: GraspParams | None = None,
    *,
    X_PH: RigidTransform | None = None,
    config: PlannerConfig | None = None,
    meshcat: Meshcat | None = None,
    draw_springs: bool = False,
) -> GraspPlan:
    """Plans a grasp: runs the planner diagram to its equilibrium.

    The closure phase is recorded in ``q_trajectory`` (and in ``meshcat``
    when given, with the interface springs when ``draw_springs``); the
    settling phase continues the same mechanism with a longer step (see
    ``PlannerConfig``). Raises ``PlanningError`` naming the time and quantity
    if the mechanism diverges, and ``ValueError`` on bad input.
    """
    g, params, X_PH = _validate_inputs(primitive, grasp_type, params, X_PH)
    config = config or PlannerConfig()
    wall0 = time.perf_counter()
    # Closure: dynamics at time_step, logged.
    builder = DiagramBuilder()
    diagram = builder.AddNamedSystem(
        "planner",
        MakeGraspPlanner(
            primitive,
            g,
            params,
            X_PH=X_PH,
            config=config,
            meshcat=meshcat,
            draw_springs=draw_springs,
        ),
    )
    # The hand's state is logged (a state output: no Python callback per
    # sample) and its q clamped to the joint limits below, as the
    # hand_position_reference output does.
    logger = LogVectorOutput(
        diagram.GetOutputPort("hand_state"), builder, config.log_period
    )
    root = builder.Build()
    simulator = Simulator(root)
    context = simulator.get_mutable_context()
    simulator.set_monitor(
        MakePlannerMonitor(
            root,
            diagram,
            context,
            converged=lambda x, x_T: _speeds(x, x_T)[0] < config.closure_joint_speed,
            # The closure is checked on the multiples of check_interval from
            # min_closure_time on.
            first_check=config.check_interval
            * np.ceil(config.min_closure_time / config.check_interval - 1e-9),
            check_interval=config.check_interval,
        )
    )
    simulator.Initialize()
    if meshcat is not None:
        meshcat.StartRecording(set_visualizations_while_recording=False)
    dctx = diagram.GetMyContextFromRoot(context)
    setup_wall = time.perf_counter() - wall0
    try:
        _advance(simulator, config.max_closure_time)
    finally:
        if meshcat is not None:
            meshcat.StopRecording()
            meshcat.PublishRecording()
    t_closure = context.get_time()
    closure_wall = time.perf_counter() - wall0 - setup_wall
    x = diagram.GetOutputPort("hand_state").Eval(dctx).copy()
    x_T = (
        diagram.GetSubsystemByName("virtual_interface")
        .GetMyContextFromRoot(context)
        .get_discrete_state(0)
        .get_value()
        .copy()
    )
    log = logger.FindLog(context)
    hand = diagram.GetSubsystemByName("hand_dynamics")
    n = len(HAND_JOINT_NAMES)
    times = log.sample_times().copy()
    samples = np.clip(log.data()[:n], hand.q_lower[:, None], hand.q_upper[:, None])
    if config.settle_method == "energy":
        settled = _settle_by_energy(diagram, context, x, config)
        t = t_closure
    else:
        settled = _settle_by_integration(
            primitive, g, params, X_PH, x, x_T, t_closure, config
        )
        t = settled.time
    x, q_final, p_T, kin = settled.x, settled.q_final, settled.p_T, settled.kin
    reason = settled.reason
    hand2 = diagram.GetSubsystemByName("hand_dynamics")
    vi2 = diagram.GetSubsystemByName("virtual_interface")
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
    z_rest = rest_lengths(primitive, HAND_POINTS, params.squeeze_depth)
    r = np.linalg.norm(core_vector(primitive, kin.p), axis=1)
    depth_err = {HAND_POINTS[k].name: float(r[k] - z_rest[k]) for k in vi2.point_idx}
    depths = settled.penetrations
    return GraspPlan(
        grasp_type=g,
        primitive=primitive,
        params=params,
        X_PH=X_PH,
        joint_names=HAND_JOINT_NAMES,
        q_trajectory=traj,
        q_final=q_final,
        terminal_positions=p_T.copy(),
        terminal_points=tuple(HAND_POINTS[k].name for k in vi2.point_idx),
        converged=reason == "converged",
        end_reason=reason,
        closure_duration=float(t_closure),
        settle_duration=float(t - t_closure),
        settle_iterations=settled.iterations,
        wall_time=time.perf_counter() - wall0,
        closure_wall_time=closure_wall,
        attractor_depth_error=depth_err,
        max_penetration=float(max(depths.values())),
        penetrations=depths,
        max_limit_violation=violation,
    )
