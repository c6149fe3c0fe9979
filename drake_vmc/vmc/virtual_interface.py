"""The virtual interface: contractive springs from hand points to terminals
that slide on the primitive surface, Eqs. (4) and (5).

Terminals as state of this system (a choice): each terminal is a point mass
constrained to its sliding surface — the cylinder of radius R (prismatic
along + revolute about the axis), the sphere of radius R (two revolutes) or
the plane of one box face (two prismatics). We integrate it in Cartesian
coordinates with its velocity projected onto the surface's tangent plane and
its position projected back onto the surface after every step: for these
surfaces that *is* the two-joint mechanism, without the coordinate
singularities of two revolutes at the sphere's poles and without adding 28
bodies (and their Jacobian calls) to the hand plant. Its mass, springs and
dampers enter the energy balance exactly like those of the virtual joints.
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, Context, LeafSystem, ValueProducer

from drake_vmc.common.grasps import GraspParams, GraspType
from drake_vmc.common.primitives import Cylinder, FlatBox, Primitive, Sphere
from drake_vmc.vmc.forces import GeneralizedForce, row_norms
from drake_vmc.vmc.hand_points import (
    ATTRACTORS,
    HAND_POINTS,
    POINT_INDEX,
    PointKinematics,
)
from drake_vmc.vmc.terminal_surfaces import TerminalSurfaces

NF, NP = 5, 3


def interface_stiffness(k0: float, alpha: float, beta: float, i: int, j: int) -> float:
    """Eq. (4) ``k_ij = k0·α^((i−1)/(Nf−1))·β^((j−1)/(Np−1))``.

    i = 1 little finger … 5 thumb; j = 1 distal … 3 proximal.
    """
    if not (1 <= i <= NF and 1 <= j <= NP):
        raise ValueError(f"finger index i={i} must be in 1..5, phalanx j={j} in 1..3")
    return k0 * alpha ** ((i - 1) / (NF - 1)) * beta ** ((j - 1) / (NP - 1))


def interface_damping(r, c0: float, c1: float, d: float):
    """Eq. (5) ``c(|z|) = c0 + c1·exp(−|z|/τ)``, ``τ = −d/ln 0.2``."""
    tau = -d / math.log(0.2)
    return c0 + c1 * np.exp(-np.asarray(r) / tau)


def active_attractors(grasp_type: GraspType) -> tuple[int, ...]:
    """Indices into HAND_POINTS of the attractors a grasp uses."""
    if grasp_type is GraspType.LATERAL_PINCH:
        names = ("ff_distal", "ff_middle", "ff_proximal", "th_distal", "th_middle")
        return tuple(POINT_INDEX[n] for n in names)
    if grasp_type is GraspType.TIP_PINCH:
        # Only the pads that pinch: a tip pinch touches nothing else.
        return tuple(POINT_INDEX[n] for n in ("ff_distal", "mf_distal", "th_distal"))
    return ATTRACTORS


# The tip pinch's box is presented with its pinched width along P's y (up
# along P's x, its length along P's z: ``placement.default_X_PH``).
TIP_PINCH_AXIS = 1


def pinch_axis(primitive: FlatBox, grasp_type: GraspType) -> int:
    """The axis of P across which a box is pinched: its thickness for the
    lateral pinch, P's y (``TIP_PINCH_AXIS``) for the tip pinch."""
    if grasp_type is GraspType.TIP_PINCH:
        return TIP_PINCH_AXIS
    return primitive.thin_axis


