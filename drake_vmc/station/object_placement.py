"""Where a trial puts things: the hand's orientation for each grasp, the
direction it approaches from, the planned primitive, the real object and
the fixture under it (``place_object``).

Frames (the package key): W world, H the hand base, P the primitive the
grasp was planned on, O the real object.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from pydrake.geometry import Box, Convex, Mesh
from pydrake.geometry import Cylinder as CylinderShape
from pydrake.math import RigidTransform, RotationMatrix

from drake_vmc.common.grasps import GraspType
from drake_vmc.common.primitives import Cylinder, FlatBox, Primitive, primitive_shape
from drake_vmc.station.fixtures import (
    CradlePost,
    EdgePedestal,
    EndCradles,
    FacePedestal,
    Pedestal,
    Table,
    TiltedPost,
)
from drake_vmc.station.real_objects import (
    half_extents_W,
    hull_underside,
    hull_vertices_W,
    lowest_point,
)
from drake_vmc.station.scenario import SupportSpec, ValidationConfig, ValidationScenario
from drake_vmc.vmc.placement import hand_extent_below, preshape_vector

# The support each grasp's object rests on (scenario support kind "auto").
SUPPORT_FOR_GRASP = {
    GraspType.MEDIUM_WRAP: "table",
    GraspType.POWER_SPHERE: "post",
    GraspType.LATERAL_PINCH: "pedestal",
    GraspType.TIP_PINCH: "table",
}

# The support under the object when the pose estimate, not the object, is
# off (``estimate_off_by``): a hand turned about the object reaches below
# its base (the wrap's little finger, a tilted pinch's curled fingers),
# which a table under the object fills; a pedestal narrower than the
# object leaves room there. The sphere keeps its cradle post, and the tip
# pinch its table: its pads come down to the support by design.
ESTIMATE_SUPPORT_FOR_GRASP = {
    **SUPPORT_FOR_GRASP,
    GraspType.MEDIUM_WRAP: "pedestal",
    GraspType.LATERAL_PINCH: "pedestal",
}

# The direction in which the hand moves to its grasp pose, in the hand base
# frame H (a choice; the published setup approached the wrap and the pinch
# from the side and the sphere from the top). Wrap and pinch: forwards along
# the fingers (H's z), so that the object enters the open hand between the
# finger plane and the abducted thumb, turned away from the object's side
# so that the gap closes only at the grasp (straight along the fingers the
# index rubs along a box's face all the way; along the palm normal the
# abducted thumb sweeps through the object). Power sphere: down the palm
# normal, tilted towards the fingers so that the ball clears the hand
# until the grasp. Tip pinch: straight down the palm normal, the box
# entering between the open tips from above.
APPROACH_H = {
    GraspType.MEDIUM_WRAP: np.array([0.0, -0.5, 1.0]),
    GraspType.POWER_SPHERE: np.array([0.0, -1.0, 0.2]),
    GraspType.LATERAL_PINCH: np.array([0.2, 0.0, 1.0]),
    GraspType.TIP_PINCH: np.array([0.0, -1.0, 0.0]),
}

# Waypoints of the approach path solved by IK (the joint path between them
# is a shape-preserving cubic; it stays within 1 mm of the straight line
# over the 12 cm approach, tests/test_approach.py).
APPROACH_WAYPOINTS = 7


def approach_direction_H(grasp_type: GraspType, config: ValidationConfig) -> np.ndarray:
    """The unit direction (in H) in which the hand moves to the grasp."""
    d = np.asarray(config.approach_direction or APPROACH_H[grasp_type], dtype=float)
    return d / np.linalg.norm(d)


def hand_orientation(
    grasp_type: GraspType, lying: bool = False, top: bool = False, flat: bool = False
) -> RotationMatrix:
    """R_WH: the hand base's orientation in world for each grasp.

    Fingers (H's z) point away from the robot (+x); medium wrap: side grasp,
    thumb up (H's x = +z), palm facing +y; power sphere, lateral pinch and
    the wrap of a ``lying`` cylinder (from the top, the cylinder's axis
    along y): palm down (H's y = +z), thumb side +y. The lateral pinch
    from the ``top`` (a box's top edge, ``TOP_PINCH_SUPPORT``): fingers
    down, thumb side +x; of a ``flat`` box (lying on a pedestal,
    ``FLAT_PINCH_SUPPORT``): the side pinch rolled a quarter about the
    fingers, thumb up (H's x = +z), so that the thumb presses on the box's
    top and the index's side under its overhanging edge.
    """
    if (top or flat) and grasp_type is not GraspType.LATERAL_PINCH:
        raise ValueError(
            "only the lateral pinch takes its box from the top or lying flat, "
            f"got {grasp_type.value}"
        )
    if top:
        x, y, z = [1, 0, 0], [0, -1, 0], [0, 0, -1]
    elif flat or (grasp_type is GraspType.MEDIUM_WRAP and not lying):
        x, y, z = [0, 0, 1], [0, -1, 0], [1, 0, 0]
    else:
        x, y, z = [0, 1, 0], [0, 0, 1], [1, 0, 0]
    return RotationMatrix(np.array([x, y, z], dtype=float).T)


def primitive_orientation(
    grasp_type: GraspType,
    X_PH: RigidTransform,
    lying: bool = False,
    support: str = "",
) -> RotationMatrix:
    """R_WP: the orientation in which a grasp puts its primitive, so that
    the hand at X_PH has ``hand_orientation`` (from the top on the
    ``TOP_PINCH_SUPPORT``)."""
    R = hand_orientation(
        grasp_type,
        lying,
        support == TOP_PINCH_SUPPORT,
        support == FLAT_PINCH_SUPPORT,
    )
    return R @ X_PH.rotation().inverse()


# The support on which the lateral pinch takes the box's top edge from
# above (its in-plane y horizontal, z down), the box on edge on a pedestal:
# pinched at its top edge a box hangs under the grip, at its side edge (the
# side pinch of the published method) its centre of mass is half its
# length out (see TOP_PINCH_MIN_HEIGHT).
TOP_PINCH_SUPPORT = "pedestal_top"
# The support on which a flat box lies on its broad face, on a pedestal
# narrower than it (the published evaluation's "flat objects on raised
# surfaces"), pinched at its overhanging edge: a box too thin or too wide
# to stand on edge lies flat, and a lying box always stands.
FLAT_PINCH_SUPPORT = "pedestal_flat"
PINCH_SUPPORTS = (TOP_PINCH_SUPPORT, FLAT_PINCH_SUPPORT)
# The grasps each fixture is made for: the room it leaves the fingers. A
# post's cradle holds a ball under its equator, the fingers close over its
# top; the lying cylinder's end cradles leave its middle to the wrap from
# the top; a narrow pedestal leaves a box's sides to the pinch, or a
# ball's upper half to the power sphere; the pinch's pedestals leave an
# edge. The table and a free stand take any grasp (``fixture_takes``).
FIXTURE_GRASPS = {
    "post": (GraspType.POWER_SPHERE,),
    "lying": (GraspType.MEDIUM_WRAP,),
    "pedestal": (GraspType.POWER_SPHERE, GraspType.LATERAL_PINCH),
    TOP_PINCH_SUPPORT: (GraspType.LATERAL_PINCH,),
    FLAT_PINCH_SUPPORT: (GraspType.LATERAL_PINCH,),
}


def fixture_takes(kind: str, grasp_type: GraspType) -> bool:
    """Whether the fixture of support ``kind`` leaves room for
    ``grasp_type`` (FIXTURE_GRASPS; any grasp on the table)."""
    return grasp_type in FIXTURE_GRASPS.get(kind, tuple(GraspType))


# A cylinder whose axis is within this many degrees of horizontal lies.
LYING_WITHIN_DEG = 30.0


def is_lying_axis(up_component: float) -> bool:
    """Whether an axis whose unit vector has ``up_component`` along the
    vertical lies (within LYING_WITHIN_DEG of horizontal)."""
    return abs(up_component) < np.sin(np.radians(LYING_WITHIN_DEG))


def is_standing_axis(up_component: float) -> bool:
    """Whether such an axis stands (within LYING_WITHIN_DEG of vertical)."""
    return abs(up_component) > np.cos(np.radians(LYING_WITHIN_DEG))


def is_lying(primitive: Primitive, X_WP: RigidTransform) -> bool:
    """Whether ``primitive`` at X_WP is a cylinder that lies (its axis
    within 30 degrees of horizontal): the wrap then comes from the top, and
    it rests on end cradles. (A flat box lying flat is not taken: the
    pinch takes boxes on edge; pinched flat by its near edge, a plate
    swings out of the grip.)"""
    if not isinstance(primitive, Cylinder):
        return False
    return is_lying_axis(X_WP.rotation().matrix()[2, 2])


# m; a mesh's footprint on its support: its hull's vertices this close to
# its lowest point.
FOOTPRINT_HEIGHT = 0.003

# rad; a cylinder whose axis is further than this from the vertical stands on
# a post tilted with it (on a table it would rest on its rim and fall over).
TILT_FOR_POST = np.radians(1.0)


def _tilted(X_WO: RigidTransform) -> bool:
    return abs(X_WO.rotation().matrix()[2, 2]) < np.cos(TILT_FOR_POST)


# m; the hand's lowest point estimate (its points less their pad radii)
# misses the capsules' ends by up to this much.
_HAND_EXTENT_MARGIN = 0.006


def raise_wrap_above_support(X_WH, X_WP, primitive, g, params, support_top, config):
    """X_WH raised along a vertical cylinder's axis so that the preshaped
    hand clears the support by support_clearance (a wrap of a short
    cylinder, an 8 cm can, put the little finger 1 cm into the table). The
    plan is unchanged by the shift: the virtual mechanism treats the
    cylinder's axis as infinite and its terminals slide along it. The hand
    stays at least 2 cm below the cylinder's top."""
    if g is not GraspType.MEDIUM_WRAP or not isinstance(primitive, Cylinder):
        return X_WH
    axis = X_WP.rotation().matrix()[:, 2]
    if abs(axis[2]) < 0.99:
        return X_WH
    reach = hand_extent_below(preshape_vector(params), X_WH.rotation())
    low = X_WH.translation()[2] - reach - _HAND_EXTENT_MARGIN
    need = support_top + config.support_clearance - low
    if need <= 0:
        return X_WH
    top = X_WP.translation()[2] + 0.5 * primitive.length
    dz = min(need, max(top - 0.02 - X_WH.translation()[2], 0.0))
    return RigidTransform(X_WH.rotation(), X_WH.translation() + [0, 0, dz])


# m; the real object starts this far into its support: a face lying exactly
# on compliant geometry at t = 0 aborts Drake, and much deeper pushes a thin
# box up at t = 0 hard enough to topple it.
SUPPORT_SINK = 2e-5


def rest_on(X_WO: RigidTransform, shape) -> tuple[RigidTransform, float]:
    """(X_WO sunk SUPPORT_SINK into its support, the support's top): a
    support that meets the object's lowest point at X_WO."""
    p = X_WO.translation().copy()
    support_top = p[2] - lowest_point(shape, X_WO.rotation())
    p[2] -= SUPPORT_SINK
    return RigidTransform(X_WO.rotation(), p), support_top


@dataclasses.dataclass
class ObjectPlacement:
    """Where a scenario puts the planned primitive, the object and its
    support."""

    X_WP: RigidTransform
    X_WO: RigidTransform
    # Height of the top of the support (m), its kind and its fixture.
    support_top: float
    support_kind: str
    fixture: object

    @property
    def support_pieces(self) -> list:
        """[(shape, X_WS)] of the fixture."""
        return self.fixture.pieces()


def canonical_primitive_pose(
    scenario: ValidationScenario,
    primitive: Primitive,
    grasp_type: GraspType,
    X_PH: RigidTransform,
) -> RigidTransform:
    """X_WP where the grasp puts its primitive: the hand orientation fixes
    the primitive's, and the primitive rests on the support at the
    support's ``primitive_position``."""
    kind = scenario.support.kind
    R_WP = primitive_orientation(grasp_type, X_PH, kind == "lying", kind)
    xy = scenario.support.primitive_position
    z_P = scenario.support.height + lowest_point(primitive_shape(primitive), R_WP)
    return RigidTransform(R_WP, [xy[0], xy[1], z_P])


def estimate_off_by(
    scenario: ValidationScenario,
    primitive: Primitive,
    grasp_type: GraspType,
    X_PH: RigidTransform,
    X_PO: RigidTransform,
) -> tuple[RigidTransform, SupportSpec]:
    """(X_WP, support) of a pose estimate that is off by ``X_PO``: the real
    object where the grasp's canonical placement puts its primitive, and
    the primitive the plan is made on (what sensing estimated) at
    X_WP_nominal · X_PO⁻¹. The object is at X_PO from the plan's
    primitive, as when the object is moved by it, but it stands on its
    support as placed, and gravity keeps its direction in the object's
    frame: a cylinder turned 30° on a post falls off it before the hand
    comes, while a robot that misjudges an upright cylinder's axis by 30°
    reaches for it turned. The support is ``scenario.support`` with its
    kind settled from the nominal placement ("auto": ESTIMATE_SUPPORT_FOR_
    GRASP, "lying" for a lying primitive), so that an estimate that lies
    does not lay the object down."""
    X_WP = canonical_primitive_pose(scenario, primitive, grasp_type, X_PH)
    kind = scenario.support.kind
    if kind == "auto":
        kind = ESTIMATE_SUPPORT_FOR_GRASP[grasp_type]
        if is_lying(primitive, X_WP):
            kind = "lying"
    support = dataclasses.replace(scenario.support, kind=kind)
    return X_WP @ X_PO.inverse(), support


def place_object(
    scenario: ValidationScenario,
    primitive: Primitive,
    grasp_type: GraspType,
    X_PH: RigidTransform,
    shape,
) -> ObjectPlacement:
    """The planned primitive's pose (``scenario.primitive_pose``, or
    ``canonical_primitive_pose``), the real object (Drake ``shape``) at
    X_WP · X_PO resting on a support that meets its lowest point (so a
    vertical offset raises or lowers the support), and the fixture under
    it (``support.kind``, or the grasp's for "auto")."""
    kind = scenario.support.kind
    if kind in PINCH_SUPPORTS and grasp_type is not GraspType.LATERAL_PINCH:
        raise ValueError(
            f"SupportSpec.kind {kind!r} is for the lateral pinch of a box from "
            f"the top or lying flat; the grasp is {grasp_type.value}"
        )
    X_WP = scenario.get_primitive_pose()
    if X_WP is None:
        X_WP = canonical_primitive_pose(scenario, primitive, grasp_type, X_PH)
    X_rest = X_WP @ scenario.object.get_X_PO()  # resting exactly on the support
    X_WO, support_top = rest_on(X_rest, shape)
    if kind == "auto":
        kind = SUPPORT_FOR_GRASP[grasp_type]
        if is_lying(primitive, X_WP):
            kind = "lying"
    R_WH = X_WP.rotation() @ X_PH.rotation()
    fixture = _fixture(kind, primitive, shape, X_WP, X_rest, X_WO, support_top, R_WH)
    return ObjectPlacement(X_WP, X_WO, support_top, kind, fixture)


def _fixture(kind, primitive, shape, X_WP, X_rest, X_WO, support_top, R_WH):
    """The fixture of ``kind`` under the object (at X_WO, resting at X_rest;
    the hand at the grasp oriented R_WH)."""
    # A mesh's cradles meet its hull's underside.
    is_mesh = isinstance(shape, (Mesh, Convex))
    p = X_WO.translation()
    if kind == FLAT_PINCH_SUPPORT:
        # The palm faces the object along H's -y: H's y points from the
        # object's centre (its hull's bounding box's) towards the fingers.
        if is_mesh:
            V = hull_vertices_W(shape, X_WO)
            p = 0.5 * (V.min(axis=0) + V.max(axis=0))
        half = half_extents_W(shape, X_WO.rotation())
        return EdgePedestal(half, p, support_top, R_WH.matrix()[:, 1])
    # A top pinch's pedestal is narrow across the box's thin axis.
    thin_W = (
        X_WP.rotation().col(primitive.thin_axis)
        if kind == TOP_PINCH_SUPPORT and isinstance(primitive, FlatBox)
        else None
    )
    if kind == "lying" and isinstance(primitive, Cylinder):
        if isinstance(shape, CylinderShape):
            return EndCradles(shape.radius(), shape.length(), X_rest)
        under = hull_underside(shape, X_rest) if is_mesh else None
        return EndCradles(primitive.radius, primitive.length, X_WP, under)
    if kind == "lying" and is_mesh:
        # A lying mesh planned as another shape (a camera's fit of it, say).
        return EndCradles.for_mesh(shape, X_rest, hull_underside(shape, X_rest))
    if kind == "lying":
        raise ValueError(
            "SupportSpec.kind 'lying' holds a lying cylinder or mesh; the "
            f"primitive is a {type(primitive).__name__}"
        )
    if kind == "pedestal" and isinstance(shape, Box):
        return FacePedestal(shape, X_rest)
    if kind == "table" and isinstance(shape, CylinderShape) and _tilted(X_rest):
        return TiltedPost(shape, X_rest)
    if kind == TOP_PINCH_SUPPORT and is_mesh:
        # A mesh stands on its footprint (a bowl on its foot ring): the
        # pedestal is narrower than that, under it.
        V = hull_vertices_W(shape, X_rest)
        foot = V[V[:, 2] < V[:, 2].min() + FOOTPRINT_HEIGHT]
        lo, hi = foot.min(axis=0), foot.max(axis=0)
        centre = np.array([*(0.5 * (lo + hi))[:2], p[2]])
        # (An object on an edge has a footprint of no width: it will not
        # stand, but the pedestal needs one.)
        half = np.maximum(0.5 * (hi - lo), FOOTPRINT_HEIGHT)
        return Pedestal(half, centre, support_top, thin_W)
    return support_fixture(
        kind,
        half_extents_W(shape, X_WO.rotation()),
        p,
        support_top,
        hull_underside(shape, X_rest) if is_mesh and kind == "post" else None,
        thin_W,
    )


def support_fixture(
    kind: str,
    half_extents_W: np.ndarray,
    p_WO: np.ndarray,
    top: float,
    lower_surface=None,
    thin_W: np.ndarray | None = None,
):
    """The fixture of ``kind`` ("post", "pedestal", TOP_PINCH_SUPPORT, or
    else a table) under an object of world-axis ``half_extents_W`` centred
    at ``p_WO`` whose support's top is at ``top``."""
    if kind == "post":
        return CradlePost(half_extents_W, p_WO, top, lower_surface)
    if kind in ("pedestal", *PINCH_SUPPORTS):
        return Pedestal(half_extents_W, p_WO, top, thin_W)
    return Table(p_WO, top)
