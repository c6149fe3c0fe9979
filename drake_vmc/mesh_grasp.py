"""Grasp any object given as a mesh: fit its primitive, plan on it,
validate on the mesh.

``grasp_mesh(path)`` samples the mesh's surface, fits a primitive
(``fitting.fit_primitive``), plans the primitive's grasp and validates the
plan on the mesh itself (non-convex, rigid hydroelastic). The object is
presented with its fitted primitive where the planned primitive is put (the
mesh at X_PO = X_MP⁻¹, M the mesh's frame, so that the plan's primitive and
the fitted one coincide), the right way up (``present_mesh``): in the
orientation of its most probable stable resting pose on a plane (trimesh's
``compute_stable_poses``), turned about the vertical. A cylinder that lies
in that pose is presented lying, on end cradles, and wrapped from the top
where its centre of mass projects on the fitted axis, the side the fingers
wrap the one with less protruding from it (``_fingers_side_worse``);
one that stands, standing on its table; a large box on edge, pinched at its
top edge from above (``_present_box``); others (a box, which the pinch
takes on edge, or a cylinder resting at 30-60 degrees) as the grasp places
its primitive, on its support. An open container that no primitive fits as
a whole (a bowl) is pinched by its rim (``rim``, ``present_object``).
"""

from __future__ import annotations

import dataclasses
import functools

import numpy as np
from pydrake.common.eigen_geometry import AngleAxis
from pydrake.math import RigidTransform, RotationMatrix

from drake_vmc.fitting import (
    FitError,
    PrimitiveFit,
    ShapeFit,
    fit_primitive,
    planning_primitive,
    sample_surface,
)
from drake_vmc.grasps import GraspParams, GraspType
from drake_vmc.objects import MeshObject, ObjectError
from drake_vmc.placement import default_X_PH
from drake_vmc.plan import GraspPlan
from drake_vmc.planner import plan_grasp
from drake_vmc.primitives import Cylinder, FlatBox, Primitive, Sphere
from drake_vmc.rim import RIM_BOX_LENGTH, fit_rim, rim_box_pose
from drake_vmc.scenario import (
    PrimitiveSpec,
    SupportSpec,
    ValidationConfig,
    ValidationScenario,
)
from drake_vmc.station import (
    LYING_WITHIN_DEG,
    TOP_PINCH_SUPPORT,
    primitive_orientation,
    resting_turn,
    takes_top_pinch,
    thumb_pad,
    thumb_pad_y,
)
from drake_vmc.trial import object_spec, validate_grasp
from drake_vmc.verdict import GraspOutcome

# The wrap from the top takes a lying cylinder of at most this radius (m)
# and at least this length (m): measured, r 1-2.5 cm held and r 3-3.5 cm
# slipped 12-14 mm (the fingers close less than half around them); a 10 cm
# cylinder held, and under an 8.9 cm bunny and a 9.2 cm piece the end
# cradles were in the hand's way. Out of that range a lying object goes to
# its sphere fit when that is graspable.
LYING_MAX_RADIUS = 0.0275
LYING_MIN_LENGTH = 0.10

# Surface samples for the fit (uniform by area, seeded).
FIT_SAMPLES = 3000


def fit_mesh(path: str, *, kind: str | None = None, seed: int = 0) -> PrimitiveFit:
    """``fit_primitive`` of FIT_SAMPLES points sampled on the mesh at ``path``
    (in its own frame M)."""
    import trimesh

    try:
        mesh = trimesh.load(str(path), force="mesh")
    except Exception as e:  # noqa: BLE001 - trimesh raises many types
        raise ObjectError(f"object mesh {path!r} could not be read: {e}") from None
    if mesh.is_empty or len(mesh.faces) == 0:
        raise ObjectError(f"object mesh {path!r} has no faces")
    points, normals = sample_surface(mesh, FIT_SAMPLES, seed=seed)
    return fit_primitive(points, normals=normals, kind=kind, seed=seed)


