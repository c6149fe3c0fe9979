"""``plan_grasp``: the planner diagram run to its equilibrium, and the plan
it records.

Frames (the package key): P the primitive (the world of the virtual
mechanism), H the hand base, welded at ``X_PH``.
"""

import dataclasses
import time

import numpy as np
from pydrake.geometry import Meshcat
from pydrake.math import RigidTransform
from pydrake.systems.analysis import Simulator, SimulatorStatus
from pydrake.systems.framework import Context, Diagram, DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput
from pydrake.trajectories import PiecewisePolynomial

from drake_vmc.common.grasps import GraspParams, GraspType
from drake_vmc.common.primitives import Primitive
from drake_vmc.common.robots import HAND_JOINT_NAMES
from drake_vmc.common.support_plane import SupportPlane
from drake_vmc.vmc.hand_points import HAND_POINTS
from drake_vmc.vmc.plan import GraspPlan
from drake_vmc.vmc.plan_diagnostics import (
    hand_geometry_penetrations,
)
from drake_vmc.vmc.planner import (
    MakeGraspPlanner,
    MakePlannerMonitor,
    PlanningError,
    _speeds,
    _validate_inputs,
    monitor_message,
)
from drake_vmc.vmc.planner_config import PlannerConfig
from drake_vmc.vmc.settling import settle_to_equilibrium
from drake_vmc.vmc.virtual_interface import VirtualInterface
from drake_vmc.vmc.virtual_object import core_vector, rest_lengths


def _settled(x: np.ndarray, x_T: np.ndarray, config: PlannerConfig) -> bool:
    qd, vt = _speeds(x, x_T)
    return qd < config.max_joint_speed and vt < config.max_terminal_speed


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
    diagram: Diagram,
    root_context: Context,
    x: np.ndarray,
    config: PlannerConfig,
    opposition_target: np.ndarray | None = None,
) -> _Settled:
    """Settles the closure's end state ``x`` as an energy minimum
    (``settling.settle_to_equilibrium``), in the closure diagram's context
    (left holding the settled state, at rest); the tip pinch's thumb tie
    fixed at the closure's ``opposition_target``."""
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
        opposition_target=opposition_target,
    )
    supports = (
        (diagram.GetSubsystemByName("virtual_plane"),)
        if diagram.HasSubsystemNamed("virtual_plane")
        else ()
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
        supports=supports,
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


def _settle_by_integration(
    primitive,
    g,
    params,
    X_PH,
    x,
    x_T,
    t_closure,
    config,
    support_plane=None,
    opposition_target=None,
):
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
        opposition_target=opposition_target,
        support_plane=support_plane,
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


@dataclasses.dataclass
class _Closure:
    """The closure phase as run: its diagram and context, its end state and
    its logged references."""

    diagram: Diagram
    context: Context
    x: np.ndarray
    x_T: np.ndarray
    # The tip pinch's thumb tie target at the end (``VirtualInterface.
    # OppositionTarget``; None for the other grasps).
    opposition_target: np.ndarray | None
    t_end: float
    wall: float
    times: np.ndarray
    samples: np.ndarray


def _run_closure(
    primitive, g, params, X_PH, config, meshcat, draw_springs, support_plane=None
):
    """The closure: the planner diagram integrated at ``config.time_step``
    until every joint slows below ``closure_joint_speed``, the hand's state
    logged (a state output: no Python callback per sample) and its q
    clamped to the joint limits, as the hand_position_reference output
    does."""
    wall0 = time.perf_counter()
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
            support_plane=support_plane,
        ),
    )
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
    setup_wall = time.perf_counter() - wall0
    try:
        _advance(simulator, config.max_closure_time)
    finally:
        if meshcat is not None:
            meshcat.StopRecording()
            meshcat.PublishRecording()
    t_closure = context.get_time()
    closure_wall = time.perf_counter() - wall0 - setup_wall
    dctx = diagram.GetMyContextFromRoot(context)
    x = diagram.GetOutputPort("hand_state").Eval(dctx).copy()
    vi = diagram.GetSubsystemByName("virtual_interface")
    vi_ctx = vi.GetMyContextFromRoot(context)
    x_T = vi_ctx.get_discrete_state(0).get_value().copy()
    opposition = vi.OppositionTarget(vi_ctx)
    log = logger.FindLog(context)
    hand = diagram.GetSubsystemByName("hand_dynamics")
    n = len(HAND_JOINT_NAMES)
    times = log.sample_times().copy()
    samples = np.clip(log.data()[:n], hand.q_lower[:, None], hand.q_upper[:, None])
    return _Closure(
        diagram, context, x, x_T, opposition, t_closure, closure_wall, times, samples
    )


