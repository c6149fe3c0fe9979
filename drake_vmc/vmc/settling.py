"""The settling of the virtual mechanism, reached as what it is: a minimum
of its potential energy.

After the closure the mechanism is passive and slow: the dampers have taken
out the kinetic energy, and what remains is a creep of the last millimetres
into the minimum of the potential energy of its springs (virtual object,
interface, joint and limit springs) with the terminals on their surfaces.
Integrating that creep at 1 s steps takes hundreds of steps (the tangential
modes of a terminal that slides with its attractor are resisted by weak
anchors only). Here the minimum is found by a damped Newton method on the
reduced energy ``V(q) = min_T V(q, T)``, the terminals eliminated in closed
form (``VirtualInterface.RestingTerminals``), started where the closure
ended, so that the closure still decides which minimum is reached:

    (H + μ·(D/h + M/h²)) Δq = u,

with u the generalized force of the springs at rest (−∇V), H the
Gauss-Newton Hessian (the virtual object's and the joint springs'
stiffness, and the interface's reduced by the terminals' sliding), D the
dampers and M the replica's inertia. At μ = 1 that is exactly the settling
integrator's implicit step of length h from rest; μ falls by 4 after every
step that lowers V (Armijo) and rises by 4 after every one that does not,
which turns it into Newton's method near the minimum. It stops by the
integrator's own criterion: a step moves no joint farther than
``max_joint_speed·h`` and no terminal farther than ``max_terminal_speed·h``
(a Newton step is longer than the damped step from the same state, so the
integrator would stop there too).

Every force, stiffness and energy comes from the LeafSystems' own methods
(one implementation of each equation); a support plane
(``virtual_plane.VirtualPlane``), when the mechanism has one, adds its
spring like the virtual object's.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from drake_vmc.vmc.forces import GeneralizedForce
from drake_vmc.vmc.hand_dynamics import HandDynamics, solve_with_limit_springs
from drake_vmc.vmc.virtual_interface import VirtualInterface
from drake_vmc.vmc.virtual_object import VirtualObject

# A step moves no joint more than this (rad): the linearisation holds over
# a few degrees, and the ReLU springs switch on within that.
MAX_STEP = 0.2
# Steps damped by at most this μ are Newton steps for the stopping rule.
NEWTON_MU = 1e-3


@dataclasses.dataclass(kw_only=True)
class SettledMechanism:
    """The minimum the mechanism settled into."""

    # Joint positions (rad, Shadow order; not clamped to the limits).
    q: np.ndarray
    # Terminal positions (n, 3) in P.
    p_T: np.ndarray
    # Potential energy (J) at the start and at the end.
    energy_start: float
    energy: float
    # Newton steps taken, and whether the stopping criterion was met.
    iterations: int
    converged: bool


def _newton_model(hand, vo, vi, q, kin, p_T, K_T, h: float, supports=()):
    """(u, g, H, metric) at q: the generalized force, −∇V (with the limit
    springs' force: their stiffness enters each solve for the joints it
    ends beyond a limit), the Gauss-Newton Hessian and the damping metric
    of the settling integrator's step ``h``."""
    idx = vi.point_idx
    nq = len(q)
    fo = vo.CalcForce(kin)
    for s in supports:
        fs = s.CalcForce(kin)
        fo = GeneralizedForce(fo.f + fs.f, fo.D + fs.D, fo.K + fs.K)
    c, F_Q = vi.CalcSpringTerms(kin, p_T, np.zeros((vi.num_terminals, 3)))
    fi = vi.CalcHandForce(kin, c, F_Q)
    f_joint, k_joint = hand.CalcJointSpringForce(q)
    u = fo.f + fi.f + f_joint
    lo, hi, k_lim = hand.q_lower, hand.q_upper, hand.joint_limit_stiffness
    g = u - k_lim * (q - np.clip(q, lo, hi))
    J = kin.J[idx].reshape(-1, nq)
    KJ = np.einsum("tab,tbj->taj", K_T, kin.J[idx]).reshape(-1, nq)
    H = fo.K + J.T @ KJ
    H += k_joint
    metric = (fo.D + fi.D) / h + hand.CalcMassMatrix(q) / (h * h)
    metric.flat[:: nq + 1] += hand.joint_damping / h
    return u, g, H, metric


