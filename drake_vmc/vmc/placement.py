"""Default hand placement relative to the primitive, per grasp type.

Frames (the package key): P the primitive, H the hand base (``rh_forearm``;
the palm faces H's −y, the fingers point along H's +z, the thumb is on H's
+x side). The rules
follow the reference implementation (VMRobotControl.jl), computed from the
primitive's size rather than hard-coded:

- medium wrap: the cylinder axis along H's x; its centre, in H's y–z plane,
  on the circle of radius ``r + clearance`` tangent to the index finger's
  axis line and to the thumb's axis line at the preshape (the cylinder sits
  in the V between index and opposed thumb, ``clearance`` off both axes),
  but no lower than ``KNUCKLE_DROP`` below the index knuckle;
- power sphere: centre at (0, −R − SPHERE_PALM_OFFSET, 0.33) in H, i.e. on
  the palm face below the knuckles;
- lateral pinch: thin axis along H's x, the inner face on the index
  finger's radial side (at the preshape the index capsules touch it, signed
  distance 0: the index starts on its face): centre (0.042 + t, −0.03, z) with
  z = max(0.37, 0.335 + half-height) so that the box clears the palm.
"""

from __future__ import annotations

import functools

import numpy as np
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.plant import MultibodyPlant

from drake_vmc.common.grasps import GraspParams, GraspType
from drake_vmc.common.primitives import Cylinder, FlatBox, Primitive, Sphere
from drake_vmc.common.robots import HAND_JOINT_NAMES, AddShadowHand
from drake_vmc.vmc.hand_points import HAND_POINTS, HandPointKinematics

# m; the reference used r + 0.01. With our pad geometry the middle phalanges
# of a small cylinder's wrap end 8 mm proud of the surface at 0.01, and
# within 5 mm at 0.015 (r = 1.5 cm); from r = 2.5 cm on, every middle
# phalanx ends within 2 mm of its rest depth with either value
# (tests/test_planner.py::test_clearance_choice).
CYLINDER_CLEARANCE = 0.015
# m; the cylinder centre is kept no lower (along H's z) than this below the
# index knuckle, so that small cylinders lie under the proximal phalanges
# instead of deep in the V between thumb and palm.
KNUCKLE_DROP = 0.01
# m; the reference put the sphere's centre R + 0.021 off the hand's y = 0
# plane. Our palm box's front face is at y = −0.022 and its top edge just
# below the sphere's centre height, so that rule started every power-sphere
# trial with the ball 0.5–0.8 mm inside the palm edge (an approach that
# would strike the ball); 0.023 leaves ~1 mm.
SPHERE_PALM_OFFSET = 0.023
# m; a hand placed over a table starts with its preshape's points (less
# their pad radii) this far above it: the station's approach keeps
# ``support_clearance`` (2 mm) from the support, and the points miss the
# capsules' ends by a few millimetres.
TABLE_HAND_CLEARANCE = 0.005
# m; the tip pinch's pads meet the box's sides this far below its top (or
# at its mid-height, when lower): deep enough that the pads press on its side
# faces rather than slide off the top edge, high enough that the object's
# centre of mass (at mid-height for a box) hangs at or below the grip.
TIP_PINCH_DEPTH = 0.025
# m; the hand goes this much lower than that: the closing fingers swing in
# about their knuckles, so their pads meet the sides higher than the
# preshaped tips were, and on the pad's side, above its end. On the tune
# half's tip-pinch plans the closed pads met the sides 1.2-1.3 cm above the
# tips' depth (the thumb's 1.0-1.5), so this puts them at it; a table below
# stops the hand higher (``clear_of_plane``).
TIP_PINCH_RISE = 0.012


def preshape_vector(params: GraspParams) -> np.ndarray:
    """The preshape as a 24-vector in Shadow order (unnamed joints at 0)."""
    q = np.zeros(len(HAND_JOINT_NAMES))
    for name, value in params.preshape.items():
        q[HAND_JOINT_NAMES.index(name)] = value
    return q


@functools.cache
def _kinematic_hand() -> MultibodyPlant:
    """The 24-joint hand welded at H = W, for kinematics only (built once)."""
    plant = MultibodyPlant(0.0)
    AddShadowHand(plant, coupled=False, X_WH=RigidTransform(), hydroelastic=False)
    plant.Finalize()
    return plant