def _recorded_trajectory(
    closure: _Closure, q_final: np.ndarray, config: PlannerConfig
) -> PiecewisePolynomial:
    """The closure in virtual time, then the settling phase compressed into
    ``settle_display_time``, ending at ``q_final``."""
    times, samples = closure.times, closure.samples
    if times.size == 0 or times[-1] < closure.t_end - 1e-9:
        dctx = closure.diagram.GetMyContextFromRoot(closure.context)
        q_c = closure.diagram.GetOutputPort("hand_position_reference").Eval(dctx)
        times = np.append(times, closure.t_end)
        samples = np.column_stack([samples, q_c]) if samples.size else q_c[:, None]
    times = np.append(times, times[-1] + config.settle_display_time)
    samples = np.column_stack([samples, q_final])
    return PiecewisePolynomial.FirstOrderHold(times, samples)


def plan_grasp(
    primitive: Primitive,
    grasp_type: GraspType | str | None = None,
    params: GraspParams | None = None,
    *,
    X_PH: RigidTransform | None = None,
    config: PlannerConfig | None = None,
    meshcat: Meshcat | None = None,
    draw_springs: bool = False,
    support_plane: SupportPlane | None = None,
) -> GraspPlan:
    """Plans a grasp: runs the planner diagram to its equilibrium.

    ``support_plane`` (in P) is the support the object rests on, as a
    repulsive plane in the mechanism (``virtual_plane.VirtualPlane``): the
    fingers stop above it; None plans the published mechanism.

    The closure phase is recorded in ``q_trajectory`` (and in ``meshcat``
    when given, with the interface springs when ``draw_springs``); the
    settling phase continues the same mechanism with a longer step (see
    ``PlannerConfig``). Raises ``PlanningError`` naming the time and quantity
    if the mechanism diverges, and ``ValueError`` on bad input.
    """
    g, params, X_PH = _validate_inputs(primitive, grasp_type, params, X_PH)
    config = config or PlannerConfig()
    wall0 = time.perf_counter()
    if support_plane is not None and not isinstance(support_plane, SupportPlane):
        raise ValueError(
            "support_plane must be a SupportPlane or None, got "
            f"{type(support_plane).__name__}"
        )
    closure = _run_closure(
        primitive, g, params, X_PH, config, meshcat, draw_springs, support_plane
    )
    diagram, t_closure = closure.diagram, closure.t_end
    if config.settle_method == "energy":
        settled = _settle_by_energy(
            diagram, closure.context, closure.x, config, closure.opposition_target
        )
        t = t_closure
    else:
        settled = _settle_by_integration(
            primitive,
            g,
            params,
            X_PH,
            closure.x,
            closure.x_T,
            t_closure,
            config,
            support_plane,
            closure.opposition_target,
        )
        t = settled.time
    hand = diagram.GetSubsystemByName("hand_dynamics")
    vi = diagram.GetSubsystemByName("virtual_interface")
    traj = _recorded_trajectory(closure, settled.q_final, config)
    q_raw = settled.x[: len(HAND_JOINT_NAMES)]
    violation = float(
        np.max(
            np.maximum(hand.q_lower - q_raw, 0) + np.maximum(q_raw - hand.q_upper, 0)
        )
    )
    z_rest = rest_lengths(primitive, HAND_POINTS, params.squeeze_depth)
    r = np.linalg.norm(core_vector(primitive, settled.kin.p), axis=1)
    depth_err = {HAND_POINTS[k].name: float(r[k] - z_rest[k]) for k in vi.point_idx}
    depths = settled.penetrations
    plan = GraspPlan(
        grasp_type=g,
        primitive=primitive,
        params=params,
        X_PH=X_PH,
        joint_names=HAND_JOINT_NAMES,
        q_trajectory=traj,
        q_final=settled.q_final,
        terminal_positions=settled.p_T.copy(),
        terminal_points=tuple(HAND_POINTS[k].name for k in vi.point_idx),
        converged=settled.reason == "converged",
        end_reason=settled.reason,
        closure_duration=float(t_closure),
        settle_duration=float(t - t_closure),
        settle_iterations=settled.iterations,
        wall_time=time.perf_counter() - wall0,
        closure_wall_time=closure.wall,
        attractor_depth_error=depth_err,
        max_penetration=float(max(depths.values())),
        penetrations=depths,
        max_limit_violation=violation,
        digit_arrival_times=None,
        support_plane=support_plane,
    )
    return plan