@functools.lru_cache(maxsize=64)
def _mesh(path: str):
    """The mesh at ``path`` (trimesh), read once per process; not to be
    modified."""
    import trimesh

    return trimesh.load(str(path), force="mesh")


@functools.lru_cache(maxsize=256)
def resting_ups(path: str) -> tuple[np.ndarray, ...]:
    """The world's up direction in the mesh's frame M in each stable pose
    of the mesh on a plane, most probable first (trimesh's quasi-static
    ``compute_stable_poses``, uniform density)."""
    import trimesh

    transforms, _ = trimesh.poses.compute_stable_poses(_mesh(path))
    return tuple(np.asarray(T[2, :3], dtype=float) for T in transforms)


def resting_up(path: str) -> np.ndarray:
    """The world's up direction in M in the mesh's most probable stable
    pose (``resting_ups``)."""
    return resting_ups(path)[0]


@dataclasses.dataclass
class MeshPresentation:
    """How a mesh is put before the hand: the primitive to plan on (at the
    origin of its own frame P), the mesh's pose in P and its support."""

    primitive: Primitive
    X_PO: RigidTransform
    support: SupportSpec
    # "lying", "standing", "upright" (a ball), "from the top" (a box) or
    # "as planned" (see present_mesh).
    how: str
    # The fit it presents: the given one, or its sphere when a cylinder
    # would lie out of the top wrap's range.
    fit: PrimitiveFit | None = None
    # The plan on ``primitive`` when the presentation needed it (the pinch
    # from the top hangs the object under the thumb's planned pad).
    plan: GraspPlan | None = None
    # The primitive's pose in W when the presentation sets it (a rim's
    # box leans with the wall); None: the grasp's placement.
    X_WP: RigidTransform | None = None


def _up_in_P(primitive: Primitive, g: GraspType, lying: bool = False) -> np.ndarray:
    """The world's up direction in the frame of ``primitive`` as grasp ``g``
    puts it (``station.primitive_orientation``)."""
    X_PH = default_X_PH(primitive, g, GraspParams.default(g))
    return primitive_orientation(g, X_PH, lying).inverse() @ [0.0, 0.0, 1.0]


def _about_z(angle: float) -> RigidTransform:
    return RigidTransform(RotationMatrix.MakeZRotation(angle), np.zeros(3))


def present_mesh(path: str, fit: PrimitiveFit) -> MeshPresentation:
    """The presentation of the mesh at ``path`` with its fitted primitive
    (see the module docstring). The fitted primitive's frame is free up to
    its symmetries (a cylinder's turn about its axis and its flip, a
    sphere's any turn); they are chosen so that the mesh comes out with
    its resting pose's up direction up: for a lying cylinder about its
    axis, for a standing one along it, for a ball exactly. A cylinder that
    would lie outside the top wrap's range (``LYING_MAX_RADIUS``,
    ``LYING_MIN_LENGTH``) is presented as its sphere fit when that is
    graspable, else stood on its end when it stands so (``_stood_up``)."""
    shown = _present(path, fit)
    prim = fit.primitive
    if shown.how == "lying" and (
        prim.radius > LYING_MAX_RADIUS or prim.length < LYING_MIN_LENGTH
    ):
        ball = fit.fits.get("sphere")
        if ball is not None and ball.graspable:
            alt = dataclasses.replace(
                fit,
                kind="sphere",
                primitive=ball.primitive,
                runner_up="cylinder",
                reason=f"{fit.reason}; presented as its sphere fit (lying out "
                "of the top wrap's range)",
            )
            return _present(path, alt)
        standing = _stood_up(path, fit)
        if standing is not None:
            return standing
    return shown


def _stands(path: str, m: MeshPresentation, grasp_type: GraspType) -> bool:
    """Whether the mesh presented as ``m`` stays put on its support, no
    robot near (it turns less than TOPPLE_TURN_DEG in TOPPLE_CHECK_TIME)."""
    scenario = ValidationScenario(
        primitive=PrimitiveSpec.of(m.primitive),
        grasp_type=grasp_type.value,
        object=object_spec(MeshObject(path=str(path)), m.X_PO),
        support=m.support,
    )
    return resting_turn(scenario, m.primitive, TOPPLE_CHECK_TIME) < TOPPLE_TURN_DEG


