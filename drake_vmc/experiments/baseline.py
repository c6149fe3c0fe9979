"""The static-pose baseline: one final hand configuration anchored to
contact points on the nominal primitive, executed without adaptation.

This is the method class the published work compared VMC against (its E4):
a planner that predicts a single grasp configuration from the object model
and moves there. Ours solves it with Drake's ``InverseKinematics`` on the
24-joint hand, placed as the VMC plan places it (``placement.default_X_PH``)
and starting from the same preshape:

- the pad of each *anchor* (below) lies on the primitive's surface: the
  anchor point is exactly its pad radius ``rho`` from the surface;
- no hand point enters the primitive (every point of ``HAND_POINTS`` at
  least ``rho`` from it; on the flat box, the index's and the thumb's points
  stay on their own side of the box);
- among those configurations, the one nearest the preshape (unit weight on
  every joint).

Anchors (our choice; the published baseline picked contact points from the
object model): on the wrap and the power sphere the five fingertips; on the
lateral pinch the index's distal and middle phalanges (its
side carries the box) and the thumb's distal phalanx. Only the phalanges
are kept out of the primitive (the palm and the thumb's base stay where the
placement put them), and a capsule's end caps may be ``SLACK`` deeper than
its anchored pad when it meets the surface at a slant. Anchoring the middle
phalanges of the sphere too made the IK infeasible at R = 3.75 and 4.5 cm,
and requiring the fingertips past the core's plane across the palm made it
infeasible on the 3.5 cm cylinder without holding any sphere.

The executed reference interpolates linearly
from the preshape to the anchored configuration and then *squeezes through*
by the grasp's ``squeeze_depth``, solved by a second IK with the anchors that
deep inside the surface: the same grip margin as the VMC plan, so that the
comparison measures adaptation and not grip force.
"""

from __future__ import annotations

import time

import numpy as np
from pydrake.math import RigidTransform
from pydrake.multibody.inverse_kinematics import InverseKinematics
from pydrake.solvers import Solve
from pydrake.trajectories import PiecewisePolynomial

from drake_vmc.common.grasps import GraspParams, GraspType, resolve_grasp_type
from drake_vmc.common.primitives import Cylinder, FlatBox, Primitive, Sphere
from drake_vmc.common.robots import HAND_JOINT_NAMES
from drake_vmc.vmc.hand_points import HAND_POINTS, POINT_INDEX, HandPoint
from drake_vmc.vmc.placement import _kinematic_hand, default_X_PH, preshape_vector
from drake_vmc.vmc.plan import GraspPlan
from drake_vmc.vmc.virtual_object import rest_lengths, surface_offset

# Anchors by grasp type (HAND_POINTS names).
ANCHORS = {
    GraspType.MEDIUM_WRAP: ("ff_tip", "mf_tip", "rf_tip", "lf_tip", "th_tip"),
    GraspType.POWER_SPHERE: ("ff_tip", "mf_tip", "rf_tip", "lf_tip", "th_tip"),
    GraspType.LATERAL_PINCH: ("ff_middle", "ff_distal", "th_distal"),
    GraspType.TIP_PINCH: ("ff_tip", "mf_tip", "th_tip"),
}
# Virtual duration of the executed reference (s); the station rescales it to
# its close time. The anchored configuration is reached at CONTACT_FRACTION
# of it, the squeezed one at the end.
DURATION = 1.0
CONTACT_FRACTION = 0.8
# Slack of the anchors' equality (m).
ANCHOR_TOLERANCE = 1e-4
# A box anchor stays this far (m) inside the face's edges.
FACE_MARGIN = 0.0
# The bodies whose points are kept out of the primitive: the phalanges the
# IK moves (the palm and the thumb's base stay where the placement put them).
PHALANGES = ("proximal", "middle", "distal")
# The other points may be this much (m) deeper than the anchors' pads: the
# end caps of a capsule that meets the surface at a slant.
SLACK = 1e-3


class BaselineError(RuntimeError):
    """The static-pose IK found no configuration; the message says which."""


