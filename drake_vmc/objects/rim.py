"""An open container's rim, and the pinch that takes it by the rim.

An object that fits no graspable primitive as a whole (a 15 cm bowl is too
large to wrap and too thick to pinch) may still have a part that fits one:
the wall of an open container, near its rim, is locally a thin box. A
person lifts a bowl by pinching its rim, thumb on the inside, index on the
outside; ``fit_rim`` finds such a rim on the object's surface points and
``rim_box`` is the flat box the lateral pinch plans on, tangent to the wall
at the rim and leaning as the wall leans.

The box leans as the wall does: pinched as a vertical box, the index
meets a leaning wall at one point and turns the container out of the
grip. The thumb goes inside: the index inside brings the hand's other
fingers down beside the container into its support.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from pydrake.common.eigen_geometry import AngleAxis
from pydrake.math import RigidTransform, RotationMatrix

# m; a rim smaller than this is not pinched (the hand's thumb goes inside).
RIM_MIN_RADIUS = 0.03
# m; the container must be at least this deep inside its rim (it is open).
RIM_MIN_DEPTH = 0.02
# m; a wall thinner or thicker than these near its rim is not pinched.
RIM_MIN_THICKNESS = 0.0015
RIM_MAX_THICKNESS = 0.015
# The rim's points may stray from their circle by this fraction of its
# radius (RMS), and must go all the way round it (RIM_SECTORS sectors).
RIM_ROUNDNESS = 0.05
RIM_SECTORS = 12
# m; the top band of points that traces the rim, the band whose inner and
# outer surfaces give the wall's thickness, and the depth over which the
# wall's lean is measured (the pinch's contacts lie within it).
RIM_BAND = 0.003
THICKNESS_BAND = (0.002, 0.010)
LEAN_DEPTH = 0.03
# m; the pinch's box reaches this far down the wall, or to 1 cm above the
# container's bottom when it is shallower; under RIM_MIN_PINCH_DEPTH there
# is no rim pinch. Its length along the rim is RIM_BOX_LENGTH (what a
# top pinch needs to be planned on a box's long edge).
RIM_PINCH_DEPTH = 0.04
RIM_MIN_PINCH_DEPTH = 0.03
RIM_BOX_LENGTH = 0.13


@dataclasses.dataclass(kw_only=True)
class Rim:
    """A rim in the object's frame M, with its object resting opening up."""

    # The resting frame R in M: z up, origin on the rim's axis at its top.
    X_MR: RigidTransform
    # Radius of the wall's middle at the top (m), its thickness (m) and its
    # lean from vertical (rad; > 0: it flares out going up).
    radius: float
    thickness: float
    lean: float
    # How far below the rim's top the container's lowest point is (m).
    height: float
    # RMS distance of the rim's points from their circle (m), and the
    # fraction of them within RIM_BAND of it.
    roundness: float
    inlier_fraction: float

    @property
    def pinch_depth(self) -> float:
        """How far down the wall the pinch's box reaches (m)."""
        return min(RIM_PINCH_DEPTH, self.height - 0.01)


def _circle(xy: np.ndarray) -> tuple[np.ndarray, float, float]:
    """Centre, radius and RMS radial residual of the least-squares circle
    through the points ``xy`` (n, 2) (algebraic fit, refined by the mean
    radius about its centre)."""
    A = np.column_stack([xy, np.ones(len(xy))])
    b = (xy * xy).sum(axis=1)
    sol, *_ = np.linalg.lstsq(A, b, rcond=None)
    c = 0.5 * sol[:2]
    r = np.linalg.norm(xy - c, axis=1)
    return c, float(r.mean()), float(np.sqrt(((r - r.mean()) ** 2).mean()))