def _stood_up(path: str, fit: PrimitiveFit) -> MeshPresentation | None:
    """A cylinder that lies out of the top wrap's range, stood on its end:
    in the most probable of its stable poses with the fitted axis within
    LYING_WITHIN_DEG of vertical in which it stands (``_stands``), wrapped
    from the side on its table; None when it stands in none. Hexagonal
    bars 15 cm long, fitted r 3.1 and 3.3 cm, slipped 13 and 17 mm lying
    and were held standing (3.9 and 3.0 mm); of E5's random pieces, a
    thick one pushed along its cradles is held standing, and a short one
    whose cradles were in the hand's way stands, is knocked over by the
    approaching hand and is wrapped where it fell."""
    X_MP = fit.primitive.X_WP
    primitive = planning_primitive(
        dataclasses.replace(fit.primitive, X_WP=RigidTransform())
    )
    axis_M = X_MP.rotation().col(2)
    for up in resting_ups(path):
        along = float(up @ axis_M)
        if abs(along) < np.cos(np.radians(LYING_WITHIN_DEG)):
            continue
        m = _standing(primitive, X_MP, along, fit)
        if _stands(path, m, GraspType.MEDIUM_WRAP):
            return m
    return None


def _standing(
    primitive: Primitive, X_MP: RigidTransform, along: float, fit: PrimitiveFit
) -> MeshPresentation:
    """The cylinder standing on its table, the primitive's axis up along the
    rest's up (``along``: the up's component on the fitted axis; flipped
    when negative)."""
    flip = RigidTransform(RotationMatrix.MakeXRotation(np.pi), np.zeros(3))
    X_MP2 = X_MP if along > 0 else X_MP @ flip
    return MeshPresentation(primitive, X_MP2.inverse(), SupportSpec(), "standing", fit)


# m; the wrap's fingers span about 9 cm along a cylinder: a grasp moved
# towards the centre of mass keeps them this far inside the fitted ends.
WRAP_HALF_SPAN = 0.05


@functools.lru_cache(maxsize=256)
def _com(path: str) -> np.ndarray:
    """The mesh's centre of mass in its frame M (uniform density, as the
    trial's inertia)."""
    return np.asarray(_mesh(path).center_mass, dtype=float)


def _axial_shift_to_com(path: str, X_MP: RigidTransform, length: float) -> float:
    """How far (m) along the fitted cylinder's axis its centre of mass lies
    from the cylinder's centre, clamped so that the wrap stays
    WRAP_HALF_SPAN inside the fitted ends. A lying object held off its
    centre of mass turns in the hand as it is lifted: a 33 cm hammer
    wrapped at its handle's middle, 2.2 cm from its centre of mass, turned
    16 degrees and slipped 11 mm."""
    s = float((X_MP.inverse() @ _com(path))[2])
    reach = max(0.5 * length - WRAP_HALF_SPAN, 0.0)
    return float(np.clip(s, -reach, reach))


# An object fitted as a ball whose horizontal extent is longer than this
# many times its width is turned about the vertical (see
# _long_side_along_fingers) ...
ELONGATED_RATIO = 1.3
# ... and so is one as wide as long (within SQUARE_RATIO) along its
# principal axes whose diagonal is SQUARE_DIAGONAL_RATIO times its width or
# more (a square section; 1.41 sharp-cornered, 1.18 for an 8.7 cm square
# rounded by 2.5 cm; a ball's is 1).
SQUARE_RATIO = 1.1
SQUARE_DIAGONAL_RATIO = 1.15
# m; ... when its ball is larger than the largest planning sphere: the 5 cm
# cubes (3.2 cm balls) are held square to the hand as well, and seen
# corner-on by a camera they were fitted as nothing graspable.
SQUARE_MIN_RADIUS = 0.045