def _hand_points_at(q: np.ndarray, frames: list[str]) -> dict[str, np.ndarray]:
    """p_HQ of the named frames' origins at joint positions q."""
    plant = _kinematic_hand()
    ctx = plant.CreateDefaultContext()
    plant.SetPositions(ctx, q)
    return {
        f: plant.GetFrameByName(f).CalcPoseInWorld(ctx).translation() for f in frames
    }


@functools.cache
def _hand_point_kinematics() -> HandPointKinematics:
    return HandPointKinematics(_kinematic_hand())


def hand_extent_below(q: np.ndarray, R_WH: RotationMatrix) -> float:
    """How far (m) the hand at joint positions q reaches below its base
    frame's origin along world −z, when oriented R_WH: the lowest of its
    points (link centres of mass and fingertips) less their pad radii."""
    q = np.asarray(q, dtype=float)
    p_HQ = _hand_point_kinematics().CalcFromState(q, np.zeros_like(q)).p
    rho = np.array([p.rho for p in HAND_POINTS])
    z = p_HQ @ R_WH.matrix()[2, :]
    return float(-(z - rho).min())


def default_X_PH(
    primitive: Primitive, grasp_type: GraspType, params: GraspParams
) -> RigidTransform:
    """The hand base pose in the primitive frame for ``grasp_type``."""
    if grasp_type is GraspType.MEDIUM_WRAP:
        if not isinstance(primitive, Cylinder):
            raise ValueError("medium_wrap placement needs a Cylinder primitive")
        p = _hand_points_at(
            preshape_vector(params),
            ["rh_ffknuckle", "rh_fftip", "rh_thproximal", "rh_thtip"],
        )
        rho = primitive.radius + CYLINDER_CLEARANCE
        yz = lambda v: np.array([v[1], v[2]])  # noqa: E731
        k, tip = yz(p["rh_ffknuckle"]), yz(p["rh_fftip"])
        b = yz(p["rh_thproximal"])
        d = yz(p["rh_thtip"]) - b
        d /= np.linalg.norm(d)
        cross = lambda a, c: a[0] * c[1] - a[1] * c[0]  # noqa: E731
        side = np.sign(cross(d, tip - b))
        c_y = k[0] - rho  # palm side (−y) of the index axis
        if abs(d[0]) < 1e-6:
            raise ValueError("thumb line parallel to the index line; change preshape")
        c_z = b[1] + (side * rho + d[1] * (c_y - b[0])) / d[0]
        c_z = max(c_z, k[1] - KNUCKLE_DROP)
        p_HP = np.array([0.0, c_y, c_z])
        R_HP = RotationMatrix(np.array([[0, 0, 1], [1, 0, 0], [0, 1, 0]], float))
        return RigidTransform(R_HP, p_HP).inverse()
    if grasp_type is GraspType.POWER_SPHERE:
        if not isinstance(primitive, Sphere):
            raise ValueError("power_sphere placement needs a Sphere primitive")
        return RigidTransform([0.0, primitive.radius + SPHERE_PALM_OFFSET, -0.33])
    if not isinstance(primitive, FlatBox):
        raise ValueError(f"{grasp_type.value} placement needs a FlatBox primitive")
    if grasp_type is GraspType.TIP_PINCH:
        return _tip_pinch_X_PH(primitive, params)
    k = primitive.thin_axis
    R = np.zeros((3, 3))
    R[0, k] = R[1, (k + 1) % 3] = R[2, (k + 2) % 3] = 1.0
    h = primitive.half_extents()
    t = primitive.half_thickness
    p_HP = np.array([0.042 + t, -0.03, max(0.37, 0.335 + h[(k + 2) % 3])])
    return RigidTransform(RotationMatrix(R), p_HP).inverse()


# m; a lying cylinder's wrap (``lying_wrap_X_PH``) sits this far off the
# index and thumb axis lines (the published wrap: CYLINDER_CLEARANCE) and
# this much nearer the wrist along the fingers.
LYING_CLEARANCE = 0.005
LYING_SEAT = 0.02


