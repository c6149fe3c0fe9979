"""An object found lying on a table, presented to the tip pinch as a box
pinched across its narrow horizontal side: the box a camera over the table
would see (its footprint's smallest rectangle, the points projected on the
table, and its height), or its fitted box where that stands upright (its
main body). P (``placement.default_X_PH``): x up, y the
pinched width, z the length, origin at the box's centre.

Frames (the package key): M the mesh's (or the points') frame, P the
primitive's.
"""

from __future__ import annotations

import numpy as np
import trimesh
from pydrake.math import RigidTransform, RotationMatrix

from drake_vmc.common.primitives import MIN_THICKNESS, FlatBox
from drake_vmc.objects.fitting import PrimitiveFit
from drake_vmc.objects.presentation import MeshPresentation
from drake_vmc.objects.scoring import primitive_samples
from drake_vmc.station.scenario import SupportSpec
from drake_vmc.vmc.placement import (
    TIP_PINCH_DEPTH,
    TIP_PINCH_MARGIN,
    widest_tip_pinch,
)

# m; the lowest object: the pads' centres stop 12 mm above the table (the
# virtual plane's clearance plus the pad radius); on a lower one the pads
# touch it below their equators, where they press it into the table
# instead of gripping its sides.
TIP_PINCH_MIN_HEIGHT = 0.015
# deg; a fitted box is pinched in a rest where one of its edges is within
# this of vertical (else it rests on an edge, its sides slanted under the
# pads).
TIP_PINCH_UPRIGHT_DEG = 20.0
# m; the pads' reach along the box's length about its centre: the index
# and middle tips 11 mm either side of it (the preshape), and a pad's
# radius beyond.
PAD_REACH = 0.02
# m; the pads meet the object within this of their centres' height: a
# pad's radius.
PAD_BAND = 0.008
# m; below its widest section an object's surface faces up over the pads
# and rests on them as it is lifted, above it slides down out of them:
# the pads' centres stop a pad band (their contact sits that far above
# them on a curved side) under the widest section, ...
# m; ... within this of the widest counts as widest (sampling's noise),
WIDEST_TOLERANCE = 0.002
# ... a side within it over more than this fraction of its height is
# straight (a cylinder's band is sqrt(tolerance / radius) of it: half for
# a 1.6 cm rod, a quarter for a 6 cm can), ...
STRAIGHT_SIDE = 0.75
# m; ... and no lower than this above the table (TIP_PINCH_MIN_HEIGHT's
# pad clearance).
PAD_LOWEST = 0.012
# The fewest surface points the pads must meet on each side of the pinch
# for it to be measured (fewer: the pads would close on nothing there).
PAD_MIN_POINTS = 3
# m; a box is also pinched through the centre of mass when that is this
# far or more from its centre along its length (a pad's radius).
COM_SHIFT = 0.01
# Surface samples of a mesh the pinch site is measured on (about one every
# 3 mm on a 10 cm object: several under each pad).
PINCH_SITE_SAMPLES = 3000


def footprint_box(
    points_M: np.ndarray, up_M: np.ndarray
) -> tuple[RigidTransform, tuple]:
    """(X_MP, (height, width, length)) of the box that bounds ``points_M``
    (n x 3, in M) standing on the table whose up in M is ``up_M``: the
    smallest-area rectangle round the points' projection on the table
    (``trimesh.bounds.oriented_bounds_2D``), P's y along its narrow side,
    x along up, from the points' lowest to their highest."""
    up = np.asarray(up_M, dtype=float)
    up = up / np.linalg.norm(up)
    e1 = np.cross(up, np.eye(3)[int(np.argmin(np.abs(up)))])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(up, e1)
    pts = np.asarray(points_M, dtype=float)
    T, extents = trimesh.bounds.oriented_bounds_2D(
        np.column_stack([pts @ e1, pts @ e2])
    )
    # T takes the projected points to the rectangle's frame, centred.
    R2 = np.asarray(T)[:2, :2]
    centre2 = np.linalg.solve(R2, -np.asarray(T)[:2, 2])
    k = int(np.argmin(extents))
    y = R2[k, 0] * e1 + R2[k, 1] * e2
    h = pts @ up
    centre = centre2[0] * e1 + centre2[1] * e2 + 0.5 * (h.min() + h.max()) * up
    R_MP = RotationMatrix(np.column_stack([up, y, np.cross(up, y)]))
    dims = (float(h.max() - h.min()), float(extents[k]), float(extents[1 - k]))
    return RigidTransform(R_MP, centre), dims


