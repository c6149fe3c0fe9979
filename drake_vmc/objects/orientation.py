"""Which way round a fitted primitive is presented to the hand.

A fitted primitive's frame is free up to its symmetries (a cylinder's turn
about its axis and its flip, a box's signed axis permutations, any turn of
a sphere). This module holds the rules that choose among them: the frame
nearest a grasp's canonical hand orientation (a camera's fit), a lying
cylinder turned so that the fingers meet its cleaner side and slid to its
centre of mass, and a ball-like object turned so that its long side (or a
square section's diagonal) lies along the fingers.

Frames (the package key): W world, P the primitive, H the hand base, M a
mesh's own frame, O the real object.
"""

from __future__ import annotations

import dataclasses
import itertools
import math

import numpy as np
from pydrake.common.eigen_geometry import AngleAxis
from pydrake.math import RigidTransform, RotationMatrix

from drake_vmc.common.grasps import GraspParams, GraspType
from drake_vmc.common.primitives import Cylinder, FlatBox, Primitive, Sphere
from drake_vmc.objects.fitting import FIT_SAMPLE, GRASPABLE, WRAP_MIN_LENGTH
from drake_vmc.objects.meshes import (
    load_mesh,
    mesh_com,
    sample_surface,
    surface_samples,
)
from drake_vmc.station.object_placement import primitive_orientation
from drake_vmc.vmc.placement import default_X_PH


def up_in_P(primitive: Primitive, g: GraspType, lying: bool = False) -> np.ndarray:
    """The world's up direction in the frame of ``primitive`` as grasp ``g``
    puts it (``object_placement.primitive_orientation``)."""
    X_PH = default_X_PH(primitive, g, GraspParams.default(g))
    return primitive_orientation(g, X_PH, lying).inverse() @ [0.0, 0.0, 1.0]


def about_z(angle: float) -> RigidTransform:
    return RigidTransform(RotationMatrix.MakeZRotation(angle), np.zeros(3))


def _angle(R1: np.ndarray, R2: np.ndarray) -> float:
    c = (np.trace(R1.T @ R2) - 1.0) / 2.0
    return float(np.arccos(np.clip(c, -1.0, 1.0)))


def _signed_permutations():
    for perm in itertools.permutations(range(3)):
        for signs in itertools.product((1.0, -1.0), repeat=3):
            Q = np.zeros((3, 3))
            for i, (j, s) in enumerate(zip(perm, signs, strict=True)):
                Q[j, i] = s
            if np.linalg.det(Q) > 0:
                yield Q, perm


def nearest_symmetric_frame(
    prim: Primitive, grasp_type: GraspType, params: GraspParams, R_WH0: np.ndarray
) -> Primitive:
    """``prim`` (in W) re-expressed in the frame of its symmetries in which
    the hand's grasp orientation, ``X_WP · X_PH``, is nearest to ``R_WH0``
    (a cylinder searched every 2 degrees about its axis, either way up; a
    box over its signed axis permutations, its sizes permuted with them; a
    sphere exactly)."""
    R_fit = prim.X_WP.rotation().matrix()
    c = prim.X_WP.translation()
    at_origin = dataclasses.replace(prim, X_WP=RigidTransform())
    if isinstance(prim, Sphere):
        R_PH = default_X_PH(at_origin, grasp_type, params).rotation().matrix()
        return dataclasses.replace(
            prim, X_WP=RigidTransform(RotationMatrix(R_WH0 @ R_PH.T), c)
        )
    best = None
    if isinstance(prim, Cylinder):
        R_PH = default_X_PH(at_origin, grasp_type, params).rotation().matrix()
        flip = np.diag([1.0, -1.0, -1.0])
        for F in (np.eye(3), flip):
            for th in np.radians(np.arange(0.0, 360.0, 2.0)):
                cz, sz = math.cos(th), math.sin(th)
                Rz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1.0]])
                R = R_fit @ F @ Rz
                cost = _angle(R @ R_PH, R_WH0)
                if best is None or cost < best[0]:
                    best = (cost, R, prim)
    else:
        cache = {}
        for Q, perm in _signed_permutations():
            size = tuple(prim.size[j] for j in perm)
            if size not in cache:
                cand = FlatBox(size=size)
                cache[size] = (
                    cand,
                    default_X_PH(cand, grasp_type, params).rotation().matrix(),
                )
            cand, R_PH = cache[size]
            R = R_fit @ Q
            cost = _angle(R @ R_PH, R_WH0)
            if best is None or cost < best[0]:
                best = (cost, R, cand)
    _, R, shaped = best
    return dataclasses.replace(shaped, X_WP=RigidTransform(RotationMatrix(R), c))


