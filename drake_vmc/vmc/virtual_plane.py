"""The support in the virtual mechanism: a repulsive virtual plane.

An object found on a table leaves the hand no room under it: the fingers
that close round it stop on the table and slide along it, as a person's do
when picking a ball or a coin off a table. The published mechanism has no
table (its objects stood on stands); here the table joins the virtual
object as one more of its elements: the ReLU spring and damper of Eqs.
(2)-(3) on every hand point, acting along the plane's normal, so that the
virtual fingers stop ``clearance`` above it whatever the interface's
springs pull them to. With no plane the mechanism is the published one.

All quantities are in the primitive frame P (the world of the virtual
mechanism).
"""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import Context, LeafSystem

from drake_vmc.common.grasps import GraspParams
from drake_vmc.common.support_plane import SupportPlane
from drake_vmc.vmc.forces import GeneralizedForce
from drake_vmc.vmc.hand_points import HAND_POINTS, PointKinematics
from drake_vmc.vmc.virtual_object import relu_damping

# m; the pads stop this far above the plane (their surfaces, not their
# centres): the real fingertips then slide over the table instead of
# pressing into it, and the test of the plan (fingers >= 1 mm above) has a
# margin for the spring's give under the interface's pull.
PLANE_CLEARANCE = 0.003


class VirtualPlane(LeafSystem):
    r"""Repels the virtual hand's points from a support plane.

    .. pydrake_system::

        name: VirtualPlane
        input_ports:
        - point_kinematics
        output_ports:
        - generalized_force

    For each hand point Q (pad radius rho) at height d = n·p_PQ − offset
    above the plane (``SupportPlane``), rest length ``z_rest = rho +
    clearance``:

    - Eq. (2) spring ``F_s = k_s·max(z_rest − d, 0)·n`` (up, off the plane);
    - Eq. (3) damper ``F_d = −c(d)·(n·v)·n``, ``c = c_max/(γ z_rest)·max(γ
      z_rest − d, 0)``, along the normal only: a finger slides freely on
      the table;

    with the grasp's k_s, c_max and γ (those of the virtual object: the
    table is as hard to the virtual hand as the primitive is), mapped to
    the hand by Eq. (1), ``u = Σ J_Qᵀ (F_s + F_d)``. Like the virtual
    object's, the element is passive: its spring is conservative
    (``PotentialEnergyAt``) and its damper dissipates, ``−c (n·v)² ≤ 0``.
    ``point_kinematics`` is a ``PointKinematics`` of ``HAND_POINTS`` in P.
    """

    def __init__(
        self,
        plane: SupportPlane,
        params: GraspParams,
        nv: int = 24,
        *,
        clearance: float = PLANE_CLEARANCE,
    ):
        super().__init__()
        if not isinstance(plane, SupportPlane):
            raise ValueError(
                f"plane must be a SupportPlane, got {type(plane).__name__}"
            )
        if not (np.isfinite(clearance) and clearance >= 0):
            raise ValueError(f"clearance must be >= 0 m, got {clearance!r}")
        self._plane = plane
        self._n = np.asarray(plane.normal_P, dtype=float)
        self._params = params
        self._nv = nv
        self.z_rest = np.array([p.rho for p in HAND_POINTS]) + clearance
        self._reach = params.gamma * self.z_rest
        self._kin_port = self.DeclareAbstractInputPort(
            "point_kinematics", AbstractValue.Make(PointKinematics.Empty(nv))
        )
        self._force_port = self.DeclareAbstractOutputPort(
            "generalized_force",
            lambda: AbstractValue.Make(GeneralizedForce.Zero(nv)),
            self._calc_force,
        )

    @property
    def plane(self) -> SupportPlane:
        return self._plane

    def get_point_kinematics_input_port(self):
        return self._kin_port

    def get_generalized_force_output_port(self):
        return self._force_port

    def _calc_force(self, context: Context, output):
        output.set_value(self.CalcForce(self._kin_port.Eval(context)))

    def CalcForce(self, kin: PointKinematics) -> GeneralizedForce:
        """The generalized force of the plane's springs and dampers at the
        point kinematics ``kin`` (what ``generalized_force`` carries)."""
        prm, nv, n = self._params, self._nv, self._n
        d = kin.p @ n - self._plane.offset
        act = np.flatnonzero(d < self._reach)
        if act.size == 0:
            return GeneralizedForce.Zero(nv)
        d, z_rest = d[act], self.z_rest[act]
        f_s = prm.k_s * np.maximum(z_rest - d, 0.0)
        c = relu_damping(d, z_rest, prm.c_max, prm.gamma)
        v_n = kin.v[act] @ n
        F = (f_s - c * v_n)[:, None] * n
        J = kin.J[act]
        Jn = np.einsum("j,pjk->pk", n, J)  # n·J_Q per point
        f = np.einsum("pj,pjk->k", F, J)
        D = Jn.T @ (c[:, None] * Jn)
        k = np.where(d < z_rest, prm.k_s, 0.0)
        K = Jn.T @ (k[:, None] * Jn)
        return GeneralizedForce(f, D, K)

    def CalcPotentialEnergy(self, context: Context) -> float:
        """Σ ½ k_s max(z_rest − d, 0)² (J)."""
        return self.PotentialEnergyAt(self._kin_port.Eval(context).p)

    def PotentialEnergyAt(self, p_PQ: np.ndarray) -> float:
        """``CalcPotentialEnergy`` at the hand point positions ``p_PQ`` (N, 3)."""
        d = self._plane.heights(p_PQ)
        return (
            0.5
            * self._params.k_s
            * float(np.sum(np.maximum(self.z_rest - d, 0.0) ** 2))
        )
