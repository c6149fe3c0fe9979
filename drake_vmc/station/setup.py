"""A scenario resolved for assembly: the plan the hand replays, where the
primitive, the object and its fixture are, the hand's grasp and pre-grasp
poses, the trial's phases and the arm's postures along its approach and
lift. Each is a step of its own; ``resolve_station`` runs them in order and
``station.MakeValidationStation`` only assembles what they give.

Frames (the package key): W world, H the hand base, P the primitive the
grasp was planned on, O the real object.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from pydrake.math import RigidTransform

from drake_vmc.common.grasps import GraspParams, GraspType
from drake_vmc.common.primitives import Primitive
from drake_vmc.common.support_plane import SupportPlane
from drake_vmc.station.arm_ik import solve_cartesian_path
from drake_vmc.station.arm_motion import (
    GuardedArmTrajectory,
    TrialPhases,
    smooth_fraction,
)
from drake_vmc.station.object_placement import (
    APPROACH_WAYPOINTS,
    SUPPORT_FOR_GRASP,
    ObjectPlacement,
    approach_direction_H,
    canonical_primitive_pose,
    place_object,
    raise_wrap_above_support,
)
from drake_vmc.station.plant_parts import object_model
from drake_vmc.station.real_objects import ObjectModel
from drake_vmc.station.scenario import (
    ONLINE_REFERENCES,
    ValidationConfig,
    ValidationScenario,
)
from drake_vmc.vmc.placement import placed_over_plane, support_X_PH
from drake_vmc.vmc.plan import GraspPlan
from drake_vmc.vmc.planning import plan_grasp


@dataclasses.dataclass
class PlannedGrasp:
    """What the hand executes: the plan (None when the references stream
    from the online planner or an input port) and the primitive, grasp,
    parameters and hand pose they belong to, and the support plane in the
    virtual mechanism (None: the published mechanism)."""

    plan: GraspPlan | None
    primitive: Primitive
    grasp_type: GraspType
    params: GraspParams
    X_PH: RigidTransform
    support_plane: SupportPlane | None = None


# The grasps whose fingers come down to a table under their object: the
# power sphere from the top closes round a ball below its equator, and the
# tip pinch's pads stop on the table by design. On a "table" support they
# plan with the table as a virtual plane (``virtual_plane.VirtualPlane``),
# as the mesh's candidates from the table do. The medium wrap keeps the
# published mechanism: on its table (the published disposition, the
# cylinder upright) the fingers close round the side, above the table.
TABLE_PLANE_GRASPS = (GraspType.POWER_SPHERE, GraspType.TIP_PINCH)


def table_plane(
    scenario: ValidationScenario,
    primitive: Primitive,
    grasp_type: GraspType,
    X_PH: RigidTransform,
) -> SupportPlane | None:
    """The table under the scenario's primitive as a ``SupportPlane`` in P
    (at ``primitive_pose``, or where the grasp puts the primitive on its
    support), for a grasp of TABLE_PLANE_GRASPS on a "table" support (the
    tip pinch's "auto" is the table); None otherwise."""
    kind = scenario.support.kind
    if kind == "auto":
        kind = SUPPORT_FOR_GRASP[grasp_type]
    if kind != "table" or grasp_type not in TABLE_PLANE_GRASPS:
        return None
    X_WP = scenario.get_primitive_pose()
    if X_WP is None:
        X_WP = canonical_primitive_pose(scenario, primitive, grasp_type, X_PH)
    return SupportPlane.under(X_WP, scenario.support.height)


def resolve_plan(
    scenario: ValidationScenario, plan: GraspPlan | None = None
) -> PlannedGrasp:
    """The grasp the scenario's hand executes. A given ``plan`` overrides
    the scenario's primitive, grasp, parameters and plan file; else
    ``hand_reference`` "plan_file" loads the file and "plan" plans the
    scenario's primitive (``plan_grasp``), with the table in the mechanism
    and the hand clear of it for a grasp that comes down to its table
    (``table_plane``)."""
    source = scenario.hand_reference
    if plan is None and source == "plan_file":
        plan = GraspPlan.load(scenario.plan_file)
    if plan is not None:
        return PlannedGrasp(
            plan,
            plan.primitive,
            plan.grasp_type,
            plan.params,
            plan.X_PH,
            plan.support_plane,
        )
    primitive = scenario.make_primitive()
    g = scenario.make_grasp_type()
    params = scenario.make_params()
    X_PH = support_X_PH(primitive, g, params, scenario.support.kind)
    plane = table_plane(scenario, primitive, g, X_PH)
    if plane is not None:
        # The hand starts clear of the table (its orientation, which placed
        # the primitive, unchanged).
        params, X_PH = placed_over_plane(g, params, X_PH, plane)
    if source == "plan":
        plan = plan_grasp(
            primitive,
            g,
            params,
            X_PH=X_PH,
            config=scenario.planner,
            support_plane=plane,
        )
    return PlannedGrasp(plan, primitive, g, params, X_PH, plane)


def trial_phases(config: ValidationConfig, close_time: float) -> TrialPhases:
    """When each phase starts: settle, approach, close over ``close_time``,
    the grip's settling, the lift, the hold."""
    t_app = config.settle_time
    t_close = t_app + config.approach_time
    t_lift = t_close + close_time + config.grip_settle_time
    return TrialPhases(
        approach=t_app,
        close=t_close,
        lift=t_lift,
        hold=t_lift + config.lift_time,
        end=t_lift + config.lift_time + config.hold_time,
    )


@dataclasses.dataclass
class ArmMotion:
    """The arm's postures (UR10e joints) at path fractions of the approach
    (pre-grasp first) and of the lift above it (``arm_motion.
    GuardedArmTrajectory`` interpolates between them)."""

    path_s: np.ndarray
    q_path: list[np.ndarray]
    lift_s: np.ndarray
    q_lift: list[np.ndarray]

    def trajectory(
        self, phases: TrialPhases, *, stop_force: float, period: float
    ) -> GuardedArmTrajectory:
        """The arm's trajectory over ``phases`` through these postures,
        guarded at ``stop_force`` (inf: unguarded)."""
        return GuardedArmTrajectory(
            self.q_path,
            self.path_s,
            self.q_lift,
            self.lift_s,
            phases,
            stop_force=stop_force,
            period=period,
        )


def solve_arm_motion(
    X_pre: RigidTransform, X_WH: RigidTransform, config: ValidationConfig
) -> ArmMotion:
    """IK along the straight approach from X_pre to X_WH and ``lift_height``
    above it. Raises ``arm_ik.UnreachableError``."""
    R_WH = X_WH.rotation()
    # Waypoints at the cubic time scaling sampled uniformly in time (denser
    # where the hand moves slowly), solved from the grasp back to the
    # pre-grasp, each posture seeded from the next: the whole path then lies
    # on the grasp's IK branch (solved from the pre-grasp, it once landed on
    # another branch, and the joint interpolation swung the hand through
    # the table).
    path_s = smooth_fraction(np.linspace(0.0, 1.0, APPROACH_WAYPOINTS))
    q_path = solve_cartesian_path(X_pre, X_WH, path_s[::-1])[::-1]
    # The lift, from wherever the guarded approach stops: postures above
    # the path at four fractions, solved from the grasp back.
    up = [0.0, 0.0, config.lift_height]
    lift_s = np.linspace(0.0, 1.0, 4)
    q_lift = solve_cartesian_path(
        RigidTransform(R_WH, X_pre.translation() + up),
        RigidTransform(R_WH, X_WH.translation() + up),
        lift_s[::-1],
        q_path[-1],
        what="the lift",
    )[::-1]
    return ArmMotion(path_s, q_path, lift_s, q_lift)


@dataclasses.dataclass
class StationSetup:
    """Everything ``MakeValidationStation`` assembles (see
    ``resolve_station``)."""

    scenario: ValidationScenario
    grasp: PlannedGrasp
    object_model: ObjectModel
    placement: ObjectPlacement
    # The hand base at the grasp and at the pre-grasp.
    X_WH: RigidTransform
    X_WH_pregrasp: RigidTransform
    # How long the hand's references take to close (s).
    close_time: float
    phases: TrialPhases
    arm: ArmMotion


def resolve_station(
    scenario: ValidationScenario, plan: GraspPlan | None = None
) -> StationSetup:
    """``scenario`` resolved step by step: the grasp (``resolve_plan``), the
    object and its fixture (``object_placement.place_object``), the hand's
    grasp pose (a wrap raised clear of the support) and its pre-grasp
    ``approach_distance`` back along the grasp's approach, the phases and
    the arm's IK (``solve_arm_motion``). Raises ValueError on a bad
    scenario and ``arm_ik.UnreachableError``."""
    config = scenario.validation
    grasp = resolve_plan(scenario, plan)
    model = object_model(scenario, grasp.primitive)
    placed = place_object(
        scenario, grasp.primitive, grasp.grasp_type, grasp.X_PH, model.shape
    )
    X_WP = placed.X_WP
    R_WH = (X_WP @ grasp.X_PH).rotation()
    X_WH = raise_wrap_above_support(
        X_WP @ grasp.X_PH,
        X_WP,
        grasp.primitive,
        grasp.grasp_type,
        grasp.params,
        placed.support_top,
        config,
    )
    d_W = R_WH @ approach_direction_H(grasp.grasp_type, config)
    X_pre = RigidTransform(R_WH, X_WH.translation() - config.approach_distance * d_W)
    close_time = config.close_time
    if scenario.hand_reference in ONLINE_REFERENCES:
        close_time = max(
            close_time,
            grasp.plan.closure_duration
            if grasp.plan is not None
            else config.online_close_time,
        )
    return StationSetup(
        scenario=scenario,
        grasp=grasp,
        object_model=model,
        placement=placed,
        X_WH=X_WH,
        X_WH_pregrasp=X_pre,
        close_time=close_time,
        phases=trial_phases(config, close_time),
        arm=solve_arm_motion(X_pre, X_WH, config),
    )
