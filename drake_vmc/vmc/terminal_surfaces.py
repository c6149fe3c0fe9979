"""Where the virtual interface's terminals slide (``virtual_interface``):
the cylinder or sphere of each terminal's rest radius, or the face of a
box on its point's side, with the projections onto it (vectorised over
the terminals). The rest depth puts the point's pad ``squeeze_depth``
inside the primitive.

Frames (the package key): P the primitive's; every array is in P.
"""

from __future__ import annotations

import numpy as np

from drake_vmc.common.grasps import GraspParams
from drake_vmc.common.primitives import Cylinder, FlatBox, Primitive, Sphere
from drake_vmc.vmc.forces import row_norms
from drake_vmc.vmc.hand_points import HAND_POINTS
from drake_vmc.vmc.virtual_object import rest_lengths


class TerminalSurfaces:
    """Where each terminal slides, with projections onto it (vectorised)."""

    def __init__(
        self,
        primitive: Primitive,
        point_idx,
        params: GraspParams,
        p0,
        axis: int | None = None,
    ):
        self.primitive = primitive
        pts = tuple(HAND_POINTS[k] for k in point_idx)
        # Terminals lie at the rest depth of their point: the pad surface of
        # the point is then squeeze_depth inside the primitive.
        self.R = rest_lengths(primitive, pts, params.squeeze_depth)
        self.n = len(pts)
        if isinstance(primitive, FlatBox):
            # ``axis``: the faces pinched (default the thickness's); on a
            # face across another axis the rest depth counts from it.
            k = primitive.thin_axis if axis is None else int(axis)
            if k != primitive.thin_axis:
                t = primitive.half_thickness
                self.R = self.R - t + primitive.half_extents()[k]
            self.axis = k
            # Each terminal slides on the face on its point's side; in a
            # lateral pinch the thumb presses the face opposite the index.
            side = np.sign(p0[:, k])
            side[side == 0] = 1.0
            names = [p.name for p in pts]
            if any(n.startswith("ff") for n in names):
                s_index = side[[i for i, n in enumerate(names) if n.startswith("ff")]]
                s_index = 1.0 if s_index.sum() >= 0 else -1.0
                side = np.array(
                    [-s_index if n.startswith("th") else s_index for n in names]
                )
            self.side = side
            self.in_plane = [a for a in range(3) if a != k]
            h = primitive.half_extents()
            self.edge = np.maximum(h[self.in_plane] - params.edge_margin, 0.0)

    def project_with_normals(self, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``project(p)`` and the surface normals there, sharing the norms."""
        prim = self.primitive
        q = p.copy()
        if isinstance(prim, Cylinder):
            n = p.copy()
            n[:, 2] = 0.0
            n /= np.maximum(row_norms(n), 1e-12)[:, None]
            q[:, :2] = self.R[:, None] * n[:, :2]
        elif isinstance(prim, Sphere):
            n = p / np.maximum(row_norms(p), 1e-12)[:, None]
            q = self.R[:, None] * n
        else:
            n = np.zeros_like(p)
            n[:, self.axis] = self.side
            q[:, self.axis] = self.side * self.R
        return q, n

    def project(self, p: np.ndarray) -> np.ndarray:
        return self.project_with_normals(p)[0]

    def normals(self, p: np.ndarray) -> np.ndarray:
        prim = self.primitive
        if isinstance(prim, Cylinder):
            n = p.copy()
            n[:, 2] = 0.0
        elif isinstance(prim, Sphere):
            n = p.copy()
        else:
            n = np.zeros_like(p)
            n[:, self.axis] = self.side
            return n
        return n / np.maximum(row_norms(n), 1e-12)[:, None]

    def tangent(self, p: np.ndarray, v: np.ndarray) -> np.ndarray:
        n = self.normals(p)
        return v - np.einsum("ij,ij->i", v, n)[:, None] * n