class VirtualInterface(LeafSystem):
    r"""Contractive springs and dampers between hand points and terminals.

    .. pydrake_system::

        name: VirtualInterface
        input_ports:
        - point_kinematics
        output_ports:
        - generalized_force
        - terminal_positions
        - terminal_state

    For attractor Q (finger i, phalanx j) and its terminal T, with
    z = p_T − p_Q:

    - Eq. (4) spring ``F_Q = k_ij·z``;
    - Eq. (5) damper ``F_Q = c(|z|)·(v_T − v_Q)``, ``c = c0 + c1·exp(−|z|/τ)``;

    and the opposite force on T. Grasp-specific elements: an extra damper on
    the thumb middle phalanx (``thumb_middle_damping``, to the primitive);
    cylinder terminals slide along the axis against a damper and a weak spring
    back to their start; box terminals slide on their face against a damper,
    kept ``edge_margin`` inside the edges by dead-zone springs; in the lateral
    pinch the index proximal and tip terminals are tied to opposite corners
    of the index face (``corner_stiffness``, ``corner_damping``) to maximise
    the span; in the tip pinch (index, middle and thumb pads on the faces
    across P's y) the thumb's terminal is tied, with the same stiffness,
    opposite where the fingers' pads touched their face
    (``_setup_opposition``; ``opposition_target`` fixes that point, as the
    settling does). Terminal state: positions then velocities (3 each, in
    P), updated every ``time_step`` by a linearly implicit Euler step; the
    tip pinch's second state group records the fingers' touches.
    """

    def __init__(
        self,
        primitive: Primitive,
        grasp_type: GraspType,
        params: GraspParams,
        p0_attractors: np.ndarray,
        *,
        time_step: float,
        nv: int = 24,
        start_time: float = 0.0,
        hold_positions: np.ndarray | None = None,
        opposition_target: np.ndarray | None = None,
    ):
        super().__init__()
        self._prim = primitive
        self._prm = params
        self._h = time_step
        self._nv = nv
        self.point_idx = np.array(active_attractors(grasp_type))
        pts = [HAND_POINTS[k] for k in self.point_idx]
        self.k = np.array(
            [
                interface_stiffness(
                    params.k0, params.alpha, params.beta, p.finger, p.phalanx
                )
                for p in pts
            ]
        )
        self.surfaces = TerminalSurfaces(
            primitive,
            self.point_idx,
            params,
            p0_attractors,
            pinch_axis(primitive, grasp_type)
            if isinstance(primitive, FlatBox)
            else None,
        )
        self.p_T0 = self.surfaces.project(np.asarray(p0_attractors, dtype=float))
        n = len(self.point_idx)
        self.num_terminals = n
        self._k3 = np.repeat(self.k, 3)
        # Extra damper on the thumb middle phalanx (point index in HAND_POINTS).
        self._thumb_middle = POINT_INDEX["th_middle"]
        # Corner ties of the lateral pinch.
        self._corner_targets = np.zeros((n, 3))
        self._corner_k = np.zeros(n)
        self._corner_c = np.zeros(n)
        # The tip pinch's thumb row and finger rows while the thumb's tie
        # follows the fingers (``_setup_opposition``); None otherwise.
        self._opposed = None
        if isinstance(primitive, FlatBox) and params.corner_stiffness > 0:
            if grasp_type is GraspType.TIP_PINCH:
                self._setup_opposition(pts, opposition_target)
            else:
                self._setup_corners(pts)
        # Settling holds (GraspParams.settle_hold_spring) to where the
        # closure left the terminals.
        self._hold_k = np.zeros(n)
        self._hold_p = np.zeros((n, 3))
        if hold_positions is not None:
            self._hold_p = self.surfaces.project(np.asarray(hold_positions, float))
            self._hold_k[:] = params.settle_hold_spring
        x0 = np.concatenate([self.p_T0.ravel(), np.zeros(3 * n)])
        self._state = self.DeclareDiscreteState(BasicVector(x0))
        if self._opposed is not None:
            # Where each finger's pad first touched its face (its point
            # projected on it, 3 per finger row, in P), and whether it has
            # (1).
            nf = len(self._opposed[1])
            self._touch = self.DeclareDiscreteState(np.zeros(4 * nf))
        # The first step at start_time: until then the terminals rest.
        self.DeclarePeriodicDiscreteUpdateEvent(time_step, start_time, self._update)
        self._kin_port = self.DeclareAbstractInputPort(
            "point_kinematics",
            AbstractValue.Make(PointKinematics.Empty(nv)),
        )
        self._force_port = self.DeclareAbstractOutputPort(
            "generalized_force",
            lambda: AbstractValue.Make(GeneralizedForce.Zero(nv)),
            self._calc_force,
        )
        self._pos_port = self.DeclareVectorOutputPort(
            "terminal_positions",
            3 * n,
            self._calc_positions,
            prerequisites_of_calc={self.xd_ticket()},
        )
        self._state_port = self.DeclareStateOutputPort("terminal_state", self._state)
        # The spring and damper terms are needed by both the force output and
        # the terminal update at the same state: compute them once.
        self._terms = self.DeclareCacheEntry(
            description="interface spring and damper terms",
            value_producer=ValueProducer(
                allocate=AbstractValue.Make(()).Clone, calc=self._calc_terms
            ),
            prerequisites_of_calc={
                self.xd_ticket(),
                self.input_port_ticket(self._kin_port.get_index()),
            },
        )

    def get_point_kinematics_input_port(self):
        return self._kin_port

    def get_generalized_force_output_port(self):
        return self._force_port

    def get_terminal_positions_output_port(self):
        return self._pos_port

    def get_terminal_state_output_port(self):
        return self._state_port

    def _setup_opposition(self, pts, fixed_target):
        """Tip pinch: the thumb's terminal tied (``corner_stiffness``) to
        the point of its face opposite where the fingers' pads touched
        theirs, so that the pads press along one line through the object;
        offset along the face, the grip would be a couple that turns the
        object in the hand.

        Where they touched, not where their terminals end: the hand is
        turned so that its thumb closes across the box
        (``placement._tip_pinch_X_PH``), and the fingers' pads, which close
        along the fingers, meet their face at an angle; the replica's pads
        go on into the primitive by the squeeze depth and slide a
        centimetre along the face as they do, where the real pads, held by
        friction, stop where they touched and press. So the target follows
        each finger's terminal until its pad touches the face
        (``_touch_update``) and stays opposite that point after; it is
        fixed at ``fixed_target`` (in P) where given (the settling's)."""
        s = self.surfaces
        names = [p.name for p in pts]
        i_th = names.index("th_distal")
        fingers = [i for i, n in enumerate(names) if not n.startswith("th")]
        if fixed_target is None:
            target = self.p_T0[fingers].mean(axis=0)
            self._opposed = (i_th, fingers)
        else:
            target = np.array(fixed_target, dtype=float)
        target[s.axis] = s.side[i_th] * s.R[i_th]
        self._corner_targets[i_th] = target
        self._corner_k[i_th] = self._prm.corner_stiffness
        self._corner_c[i_th] = self._prm.corner_damping

    def _tie_targets(self, touch: np.ndarray, p_T: np.ndarray) -> np.ndarray:
        """The corner ties' targets (n, 3) with the terminals at ``p_T`` and
        the touch state ``touch`` (``_setup_opposition``)."""
        if self._opposed is None:
            return self._corner_targets
        i_th, fingers = self._opposed
        nf = len(fingers)
        touched = touch[3 * nf :] > 0.5
        at = np.where(touched[:, None], touch[: 3 * nf].reshape(nf, 3), p_T[fingers])
        targets = self._corner_targets.copy()
        ax = self.surfaces.in_plane
        targets[i_th, ax] = at[:, ax].mean(axis=0)
        return targets

    def _touch_update(self, touch, p_Q):
        """The touch state after a step: a finger whose pad centre is now
        within its radius of its face (the point ``squeeze_depth`` short of
        its terminal's depth) records where it touches: its point projected
        on the face (its terminal, which lags it, would be short of it)."""
        i_th, fingers = self._opposed
        nf = len(fingers)
        if (touch[3 * nf :] > 0.5).all():
            return touch
        s = self.surfaces
        out = touch.copy()
        at = s.project(p_Q)
        depth = s.side[fingers] * p_Q[fingers, s.axis]
        new = (touch[3 * nf :] < 0.5) & (
            depth <= s.R[fingers] + self._prm.squeeze_depth
        )
        for j in np.flatnonzero(new):
            out[3 * j : 3 * j + 3] = at[fingers[j]]
            out[3 * nf + j] = 1.0
        return out

    def OppositionTarget(self, context: Context) -> np.ndarray | None:
        """The tip pinch's thumb tie target (3, in P) in ``context`` (for
        a settling interface's ``opposition_target``); None for the other
        grasps."""
        if self._opposed is None:
            return None
        p_T, _ = self._split(context.get_discrete_state(0).get_value())
        touch = context.get_discrete_state(self._touch).get_value()
        return self._tie_targets(touch, p_T)[self._opposed[0]].copy()

    def _setup_corners(self, pts):
        s = self.surfaces
        names = [p.name for p in pts]
        i_prox, i_tip = names.index("ff_proximal"), names.index("ff_distal")
        corners = []
        for a in (-1, 1):
            for b in (-1, 1):
                c = np.zeros(3)
                c[s.axis] = s.side[i_prox] * s.R[i_prox]
                c[s.in_plane[0]] = a * s.edge[0]
                c[s.in_plane[1]] = b * s.edge[1]
                corners.append(c)
        corners = np.array(corners)
        # Proximal tie: the face corner nearest the index proximal phalanx;
        # tip tie: the diagonally opposite corner (the largest span).
        near = int(np.argmin(np.linalg.norm(corners - self.p_T0[i_prox], axis=1)))
        far = 3 - near
        self._corner_targets[i_prox] = corners[near]
        self._corner_targets[i_tip] = corners[far]
        self._corner_targets[i_tip, s.axis] = s.side[i_tip] * s.R[i_tip]
        for i in (i_prox, i_tip):
            self._corner_k[i] = self._prm.corner_stiffness
            self._corner_c[i] = self._prm.corner_damping

    def _split(self, x):
        n = self.num_terminals
        return x[: 3 * n].reshape(n, 3), x[3 * n :].reshape(n, 3)

    def _calc_terms(self, context: Context, value) -> None:
        kin = self._kin_port.Eval(context)
        p_T, v_T = self._split(context.get_discrete_state(0).get_value())
        c, F_Q = self.CalcSpringTerms(kin, p_T, v_T)
        value.set_value((kin, p_T, v_T, c, F_Q))

    def CalcSpringTerms(
        self, kin: PointKinematics, p_T: np.ndarray, v_T: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Eq. (5) damping c of each spring and the Eq. (4)-(5) force F_Q on
        each attractor (n, 3), at terminal positions and velocities (n, 3)."""
        idx = self.point_idx
        z = p_T - kin.p[idx]
        c = interface_damping(row_norms(z), self._prm.c0, self._prm.c1, self._prm.d)
        # Eq. (4) spring and Eq. (5) damper: the force on each hand point.
        F_Q = self.k[:, None] * z + c[:, None] * (v_T - kin.v[idx])
        return c, F_Q

    def _terminal_forces(self, p_T, v_T, c, F_Q, targets):
        """Forces on the terminals and their scalar (c, k) for the implicit
        step, the corner ties aiming at ``targets`` (n, 3)."""
        prm, prim = self._prm, self._prim
        F_T = -F_Q
        c_tot = c + self._corner_c
        k_tot = self.k + self._corner_k
        if self._corner_k.any():
            F_T -= self._corner_k[:, None] * (p_T - targets)
            F_T -= self._corner_c[:, None] * v_T
        if self._hold_k.any():
            F_T -= self._hold_k[:, None] * (p_T - self._hold_p)
            k_tot = k_tot + self._hold_k
        if isinstance(prim, Cylinder):
            F_T[:, 2] -= prm.axial_spring * (p_T[:, 2] - self.p_T0[:, 2])
            F_T[:, 2] -= prm.terminal_damping * v_T[:, 2]
            return F_T, c_tot + prm.terminal_damping, k_tot + prm.axial_spring
        F_T -= prm.anchor_spring * (p_T - self.p_T0) + prm.terminal_damping * v_T
        c_tot = c_tot + prm.terminal_damping
        k_tot = k_tot + prm.anchor_spring
        if isinstance(prim, FlatBox):
            s = self.surfaces
            u = p_T[:, s.in_plane]
            excess = np.abs(u) - s.edge
            active = excess > 0
            F_T[:, s.in_plane] -= (
                prm.edge_spring * np.where(active, excess, 0.0) * (np.sign(u))
            )
            k_tot = k_tot + prm.edge_spring * active.any(axis=1)
        return F_T, c_tot, k_tot

    def _update(self, context: Context, state):
        kin, p_T, v_T, c, F_Q = self._terms.Eval(context)
        targets = self._corner_targets
        if self._opposed is not None:
            touch = context.get_discrete_state(self._touch).get_value()
            targets = self._tie_targets(touch, p_T)
        F_T, c_tot, k_tot = self._terminal_forces(p_T, v_T, c, F_Q, targets)
        h, m = self._h, self._prm.terminal_mass
        # Linearly implicit Euler: (m + h c + h² k) Δv = h (F − h k v).
        m_eff = m + h * c_tot + h * h * k_tot
        dv = h * (F_T - h * k_tot[:, None] * v_T) / m_eff[:, None]
        s = self.surfaces
        v_new = s.tangent(p_T, v_T + dv)
        p_new, n = s.project_with_normals(p_T + h * v_new)
        v_new -= np.einsum("ij,ij->i", v_new, n)[:, None] * n
        state.get_mutable_vector(0).SetFromVector(
            np.concatenate([p_new.ravel(), v_new.ravel()])
        )
        if self._opposed is not None:
            state.get_mutable_vector(self._touch).SetFromVector(
                self._touch_update(touch, kin.p[self.point_idx])
            )

    def _calc_force(self, context: Context, output):
        kin, _, _, c, F = self._terms.Eval(context)
        output.set_value(self.CalcHandForce(kin, c, F))

    def CalcHandForce(
        self, kin: PointKinematics, c: np.ndarray, F_Q: np.ndarray
    ) -> GeneralizedForce:
        """Eq. (1) ``u = Σ Jᵀ F_Q`` with its damping and stiffness matrices
        (what ``generalized_force`` carries), from ``CalcSpringTerms``."""
        Jf = kin.J[self.point_idx].reshape(-1, self._nv)
        f = Jf.T @ F_Q.ravel()
        D = (Jf.T * np.repeat(c, 3)) @ Jf
        K = (Jf.T * self._k3) @ Jf
        c_th = self._prm.thumb_middle_damping
        if c_th > 0:
            Jt = kin.J[self._thumb_middle]
            f -= c_th * Jt.T @ kin.v[self._thumb_middle]
            D += c_th * Jt.T @ Jt
        return GeneralizedForce(f, D, K)

    def _calc_positions(self, context: Context, output):
        n = self.num_terminals
        output.SetFromVector(context.get_discrete_state(0).get_value()[: 3 * n])

    def CalcPotentialEnergy(self, context: Context) -> float:
        """Springs of the interface, axial, edge and corner springs (J)."""
        kin = self._kin_port.Eval(context)
        p_T, _ = self._split(context.get_discrete_state(0).get_value())
        targets = None
        if self._opposed is not None:
            touch = context.get_discrete_state(self._touch).get_value()
            targets = self._tie_targets(touch, p_T)
        return self.PotentialEnergyAt(kin.p[self.point_idx], p_T, targets)

    def PotentialEnergyAt(
        self, p_Q: np.ndarray, p_T: np.ndarray, targets: np.ndarray | None = None
    ) -> float:
        """``CalcPotentialEnergy`` with the attractors at ``p_Q`` and the
        terminals at ``p_T`` (n, 3 each, in P), the corner ties aiming at
        ``targets`` (n, 3; None: where they start)."""
        prm = self._prm
        if targets is None:
            targets = self._corner_targets
        z = p_T - p_Q
        V = 0.5 * float(np.sum(self.k * np.sum(z * z, axis=1)))
        V += 0.5 * float(np.sum(self._corner_k * np.sum((p_T - targets) ** 2, axis=1)))
        V += 0.5 * float(
            np.sum(self._hold_k * np.sum((p_T - self._hold_p) ** 2, axis=1))
        )
        if isinstance(self._prim, Cylinder):
            V += (
                0.5
                * prm.axial_spring
                * float(np.sum((p_T[:, 2] - self.p_T0[:, 2]) ** 2))
            )
        else:
            V += 0.5 * prm.anchor_spring * float(np.sum((p_T - self.p_T0) ** 2))
        if isinstance(self._prim, FlatBox):
            s = self.surfaces
            excess = np.maximum(np.abs(p_T[:, s.in_plane]) - s.edge, 0.0)
            V += 0.5 * prm.edge_spring * float(np.sum(excess**2))
        return V

    def RestingTerminals(self, p_Q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Where the terminals come to rest with the attractors held at
        ``p_Q`` (n, 3), and the stiffness the attractors then feel.

        The terminal positions minimise ``PotentialEnergyAt(p_Q, ·)`` on
        their surfaces, in closed form: on the sphere the direction of
        k·p_Q + k_a·p_T0 (k_a the anchor spring); on the cylinder the
        attractor's azimuth, and along the axis the balance of the spring
        and the axial spring; on a box face, per in-plane axis, the balance
        of the spring, the anchor and the corner tie (at its fixed target:
        a settling interface is built with the tip pinch's fixed,
        ``opposition_target``), and past the edge margin of the edge
        spring too; the settling holds (if any) pull
        like the anchors, to where the closure left the terminals. The
        stiffness (n, 3, 3) is the
        Hessian of that minimum in p_Q, ``k·(I − ∂p_T/∂p_Q)`` (envelope
        theorem): a terminal that slides with its attractor resists only
        through its anchor. Negative curvatures (an attractor inside the
        cylinder or sphere, where the nearest surface point is a maximum in
        the tangential directions) are clipped to 0.
        """
        prm, prim, s = self._prm, self._prim, self.surfaces
        k, kh, ph = self.k, self._hold_k, self._hold_p
        n = self.num_terminals
        eye = np.eye(3)
        if isinstance(prim, Cylinder):
            w = k[:, None] * p_Q[:, :2] + kh[:, None] * ph[:, :2]
            wn = np.maximum(row_norms(w), 1e-12)
            u = np.zeros((n, 3))
            u[:, :2] = w / wn[:, None]
            t = np.stack([-u[:, 1], u[:, 0], np.zeros(n)], axis=1)
            kz = k + prm.axial_spring + kh
            p_T = s.R[:, None] * u
            p_T[:, 2] = (
                k * p_Q[:, 2] + prm.axial_spring * self.p_T0[:, 2] + kh * ph[:, 2]
            ) / kz
            f_t = np.maximum(1.0 - s.R * k / wn, 0.0)
            f_z = 1.0 - k / kz
            K = (
                np.einsum("ni,nj->nij", u, u)
                + f_t[:, None, None] * np.einsum("ni,nj->nij", t, t)
                + f_z[:, None, None] * eye[2][None, :, None] * eye[2][None, None, :]
            )
            return p_T, k[:, None, None] * K
        if isinstance(prim, Sphere):
            w = k[:, None] * p_Q + prm.anchor_spring * self.p_T0 + kh[:, None] * ph
            wn = np.maximum(row_norms(w), 1e-12)
            u = w / wn[:, None]
            p_T = s.R[:, None] * u
            uu = np.einsum("ni,nj->nij", u, u)
            f_t = np.maximum(1.0 - s.R * k / wn, 0.0)
            K = uu + f_t[:, None, None] * (eye - uu)
            return p_T, k[:, None, None] * K
        # Flat box: the normal coordinate is the face's; in-plane axes apart.
        A = k + prm.anchor_spring + self._corner_k + kh
        p_T = np.zeros((n, 3))
        p_T[:, s.axis] = s.side * s.R
        K = np.zeros((n, 3, 3))
        K[:, s.axis, s.axis] = k
        for col, ax in enumerate(s.in_plane):
            m = (
                k * p_Q[:, ax]
                + prm.anchor_spring * self.p_T0[:, ax]
                + self._corner_k * self._corner_targets[:, ax]
                + kh * ph[:, ax]
            ) / A
            e = s.edge[col]
            out = np.abs(m) > e
            u = np.where(
                out,
                np.sign(m)
                * (A * np.abs(m) + prm.edge_spring * e)
                / (A + prm.edge_spring),
                m,
            )
            p_T[:, ax] = u
            K[:, ax, ax] = k * (1.0 - k / np.where(out, A + prm.edge_spring, A))
        return p_T, K

    def CalcKineticEnergy(self, context: Context) -> float:
        _, v_T = self._split(context.get_discrete_state(0).get_value())
        return 0.5 * self._prm.terminal_mass * float(np.sum(v_T * v_T))