def lying_wrap_X_PH(primitive: Cylinder, params: GraspParams) -> RigidTransform:
    """The medium wrap's X_PH (``default_X_PH``) for a cylinder lying across
    the fingers, wrapped from the top: seated LYING_SEAT nearer the palm and
    LYING_CLEARANCE (instead of CYLINDER_CLEARANCE) off the finger axes.

    A standing cylinder's weight runs along its axis, and the published
    wrap holds it by friction with the cylinder out in the fingers. A
    lying one's weight runs across the axis, and the fingers must carry
    it curled under it. Seated nearer the palm, they reach farther round
    it before they close (and the palm meets the thinner ones). Chosen on primitive
    cylinders lying on end cradles, radius 1.5-3.5 cm, 0.05-0.15 kg
    (``tests/test_placement.py``): seated so, all held; with the published
    placement, the 3 cm and thicker slipped. The outcome holds at 2.5 mm
    either side of the clearance and 5 mm either side of the seat.

    A scenario of a cylinder on its end cradles (support "lying") plans
    so. A mesh's choice keeps the published placement: seated, the
    abducted thumb comes within the support clearance of the cradle at
    its end on half the shapes, and the E5 sweeps held as many either way
    (``results/choice/README.md``)."""
    X_HP = default_X_PH(primitive, GraspType.MEDIUM_WRAP, params).inverse()
    p_HP = X_HP.translation() + np.array(
        [0.0, CYLINDER_CLEARANCE - LYING_CLEARANCE, -LYING_SEAT]
    )
    return RigidTransform(X_HP.rotation(), p_HP).inverse()


def support_X_PH(
    primitive: Primitive, grasp_type: GraspType, params: GraspParams, support: str
) -> RigidTransform:
    """The hand base pose in P for ``grasp_type`` with the object on the
    support of kind ``support``: ``lying_wrap_X_PH`` for the wrap of a
    cylinder on its end cradles ("lying"), else ``default_X_PH``."""
    if support == "lying" and grasp_type is GraspType.MEDIUM_WRAP:
        return lying_wrap_X_PH(primitive, params)
    return default_X_PH(primitive, grasp_type, params)


# m; the half-width across the hand of the published set's boxes (7.5 cm
# wide): the lateral pinch's placement puts their near edge 7.5 mm past
# the hand base's plane.
PINCH_BOX_HALF_WIDTH = 0.0375


def edge_pinch_X_PH(primitive: FlatBox) -> RigidTransform:
    """The lateral pinch's X_PH (``default_X_PH``) with a box wider across
    the hand than the published ones moved away from the hand by the
    difference, so that the index takes its near edge as it takes theirs
    and lies no deeper under it (an 18 cm plate is otherwise pinched 5 cm
    in from its edge, over its support)."""
    if not isinstance(primitive, FlatBox):
        raise ValueError("edge_pinch_X_PH needs a FlatBox primitive")
    X_PH = default_X_PH(
        primitive, GraspType.LATERAL_PINCH, GraspParams.default(GraspType.LATERAL_PINCH)
    )
    k = primitive.thin_axis
    extra = max(0.0, primitive.half_extents()[(k + 1) % 3] - PINCH_BOX_HALF_WIDTH)
    X_HP = X_PH.inverse()
    return RigidTransform(
        X_HP.rotation(), X_HP.translation() - [0.0, extra, 0.0]
    ).inverse()


def _tip_pinch_X_PH(primitive: FlatBox, params: GraspParams) -> RigidTransform:
    """The tip pinch's hand over the box (P: x up, y the pinched width, z
    the length; ``virtual_interface.TIP_PINCH_AXIS``): P's x along H's
    palm-normal-up (y), P's y along the line from the preshaped thumb tip
    to the index and middle tips' mean seen from above (H's x-z plane),
    its centre midway between them, the pads TIP_PINCH_DEPTH below its top
    (at mid-height for a low box): the preshaped tips TIP_PINCH_RISE lower
    still.

    The line, not the fingers' direction (H's z): the thumb's root is
    beside the palm, and its preshaped tip lies 5-9 cm to the thumb side
    of the fingers' (the more, the wider the aperture). With P's y along
    the fingers the thumb closed across the box's length, sweeping its
    side: it dragged a 9 cm slab 4 cm along its length, or, where friction
    held it, stopped off the fingers' line, a couple that turned the box
    out of the pads. Turned about the vertical onto the line (by 28-30
    degrees, a fact of the hand's kinematics, not a fitted angle), the
    thumb starts opposite the fingers and closes across the box; the
    fingers, whose pads close along H's z, slide along their face by the
    tangent of that angle over the last centimetre or two."""
    p = _hand_points_at(preshape_vector(params), ["rh_fftip", "rh_mftip", "rh_thtip"])
    fingers = 0.5 * (p["rh_fftip"] + p["rh_mftip"])
    tips = 0.5 * (fingers + p["rh_thtip"])
    h_up = 0.5 * primitive.size[0]
    depth = min(h_up, TIP_PINCH_DEPTH)
    d = fingers - p["rh_thtip"]
    y_HP = np.array([d[0], 0.0, d[2]]) / np.hypot(d[0], d[2])
    x_HP = np.array([0.0, 1.0, 0.0])
    R_HP = RotationMatrix(np.column_stack([x_HP, y_HP, np.cross(x_HP, y_HP)]))
    p_HP = np.array([tips[0], tips[1] + depth + TIP_PINCH_RISE - h_up, tips[2]])
    return RigidTransform(R_HP, p_HP).inverse()