# m; the wrap's fingers span about 9 cm along a cylinder: a grasp moved
# towards the centre of mass keeps them this far inside the fitted ends.
WRAP_HALF_SPAN = 0.05


def axial_shift_to_com(path: str, X_MP: RigidTransform, length: float) -> float:
    """How far (m) along the fitted cylinder's axis its centre of mass lies
    from the cylinder's centre, clamped so that the wrap stays
    WRAP_HALF_SPAN inside the fitted ends: a lying object held off its
    centre of mass turns in the hand as it is lifted."""
    return wrap_shift(float((X_MP.inverse() @ mesh_com(path))[2]), length)


def wrap_shift(s: float, length: float) -> float:
    """A slide ``s`` (m) of the wrap along a cylinder of ``length`` from its
    centre, clamped so that the wrap stays WRAP_HALF_SPAN inside its ends."""
    reach = max(0.5 * length - WRAP_HALF_SPAN, 0.0)
    return float(np.clip(s, -reach, reach))


# A lying cylinder's top wrap is not symmetric about the vertical: the
# fingers come down over one side of it from the top (their tips under it),
# the thumb up the other from below. Material standing off the fitted
# cylinder by more than PROTRUSION_DEPTH (m), above the axis and within
# WRAP_HALF_SPAN of the wrap, on the fingers' side is what they land on
# instead of the cylinder; a side has more of it when it has
# PROTRUSION_IMBALANCE more of the surface (a fraction of the whole: below
# that, the sides are even to within the surface sampling).
PROTRUSION_DEPTH = 0.01
PROTRUSION_IMBALANCE = 0.01
PROTRUSION_SAMPLES = 20000


def fingers_side(primitive: Cylinder) -> np.ndarray:
    """The level direction across a lying cylinder's axis, in its frame P,
    towards the side its top wrap's fingers come down (the hand's
    wrist-to-fingertips direction; the thumb comes up the other side)."""
    g = GraspType.MEDIUM_WRAP
    up = up_in_P(primitive, g, lying=True)
    d = default_X_PH(primitive, g, GraspParams.default(g)).rotation().col(2)
    side = d - d[2] * np.array([0.0, 0.0, 1.0]) - (d @ up) * up
    return side / np.linalg.norm(side)


def fingers_side_worse(path: str, X_MP: RigidTransform, primitive: Cylinder) -> bool:
    """Whether the lying presentation X_MP (the planning cylinder's frame P
    in the mesh's frame M) is better turned half round the vertical: when
    more material protrudes above the axis on the fingers' side than on
    the thumb's (PROTRUSION_DEPTH), or, the sides even, when the centre of
    mass is off the axis towards the thumb (the fingers, closing from
    above, then carry it)."""
    up = up_in_P(primitive, GraspType.MEDIUM_WRAP, lying=True)
    side = fingers_side(primitive)
    X_PM = X_MP.inverse()
    pts, _ = sample_surface(load_mesh(path), PROTRUSION_SAMPLES, seed=0)
    p_P = X_PM.multiply(pts.T).T
    off = (
        (np.hypot(p_P[:, 0], p_P[:, 1]) > primitive.radius + PROTRUSION_DEPTH)
        & (np.abs(p_P[:, 2]) < WRAP_HALF_SPAN)
        & (p_P @ up > 0.0)
    )
    y = p_P @ side
    imbalance = np.mean(off & (y > 0)) - np.mean(off & (y < 0))
    if abs(imbalance) >= PROTRUSION_IMBALANCE:
        return bool(imbalance > 0)
    return bool((X_PM @ mesh_com(path)) @ side < 0)


# An object fitted as a ball whose horizontal extent is at least this many
# times its width is turned so that its long side lies along the fingers:
# the four fingers, side by side across it, then close on its narrow girth,
# and its ends do not meet the outer fingers.
ELONGATED_RATIO = 1.3
# An object as wide as long along its principal axes (within SQUARE_RATIO)
# whose diagonal is SQUARE_DIAGONAL_RATIO times its width or more has a
# square section (a sharp square's is 1.41, a ball's 1): its diagonal, its
# longest extent, is turned along the fingers ...
SQUARE_RATIO = 1.1
SQUARE_DIAGONAL_RATIO = 1.15
# m; ... when its ball is larger than the largest planning sphere: a smaller
# square object fits inside the power sphere's closed hand either way.
SQUARE_MIN_RADIUS = 0.045


