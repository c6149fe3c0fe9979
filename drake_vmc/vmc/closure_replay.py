"""How the real hand replays a plan: the plan's joint paths over the trial's
closure, re-timed so that the digits reach the object together.

The virtual closure is a dynamic simulation in which each digit reaches the
primitive when its own springs bring it there, one after another. Replayed
as recorded on an object that is not where the primitive was, the early
digits meet it alone and push it. A synchronised replay keeps every digit's
path (the same configurations, in the same order) and only re-times it, so
that each digit reaches the surface when the last one does; the grasp then
closes on the object from all sides at once, as a hand executing a
precomputed grasp is commanded to.

A free wrist (``GraspParams.wrist_stiffness`` 0, the power sphere's) turns
the whole replica hand round the object as its virtual fingers settle
(3-5 degrees on 8-10 cm objects): that turn is how the replica reaches
its equilibrium about the primitive. Replayed (``free_wrist``
"replayed"), it comes while the fingers close on an object its support
holds, presses the object into the support, and swings it by what is
left of the turn when the lift frees it; "settled_first" holds the
settled angle throughout (the palm oriented during the approach, before
any finger closes); "held" keeps the wrist at its preshape angle, the
replica's turn not replayed at all; "latched" replays it and, from the
lift on, holds the wrist where the closure left it (the station's
``wrist_latch.WristLatch``: a replay here). A sprung wrist (the wrap's, the
pinch's) turns well under a degree, and that small turn is part of how
its fingers meet the object: it keeps its timing in every mode.

Functions take a ``plan.GraspPlan`` (not imported here: the plan record
replays itself through this module, ``GraspPlan.trajectory``).
"""

from __future__ import annotations

import numpy as np
from pydrake.trajectories import PiecewisePolynomial

from drake_vmc.common.robots import digit_joint_indices
from drake_vmc.vmc import digit_arrivals

# Digits that reach the surface before this fraction of the closure (the
# pinch's index, already beside the box in its preshape) keep their timing.
MIN_ARRIVAL_FRACTION = 0.05
# How a replayed plan's free wrist moves (see the module docstring).
FREE_WRIST_MODES = ("replayed", "settled_first", "held", "latched")


def closure_samples(
    plan, synchronous: bool = True, free_wrist: str = "replayed"
) -> tuple[np.ndarray, np.ndarray]:
    """(times, samples): the plan's trajectory at its breakpoints, virtual
    time from 0, as (m,) and (24, m), with each digit re-timed when
    ``synchronous`` and a free wrist moved as ``free_wrist`` says
    (FREE_WRIST_MODES: as planned, at its settled angle throughout, at its
    preshape angle throughout; "latched" is replayed as planned, the
    station holding it from the lift on).

    Re-timing: with ``a`` a digit's arrival time and ``s`` the last
    digit's, the digit's clock runs at ``a/s`` until ``s`` and then at
    ``(T − a)/(T − s)`` to the end of the closure ``T``; the settling
    segment after it is unchanged. The wrist keeps its timing.
    """
    if free_wrist not in FREE_WRIST_MODES:
        raise ValueError(
            f"free_wrist must be one of {', '.join(FREE_WRIST_MODES)}, "
            f"got {free_wrist!r}"
        )
    grid, out = _retimed(plan, synchronous)
    if free_wrist in ("settled_first", "held") and plan.params.wrist_stiffness == 0:
        k = -1 if free_wrist == "settled_first" else 0
        for i in digit_joint_indices(plan.joint_names, "wr"):
            out[i] = out[i, k]
    return grid, out


def _retimed(plan, synchronous: bool) -> tuple[np.ndarray, np.ndarray]:
    traj = plan.q_trajectory
    b0 = traj.start_time()
    tau = np.array(traj.get_segment_times()) - b0
    T = plan.closure_duration
    if not synchronous or T <= 0:
        return tau, np.column_stack([traj.value(b0 + t) for t in tau])
    arrivals = {
        d: a
        for d, a in digit_arrivals.arrivals(plan).items()
        if MIN_ARRIVAL_FRACTION * T <= a < T
    }
    # Every breakpoint and the common arrival are samples, so that the kink
    # of each re-timing is exact.
    s = max(arrivals.values(), default=0.0)
    grid = np.union1d(tau, [s]) if arrivals else tau
    samples = np.column_stack([traj.value(b0 + t) for t in grid])
    out = samples.copy()
    for d, a in arrivals.items():
        phi = np.where(grid <= s, grid * a / s, a + (grid - s) * (T - a) / (T - s))
        phi = np.where(grid <= T, phi, grid)
        for i in digit_joint_indices(plan.joint_names, d):
            out[i] = np.interp(phi, grid, samples[i])
    return grid, out


def replay_start(plan, free_wrist: str = "replayed") -> np.ndarray:
    """The first sample (24) of ``replay_trajectory(plan, ..., free_wrist=
    free_wrist)``, either timing: re-timing starts every digit's clock at 0,
    so the plan's first sample leads either way (the digits' arrival times
    are not needed)."""
    return closure_samples(plan, False, free_wrist)[1][:, 0]


def replay_trajectory(
    plan,
    t0: float,
    close_time: float,
    synchronous: bool = True,
    free_wrist: str = "replayed",
) -> PiecewisePolynomial:
    """The plan's references held until ``t0``, then replayed over
    ``close_time`` (time-scaled; see ``closure_samples``), then held."""
    tau, samples = closure_samples(plan, synchronous, free_wrist)
    times = np.concatenate([[0.0], t0 + tau * (close_time / tau[-1])])
    return PiecewisePolynomial.FirstOrderHold(
        times, np.column_stack([samples[:, 0], samples])
    )
