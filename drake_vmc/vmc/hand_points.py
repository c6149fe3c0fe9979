"""Interconnection points of the virtual hand and their batched kinematics.

A point P is fixed on a hand body B at ``p_BP``; its *pad offset* ``rho`` is
the distance from P to the collision surface of B on the side that meets the
object (a phalanx centre of mass lies one capsule radius inside the pad; a
fingertip or a palm-face point lies on it). The virtual elements place their
rest lengths at ``rho`` from the primitive, so the designed squeeze depth is
the depth of the *collision surface*, not of the point.

Index order of the attractor points follows the published Eq. (4): finger
i = 1 little … 4 index, 5 thumb; phalanx j = 1 distal … 3 proximal.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.systems.framework import Context

from drake_vmc.common.robots import HAND_JOINT_NAMES

FINGER_RADIUS = 0.009
THUMB_RADIUS = 0.010

# Finger index i of Eq. (4) by Shadow prefix.
FINGER_INDEX = {"lf": 1, "rf": 2, "mf": 3, "ff": 4, "th": 5}


@dataclasses.dataclass(frozen=True)
class HandPoint:
    """One interconnection point: name, body, position in the body, pad offset."""

    name: str
    body: str
    p_BP: tuple[float, float, float]
    rho: float
    # Eq. (4) finger index i (1..5) and phalanx index j (1..3); 0 when the
    # point is only repelled (not an attractor).
    finger: int = 0
    phalanx: int = 0

    @property
    def is_attractor(self) -> bool:
        return self.finger > 0


# Capsule (z0, z1, radius) of each phalanx on its link z axis, as in
# tools/generate_models.py (the caps included in z0..z1).
CAPSULES = {
    **{
        f"rh_{f}proximal": (0.0, 0.045, FINGER_RADIUS) for f in ("ff", "mf", "rf", "lf")
    },
    **{f"rh_{f}middle": (0.0, 0.025, FINGER_RADIUS) for f in ("ff", "mf", "rf", "lf")},
    **{f"rh_{f}distal": (0.0, 0.026, FINGER_RADIUS) for f in ("ff", "mf", "rf", "lf")},
    "rh_thproximal": (0.0, 0.038, 0.011),
    "rh_thmiddle": (0.0, 0.032, THUMB_RADIUS),
    "rh_thdistal": (0.0, 0.0275, THUMB_RADIUS),
}


def _make_points() -> tuple[HandPoint, ...]:
    pts = []
    # Attractors: the centres of mass of the distal, middle and proximal
    # phalanges of the four fingers, then the thumb's distal and middle.
    coms = {"distal": 0.012, "middle": 0.0125, "proximal": 0.0225}
    for prefix in ("lf", "rf", "mf", "ff"):
        for j, seg in enumerate(("distal", "middle", "proximal"), start=1):
            pts.append(
                HandPoint(
                    f"{prefix}_{seg}",
                    f"rh_{prefix}{seg}",
                    (0.0, 0.0, coms[seg]),
                    FINGER_RADIUS,
                    FINGER_INDEX[prefix],
                    j,
                )
            )
    pts.append(
        HandPoint("th_distal", "rh_thdistal", (0, 0, 0.01375), THUMB_RADIUS, 5, 1)
    )
    pts.append(HandPoint("th_middle", "rh_thmiddle", (0, 0, 0.016), THUMB_RADIUS, 5, 2))
    # Repelled only: the thumb proximal's and the little-finger metacarpal's
    # centres of mass, the palm centre and a palm point 7 cm out (both on the
    # palm face, rho = 0) ...
    pts.append(HandPoint("th_proximal", "rh_thproximal", (0, 0, 0.019), 0.011))
    pts.append(
        HandPoint("lf_metacarpal", "rh_lfmetacarpal", (0.0317, 0.0, 0.0224), 0.011)
    )
    pts.append(HandPoint("palm_centre", "rh_palm", (0.011, -0.012, 0.035), 0.0))
    pts.append(HandPoint("palm_out", "rh_palm", (0.011, -0.012, 0.070), 0.0))
    # ... and the two end-cap centres of every phalanx capsule (the far one
    # of a distal phalanx is its fingertip). A capsule is the union of the
    # spheres along its segment, so with its two cap centres and its centre
    # of mass repelled, no part of it enters the primitive deeper than the
    # squeeze depth (up to the springs' compression and, on a curved
    # primitive, the segment's sagitta). Repelling only the centres of mass,
    # as the reference did, lets a tilted distal capsule dip ~12 mm in.
    for body, (z0, z1, rad) in CAPSULES.items():
        short = body.removeprefix("rh_")
        digit, seg = short[:2], short[2:]
        ends = (("base", z0 + rad), ("tip" if seg == "distal" else "end", z1 - rad))
        for label, z in ends:
            name = f"{digit}_tip" if label == "tip" else f"{digit}_{seg}_{label}"
            pts.append(HandPoint(name, body, (0.0, 0.0, z), rad))
    return tuple(pts)


HAND_POINTS: tuple[HandPoint, ...] = _make_points()
ATTRACTORS: tuple[int, ...] = tuple(
    k for k, p in enumerate(HAND_POINTS) if p.is_attractor
)
POINT_INDEX = {p.name: k for k, p in enumerate(HAND_POINTS)}


@dataclasses.dataclass
class PointKinematics:
    """Positions, velocities and Jacobians of all HAND_POINTS in a frame.

    ``p`` (N, 3), ``v`` (N, 3) and ``J`` (N, 3, nv) with ``v = J q̇``.
    """

    p: np.ndarray
    v: np.ndarray
    J: np.ndarray

    @staticmethod
    def Empty(nv: int) -> PointKinematics:
        """The model value of a ``point_kinematics`` port."""
        return PointKinematics(np.zeros((0, 3)), np.zeros((0, 3)), np.zeros((0, 3, nv)))


class DrakePointKinematics:
    """Point kinematics through MultibodyPlant queries, one Jacobian call per
    body (measured: one call per point costs ~7 µs each). The reference
    that ``HandPointKinematics`` is tested against; ~170 µs for 23 points.
    """

    def __init__(self, plant: MultibodyPlant, points=HAND_POINTS, frame=None):
        self._plant = plant
        self._frame = frame if frame is not None else plant.world_frame()
        self.points = tuple(points)
        groups: dict[str, list[int]] = {}
        for k, p in enumerate(self.points):
            groups.setdefault(p.body, []).append(k)
        self._groups = []
        for body_name, idx in groups.items():
            body = plant.GetBodyByName(body_name)
            p_BP = np.array([self.points[k].p_BP for k in idx], dtype=float).T
            self._groups.append((body, np.array(idx), p_BP))
        self.num_points = len(self.points)
        self.nv = plant.num_velocities()

    def Calc(self, context: Context) -> PointKinematics:
        plant, frame = self._plant, self._frame
        N = self.num_points
        p = np.empty((N, 3))
        J = np.empty((N, 3, self.nv))
        for body, idx, p_BP in self._groups:
            X = plant.EvalBodyPoseInWorld(context, body)
            p[idx] = (X.rotation().matrix() @ p_BP + X.translation()[:, None]).T
            Jb = plant.CalcJacobianTranslationalVelocity(
                context, JacobianWrtVariable.kV, body.body_frame(), p_BP, frame, frame
            )
            J[idx] = Jb.reshape(len(idx), 3, self.nv)
        v = J @ plant.GetVelocities(context)
        return PointKinematics(p=p, v=v, J=J)


def _skew(a: np.ndarray) -> np.ndarray:
    return np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])


class HandPointKinematics:
    """Vectorised forward kinematics and point Jacobians of the hand's tree.

    The tree data (each revolute joint's parent, fixed pose ``X_PF`` in its
    parent body and axis) are read once from ``plant``. The hand is a trunk
    (forearm, wrist, palm) from which five serial chains hang (four fingers
    and the thumb); joint transforms are stored trunk first, then the chains
    depth by depth, longest chains first, so that each depth's bodies and
    their parents are contiguous slices and one batched 4x4 product composes
    a whole depth. Every point's Jacobian column is ``a_j × (p − o_j)`` for
    its ancestor joints j (axis a_j through o_j). About 40 µs for 48 points,
    against ~300 µs of per-body MultibodyPlant queries
    (``DrakePointKinematics``), with which the tests check it agrees to
    round-off.

    ``Calc(context)`` reads q and v from a plant context; ``CalcFromState(q,
    v)`` takes them directly (Shadow joint order = the plant's q order).
    """

    def __init__(self, plant: MultibodyPlant, points=HAND_POINTS):
        from pydrake.multibody.tree import RevoluteJoint

        self._plant = plant
        self.points = tuple(points)
        self.num_points = len(self.points)
        self.nv = plant.num_velocities()
        names = HAND_JOINT_NAMES
        joints = [plant.GetJointByName(n) for n in names]
        for j in joints:
            if not isinstance(j, RevoluteJoint):
                raise ValueError(f"{j.name()} is not revolute")
            if j.position_start() != names.index(j.name()):
                raise ValueError("plant q order differs from Shadow joint order")
            if not j.frame_on_child().GetFixedPoseInBodyFrame().IsExactlyIdentity():
                raise ValueError(f"{j.name()}: joint frame on child is not the body")
        n = len(joints)
        by_child = {j.child_body().name(): k for k, j in enumerate(joints)}
        children: dict[str, list[int]] = {}
        for k, j in enumerate(joints):
            children.setdefault(j.parent_body().name(), []).append(k)
        root = joints[0].parent_body().name()
        # Trunk: follow single children from the root to the first branching.
        trunk, body = [], root
        while len(children.get(body, [])) == 1:
            k = children[body][0]
            trunk.append(k)
            body = joints[k].child_body().name()
        chains = []
        for k in children.get(body, []):
            chain = [k]
            while children.get(joints[chain[-1]].child_body().name()):
                nxt = children[joints[chain[-1]].child_body().name()]
                if len(nxt) != 1:
                    raise ValueError("hand tree: a finger chain branches")
                chain.append(nxt[0])
            chains.append(chain)
        chains.sort(key=len, reverse=True)
        depth = max(len(c) for c in chains)
        # Slot order: trunk joints, then chains depth by depth.
        order = list(trunk)
        self._levels = []  # (start, count, parent_start or -1 for the trunk end)
        prev = None
        for d in range(depth):
            members = [c[d] for c in chains if len(c) > d]
            start = len(order)
            order += members
            self._levels.append((start, len(members), prev))
            prev = start
        if sorted(order) != list(range(n)):
            raise ValueError("hand tree: not a trunk with serial chains")
        self._perm = np.array(order)  # slot -> joint index
        self._inv = np.argsort(self._perm)  # joint index -> slot
        self._n_trunk = len(trunk)
        ctx = plant.CreateDefaultContext()
        X_WR = plant.EvalBodyPoseInWorld(ctx, joints[0].parent_body())
        X_PF = [joints[k].frame_on_parent().GetFixedPoseInBodyFrame() for k in order]
        self._R_PF = np.array([X.rotation().matrix() for X in X_PF])
        self._axis = np.array([joints[k].revolute_axis() for k in order])
        K = np.array([_skew(a) for a in self._axis])
        # Rodrigues: R_PF·Rot(a, q) = R_PF + sin q·R_PF K + (1 − cos q)·R_PF K².
        self._RK, self._RK2 = self._R_PF @ K, self._R_PF @ K @ K
        self._B = np.zeros((n, 4, 4))
        self._B[:, :3, 3] = [X.translation() for X in X_PF]
        self._B[:, 3, 3] = 1.0
        self._T = np.zeros((n + 1, 4, 4))  # slot s's body at T[s + 1]
        self._T[0] = X_WR.GetAsMatrix4()
        # Ancestor joints (in slot order) of each body.
        slot_of_body = {
            root: -1,
            **{joints[k].child_body().name(): s for s, k in enumerate(order)},
        }
        anc = np.zeros((n + 1, n))
        for s, k in enumerate(order):
            parent = slot_of_body[joints[k].parent_body().name()]
            anc[s + 1] = anc[parent + 1]
            anc[s + 1, s] = 1.0
        del by_child
        self._pt_body = np.array([slot_of_body[p.body] + 1 for p in self.points])
        self._p_BP = np.array([p.p_BP for p in self.points], dtype=float)
        # Homogeneous points (N, 4, 1) and joint axes in Shadow order (nv, 3, 1).
        self._p_BP1 = np.concatenate(
            [self._p_BP, np.ones((self.num_points, 1))], axis=1
        )[:, :, None]
        self._axis_j = self._axis[self._inv][:, :, None]
        # Ancestor mask of each point, by joint in Shadow order.
        self._mask = anc[self._pt_body][:, self._inv][:, None, :]  # (N, 1, nv)
        self._Sp = np.zeros((3, 3, n))

    def CalcFromState(self, q: np.ndarray, v: np.ndarray) -> PointKinematics:
        nv = self.nv
        qs = q[self._perm]
        B = self._B
        B[:, :3, :3] = (
            self._R_PF
            + np.sin(qs)[:, None, None] * self._RK
            + (1.0 - np.cos(qs))[:, None, None] * self._RK2
        )
        T = self._T
        for k in range(self._n_trunk):
            T[k + 1] = T[k] @ B[k]
        trunk_end = T[self._n_trunk]
        for start, count, parent in self._levels:
            if parent is None:
                T[start + 1 : start + 1 + count] = trunk_end @ B[start : start + count]
            else:
                T[start + 1 : start + 1 + count] = (
                    T[parent + 1 : parent + 1 + count] @ B[start : start + count]
                )
        Tj = T[self._inv + 1]  # joint child bodies, Shadow order
        a = (Tj[:, :3, :3] @ self._axis_j)[:, :, 0]  # (nv, 3)
        o = Tj[:, :3, 3]
        pts = (T[self._pt_body] @ self._p_BP1)[:, :3, 0]
        # J[i, :, j] = a_j × (p_i − o_j) = [a_j]× p_i − a_j × o_j, as one
        # (N, 3) x (3, 3 nv) product: Sp[c, r, j] = [a_j]×[r, c].
        Sp = self._Sp
        Sp[1, 0], Sp[2, 0] = -a[:, 2], a[:, 1]
        Sp[0, 1], Sp[2, 1] = a[:, 2], -a[:, 0]
        Sp[0, 2], Sp[1, 2] = -a[:, 1], a[:, 0]
        # a × o = [a]× o with the same skew matrices (one einsum; np.cross
        # costs ~20 µs on these small arrays).
        Sp2 = Sp.reshape(3, 3 * nv)
        ao = np.einsum("crj,jc->rj", Sp, o).reshape(1, 3 * nv)
        J = (pts @ Sp2 - ao).reshape(-1, 3, nv)
        J *= self._mask
        return PointKinematics(p=pts, v=(J.reshape(-1, nv) @ v).reshape(-1, 3), J=J)

    def Calc(self, context: Context) -> PointKinematics:
        x = self._plant.GetPositionsAndVelocities(context)
        n = self.nv
        return self.CalcFromState(x[:n], x[n:])
