"""When each digit of a plan's closure reaches the primitive's surface: the
times by which the real hand's replay re-times the digits
(``closure_replay``), computed from the plan's recorded closure.

Functions take a ``plan.GraspPlan`` (not imported here: the plan replays
itself through ``closure_replay``, which asks this module).
"""

from __future__ import annotations

import numpy as np

from drake_vmc.common.robots import HAND_JOINT_NAMES
from drake_vmc.vmc.hand_dynamics import make_virtual_hand_plant
from drake_vmc.vmc.hand_points import HAND_POINTS, HandPointKinematics
from drake_vmc.vmc.virtual_object import core_vector, rest_lengths


def attractor_depth_history(
    plan,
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


def attractor_arrival_times(plan, threshold: float | None = None) -> dict[str, float]:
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


def digit_arrival_times(plan) -> dict[str, float]:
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


def arrivals(plan) -> dict[str, float]:
    """``plan.digit_arrival_times``, computed (``digit_arrival_times``) and
    kept in the plan the first time it is asked for."""
    if plan.digit_arrival_times is None:
        plan.digit_arrival_times = digit_arrival_times(plan)
    return plan.digit_arrival_times