# m; the tip pinch's open pads clear the box by this much on each side
# (the approach's error, the pads' compliant layer).
TIP_PINCH_MARGIN = 0.015
# rad; the tip pinch's aperture family, from its preshape (s = 0) to its
# widest (s = 1): index and middle less bent at the knuckle, the thumb
# swung back towards its THJ5 limit.
TIP_PINCH_WIDEST = {"rh_FFJ3": 0.5, "rh_MFJ3": 0.5, "rh_THJ5": -1.0}


def tip_pinch_gap(params: GraspParams) -> float:
    """The gap between the tip pinch's open pads along the fingers (m):
    the index-middle tips' mean to the thumb tip, less both pad radii."""
    p = _hand_points_at(preshape_vector(params), ["rh_fftip", "rh_mftip", "rh_thtip"])
    fingers = 0.5 * (p["rh_fftip"] + p["rh_mftip"])
    rho = {q.name: q.rho for q in HAND_POINTS}
    return float(fingers[2] - p["rh_thtip"][2] - rho["ff_distal"] - rho["th_distal"])


def _aperture(params: GraspParams, s: float) -> GraspParams:
    pre = dict(params.preshape)
    for name, wide in TIP_PINCH_WIDEST.items():
        q0 = pre.get(name, 0.0)
        pre[name] = q0 + s * (wide - q0)
    return params.replace(preshape=pre)


def opened_for_width(params: GraspParams, width: float) -> GraspParams:
    """The tip pinch's ``params`` opened (along ``TIP_PINCH_WIDEST``, by
    the least fraction, found by bisection) until its pads clear a box
    ``width`` wide by TIP_PINCH_MARGIN on each side, as a hand's aperture
    scales with what it reaches for; fully open when even that does not
    (``widest_tip_pinch``). The default preshape, when it is wide enough."""
    need = width + 2.0 * TIP_PINCH_MARGIN
    if tip_pinch_gap(params) >= need:
        return params
    if tip_pinch_gap(_aperture(params, 1.0)) < need:
        return _aperture(params, 1.0)
    lo, hi = 0.0, 1.0
    for _ in range(12):
        mid = 0.5 * (lo + hi)
        if tip_pinch_gap(_aperture(params, mid)) >= need:
            hi = mid
        else:
            lo = mid
    return _aperture(params, hi)


@functools.lru_cache(maxsize=1)
def widest_tip_pinch() -> float:
    """The widest box the tip pinch takes (m): its widest aperture's gap
    less the margins."""
    wide = _aperture(GraspParams.default(GraspType.TIP_PINCH), 1.0)
    return tip_pinch_gap(wide) - 2.0 * TIP_PINCH_MARGIN


def default_params(primitive: Primitive, grasp_type: GraspType) -> GraspParams:
    """The grasp's default parameters for ``primitive``: Table I's
    (``GraspParams.default``), the tip pinch's opened for the box's
    pinched width (``opened_for_width``)."""
    params = GraspParams.default(grasp_type)
    if grasp_type is GraspType.TIP_PINCH and isinstance(primitive, FlatBox):
        params = opened_for_width(params, primitive.size[1])
    return params