def fit_rim(points: np.ndarray, normals: np.ndarray, up: np.ndarray) -> Rim | None:
    """The rim of the object whose surface ``points`` and outward
    ``normals`` (in its frame M) are given, resting with ``up`` (in M) up;
    None when it has none to pinch: the top of its surface is not a round
    rim (RIM_ROUNDNESS, RIM_SECTORS) at least RIM_MIN_RADIUS in radius
    around an opening RIM_MIN_DEPTH deep, or its wall is out of
    RIM_MIN_THICKNESS..RIM_MAX_THICKNESS, or it is shallower than
    RIM_MIN_PINCH_DEPTH + 1 cm."""
    R_MR = RotationMatrix.MakeFromOneVector(np.asarray(up, dtype=float), 2)
    R = R_MR.matrix()
    p = np.asarray(points, dtype=float) @ R  # in R's axes
    n = np.asarray(normals, dtype=float) @ R
    z_top = float(p[:, 2].max())
    band = p[p[:, 2] > z_top - RIM_BAND]
    if len(band) < 3 * RIM_SECTORS:
        return None
    c, radius, rms = _circle(band[:, :2])
    on_circle = float(
        np.mean(np.abs(np.linalg.norm(band[:, :2] - c, axis=1) - radius) < RIM_BAND)
    )
    if radius < RIM_MIN_RADIUS or rms > RIM_ROUNDNESS * radius:
        return None
    angles = np.arctan2(band[:, 1] - c[1], band[:, 0] - c[0])
    sectors = np.floor((angles + np.pi) / (2 * np.pi) * RIM_SECTORS).astype(int)
    if len(set(np.clip(sectors, 0, RIM_SECTORS - 1))) < RIM_SECTORS:
        return None
    d = np.column_stack([p[:, 0] - c[0], p[:, 1] - c[1]])
    r = np.linalg.norm(d, axis=1)
    depth = z_top - p[:, 2]
    # Open: nothing near the axis comes within RIM_MIN_DEPTH of the top.
    inside = r < 0.5 * radius
    if inside.any() and depth[inside].min() < RIM_MIN_DEPTH:
        return None
    height = float(depth.max())
    if height - 0.01 < RIM_MIN_PINCH_DEPTH:
        return None
    n_r = (n[:, 0] * d[:, 0] + n[:, 1] * d[:, 1]) / np.maximum(r, 1e-9)
    wall = (depth > THICKNESS_BAND[0]) & (depth < THICKNESS_BAND[1])
    outer, inner = wall & (n_r > 0.5), wall & (n_r < -0.5)
    if outer.sum() < RIM_SECTORS or inner.sum() < RIM_SECTORS:
        return None
    # Measured across the wall, not horizontally.
    thickness = float(r[outer].mean() - r[inner].mean())
    # The lean: the outer surface's radius against depth over LEAN_DEPTH.
    side = (depth < LEAN_DEPTH) & (n_r > 0.5)
    slope = -np.polyfit(depth[side], r[side], 1)[0]
    thickness *= float(np.cos(np.arctan(slope)))
    if not RIM_MIN_THICKNESS <= thickness <= RIM_MAX_THICKNESS:
        return None
    mid = 0.5 * (r[outer].mean() + r[inner].mean())
    X_MR = RigidTransform(R_MR, R @ np.array([c[0], c[1], z_top]))
    return Rim(
        X_MR=X_MR,
        radius=float(mid),
        thickness=thickness,
        lean=float(np.arctan(slope)),
        height=height,
        roundness=rms,
        inlier_fraction=on_circle,
    )


def rim_box_pose(
    rim: Rim,
    R_WP: RotationMatrix,
    p_PQ: np.ndarray,
    p_WQ: np.ndarray,
    thumb_side: float,
) -> tuple[RigidTransform, RigidTransform]:
    """(X_WP, X_WO): the pose of the pinch's box and of the object it
    takes by the rim. Before it leans the box has orientation ``R_WP`` (the
    top pinch's: its thin x horizontal, y along the rim, z vertical) and
    its point Q (``p_PQ``: on its mid-plane, at its top edge, where the
    thumb pinches) at ``p_WQ``, on the middle of the rim's top. The object
    rests opening up with its axis on the box's ``thumb_side`` (the sign
    along the box's x of the thumb's terminals: the thumb goes inside), and
    the box turns about its y through Q so that its faces lean as the wall
    does there."""
    R = R_WP.matrix()
    a = R[:, 0]
    p_WQ = np.asarray(p_WQ, dtype=float)
    u = -np.sign(thumb_side) * a  # outward from the rim's axis through Q
    z = np.array([0.0, 0.0, 1.0])
    # The wall's outward normal at the rim: out, and down as it flares out.
    n_wall = np.cos(rim.lean) * u - np.sin(rim.lean) * z
    target = n_wall if a @ n_wall > 0 else -n_wall
    axis = np.cross(a, target)
    s = float(np.linalg.norm(axis))
    R_lean = (
        RotationMatrix(AngleAxis(float(np.arctan2(s, a @ target)), axis / s))
        if s > 1e-12
        else RotationMatrix()
    )
    X_WP_upright = RigidTransform(R_WP, p_WQ - R @ np.asarray(p_PQ, dtype=float))
    X_WQ = RigidTransform(p_WQ)
    X_WP = X_WQ @ RigidTransform(R_lean, np.zeros(3)) @ X_WQ.inverse() @ X_WP_upright
    # R: the rim's top centre, rim.radius in from Q, axes along W's (a
    # round rim: any turn about the vertical).
    X_WR = RigidTransform(p_WQ - rim.radius * u)
    return X_WP, X_WR @ rim.X_MR.inverse()
