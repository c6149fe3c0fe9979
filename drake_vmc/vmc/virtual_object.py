"""The virtual object: ReLU repulsive springs and dampers, Eqs. (2) and (3).

All quantities are expressed in the primitive frame P, which is the world of
the virtual mechanism (the virtual hand is welded at ``X_PH``).
"""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import Context, LeafSystem

from drake_vmc.common.grasps import GraspParams
from drake_vmc.common.primitives import Cylinder, FlatBox, Primitive, Sphere
from drake_vmc.vmc.forces import GeneralizedForce, row_norms
from drake_vmc.vmc.hand_points import HAND_POINTS, HandPoint, PointKinematics

_EPS = 1e-12
_AXES = np.eye(3)


def relu_spring_force(z: np.ndarray, z_rest, k_s: float) -> np.ndarray:
    """Eq. (2) ``F = k_s·min(|z| − z_rest, 0)·z/|z|`` for rows of z.

    Returned as the force *on the hand point* (−F of Eq. (2), whose sign is
    the spring's tension): outward, along z, only when |z| < z_rest.
    """
    z = np.atleast_2d(z)
    r = row_norms(z)
    n = z / np.maximum(r, _EPS)[:, None]
    return (k_s * np.maximum(np.asarray(z_rest) - r, 0.0))[:, None] * n


def relu_damping(r, z_rest, c_max: float, gamma: float):
    """Eq. (3) ``c(|z|) = c_max/(γ z_rest)·max(γ z_rest − |z|, 0)``."""
    z_rest = np.asarray(z_rest, dtype=float)
    return c_max / (gamma * z_rest) * np.maximum(gamma * z_rest - np.asarray(r), 0.0)


def core_vector(primitive: Primitive, p_PQ: np.ndarray) -> np.ndarray:
    """The vector z from the primitive's core to each point Q (rows of p_PQ).

    Cylinder: radial vector from the (infinite) axis. Sphere: vector from the
    centre. Flat box: ``|z| = φ + t`` along ∇φ, φ the box's signed distance
    and t its half-thickness, so |z| = t on the surface, |z| is the per-axis
    distance from the mid-plane beside the large faces, and the rest length
    is ``t + rho − squeeze_depth`` everywhere on the box.
    """
    p = np.atleast_2d(p_PQ)
    if isinstance(primitive, Cylinder):
        z = p.copy()
        z[:, 2] = 0.0
        return z
    if isinstance(primitive, Sphere):
        return p.copy()
    if isinstance(primitive, FlatBox):
        # |z| = φ + t with φ the box's signed distance, along ∇φ: on a large
        # face |z| is the per-axis distance from the mid-plane, at an edge
        # or corner the Euclidean distance from it plus t; continuous.
        q = np.abs(p) - primitive.half_extents()
        q_out = np.maximum(q, 0.0)
        d_out = row_norms(q_out)
        # Outside: ∇φ = q_out/|q_out|; inside: the normal of the nearest face
        # (the axis of the largest q). Both with the point's octant signs.
        g = np.where(
            (d_out > 0)[:, None],
            q_out / np.maximum(d_out, _EPS)[:, None],
            _AXES[np.argmax(q, axis=1)],
        )
        g *= np.where(p >= 0, 1.0, -1.0)
        phi = d_out + np.minimum(q.max(axis=1), 0.0)
        return g * (phi + primitive.half_thickness)[:, None]
    raise TypeError(f"unsupported primitive {type(primitive).__name__}")


def surface_offset(primitive: Primitive) -> float:
    """Distance from the core to the primitive's surface (radius, half-thickness)."""
    if isinstance(primitive, FlatBox):
        return primitive.half_thickness
    return primitive.radius


# The rest length is kept at least this far out of the primitive's core
# (m), and at least half the point's pad radius: a squeeze deeper than a thin
# primitive (a 1 cm box, a 1.5 cm cylinder's palm points) would put the rest
# at or behind the core, where Eq. (2)-(3) no longer repel (z_rest <= 0).
MIN_REST_LENGTH = 0.002


def rest_lengths(
    primitive: Primitive, points: tuple[HandPoint, ...], squeeze_depth: float
) -> np.ndarray:
    """z_rest for each point: the pad surface ends ``squeeze_depth`` inside,
    but the pad's centre no closer to the core than max(rho/2,
    MIN_REST_LENGTH) (the squeeze is shallower on primitives thinner than
    it)."""
    rho = np.array([p.rho for p in points])
    floor = np.maximum(0.5 * rho, MIN_REST_LENGTH)
    return np.maximum(surface_offset(primitive) + rho - squeeze_depth, floor)