def _box_sides(primitive: FlatBox, X_HP: RigidTransform, q0: np.ndarray) -> dict:
    """+1 or -1 along the thin axis of P: the index's side (where its tip is
    in the preshape) and the thumb's (the opposite face)."""
    plant = _kinematic_hand()
    ctx = plant.CreateDefaultContext()
    plant.SetPositions(ctx, q0)
    p_HQ = plant.GetFrameByName("rh_ffdistal").CalcPoseInWorld(ctx).translation()
    k = primitive.thin_axis
    s = 1.0 if (X_HP.inverse() @ p_HQ)[k] >= 0 else -1.0
    return {"ff": s, "th": -s}


def _add_surface_constraint(
    ik: InverseKinematics,
    primitive: Primitive,
    X_HP: RigidTransform,
    point: HandPoint,
    lower: float,
    upper: float,
    sides: dict,
    anchor: bool = False,
) -> bool:
    """Bounds the distance of ``point`` from the primitive's core to
    [lower, upper] (a cylinder's axis, a sphere's centre, a box's mid-plane
    on the point's side). False when no constraint applies (a box and a
    finger the pinch does not use)."""
    plant = _kinematic_hand()
    frame = plant.GetBodyByName(point.body).body_frame()
    world = plant.world_frame()
    p_BQ = np.array(point.p_BP)
    if isinstance(primitive, Sphere):
        ik.AddPointToPointDistanceConstraint(
            frame, p_BQ, world, X_HP.translation(), lower, upper
        )
    elif isinstance(primitive, Cylinder):
        ik.AddPointToLineDistanceConstraint(
            frame,
            p_BQ,
            world,
            X_HP.translation(),
            X_HP.rotation().col(2),
            lower,
            upper,
        )
    else:
        # The index's and the thumb's distal and middle phalanges stay on
        # their side of the box; the knuckles and the thumb's base may lie
        # beyond its edges, on either side.
        side = sides.get(point.name[:2])
        if side is None or not point.body.endswith(("distal", "middle")):
            return False
        k = primitive.thin_axis
        lo = np.full(3, -np.inf)
        hi = np.full(3, np.inf)
        if anchor:
            # An anchor's pad lies on the face, not past its edges.
            h = primitive.half_extents() - FACE_MARGIN
            lo, hi = -h, h.copy()
        if side > 0:
            lo[k], hi[k] = lower, upper
        else:
            lo[k], hi[k] = -upper, -lower
        ik.AddPositionConstraint(frame, p_BQ, world, X_HP, lo, hi)
    return True


def _solve(primitive, g, X_HP, q0, q_guess, depth: float, sides) -> np.ndarray:
    """The configuration nearest ``q0`` with the anchors' pads ``depth``
    inside the surface and no point deeper than that."""
    plant = _kinematic_hand()
    ik = InverseKinematics(plant, with_joint_limits=True)
    anchors = set(ANCHORS[g])
    targets = rest_lengths(primitive, HAND_POINTS, depth)
    for point, target in zip(HAND_POINTS, targets, strict=True):
        if not point.body.endswith(PHALANGES):
            continue
        if point.name in anchors:
            lower, upper = target - ANCHOR_TOLERANCE, target + ANCHOR_TOLERANCE
        else:
            lower, upper = target - SLACK, np.inf
        _add_surface_constraint(
            ik, primitive, X_HP, point, lower, upper, sides, point.name in anchors
        )
    q = ik.q()
    prog = ik.get_mutable_prog()
    prog.AddQuadraticErrorCost(np.eye(len(q)), q0, q)
    # SNOPT is local: from the guess, then from the guess with every joint
    # flexed 0.4 rad (within limits), which the larger primitives need.
    lo, hi = plant.GetPositionLowerLimits(), plant.GetPositionUpperLimits()
    for guess in (q_guess, np.clip(q_guess + 0.4, lo, hi)):
        prog.SetInitialGuess(q, guess)
        result = Solve(prog)
        if result.is_success():
            break
    if not result.is_success():
        bad = ", ".join(result.GetInfeasibleConstraintNames(prog)[:4]) or "none named"
        raise BaselineError(
            f"static-pose IK ({result.get_solver_id().name()}) found no {g.value} "
            f"configuration with the pads {depth * 1e3:.0f} mm inside the "
            f"primitive: {result.get_solution_result()} (violated: {bad})"
        )
    return result.GetSolution(q)