def _long_side_along_fingers(
    path: str, X_PO: RigidTransform, ball: Primitive, up_P: np.ndarray
) -> RigidTransform:
    """X_PO turned about the vertical through the ball's centre so that an
    elongated object (its hull's horizontal extent ELONGATED_RATIO times
    its width or more) points its long side along the fingers (the hand's
    z, wrist to fingertips, in the horizontal plane): the four fingers,
    side by side across it, then close on its narrow girth. A lemon, 6.8 by
    4 cm, fitted as a 2.3 cm ball, lying across the fingers was knocked off
    its cradle by the outer fingers (its ends reach 3.4 cm from the centre)
    and dropped; turned 60-120 degrees from there it was held. An object
    of square section (SQUARE_RATIO, SQUARE_DIAGONAL_RATIO) points its diagonal along
    the fingers when its ball is larger than SQUARE_MIN_RADIUS: a toy cube
    8.7 cm square, fitted as a 5.2 cm ball, square to the hand was
    dropped, turned 45 degrees it was held, and the 5 cm cubes are held
    either way. (The longest extent along the fingers for
    every object lost a duck and a toy prism, elongated 1.2-1.4 times
    along their principal axes, whose head or corners then met the
    approaching hand.)"""

    up = up_P / np.linalg.norm(up_P)
    V = _mesh(path).convex_hull.vertices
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
    z_H = (
        default_X_PH(
            ball, GraspType.POWER_SPHERE, GraspParams.default(GraspType.POWER_SPHERE)
        )
        .rotation()
        .matrix()[:, 2]
    )
    target = np.array([z_H @ e1, z_H @ e2])
    # The long axis is a line: turn it by the smaller angle onto the target.
    angle = np.arctan2(a[0] * target[1] - a[1] * target[0], a @ target)
    if angle > np.pi / 2:
        angle -= np.pi
    elif angle < -np.pi / 2:
        angle += np.pi
    R = RotationMatrix(AngleAxis(angle, up))
    return RigidTransform(R, np.zeros(3)) @ X_PO


# deg; a presentation whose object turns more than this on its support in
# TOPPLE_CHECK_TIME s, with no robot near, does not stand. (A mesh settles
# a few degrees from its computed resting pose: a random piece stood on
# end came to rest at 5.7 degrees and was held standing; what topples, as
# the paddle on its long side, turns 30 degrees and more. At 5 degrees in
# 0.3 s, the first choice, the same E5 boxes stood and fell.)
TOPPLE_TURN_DEG = 10.0
TOPPLE_CHECK_TIME = 0.6


def _hung_under_thumb(path: str, m: MeshPresentation) -> MeshPresentation:
    """``m`` with the object slid along the box's top edge (P's y) so that
    its centre of mass is under the pad of the thumb (``station.thumb_pad_y``),
    about which a box pinched from the top swings as it leaves its
    pedestal."""
    plan = plan_grasp(m.primitive, GraspType.LATERAL_PINCH)
    com_P = m.X_PO @ _com(path)
    X_PO = RigidTransform([0.0, thumb_pad_y(plan) - float(com_P[1]), 0.0]) @ m.X_PO
    return dataclasses.replace(m, X_PO=X_PO, plan=plan)