def fit_footprints(
    fits: dict, up_M: np.ndarray
) -> list[tuple[str, RigidTransform, tuple, np.ndarray]]:
    """(name, X_MP, dims, samples) of ``footprint_box`` round each fitted
    shape of ``fits`` (``fitting.ShapeFit`` by kind, in M) and the surface
    samples (n x 3, in M) it bounds: for a cloud seen from one side, whose
    own footprint stops where the camera's view does, the fit is what the
    planner knows of the far side (a ball's, a lying cylinder's)."""
    out = []
    for kind, f in fits.items():
        prim = getattr(f, "primitive", None)
        if prim is None:
            continue
        X = prim.X_WP
        s_P = primitive_samples(prim, 500)
        s_M = (X.rotation().matrix() @ s_P.T).T + X.translation()
        out.append((f"{kind} fit", *footprint_box(s_M, up_M), s_M))
    return out


def takes_tip_pinch(dims: tuple) -> bool:
    """Whether a box on the table, (height, width, length), suits the tip
    pinch: its width within the pads' widest opening less the margins
    (``placement.widest_tip_pinch``), tall enough for the pads, and no edge
    thinner than a box can be (``primitives.MIN_THICKNESS``: a sliver the
    pads meet at an edge of the object is no box to pinch)."""
    height, width, _ = dims
    return (
        width <= widest_tip_pinch()
        and height >= TIP_PINCH_MIN_HEIGHT
        and min(dims) >= MIN_THICKNESS
    )


def fitted_box_upright(fit, up_M: np.ndarray) -> tuple[RigidTransform, tuple] | None:
    """(X_MP, (height, width, length)) of the fitted box ``fit`` (a
    ``fitting.ShapeFit`` or ``PrimitiveFit`` of a ``FlatBox`` in M) in the
    rest whose up in M is ``up_M``, P as ``footprint_box``'s; None when no
    edge of it stands within TIP_PINCH_UPRIGHT_DEG of vertical. The fit
    takes an object's main body (a handle or a knob left out), where the
    footprint bounds all of it."""
    box = getattr(fit, "primitive", None)
    if not isinstance(box, FlatBox):
        return None
    R_MB = box.X_WP.rotation().matrix()
    size = np.asarray(box.size, dtype=float)
    up = np.asarray(up_M, dtype=float) / np.linalg.norm(up_M)
    along = R_MB.T @ up
    a_up = int(np.argmax(np.abs(along)))
    if abs(along[a_up]) < np.cos(np.radians(TIP_PINCH_UPRIGHT_DEG)):
        return None
    a_w, a_l = sorted((a for a in range(3) if a != a_up), key=lambda a: size[a])
    x = R_MB[:, a_up] * np.sign(along[a_up])
    y = R_MB[:, a_w]
    R_MP = RotationMatrix(np.column_stack([x, y, np.cross(x, y)]))
    dims = (float(size[a_up]), float(size[a_w]), float(size[a_l]))
    return RigidTransform(R_MP, box.X_WP.translation()), dims


def pinch_site(
    surface_M: np.ndarray, X_MP: RigidTransform, dims: tuple, along: float = 0.0
) -> tuple[RigidTransform, tuple] | None:
    """The box (X_MP, (height, width, length)) the pads will close on,
    from the object's surface points ``surface_M`` (n x 3, in M) about a
    box (X_MP, dims; P as ``footprint_box``'s) standing on the table, at
    ``along`` from its centre along its length (m): the pads come down in
    the column PAD_REACH either side of there and within their opening
    across it (its width and TIP_PINCH_MARGIN each side), stop
    TIP_PINCH_DEPTH below the column's highest point (at mid-height for a
    low one, ``placement``'s rule) or a pad band under its widest section
    if that is lower, and meet what lies within PAD_BAND of that height.
    The box spans the table to the top that puts the pads there and,
    across, the points they meet, centred on them; along, the column's
    points. A fitted box stands for the object's body, its footprint
    bounds all of it; neither is what the pads meet when the object
    narrows, widens or stops under them, and a box wider than that leaves
    the pads short of it, a narrower one drives them into it. None when
    the pads would meet fewer than PAD_MIN_POINTS points on a side, or
    when they cannot get under the widest section (it is lower than
    PAD_LOWEST: a thin rod)."""
    height, width, length = dims
    X_PM = X_MP.inverse()
    p = (X_PM.rotation().matrix() @ np.asarray(surface_M, float).T).T
    p += X_PM.translation()
    bottom = -0.5 * height
    column = p[
        (np.abs(p[:, 2] - along) <= PAD_REACH)
        & (np.abs(p[:, 1]) <= 0.5 * width + TIP_PINCH_MARGIN)
        & (p[:, 0] >= bottom)
    ]
    if len(column) == 0:
        return None
    top = float(column[:, 0].max())
    pads = top - min(TIP_PINCH_DEPTH, 0.5 * (top - bottom))
    widest = _widest_height(column, bottom, top)
    if widest is not None:
        if widest < bottom + PAD_LOWEST:
            return None
        pads = max(min(pads, widest - PAD_BAND), bottom + PAD_LOWEST)
    met = column[np.abs(column[:, 0] - pads) <= PAD_BAND]
    if min(np.sum(met[:, 1] <= 0), np.sum(met[:, 1] >= 0)) < PAD_MIN_POINTS:
        return None
    y0, y1 = float(met[:, 1].min()), float(met[:, 1].max())
    z0, z1 = (float(f(column[:, 2] - along)) for f in (np.min, np.max))
    # The box whose top puts the pads there (``placement``'s rule).
    top = pads + min(TIP_PINCH_DEPTH, pads - bottom)
    centre_P = np.array([0.5 * (bottom + top), 0.5 * (y0 + y1), along])
    X_MS = X_MP.multiply(RigidTransform(centre_P))
    if along:
        # The box about the column as far as the object reaches both ways.
        length = max(length - 2 * abs(along), z1 - z0)
    return RigidTransform(X_MP.rotation(), X_MS.translation()), (
        top - bottom,
        y1 - y0,
        length,
    )