def _anchor_positions(g: GraspType, q: np.ndarray, X_PH: RigidTransform):
    """p_PQ of each anchor of grasp ``g`` at joint positions ``q``."""
    plant = _kinematic_hand()
    ctx = plant.CreateDefaultContext()
    plant.SetPositions(ctx, q)
    out = []
    for name in ANCHORS[g]:
        point = HAND_POINTS[POINT_INDEX[name]]
        X_HB = plant.GetBodyByName(point.body).EvalPoseInWorld(ctx)
        out.append(X_PH @ (X_HB @ np.array(point.p_BP)))
    return np.array(out)


def anchor_distances(plan: GraspPlan, q: np.ndarray | None = None) -> dict[str, float]:
    """Distance (m) from each anchor's pad surface to the primitive's
    surface at joint positions ``q`` (default: the anchored configuration,
    ``plan.q_trajectory`` at CONTACT_FRACTION): 0 on the surface, < 0
    inside. Computed from the hand's kinematics, independently of the IK."""
    from drake_vmc.vmc.virtual_object import core_vector

    if q is None:
        q = plan.q_trajectory.value(CONTACT_FRACTION * DURATION).ravel()
    p_PQ = _anchor_positions(plan.grasp_type, q, plan.X_PH)
    r = np.linalg.norm(core_vector(plan.primitive, p_PQ), axis=1)
    offset = surface_offset(plan.primitive)
    return {
        name: float(r[k] - offset - HAND_POINTS[POINT_INDEX[name]].rho)
        for k, name in enumerate(ANCHORS[plan.grasp_type])
    }


def plan_static_grasp(
    primitive: Primitive,
    grasp_type: GraspType | str | None = None,
    params: GraspParams | None = None,
    *,
    X_PH: RigidTransform | None = None,
) -> GraspPlan:
    """The static-pose baseline's plan for ``primitive``: a ``GraspPlan``
    that the validation station executes like a VMC plan. Raises
    ``BaselineError`` when the IK has no solution."""
    wall0 = time.perf_counter()
    g = resolve_grasp_type(primitive, grasp_type)
    params = params or GraspParams.default(g)
    X_PH = X_PH if X_PH is not None else default_X_PH(primitive, g, params)
    X_HP = X_PH.inverse()
    q0 = preshape_vector(params)
    sides = _box_sides(primitive, X_HP, q0) if isinstance(primitive, FlatBox) else {}
    q_contact = _solve(primitive, g, X_HP, q0, q0, 0.0, sides)
    q_final = _solve(primitive, g, X_HP, q0, q_contact, params.squeeze_depth, sides)
    times = np.array([0.0, CONTACT_FRACTION * DURATION, DURATION])
    traj = PiecewisePolynomial.FirstOrderHold(
        times, np.column_stack([q0, q_contact, q_final])
    )
    names = ANCHORS[g]
    p_PT = _anchor_positions(g, q_contact, X_PH)
    wall = time.perf_counter() - wall0
    plan = GraspPlan(
        grasp_type=g,
        primitive=primitive,
        params=params,
        X_PH=X_PH,
        joint_names=HAND_JOINT_NAMES,
        q_trajectory=traj,
        q_final=q_final,
        terminal_positions=p_PT,
        terminal_points=names,
        converged=True,
        end_reason="static_ik",
        closure_duration=DURATION,
        settle_duration=0.0,
        wall_time=wall,
        closure_wall_time=wall,
        attractor_depth_error={},
        max_penetration=0.0,
        penetrations={},
        max_limit_violation=0.0,
        digit_arrival_times=None,
    )
    plan.attractor_depth_error = anchor_distances(plan)
    return plan