def clear_of_plane(
    X_PH: RigidTransform, params: GraspParams, plane, clearance: float
) -> RigidTransform:
    """X_PH moved along the support ``plane``'s normal (a
    ``support_plane.SupportPlane`` in P) just far enough that the preshaped
    hand's points (less their pad radii) are ``clearance`` above it: a hand
    placed for an object on a stand reaches below the object's bottom, and
    on a table it would start in the table. Unchanged when it is clear."""
    q = preshape_vector(params)
    p_HQ = _hand_point_kinematics().CalcFromState(q, np.zeros_like(q)).p
    rho = np.array([p.rho for p in HAND_POINTS])
    low = float((plane.heights(X_PH.multiply(p_HQ.T).T) - rho).min())
    need = clearance - low
    if need <= 0:
        return X_PH
    n = np.asarray(plane.normal_P, dtype=float)
    return RigidTransform(X_PH.rotation(), X_PH.translation() + need * n)


# rad; how each digit curls from its preshape to clear a support plane, at
# the full curl (s = 1): the fingers' middle and distal joints (J2, J1)
# most, their knuckles (J3) less, as a hand coming down on a table curls
# its fingers; the thumb's distal joints likewise.
CURL = {
    "ff": {"rh_FFJ3": 0.5, "rh_FFJ2": 1.2, "rh_FFJ1": 1.2},
    "mf": {"rh_MFJ3": 0.5, "rh_MFJ2": 1.2, "rh_MFJ1": 1.2},
    "rf": {"rh_RFJ3": 0.5, "rh_RFJ2": 1.2, "rh_RFJ1": 1.2},
    "lf": {"rh_LFJ3": 0.5, "rh_LFJ2": 1.2, "rh_LFJ1": 1.2},
    "th": {"rh_THJ2": 0.5, "rh_THJ1": 1.2},
}


def curled_for_plane(
    params: GraspParams, X_PH: RigidTransform, plane, clearance: float
) -> GraspParams:
    """``params`` with each digit's preshape curled (``CURL``, by the least
    fraction, found by bisection, that does it) so that its points (less
    their pad radii) are ``clearance`` above the support ``plane`` with
    the hand at X_PH: a hand over a table keeps its palm where the grasp
    wants it and curls the fingers that would reach into the table,
    instead of rising off the object. A digit that even fully curled does
    not clear it is left fully curled (``clear_of_plane`` then raises the
    hand)."""
    rho = np.array([p.rho for p in HAND_POINTS])
    kin = _hand_point_kinematics()
    base = dict(params.preshape)
    idx = {name: i for i, name in enumerate(HAND_JOINT_NAMES)}

    def lowest(pre: dict, digit: str) -> float:
        q = np.zeros(len(HAND_JOINT_NAMES))
        for name, v in pre.items():
            q[idx[name]] = v
        p_HQ = kin.CalcFromState(q, np.zeros_like(q)).p
        mine = [i for i, p in enumerate(HAND_POINTS) if p.name.startswith(digit)]
        h = plane.heights(X_PH.multiply(p_HQ[mine].T).T) - rho[mine]
        return float(h.min())

    def curled(pre: dict, digit: str, s: float) -> dict:
        out = dict(pre)
        for name, full in CURL[digit].items():
            out[name] = base.get(name, 0.0) + s * full
        return out

    pre = dict(base)
    for digit in CURL:
        if lowest(pre, digit) >= clearance:
            continue
        if lowest(curled(pre, digit, 1.0), digit) < clearance:
            pre = curled(pre, digit, 1.0)
            continue
        lo, hi = 0.0, 1.0
        for _ in range(12):
            mid = 0.5 * (lo + hi)
            if lowest(curled(pre, digit, mid), digit) >= clearance:
                hi = mid
            else:
                lo = mid
        pre = curled(pre, digit, hi)
    return params.replace(preshape=pre)


def placed_over_plane(
    grasp_type: GraspType,
    params: GraspParams,
    X_PH: RigidTransform,
    plane,
    clearance: float = TABLE_HAND_CLEARANCE,
) -> tuple[GraspParams, RigidTransform]:
    """(params, X_PH) of a hand placed at X_PH for an object on the
    support ``plane``: the wrap's fingers, which reach down beside a lying
    object past its bottom, curl until they clear it (``curled_for_plane``;
    the palm kept where the grasp wants it); the other grasps' digits,
    which come down over the object, stay open; then the hand rises as far
    as what is left still reaches into it (``clear_of_plane``)."""
    if grasp_type is GraspType.MEDIUM_WRAP:
        params = curled_for_plane(params, X_PH, plane, clearance)
    return params, clear_of_plane(X_PH, params, plane, clearance)
