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

import re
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
from pydrake.systems.framework import Context, Diagram, DiagramBuilder, EventStatus
from pydrake.systems.rendering import MultibodyPositionToGeometryPose

from drake_vmc.common.grasps import GraspParams, GraspType, resolve_grasp_type
from drake_vmc.common.meshcat_view import look_at_grasp
from drake_vmc.common.primitives import Primitive, as_rigid_transform
from drake_vmc.common.robots import HAND_JOINT_NAMES
from drake_vmc.common.support_plane import SupportPlane
from drake_vmc.vmc.hand_dynamics import HandDynamics, make_virtual_hand_plant
from drake_vmc.vmc.moving_primitive import PointKinematicsInPrimitive
from drake_vmc.vmc.placement import default_params, default_X_PH, preshape_vector
from drake_vmc.vmc.planner_config import PlannerConfig
from drake_vmc.vmc.terminal_visualizer import TerminalVisualizer
from drake_vmc.vmc.virtual_interface import VirtualInterface, active_attractors
from drake_vmc.vmc.virtual_object import VirtualObject
from drake_vmc.vmc.virtual_plane import VirtualPlane


class PlanningError(RuntimeError):
    """The virtual mechanism diverged; the message names the time and quantity."""


def _validate_inputs(primitive, grasp_type, params, X_PH):
    g = resolve_grasp_type(primitive, grasp_type)
    if params is None:
        params = default_params(primitive, g)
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
    opposition_target: np.ndarray | None = None,
    support_plane: SupportPlane | None = None,
    primitive_pose_input: bool = False,
) -> Diagram:
    """Builds the grasp planner diagram.

    Systems (named): ``hand_dynamics``, ``virtual_object``,
    ``virtual_interface``, ``scene_graph``, ``to_geometry_pose`` (and
    ``meshcat_visualizer``, ``terminal_visualizer`` with ``meshcat``; and
    ``virtual_plane`` with ``support_plane``: the support the fingers stop
    on, ``virtual_plane.VirtualPlane``; None: the published mechanism; and
    ``points_in_primitive`` with ``primitive_pose_input``).
    ``primitive_pose_input=True`` exports the input ``primitive_pose``
    (X_PE, a RigidTransform): the virtual object and interface act on the
    primitive moved to E (``moving_primitive``), as a grasp that feels
    moves it to where the hand touches the object. Exported outputs:
    ``hand_position_reference`` (24, Shadow order), ``hand_state`` (48),
    ``terminal_positions`` (3 per terminal, in P).
    With ``meshcat`` the virtual hand, the primitive and the terminals are
    drawn in the primitive's world pose ``primitive.X_WP``, and with
    ``draw_springs`` the interface springs (attractor to terminal) too.
    ``settle=True``
    integrates at ``config.settle_time_step`` instead of ``config.time_step``.
    The virtual hand holds its preshape until ``start_time`` (s), when it
    takes its first step (a station streaming it starts it when the
    approach ends). ``hold_positions`` (n, 3, in P) are where the settling
    holds the terminals (``GraspParams.settle_hold_spring``);
    ``opposition_target`` (3, in P) fixes the tip pinch's thumb tie there
    (``VirtualInterface``; None: it follows the fingers' touch).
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
            opposition_target=opposition_target,
        ),
    )
    _connect_elements(builder, hand, vo, vi, primitive_pose_input)
    if support_plane is not None:
        _add_virtual_plane(builder, hand, support_plane, params)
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
        _draw_in_meshcat(
            builder, scene_graph, meshcat, primitive, X_PH, hand, vi, draw_springs
        )
    builder.ExportOutput(
        hand.get_hand_position_reference_output_port(), "hand_position_reference"
    )
    builder.ExportOutput(hand.get_hand_state_output_port(), "hand_state")
    builder.ExportOutput(vi.get_terminal_positions_output_port(), "terminal_positions")
    diagram = builder.Build()
    diagram.set_name("grasp_planner")
    return diagram


def _connect_elements(builder, hand, vo, vi, primitive_pose_input: bool) -> None:
    """The hand points into the virtual object and interface (through
    ``points_in_primitive``, its ``primitive_pose`` exported, with
    ``primitive_pose_input``) and their forces back into the hand."""
    kin = hand.get_point_kinematics_output_port()
    if primitive_pose_input:
        shift = builder.AddNamedSystem(
            "points_in_primitive", PointKinematicsInPrimitive(len(HAND_JOINT_NAMES))
        )
        builder.Connect(kin, shift.get_point_kinematics_input_port())
        builder.ExportInput(shift.get_primitive_pose_input_port(), "primitive_pose")
        kin = shift.get_point_kinematics_output_port()
    builder.Connect(kin, vo.get_point_kinematics_input_port())
    builder.Connect(kin, vi.get_point_kinematics_input_port())
    builder.Connect(
        vo.get_generalized_force_output_port(),
        hand.get_virtual_object_force_input_port(),
    )
    builder.Connect(
        vi.get_generalized_force_output_port(),
        hand.get_virtual_interface_force_input_port(),
    )


def _add_virtual_plane(builder, hand, plane: SupportPlane, params) -> None:
    """The support ``plane`` as the hand's ``virtual_support_force``."""
    vp = builder.AddNamedSystem("virtual_plane", VirtualPlane(plane, params))
    builder.Connect(
        hand.get_point_kinematics_output_port(), vp.get_point_kinematics_input_port()
    )
    builder.Connect(
        vp.get_generalized_force_output_port(),
        hand.get_virtual_support_force_input_port(),
    )


def _draw_in_meshcat(
    builder, scene_graph, meshcat, primitive, X_PH, hand, vi, draw_springs
):
    """The virtual hand, the primitive and the terminals (and with
    ``draw_springs`` the interface springs) drawn in ``meshcat`` at the
    primitive's world pose."""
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


def monitor_message(error: RuntimeError) -> str:
    """The message a monitor's failure status carried, from the Simulator's
    RuntimeError (its own text when it is not one)."""
    m = re.search(r'failed with message: "(.*)"', str(error), re.S)
    return m.group(1) if m else str(error)