class VirtualObject(LeafSystem):
    r"""Repels the virtual hand's points from the primitive.

    .. pydrake_system::

        name: VirtualObject
        input_ports:
        - point_kinematics
        output_ports:
        - generalized_force

    For each repelled point Q with core vector z (see ``core_vector``), rest
    length ``z_rest = surface + rho − squeeze_depth``:

    - Eq. (2) spring ``F_s = k_s·max(z_rest − |z|, 0)·z/|z|`` (outward);
    - Eq. (3) damper ``F_d = −c(|z|)·ż``, ``c = c_max/(γ z_rest)·max(γ z_rest −
      |z|, 0)``, acting from |z| < γ z_rest, i.e. just before the spring;

    mapped to the hand by Eq. (1), ``u = Σ J_Qᵀ (F_s + F_d)``. The output is a
    ``GeneralizedForce`` carrying ``u`` and its damping/stiffness matrices.
    ``point_kinematics`` is a ``PointKinematics`` of ``HAND_POINTS`` in P.
    """

    def __init__(self, primitive: Primitive, params: GraspParams, nv: int = 24):
        super().__init__()
        self._primitive = primitive
        self._params = params
        self._nv = nv
        self.z_rest = rest_lengths(primitive, HAND_POINTS, params.squeeze_depth)
        self._reach = params.gamma * self.z_rest
        self._kin_port = self.DeclareAbstractInputPort(
            "point_kinematics",
            AbstractValue.Make(PointKinematics.Empty(nv)),
        )
        self._force_port = self.DeclareAbstractOutputPort(
            "generalized_force",
            lambda: AbstractValue.Make(GeneralizedForce.Zero(nv)),
            self._calc_force,
        )

    def get_point_kinematics_input_port(self):
        return self._kin_port

    @property
    def primitive(self) -> Primitive:
        return self._primitive

    @property
    def params(self) -> GraspParams:
        return self._params

    def get_generalized_force_output_port(self):
        return self._force_port

    def _box_lower_bound(self, p: np.ndarray) -> np.ndarray:
        """A lower bound of the box's |z| per point: its signed distance is at
        least the largest per-axis excess over the half extents."""
        prim = self._primitive
        return (np.abs(p) - prim.half_extents()).max(axis=1) + prim.half_thickness

    def _calc_force(self, context: Context, output):
        output.set_value(self.CalcForce(self._kin_port.Eval(context)))

    def CalcForce(self, kin: PointKinematics) -> GeneralizedForce:
        """The Eq. (1)-(3) generalized force of the springs and dampers at
        the point kinematics ``kin`` (what ``generalized_force`` carries)."""
        prm, nv = self._params, self._nv
        # Only points inside the inflated primitive (γ z_rest) carry force.
        # For the box, screen with a cheap lower bound of |z| first (its
        # exact z costs a dozen array operations).
        p = kin.p
        cand = None
        if isinstance(self._primitive, FlatBox):
            cand = np.flatnonzero(self._box_lower_bound(p) < self._reach)
            p = p[cand]
        z = core_vector(self._primitive, p)
        r = row_norms(z)
        inside = np.flatnonzero(
            r < (self._reach if cand is None else self._reach[cand])
        )
        act = inside if cand is None else cand[inside]
        if act.size == 0:
            return GeneralizedForce.Zero(nv)
        z, r, z_rest = z[inside], r[inside], self.z_rest[act]
        # Eq. (2) spring and Eq. (3) damper on the active points.
        F_s = relu_spring_force(z, z_rest, prm.k_s)
        c = relu_damping(r, z_rest, prm.c_max, prm.gamma)
        F = F_s - c[:, None] * kin.v[act]
        J = kin.J[act]
        Jf = J.reshape(-1, nv)
        f = F.reshape(-1) @ Jf
        cJ = Jf * np.repeat(c, 3)[:, None]
        # Stiffness along the spring's direction only (the ReLU is radial):
        # rows n·J of the compressed springs, scaled by sqrt(k_s) / |z|.
        w = np.where(r < z_rest, np.sqrt(prm.k_s) / np.maximum(r, _EPS), 0.0)
        Jn = np.einsum("pi,pij->pj", z * w[:, None], J)
        return GeneralizedForce(f, Jf.T @ cJ, Jn.T @ Jn)

    def CalcPotentialEnergy(self, context: Context) -> float:
        """Σ ½ k_s max(z_rest − |z|, 0)² (J)."""
        return self.PotentialEnergyAt(self._kin_port.Eval(context).p)

    def PotentialEnergyAt(self, p_PQ: np.ndarray) -> float:
        """``CalcPotentialEnergy`` at the hand point positions ``p_PQ`` (N, 3)."""
        r = row_norms(core_vector(self._primitive, p_PQ))
        return (
            0.5
            * self._params.k_s
            * float(np.sum(np.maximum(self.z_rest - r, 0.0) ** 2))
        )