def pinch_sites(
    surface_M: np.ndarray,
    X_MP: RigidTransform,
    dims: tuple,
    com_M: np.ndarray | None = None,
) -> list[tuple[str, tuple[RigidTransform, tuple]]]:
    """(suffix, site) of each ``pinch_site`` of the box (X_MP, dims) on
    ``surface_M``: at its centre (suffix ""), and through the centre of
    mass ``com_M`` (in M; " at its centre of mass") when that is COM_SHIFT
    or more from it along its length, where the weight makes no couple
    about the pinch that the pads' grip must hold. Sites the pads would
    not meet are left out."""
    shifts = [("", 0.0)]
    if com_M is not None:
        along = float(X_MP.inverse().multiply(np.asarray(com_M, float))[2])
        if abs(along) >= COM_SHIFT:
            shifts.append((" at its centre of mass", along))
    sites = [(n, pinch_site(surface_M, X_MP, dims, along=a)) for n, a in shifts]
    return [(n, site) for n, site in sites if site is not None]


def _widest_height(column: np.ndarray, bottom: float, top: float) -> float | None:
    """The height (P's x) of the column's widest section across the pinch
    (its points' extent along P's y, in slices of half a PAD_BAND), the
    middle of those within WIDEST_TOLERANCE of the widest; None for a
    straight side (that band more than STRAIGHT_SIDE of the column's
    height), where the pads' height does not matter."""
    dz = 0.5 * PAD_BAND
    edges = np.arange(bottom, top + dz, dz)
    widths = []
    for lo in edges[:-1]:
        y = column[(column[:, 0] >= lo) & (column[:, 0] < lo + dz), 1]
        widths.append(float(y.max() - y.min()) if len(y) >= 2 else 0.0)
    widths = np.array(widths)
    band = np.flatnonzero(widths >= widths.max() - WIDEST_TOLERANCE)
    if (band[-1] - band[0] + 1) * dz > STRAIGHT_SIDE * (top - bottom):
        return None
    return float(edges[band].mean() + 0.5 * dz)


def present_tip_pinch(
    points_M: np.ndarray,
    up_M: np.ndarray,
    fits: dict | None = None,
    surface_M: np.ndarray | None = None,
    com_M: np.ndarray | None = None,
) -> list[tuple[str, MeshPresentation]]:
    """The object of ``points_M`` in the rest whose up in M is ``up_M``,
    presented to the tip pinch on the table (its support and plane are set
    by ``candidates.on_the_table``) as each box that suits
    (``takes_tip_pinch``), with its name: "footprint" (``footprint_box``)
    and "box fit" (``fitted_box_upright`` of ``fits["box"]``, when given).
    ``fits``: the shape fits they are reported with. ``surface_M``: the
    object's surface points, where given each box is the one the pads meet
    (``pinch_sites``: with its centre of mass ``com_M`` too, each box is
    also pinched through it, "... at its centre of mass")."""
    fits = dict(fits or {})
    boxes = [("footprint", footprint_box(points_M, up_M))]
    if "box" in fits:
        boxes.append(("box fit", fitted_box_upright(fits["box"], up_M)))
    if surface_M is not None:
        boxes = [
            (name + suffix, site)
            for name, box in boxes
            if box is not None
            for suffix, site in pinch_sites(surface_M, *box, com_M)
        ]
    out = []
    for name, shown in boxes:
        if shown is None or not takes_tip_pinch(shown[1]):
            continue
        X_MP, dims = shown
        fit = PrimitiveFit(
            "box",
            FlatBox(size=dims, X_WP=X_MP),
            fits,
            "",
            f"the box of its {name} on the table, pinched at the tips",
        )
        out.append(
            (
                name,
                MeshPresentation(
                    FlatBox(size=dims),
                    X_MP.inverse(),
                    SupportSpec(kind="table"),
                    "from the top",
                    fit,
                ),
            )
        )
    return out