def long_side_along_fingers(
    path: str, X_PO: RigidTransform, ball: Primitive, up_P: np.ndarray
) -> RigidTransform:
    """X_PO turned about the vertical through the ball's centre so that an
    elongated object (ELONGATED_RATIO) or one of square section
    (SQUARE_RATIO, SQUARE_DIAGONAL_RATIO, SQUARE_MIN_RADIUS) points its
    longest horizontal extent along the fingers (the hand's z, wrist to
    fingertips, in the horizontal plane); other objects as they are."""
    up = up_P / np.linalg.norm(up_P)
    V = load_mesh(path).convex_hull.vertices
    V_P = V @ X_PO.rotation().matrix().T + X_PO.translation()
    e1 = np.cross(up, [1.0, 0.0, 0.0] if abs(up[0]) < 0.9 else [0.0, 1.0, 0.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(up, e1)
    q = np.column_stack([V_P @ e1, V_P @ e2])
    _, W = np.linalg.eigh(np.cov(q.T))
    long, wide = np.ptp(q @ W[:, -1]), np.ptp(q @ W[:, 0])
    a = W[:, -1]
    if long < ELONGATED_RATIO * wide:
        if long > SQUARE_RATIO * wide or ball.radius <= SQUARE_MIN_RADIUS:
            return X_PO
        # As wide as long along its principal axes: a square section's
        # longest extent is its diagonal (every 1°).
        angles = np.radians(np.arange(180.0))
        dirs = np.column_stack([np.cos(angles), np.sin(angles)])
        extent = np.ptp(q @ dirs.T, axis=0)
        if extent.max() < SQUARE_DIAGONAL_RATIO * extent.min():
            return X_PO
        a = dirs[int(np.argmax(extent))]
    g = GraspType.POWER_SPHERE
    z_H = default_X_PH(ball, g, GraspParams.default(g)).rotation().matrix()[:, 2]
    target = np.array([z_H @ e1, z_H @ e2])
    # The long axis is a line: turn it by the smaller angle onto the target.
    angle = np.arctan2(a[0] * target[1] - a[1] * target[0], a @ target)
    if angle > np.pi / 2:
        angle -= np.pi
    elif angle < -np.pi / 2:
        angle += np.pi
    R = RotationMatrix(AngleAxis(angle, up))
    return RigidTransform(R, np.zeros(3)) @ X_PO


# deg; a surface point whose normal is within this of level is on the side
# of a standing cylinder (``shape_fits``' cylinder fit takes the same).
SIDE_DEG = 25.0


def cylinder_upright_in_rest(
    path: str, primitive: Cylinder, X_MP: RigidTransform, up_M: np.ndarray
) -> tuple[Cylinder, RigidTransform] | None:
    """(the cylinder, X_PM) that stands for the mesh at ``path`` in the rest
    whose up (in M) is ``up_M``: its axis vertical through the horizontal
    centroid of the surface points of its side, its radius their mean
    distance from that axis, its length the points' height (1st to 99th
    percentile, as the fit's), P's x the fitted frame's (``X_MP``) x
    made level. None when that cylinder is not graspable (``GRASPABLE``,
    ``WRAP_MIN_LENGTH``). A rest a few degrees off the fitted axis
    leaves the fitted cylinder leaning; refitted about the vertical, the
    wrap closes round what stands there."""
    z = np.asarray(up_M, dtype=float) / np.linalg.norm(up_M)
    x = X_MP.rotation().col(0) - (X_MP.rotation().col(0) @ z) * z
    if np.linalg.norm(x) < 1e-6:  # the fitted x is vertical: any level x
        x = np.cross(z, [1.0, 0.0, 0.0] if abs(z[0]) < 0.9 else [0.0, 1.0, 0.0])
    x /= np.linalg.norm(x)
    R_MP = np.column_stack([x, np.cross(z, x), z])
    # The choice's own samples (its SCORE_SAMPLES is FIT_SAMPLE, seed 1).
    points, normals = surface_samples(path, FIT_SAMPLE, 1)
    q = points @ R_MP  # the points along P's axes
    # The side's points, as the fit takes them: their normals within
    # SIDE_DEG of level (the ends' points would pull the radius in).
    side = np.abs(normals @ z) < np.sin(np.radians(SIDE_DEG))
    s = q[side] if side.sum() >= 10 else q
    centre = s[:, :2].mean(axis=0)
    radius = float(np.mean(np.linalg.norm(s[:, :2] - centre, axis=1)))
    low, high = (float(h) for h in np.percentile(q[:, 2], [1, 99]))
    lo_r, hi_r = GRASPABLE["cylinder"]
    if not lo_r <= radius <= hi_r or high - low < WRAP_MIN_LENGTH:
        return None
    p_MP = R_MP @ np.array([centre[0], centre[1], 0.5 * (low + high)])
    X_PM = RigidTransform(RotationMatrix(R_MP), p_MP).inverse()
    return dataclasses.replace(primitive, radius=radius, length=high - low), X_PM