def _present_box(path: str, fit: PrimitiveFit) -> MeshPresentation:
    """A box as the pinch takes it. One large enough
    (``station.takes_top_pinch``): on edge on a pedestal, its longer side
    horizontal, pinched at its top edge from above, if it stands so
    (``station.resting_turn``). Otherwise as the side pinch
    places it (on edge, its y up, the hand at its -z edge) in the fitted
    frame; if the object does not stand so (a fitted box is only an
    approximation of the object's edge), the frame turned a quarter about
    the thin axis, when the object stands that way. A 25 cm paddle, fitted
    as a box 2.8 cm by 24.6 cm, toppled 32 degrees off its pedestal
    standing on its long side and was held standing on its end. (Turned
    always, to pinch the edge nearer the centre of mass, a domino and a
    Jenga block that stood and were held as fitted stood on end and were
    lost.)"""

    def shown(X_MP: RigidTransform, size, how: str, support: str = "auto"):
        primitive = dataclasses.replace(fit.primitive, size=size, X_WP=RigidTransform())
        return MeshPresentation(
            primitive, X_MP.inverse(), SupportSpec(kind=support), how, fit
        )

    def stands(m: MeshPresentation) -> bool:
        return _stands(path, m, GraspType.LATERAL_PINCH)

    X_MP, size = fit.primitive.X_WP, fit.primitive.size
    quarter = RigidTransform(RotationMatrix.MakeXRotation(np.pi / 2), np.zeros(3))
    turned_size = (size[0], size[2], size[1])
    if takes_top_pinch(size):
        # From the top the box's y is horizontal: its longer side.
        X_top, size_top = (
            (X_MP, size) if size[1] >= size[2] else (X_MP @ quarter, turned_size)
        )
        top = _hung_under_thumb(
            path, shown(X_top, size_top, "from the top", TOP_PINCH_SUPPORT)
        )
        if stands(top):
            return top
    plain = shown(X_MP, size, "as planned")
    if stands(plain):
        return plain
    turned = shown(X_MP @ quarter, turned_size, "as planned")
    return turned if stands(turned) else plain


def _present(path: str, fit: PrimitiveFit) -> MeshPresentation:
    X_MP = fit.primitive.X_WP
    primitive = planning_primitive(
        dataclasses.replace(fit.primitive, X_WP=RigidTransform())
    )
    if isinstance(fit.primitive, FlatBox):
        return _present_box(path, fit)
    plain = MeshPresentation(
        primitive, X_MP.inverse(), SupportSpec(), "as planned", fit
    )
    if not isinstance(fit.primitive, (Cylinder, Sphere)):
        return plain
    up_P = X_MP.rotation().inverse() @ resting_up(path)  # the rest's up, in P
    if isinstance(fit.primitive, Sphere):
        want = _up_in_P(primitive, GraspType.POWER_SPHERE)
        R = RotationMatrix.MakeFromOneVector(up_P, 2)
        R_want = RotationMatrix.MakeFromOneVector(want, 2)
        X_MP2 = X_MP @ RigidTransform(R @ R_want.inverse(), np.zeros(3))
        X_PO = _long_side_along_fingers(path, X_MP2.inverse(), primitive, want)
        return MeshPresentation(primitive, X_PO, SupportSpec(), "upright", fit)
    along = float(up_P[2])
    if abs(along) > np.cos(np.radians(LYING_WITHIN_DEG)):
        return _standing(primitive, X_MP, along, fit)
    if abs(along) > np.sin(np.radians(LYING_WITHIN_DEG)):
        return plain
    # Lying: turn the primitive's frame about its axis so that the up of
    # the lying presentation (station: the wrap from the top) is the rest's,
    # and slide it along the axis to the centre of mass.
    u = _up_in_P(primitive, GraspType.MEDIUM_WRAP, lying=True)
    theta = np.arctan2(up_P[1], up_P[0]) - np.arctan2(u[1], u[0])
    # Slid by s, the primitive is shortened by 2|s|: its far end stays at
    # the fitted one, and the end cradles (station.end_cradles) under the
    # object.
    shift = _axial_shift_to_com(path, X_MP, fit.primitive.length)
    X_MP2 = X_MP @ _about_z(theta) @ RigidTransform([0.0, 0.0, shift])
    primitive = dataclasses.replace(
        primitive, length=fit.primitive.length - 2.0 * abs(shift)
    )
    if _fingers_side_worse(path, X_MP2, primitive):
        X_MP2 = X_MP2 @ RigidTransform(RotationMatrix(AngleAxis(np.pi, u)), [0, 0, 0])
    return MeshPresentation(
        primitive, X_MP2.inverse(), SupportSpec(kind="lying"), "lying", fit
    )


