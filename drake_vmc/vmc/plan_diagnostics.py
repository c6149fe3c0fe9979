"""Diagnostics of a plan: how deep the hand enters the primitive, and when
each finger arrives at its surface."""

from __future__ import annotations

import numpy as np
from pydrake.geometry import Role
from pydrake.systems.framework import Context, Diagram

from drake_vmc.common.robots import HAND_JOINT_NAMES
from drake_vmc.vmc.hand_dynamics import make_virtual_hand_plant
from drake_vmc.vmc.hand_points import HAND_POINTS, HandPointKinematics
from drake_vmc.vmc.plan import GraspPlan
from drake_vmc.vmc.virtual_object import core_vector, rest_lengths


def hand_geometry_penetrations(diagram: Diagram, root_context: Context) -> dict:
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


def attractor_depth_history(
    plan: GraspPlan,
) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """|z| − z_rest of each attractor over the recorded closure (m).

    Returns the sample times and, per attractor name, its depth error at
    those times (forward kinematics of ``plan.q_trajectory``).
    """
    plant = make_virtual_hand_plant(plan.primitive, plan.X_PH)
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


def digit_arrival_times(plan: GraspPlan) -> dict[str, float]:
    """Per digit ("ff", "mf", "rf", "lf", "th"), the closure time (s, from
    its start) at which its first pad reaches the primitive surface
    (``attractor_arrival_times``); digits that never do are left out."""
    t0 = plan.q_trajectory.start_time()
    out: dict[str, float] = {}
    for name, t in attractor_arrival_times(plan).items():
        if np.isfinite(t):
            d = name[:2]
            out[d] = min(out.get(d, np.inf), t - t0)
    return out
