"""The fixtures an object rests on before the hand comes: a table, a post
with a three-point cradle, a pedestal, end cradles for a lying cylinder and
a post under a tilted one. Each owns its geometry: ``pieces()`` is the list
of (Drake shape, X_WS) welded to the world, compliant hydroelastic
(``plant_parts.add_support``).

Frames (the package key): W world, O the real object, P the primitive, S a
support piece.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import numpy as np
from pydrake.geometry import Box
from pydrake.geometry import Cylinder as CylinderShape
from pydrake.geometry import Sphere as SphereShape
from pydrake.math import RigidTransform, RotationMatrix

from drake_vmc.station.real_objects import hull_vertices_W

# Cradle balls (m) and how far from the object's axis they stand (in radii).
CRADLE_BALL = 0.006
CRADLE_OFFSET = 0.6
# m; the height of every post and pedestal.
STAND_HEIGHT = 0.15
# m; a flat box's pedestal is this much wider than the box is thick, so
# that a thin box stands on it when a finger brushes it; the fingers pinch
# the box well above it.
PEDESTAL_MARGIN = 0.02

# (x, y) -> the height of the object's underside above that point (m).
LowerSurface = Callable[[np.ndarray], float]


def _cradle_balls(
    xys, radius: float, z_axis: float, lower_surface: LowerSurface | None = None
) -> list:
    """[(ball, X_WS)]: cradle balls at the points ``xys`` (x, y in W) under
    a round object of ``radius`` whose axis (or centre) is at height
    ``z_axis``, each 0.5 mm into its surface, or into ``lower_surface``."""
    d = radius + CRADLE_BALL - 5e-4
    rho = CRADLE_OFFSET * radius
    z_round = z_axis - np.sqrt(d * d - rho * rho)
    out = []
    for xy in xys:
        z = z_round
        if lower_surface is not None:
            z = lower_surface(xy) - CRADLE_BALL + 5e-4
        out.append((SphereShape(CRADLE_BALL), RigidTransform([xy[0], xy[1], z])))
    return out


@dataclasses.dataclass(frozen=True)
class Table:
    """A table top whose surface is at ``top``, centred under ``p_WO``."""

    p_WO: np.ndarray
    top: float

    def pieces(self) -> list:
        x, y = self.p_WO[0], self.p_WO[1]
        return [(Box(0.5, 0.6, 0.05), RigidTransform([x, y, self.top - 0.025]))]


@dataclasses.dataclass(frozen=True)
class CradlePost:
    """A thin post ending in a three-point cradle (a ball on a flat post top
    rolls off at the first sideways touch), narrow enough for the power
    sphere's fingers to wrap under the object's equator. Its balls meet a
    ball of the object's smaller horizontal half extent, or the object's
    ``lower_surface``."""

    half_extents_W: np.ndarray
    p_WO: np.ndarray
    top: float
    lower_surface: LowerSurface | None = None

    def pieces(self) -> list:
        x, y = self.p_WO[0], self.p_WO[1]
        R = float(min(self.half_extents_W[:2]))
        rho = CRADLE_OFFSET * R
        angles = 2 * np.pi * np.arange(3) / 3
        xys = np.column_stack([x + rho * np.cos(angles), y + rho * np.sin(angles)])
        zc = self.top + float(self.half_extents_W[2])  # the object's centre
        balls = _cradle_balls(xys, R, zc, self.lower_surface)
        z_post = min(X.translation()[2] for _, X in balls)
        h = STAND_HEIGHT
        return [
            (CylinderShape(0.4 * R, h), RigidTransform([x, y, z_post - h / 2]))
        ] + balls


@dataclasses.dataclass(frozen=True)
class Pedestal:
    """A pedestal narrower than the object, so that the pinch's index and
    thumb pass beside it (from the top they come down beside the box to its
    bottom): 60 % of the object across its thin horizontal side, 80 % along
    the other. The thin side is along ``thin_W`` when given (a round
    object's extents do not say), else the smaller extent."""

    half_extents_W: np.ndarray
    p_WO: np.ndarray
    top: float
    thin_W: np.ndarray | None = None

    def pieces(self) -> list:
        half = self.half_extents_W
        thin_first = (
            half[0] < half[1]
            if self.thin_W is None
            else abs(self.thin_W[0]) > abs(self.thin_W[1])
        )
        w = (
            2
            * half[:2]
            * (np.array([0.6, 0.8]) if thin_first else np.array([0.8, 0.6]))
        )
        h = STAND_HEIGHT
        x, y = self.p_WO[0], self.p_WO[1]
        return [(Box(w[0], w[1], h), RigidTransform([x, y, self.top - h / 2]))]


# m; the near part of a flat-lying object an edge pedestal leaves
# overhanging, where the pinching hand's index and curled fingers come
# under it: the published boxes' near half (3.75 cm) less 5 mm, which the
# pedestal reaches past their centre so that the centre of mass stays over
# it (a lumpy object's is off its middle by a few millimetres).
EDGE_OVERHANG = 0.0325
EDGE_PEDESTAL_REACH = 0.005


@dataclasses.dataclass(frozen=True)
class EdgePedestal:
    """A pedestal under a flat-lying object but for its near EDGE_OVERHANG
    towards the hand (``hand_W``: the horizontal unit direction from the
    object's centre towards the hand's fingers; at least
    EDGE_PEDESTAL_REACH past its centre), 80 % of it across: the near edge
    overhangs, so that the pinch's index comes under it and its curled
    fingers pass beneath, as a plate's rim overhangs a table's edge."""

    half_extents_W: np.ndarray
    p_WO: np.ndarray
    top: float
    hand_W: np.ndarray

    def pieces(self) -> list:
        u = np.array([self.hand_W[0], self.hand_W[1], 0.0])
        u /= np.linalg.norm(u)
        v = np.array([-u[1], u[0], 0.0])
        half = self.half_extents_W
        # The object's extents along u and v (its world-axis box's support).
        along = abs(u[0]) * half[0] + abs(u[1]) * half[1]
        across = abs(v[0]) * half[0] + abs(v[1]) * half[1]
        near = max(along - EDGE_OVERHANG, EDGE_PEDESTAL_REACH)
        length = near + along
        h = STAND_HEIGHT
        centre = np.asarray(self.p_WO, dtype=float)[:2] + u[:2] * (near - along) / 2
        R = RotationMatrix(np.column_stack([u, v, [0.0, 0.0, 1.0]]))
        return [
            (
                Box(length, 1.6 * across, h),
                RigidTransform(R, [centre[0], centre[1], self.top - h / 2]),
            )
        ]


@dataclasses.dataclass(frozen=True)
class FacePedestal:
    """A pedestal under a box's most downward face, its top on that face
    (tilted with it: a box turned about a horizontal axis rests on its
    face, not balanced on an edge), PEDESTAL_MARGIN wider than the face
    along its thinner side, 80 % of it along the other."""

    shape: Box
    X_WO: RigidTransform

    def pieces(self) -> list:
        R = self.X_WO.rotation().matrix()
        half = 0.5 * np.array(
            [self.shape.width(), self.shape.depth(), self.shape.height()]
        )
        i = int(np.argmax(np.abs(R[2, :])))  # the face most downward
        n = -np.sign(R[2, i]) * R[:, i]
        j, k = [a for a in range(3) if a != i]
        if half[j] > half[k]:
            j, k = k, j
        h = STAND_HEIGHT
        R_WS = np.column_stack([R[:, j], R[:, k], -n])
        if np.linalg.det(R_WS) < 0:
            R_WS[:, 0] *= -1
        p_WS = self.X_WO.translation() + (half[i] + h / 2) * n
        return [
            (
                Box(2 * half[j] + PEDESTAL_MARGIN, 1.6 * half[k], h),
                RigidTransform(RotationMatrix(R_WS), p_WS),
            )
        ]


@dataclasses.dataclass(frozen=True)
class EndCradles:
    """A two-point cradle under each end of a lying cylinder (``radius``,
    ``length``, at X_WP; its axis taken horizontal): two balls
    CRADLE_OFFSET radii either side of the axis on a thin post, 8 mm in
    from each end, so that the wrap's fingers close around the middle from
    the top. Balls, not flat tops: a cylinder on two narrow flat posts
    rolls off them. Given ``lower_surface``, each ball meets the object's
    underside (a bottle's neck is narrower than its body)."""

    radius: float
    length: float
    X_WP: RigidTransform
    lower_surface: LowerSurface | None = None

    def pieces(self) -> list:
        a = self.X_WP.rotation().matrix()[:, 2].copy()
        a[2] = 0.0
        a /= np.linalg.norm(a)
        n = np.cross([0.0, 0.0, 1.0], a)
        rho, h = CRADLE_OFFSET * self.radius, STAND_HEIGHT
        c = self.X_WP.translation()
        out = []
        for sgn in (-1.0, 1.0):
            p = c + sgn * (0.5 * self.length - 0.008) * a
            xys = [(p + side * rho * n)[:2] for side in (-1.0, 1.0)]
            balls = _cradle_balls(xys, self.radius, c[2], self.lower_surface)
            z = min(X.translation()[2] for _, X in balls)
            post = [p[0], p[1], z - CRADLE_BALL - 0.5 * h]
            out += balls + [(Box(0.01, 0.01, h), RigidTransform(post))]
        return out

    @staticmethod
    def for_mesh(shape, X_WO: RigidTransform, lower_surface: LowerSurface):
        """End cradles along the longer horizontal side of a lying mesh's
        world-aligned hull box (a mesh planned as another shape)."""
        V = hull_vertices_W(shape, X_WO)
        lo, hi = V.min(axis=0), V.max(axis=0)
        k = 0 if hi[0] - lo[0] >= hi[1] - lo[1] else 1
        a = np.zeros(3)
        a[k] = 1.0
        X_WA = RigidTransform(RotationMatrix.MakeFromOneVector(a, 2), 0.5 * (lo + hi))
        return EndCradles(
            0.5 * (hi[1 - k] - lo[1 - k]), hi[k] - lo[k], X_WA, lower_surface
        )


@dataclasses.dataclass(frozen=True)
class TiltedPost:
    """A post under a tilted cylinder's lower end, coaxial with it (as a
    test stand presents a turned object), 1.8 radii wide so that the
    fingers pass beside it. The object stands on its end up to its tipping
    tilt, and by friction somewhat beyond. A box, not a cylinder: a
    compliant cylinder's pressure field rises steeply under its end cap."""

    shape: CylinderShape
    X_WO: RigidTransform

    def pieces(self) -> list:
        a = self.X_WO.rotation().matrix()[:, 2]
        n = -np.sign(a[2]) * a if a[2] != 0 else a
        h = STAND_HEIGHT
        R_WS = RotationMatrix.MakeFromOneVector(n, 2)
        p_WS = self.X_WO.translation() + (0.5 * self.shape.length() + 0.5 * h) * n
        w = 1.8 * self.shape.radius()
        return [(Box(w, w, h), RigidTransform(R_WS, p_WS))]