# A lying cylinder's top wrap is not symmetric about the vertical: the
# fingers come down over one side of it from the top (their middle
# phalanges 120-140 degrees round the axis from the top, their tips under
# it), the thumb up the other from below. Material standing off the fitted
# cylinder by more than PROTRUSION_DEPTH (m), above the axis and within
# WRAP_HALF_SPAN of the wrap, on the fingers' side is what they land on
# instead of the cylinder; a side counts as having more of it when it has
# PROTRUSION_IMBALANCE more of the surface (a fraction of the whole; the
# random pieces' near-symmetric flanges are 0.2 % apart).
PROTRUSION_DEPTH = 0.01
PROTRUSION_IMBALANCE = 0.01
PROTRUSION_SAMPLES = 20000


def fingers_side(primitive: Cylinder) -> np.ndarray:
    """The level direction across a lying cylinder's axis, in its frame P,
    towards the side its top wrap's fingers come down (the hand's
    wrist-to-fingertips direction; the thumb comes up the other side)."""
    g = GraspType.MEDIUM_WRAP
    up = _up_in_P(primitive, g, lying=True)
    d = default_X_PH(primitive, g, GraspParams.default(g)).rotation().col(2)
    side = d - d[2] * np.array([0.0, 0.0, 1.0]) - (d @ up) * up
    return side / np.linalg.norm(side)


def _fingers_side_worse(path: str, X_MP: RigidTransform, primitive: Cylinder) -> bool:
    """Whether the lying presentation X_MP (the planning cylinder's frame P
    in the mesh's frame M) is better turned half round the vertical: when
    more material protrudes above the axis on the fingers' side than on
    the thumb's (PROTRUSION_DEPTH), or, the sides even, when the centre of
    mass is off the axis towards the thumb.

    Measured (a choice the published method leaves open; strict verdict):
    two random E5 pieces of a rod between slabs as tall as it: with more
    slab on the fingers' side one slipped 15 mm (turned: held, 8.3 mm;
    7.9 mm at a 4x finer step; over six seeds of the surface sampling, so
    six slightly different fits, held in 5 as the rule turns it and in
    none turned the other way) and the other was pushed off its cradles
    (turned: held, 2.0 mm). The even case: a hammer, its centre of mass
    5.9 mm off its fitted handle, was held (3.1 mm) with it on the
    fingers' side and slipped 10.8 mm on the thumb's; a rod with a 3 cm
    flange along its foot (below the axis, where the thumb comes up) was
    held (0.6 mm) with the flange, and its centre of mass, on the fingers'
    side and was pushed away with them on the thumb's. The other five
    lying E5 objects are held either way."""
    up = _up_in_P(primitive, GraspType.MEDIUM_WRAP, lying=True)
    side = fingers_side(primitive)
    X_PM = X_MP.inverse()
    pts, _ = sample_surface(_mesh(path), PROTRUSION_SAMPLES, seed=0)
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
    return bool((X_PM @ _com(path)) @ side < 0)


# Surface samples for the rim (its top band is a few millimetres).
RIM_SAMPLES = 12000