def settle_to_equilibrium(
    hand: HandDynamics,
    virtual_object: VirtualObject,
    virtual_interface: VirtualInterface,
    q0: np.ndarray,
    *,
    h: float,
    max_joint_step: float,
    max_terminal_step: float,
    max_iterations: int = 200,
    supports: tuple = (),
) -> SettledMechanism:
    """The mechanism's potential-energy minimum nearest (downhill of) q0.

    ``h`` (s) is the settling integrator's step that the first trial step
    reproduces; the solve stops when a step moves every joint less than
    ``max_joint_step`` (rad) and every terminal less than
    ``max_terminal_step`` (m), or after ``max_iterations`` steps
    (``converged`` False). ``supports`` are the mechanism's support planes
    (``VirtualPlane``), whose springs join the virtual object's.
    """
    vo, vi = virtual_object, virtual_interface
    idx = vi.point_idx

    def evaluate(q):
        kin = hand.CalcPointKinematics(q)
        p_Q = kin.p[idx]
        p_T, K_T = vi.RestingTerminals(p_Q)
        V = (
            vo.PotentialEnergyAt(kin.p)
            + sum(s.PotentialEnergyAt(kin.p) for s in supports)
            + vi.PotentialEnergyAt(p_Q, p_T)
            + hand.PotentialEnergyAt(q)
        )
        return V, kin, p_T, K_T

    lo, hi, k_lim = hand.q_lower, hand.q_upper, hand.joint_limit_stiffness
    q = np.array(q0, dtype=float)
    V, kin, p_T, K_T = evaluate(q)
    V_start = V
    mu = 1.0
    converged = False
    it = 0
    while it < max_iterations and not converged:
        it += 1
        u, g, H, metric = _newton_model(hand, vo, vi, q, kin, p_T, K_T, h, supports)
        while True:
            dq = solve_with_limit_springs(
                H + mu * metric, u, q, 1.0, k_lim, lo, hi, max_iterations=6
            )
            big = np.abs(dq).max()
            if big > MAX_STEP:
                dq *= MAX_STEP / big
            V1, kin1, p_T1, K_T1 = evaluate(q + dq)
            fall = float(g @ dq)  # first-order fall of V
            # The minimum along dq of the parabola through V, its slope
            # and V1: where the ReLU springs switch within the step (a
            # kink in the Hessian), Newton's full step overshoots and
            # zig-zags about the minimum; the parabola's minimum does not.
            # Where the Gauss-Newton Hessian overestimates the curvature
            # (the compressed springs' tangential softening is left out of
            # it, to keep it positive definite), the parabola's minimum
            # lies beyond the step, and the step is lengthened to it.
            curv = V1 - V + fall
            a = fall / (2 * curv) if curv > 0 else 0.0
            big = np.abs(dq).max()
            if 0.05 < a < 0.7 or (a > 1.5 and big < MAX_STEP):
                a = min(a, 8.0, MAX_STEP / big)
                trial = evaluate(q + a * dq)
                if trial[0] < V1:
                    dq, fall = a * dq, a * fall
                    V1, kin1, p_T1, K_T1 = trial
            # Armijo on the reduced energy.
            if V1 <= V - 1e-4 * fall:
                break
            mu *= 4.0
            if mu > 1e12:
                break
        if mu > 1e12:
            # No damped direction descends: a minimum to round-off.
            converged = True
            break
        # A short step counts only when it is (nearly) Newton's, not one
        # that a large μ shortened.
        converged = (
            mu <= NEWTON_MU
            and np.abs(dq).max() < max_joint_step
            and np.sqrt(((p_T1 - p_T) ** 2).sum(axis=1)).max() < max_terminal_step
        )
        mu = max(mu / 4.0, 1e-9)
        q, V, kin, p_T, K_T = q + dq, V1, kin1, p_T1, K_T1
    return SettledMechanism(
        q=q,
        p_T=p_T,
        energy_start=V_start,
        energy=V,
        iterations=it,
        converged=converged,
    )