def _present_rim(path: str, whole: FitError) -> MeshPresentation | None:
    """The mesh pinched by its rim from the top (``rim``), resting opening
    up on a pedestal, the thumb inside; None when it has no rim to pinch
    in any of its stable poses.
    ``whole`` is why no primitive fits the whole object (its fits are
    kept in the report)."""
    mesh = _mesh(path)
    points, normals = sample_surface(mesh, RIM_SAMPLES, seed=0)
    # Turned opening up: the most probable stable pose that has its rim on
    # top (a steep bowl rests upside down more often than upright).
    found = next(
        (
            r
            for r in (fit_rim(points, normals, up) for up in resting_ups(path))
            if r is not None
        ),
        None,
    )
    if found is None:
        return None
    g = GraspType.LATERAL_PINCH
    box = FlatBox(size=(max(found.thickness, 0.002), RIM_BOX_LENGTH, found.pinch_depth))
    plan = plan_grasp(box, g)
    R_WP = primitive_orientation(g, plan.X_PH, False, TOP_PINCH_SUPPORT)
    up_z = 1.0 if R_WP.matrix()[2, 2] > 0 else -1.0  # P's z up or down
    pad = thumb_pad(plan)
    p_PQ = np.array([0.0, pad[1], 0.5 * up_z * box.size[2]])
    thumb_side = float(pad[0])
    support = SupportSpec(kind=TOP_PINCH_SUPPORT)
    xy = support.primitive_position
    # The rim's top at the height that puts the object's bottom on the
    # support's.
    p_WQ = np.array([xy[0], xy[1], support.height + found.height])
    X_WP, X_WO = rim_box_pose(found, R_WP, p_PQ, p_WQ, thumb_side)
    X_PO = X_WP.inverse() @ X_WO
    X_MP = X_PO.inverse()
    shape = ShapeFit(
        kind="box",
        primitive=dataclasses.replace(box, X_WP=X_MP),
        size=0.5 * box.size[0],
        centre=X_MP.translation(),
        rms=found.roundness,
        median=found.roundness,
        inlier_fraction=found.inlier_fraction,
        score=found.roundness / found.radius,
        graspable=True,
    )
    # The rim's box is the fit chosen ("box"); the whole object's box fit
    # stays in the report as "whole_box".
    fits = {k: f for k, f in whole.fits.items() if k != "box"}
    if "box" in whole.fits:
        fits["whole_box"] = whole.fits["box"]
    fit = PrimitiveFit(
        "box",
        shape.primitive,
        {**fits, "box": shape},
        "",
        f"{whole}; its rim (radius {found.radius * 100:.1f} cm, wall "
        f"{found.thickness * 1e3:.1f} mm leaning {np.degrees(found.lean):.0f} "
        f"degrees) fitted as a box {box.size[0] * 1e3:.1f} mm thick",
    )
    return MeshPresentation(box, X_PO, support, "by its rim", fit, plan=plan, X_WP=X_WP)


def present_object(
    path: str, *, kind: str | None = None, seed: int = 0
) -> MeshPresentation:
    """The mesh's fitted primitive and its presentation (``fit_mesh``,
    ``present_mesh``); an object that no graspable primitive fits as a
    whole is pinched by its rim when it is an open container
    (``_present_rim``). Raises FitError otherwise."""
    try:
        fit = fit_mesh(path, kind=kind, seed=seed)
    except FitError as e:
        shown = _present_rim(str(path), e) if kind is None and e.fits else None
        if shown is None:
            raise
        return shown
    return present_mesh(str(path), fit)


@dataclasses.dataclass
class MeshGrasp:
    fit: PrimitiveFit
    plan: GraspPlan
    outcome: GraspOutcome
    presentation: MeshPresentation | None = None


def grasp_mesh(
    path: str,
    *,
    mass: float | None = None,
    kind: str | None = None,
    config: ValidationConfig | None = None,
    meshcat=None,
    seed: int = 0,
    collision: str = "mesh",
) -> MeshGrasp:
    """Fits, plans and validates a grasp of the mesh at ``path`` (``mass``
    None: the validation's density x its volume; ``kind`` forces the
    primitive; ``collision`` "hull" validates on its convex hull instead of
    the mesh itself). Raises FitError when no graspable primitive fits it
    and it has no rim to pinch (``present_object``)."""
    shown = present_object(path, kind=kind, seed=seed)
    plan = shown.plan or plan_grasp(shown.primitive)
    outcome = validate_grasp(
        plan,
        MeshObject(path=str(path), mass=mass, collision=collision),
        X_PO=shown.X_PO,
        X_WP=shown.X_WP,
        config=config,
        support=shown.support,
        meshcat=meshcat,
    )
    return MeshGrasp(fit=shown.fit, plan=plan, outcome=outcome, presentation=shown)
