"""The validation station: a second plant with hydroelastic contact in which
the Shadow Hand on a UR10e closes on the real object, lifts it and holds it.

``MakeValidationStation(scenario, meshcat)`` mirrors manipulation's
``MakeHardwareStation``: a scenario in, a Diagram out, whose default context
is ready to simulate (the arm at its pre-grasp pose, the hand at the plan's
first reference, the object resting on its support), with the arm's
trajectory and the hand references (a replayed plan, the online planner, or
an input port) inside.

A trial runs as a real robot runs it: the hand waits at a pre-grasp pose
``approach_distance`` back from the grasp pose while the object settles,
moves to the grasp pose along a straight Cartesian path (IK per waypoint,
checked for clearance from the support; guarded: it stops where the hand
first presses on the object), closes its fingers, and the arm lifts from
there and holds. Where the real object differs from the primitive the hand
may touch it on the way, and push it: that is physics, not a verdict.

Frames (the package key): W world, H the hand base, P the primitive the
grasp was planned on, O the real object.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from pydrake.geometry import (
    AddCompliantHydroelasticProperties,
    AddContactMaterial,
    AddRigidHydroelasticProperties,
    Box,
    CollisionFilterDeclaration,
    Convex,
    GeometryId,
    GeometrySet,
    Mesh,
    Meshcat,
    MeshcatVisualizer,
    MeshcatVisualizerParams,
    ProximityProperties,
    Rgba,
    Role,
)
from pydrake.geometry import Cylinder as CylinderShape
from pydrake.geometry import Sphere as SphereShape
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.meshcat import ContactVisualizer, ContactVisualizerParams
from pydrake.multibody.plant import (
    AddMultibodyPlant,
    CoulombFriction,
    MultibodyPlant,
    MultibodyPlantConfig,
)
from pydrake.multibody.tree import (
    JointActuatorIndex,
    ModelInstanceIndex,
    PdControllerGains,
)
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import MatrixGain, TrajectorySource

from drake_vmc.arm_ik import UnreachableError, solve_cartesian_path
from drake_vmc.arm_motion import GuardedArmTrajectory, TrialPhases, smooth_fraction
from drake_vmc.closure_replay import replay_trajectory
from drake_vmc.grasps import GraspType
from drake_vmc.object_contact import ObjectContactSensor, digit_of
from drake_vmc.objects import (
    ObjectModel,
    half_extents_W,
    hull_underside,
    hull_vertices_W,
    lowest_point,
    make_object_model,
    primitive_shape,
)
from drake_vmc.placement import default_X_PH, hand_extent_below, preshape_vector
from drake_vmc.plan import GraspPlan
from drake_vmc.planner import MakeGraspPlanner, plan_grasp
from drake_vmc.primitives import Cylinder, FlatBox, Primitive
from drake_vmc.robots import (
    AddUr10eWithHand,
    coupled_reference,
    coupled_reference_matrix,
)
from drake_vmc.scenario import ValidationConfig, ValidationScenario
from drake_vmc.visualization import look_at_grasp

# The support each grasp's object rests on (scenario support kind "auto").
SUPPORT_FOR_GRASP = {
    GraspType.MEDIUM_WRAP: "table",
    GraspType.POWER_SPHERE: "post",
    GraspType.LATERAL_PINCH: "pedestal",
}


# The direction in which the hand moves to its grasp pose, in the hand base
# frame H (a choice; the published setup approached the wrap and the pinch
# from the side and the sphere from the top). Medium wrap and lateral pinch:
# forwards along the fingers (H's z), so that the object enters the open
# hand between the finger plane and the abducted thumb, turned away from
# the object's side so that the gap closes only at the grasp (straight
# along the fingers the clearance stays at 6 mm for the cylinder and the
# index rubs along the box's face all the way, which topples a 1 cm box
# off its pedestal). The pinch turns 11°; the wrap 27° (the palm comes
# down on the object as much as it slides along it): at 11° a cylinder
# 1.6-2.4 cm towards the palm was held in 3 of 7 trials, pushed and
# tilted by the sliding hand, at 27° in 6 of 7. Along the palm normal the
# abducted thumb (THJ4 = 1.2) sweeps through the cylinder (12 mm deep) and
# the box. Power sphere: down the palm normal (-H's y), 11° towards the
# fingers: the ball clears the hand by 1.5 mm at the grasp, by 11 mm 1 cm
# above it.
APPROACH_H = {
    GraspType.MEDIUM_WRAP: np.array([0.0, -0.5, 1.0]),
    GraspType.POWER_SPHERE: np.array([0.0, -1.0, 0.2]),
    GraspType.LATERAL_PINCH: np.array([0.2, 0.0, 1.0]),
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
    grasp_type: GraspType, lying: bool = False, top: bool = False
) -> RotationMatrix:
    """R_WH: the hand base's orientation in world for each grasp.

    Fingers (H's z) point away from the robot (+x); medium wrap: side grasp,
    thumb up (H's x = +z), palm facing +y; power sphere, lateral pinch and
    the wrap of a ``lying`` cylinder (from the top, the cylinder's axis
    along y): palm down (H's y = +z), thumb side +y. The lateral pinch
    from the ``top`` (a box's top edge, ``TOP_PINCH_SUPPORT``): fingers
    down, thumb side +x.
    """
    if top:
        if grasp_type is not GraspType.LATERAL_PINCH:
            raise ValueError(
                "only the lateral pinch takes its box from the top, got "
                f"{grasp_type.value}"
            )
        x, y, z = [1, 0, 0], [0, -1, 0], [0, 0, -1]
    elif grasp_type is GraspType.MEDIUM_WRAP and not lying:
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
    R = hand_orientation(grasp_type, lying, support == TOP_PINCH_SUPPORT)
    return R @ X_PH.rotation().inverse()


# The support on which the lateral pinch takes the box's top edge from
# above (its in-plane y horizontal, z down), the box on edge on a pedestal:
# pinched at its top edge a box hangs under the grip, at its side edge (the
# side pinch of the published method) its centre of mass is half its
# length out (see TOP_PINCH_MIN_HEIGHT).
TOP_PINCH_SUPPORT = "pedestal_top"
# m; a box at least this tall on edge (its shorter in-plane side) and
# longer than SIDE_PINCH_MAX_DEPTH is pinched at its top edge from above
# (``takes_top_pinch``). The side pinch leaves the centre of mass half the
# box's length beyond the grip: a cereal box 15 cm long slipped 18 mm and
# a 0.56 kg chopping board fell out of it, and the side-pinched everyday
# boxes up to 10 cm by 10 cm (a puck, a ring) are held. From the top, the
# thumb and index reach about 9 cm down the box's faces: a 15 cm box 9 cm
# tall was held (1.6 mm), 8.5 cm tall it slipped 15 mm, and on a 7.5 cm
# box the fingers met its pedestal (the approach path was refused). 9 cm,
# not 10: a camera's fit of the 10 cm cereal box was 9.8 cm tall.
TOP_PINCH_MIN_HEIGHT = 0.09
SIDE_PINCH_MAX_DEPTH = 0.12


def takes_top_pinch(size) -> bool:
    """Whether a box of ``size`` (thin side first) is pinched from the top
    (see TOP_PINCH_MIN_HEIGHT)."""
    s = sorted(size)
    return s[1] >= TOP_PINCH_MIN_HEIGHT and s[2] > SIDE_PINCH_MAX_DEPTH


def thumb_pad_y(plan: GraspPlan) -> float:
    """Where along the box's y (P's, m) a lateral pinch plan puts the pad of
    the thumb (its distal terminal): the point about which a box pinched
    from the top swings as it leaves its support, under which its centre of
    mass hangs. 1-2 cm from it a 0.56 kg chopping board swung 9 degrees and
    slipped 19 mm; under it, it was held (4.6 mm), and 1 cm past it slipped
    11 mm."""
    return float(thumb_pad(plan)[1])


def thumb_pad(plan: GraspPlan) -> np.ndarray:
    """The planned position (in P, m) of the thumb's pad: its distal
    terminal."""
    return np.asarray(
        plan.terminal_positions[plan.terminal_points.index("th_distal")], dtype=float
    )


# A cylinder whose axis is within this many degrees of horizontal lies.
LYING_WITHIN_DEG = 30.0


def is_lying(primitive: Primitive, X_WP: RigidTransform) -> bool:
    """Whether ``primitive`` at X_WP is a cylinder that lies (its axis
    within 30 degrees of horizontal): the wrap then comes from the top, and
    it rests on end cradles. (A flat box lying flat is not taken: pinched
    by its near edge, thumb under it, a 19 cm plate, 1.7 cm thick, turned
    40 degrees in the pinch and fell, measured; the pinch takes boxes on
    edge.)"""
    if not isinstance(primitive, Cylinder):
        return False
    return abs(X_WP.rotation().matrix()[2, 2]) < np.sin(np.radians(LYING_WITHIN_DEG))


# Cradle balls (m) and how far from the object's axis they stand (in radii).
CRADLE_BALL = 0.006
CRADLE_OFFSET = 0.6


def _cradle_balls(xys, radius: float, z_axis: float, lower_surface=None) -> list:
    """[(ball, X_WS)]: cradle balls at the points ``xys`` (x, y in W),
    CRADLE_OFFSET radii from the axis of a round object of ``radius`` whose
    axis (or centre) is at height ``z_axis``, each 0.5 mm into its surface;
    or, given ``lower_surface(x, y)`` (the height of the object's underside
    above a point, m), 0.5 mm into that."""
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


def support_pieces(
    half_extents_W: np.ndarray,
    p_WO: np.ndarray,
    top: float,
    kind: str,
    lower_surface=None,
    thin_W: np.ndarray | None = None,
):
    """[(shape, X_WS)] of the support on which the object rests at ``top``.

    ``half_extents_W`` are the object's half extents along the world axes.
    Power sphere: a thin post, narrow enough for the fingers to wrap under
    the object's equator, ending in a three-point cradle; its balls meet a
    ball's surface, or, given ``lower_surface(x, y)`` (the height of the
    object's underside above a point, m), the object's underside. Lateral
    pinch: a pedestal narrower than the object, so that index and thumb
    pass beside it. Otherwise a table.
    """
    x, y = p_WO[0], p_WO[1]
    h = 0.15
    if kind == "post":
        # A post ending in a three-point cradle that centres the object (a
        # ball on a flat post top rolls off at the first sideways touch).
        R = float(min(half_extents_W[:2]))
        rho = CRADLE_OFFSET * R
        angles = 2 * np.pi * np.arange(3) / 3
        xys = np.column_stack([x + rho * np.cos(angles), y + rho * np.sin(angles)])
        # The object's centre height.
        zc = top + float(half_extents_W[2])
        balls = _cradle_balls(xys, R, zc, lower_surface)
        z_post = min(X.translation()[2] for _, X in balls)
        return [
            (CylinderShape(0.4 * R, h), RigidTransform([x, y, z_post - h / 2]))
        ] + balls
    if kind in ("pedestal", TOP_PINCH_SUPPORT):
        # 60 % of the object along its thin horizontal side, 80 % along the
        # other (from the top, the pinch's thumb and index come down beside
        # the box to its bottom: a pedestal wider than the box is in their
        # way).
        # The narrower side across the pinch: along the box's thin axis
        # ``thin_W`` when given (a round object's extents do not say).
        thin_first = (
            half_extents_W[0] < half_extents_W[1]
            if thin_W is None
            else abs(thin_W[0]) > abs(thin_W[1])
        )
        w = (
            2
            * half_extents_W[:2]
            * (np.array([0.6, 0.8]) if thin_first else np.array([0.8, 0.6]))
        )
        return [(Box(w[0], w[1], h), RigidTransform([x, y, top - h / 2]))]
    return [(Box(0.5, 0.6, 0.05), RigidTransform([x, y, top - 0.025]))]


# m; a mesh's footprint on its support: its hull's vertices this close to
# its lowest point.
FOOTPRINT_HEIGHT = 0.003

# m; the pedestal is this much wider than a flat box is thick, so that a thin
# box stands on it when a finger brushes it (at 60 % of the thickness, the
# first choice, a 1 cm box on a 6 mm top toppled at the index's touch at the
# end of the approach); the fingers pinch the box 6 cm above it.
PEDESTAL_MARGIN = 0.02


# m; the hand's lowest point estimate (its points less their pad radii)
# misses the capsules' ends by up to this much.
_HAND_EXTENT_MARGIN = 0.006


def _raise_wrap_above_support(X_WH, X_WP, primitive, g, params, support_top, config):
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


def box_pedestal(shape: Box, X_WO: RigidTransform) -> list:
    """[(shape, X_WS)]: a pedestal under the box's most downward face, its
    top on that face (tilted with it: a box turned about a horizontal axis
    rests on its face, not balanced on an edge), PEDESTAL_MARGIN wider than
    the face along its thinner side, 80 % of it along the other, 15 cm
    tall."""
    R = X_WO.rotation().matrix()
    half = 0.5 * np.array([shape.width(), shape.depth(), shape.height()])
    # The face whose outward normal points most downwards.
    i = int(np.argmax(np.abs(R[2, :])))
    n = -np.sign(R[2, i]) * R[:, i]
    j, k = [a for a in range(3) if a != i]
    if half[j] > half[k]:
        j, k = k, j
    h = 0.15
    R_WS = np.column_stack([R[:, j], R[:, k], -n])
    if np.linalg.det(R_WS) < 0:
        R_WS[:, 0] *= -1
    p_WS = X_WO.translation() + (half[i] + h / 2) * n
    return [
        (
            Box(2 * half[j] + PEDESTAL_MARGIN, 1.6 * half[k], h),
            RigidTransform(RotationMatrix(R_WS), p_WS),
        )
    ]


# rad; a cylinder whose axis is further than this from the vertical stands on
# a post tilted with it (on a table it would rest on its rim and fall over).
TILT_FOR_POST = np.radians(1.0)


def _tilted(X_WO: RigidTransform) -> bool:
    return abs(X_WO.rotation().matrix()[2, 2]) < np.cos(TILT_FOR_POST)


def end_cradles(
    radius: float, length: float, X_WP: RigidTransform, lower_surface=None
) -> list:
    """[(shape, X_WS)]: a two-point cradle under each end of a lying
    cylinder (radius, length, at X_WP; its axis made horizontal), each two
    6 mm balls 0.6 radii either side of the axis on a thin post, 8 mm in
    from the end, so that the wrap's fingers close around the middle from
    the top. Balls, not a flat top: a cylinder on two narrow flat posts
    rolls off them at the first disturbance (seen: with no contact at all).
    Given ``lower_surface(x, y)`` (the height of the object's underside
    above a point, m), each ball meets it (a bottle's neck is narrower than
    its body)."""
    a = X_WP.rotation().matrix()[:, 2].copy()
    a[2] = 0.0
    a /= np.linalg.norm(a)
    n = np.cross([0.0, 0.0, 1.0], a)
    rho, h = CRADLE_OFFSET * radius, 0.15
    c = X_WP.translation()
    out = []
    for sgn in (-1.0, 1.0):
        p = c + sgn * (0.5 * length - 0.008) * a
        xys = [(p + side * rho * n)[:2] for side in (-1.0, 1.0)]
        balls = _cradle_balls(xys, radius, c[2], lower_surface)
        z = min(X.translation()[2] for _, X in balls)
        post = [p[0], p[1], z - CRADLE_BALL - 0.5 * h]
        out += balls + [(Box(0.01, 0.01, h), RigidTransform(post))]
    return out


def _lying_extent(shape, X_WO: RigidTransform):
    """(half width, length, X_WA) of a mesh lying at X_WO: its world-aligned
    hull box, the frame A at the box's centre with z along its longer
    horizontal side (as ``end_cradles`` takes a lying cylinder)."""
    V = hull_vertices_W(shape, X_WO)
    lo, hi = V.min(axis=0), V.max(axis=0)
    k = 0 if hi[0] - lo[0] >= hi[1] - lo[1] else 1
    a = np.zeros(3)
    a[k] = 1.0
    X_WA = RigidTransform(RotationMatrix.MakeFromOneVector(a, 2), 0.5 * (lo + hi))
    return 0.5 * (hi[1 - k] - lo[1 - k]), hi[k] - lo[k], X_WA


def cylinder_post(shape: CylinderShape, X_WO: RigidTransform) -> list:
    """[(shape, X_WS)]: a post under a tilted cylinder's lower end, coaxial
    with it (as a test stand presents a turned object), 15 cm long and 1.8
    radii wide (the fingers pass beside it). The object stands on its end
    up to its tipping tilt, atan(radius / half-length) (22 degrees for a
    12 cm cylinder of r = 2.5 cm), and by friction up to 29 degrees against
    the support's 0.5. A box, not a cylinder: a compliant cylinder's
    pressure field rises steeply under its end cap, and the object bounced
    off it."""
    a = X_WO.rotation().matrix()[:, 2]
    n = -np.sign(a[2]) * a if a[2] != 0 else a
    h = 0.15
    R_WS = RotationMatrix.MakeFromOneVector(n, 2)
    p_WS = X_WO.translation() + (0.5 * shape.length() + 0.5 * h) * n
    w = 1.8 * shape.radius()
    return [(Box(w, w, h), RigidTransform(R_WS, p_WS))]


@dataclasses.dataclass
class Station:
    """What ``build_station`` built: the Diagram and where things are."""

    diagram: Diagram
    plant: MultibodyPlant
    arm: ModelInstanceIndex
    hand: ModelInstanceIndex
    grasp_type: GraspType
    primitive: Primitive
    # The plan whose references the hand replays (None: online or input).
    plan: GraspPlan | None
    object_model: ObjectModel
    # Collision geometries of the support pieces and the floor.
    support_ids: set[GeometryId]
    # Height of the top of the object's support (m).
    support_top: float
    X_WP: RigidTransform
    # The hand base at the grasp and at the pre-grasp.
    X_WH: RigidTransform
    X_WH_pregrasp: RigidTransform
    # The object's initial pose.
    X_WO0: RigidTransform
    # Arm postures along the approach (pre-grasp first, grasp last).
    q_arm_path: list[np.ndarray]
    phases: TrialPhases
    # Least signed distance between the robot and the support along the
    # approach and the lift (m).
    approach_clearance: float
    # Deepest overlap of the hand at its grasp pose (preshaped) with the
    # object at its start (m): > 0 means the approach will touch it.
    approach_overlap: float

    @property
    def q_arm_grasp(self) -> np.ndarray:
        return self.q_arm_path[-1]


@dataclasses.dataclass
class ObjectPlacement:
    """Where a scenario puts the planned primitive, the object and its
    support."""

    X_WP: RigidTransform
    X_WO: RigidTransform
    # Height of the top of the support (m), and its pieces [(shape, X_WS)].
    support_top: float
    support_kind: str
    support_pieces: list


def place_object(
    scenario: ValidationScenario,
    primitive: Primitive,
    grasp_type: GraspType,
    X_PH: RigidTransform,
    shape,
) -> ObjectPlacement:
    """The planned primitive's pose (``scenario.primitive_pose``, or the
    grasp's: the hand orientation fixes the primitive's, and the primitive
    rests on the support at its planned position), the real object (Drake
    ``shape``) at X_WP · X_PO, and its support under it."""
    X_WP = scenario.get_primitive_pose()
    kind = scenario.support.kind
    if kind == TOP_PINCH_SUPPORT and grasp_type is not GraspType.LATERAL_PINCH:
        raise ValueError(
            f"SupportSpec.kind {kind!r} is for the lateral pinch of a box from "
            f"the top; the grasp is {grasp_type.value}"
        )
    if X_WP is None:
        R_WP = primitive_orientation(grasp_type, X_PH, kind == "lying", kind)
        xy = scenario.support.primitive_position
        z_P = scenario.support.height + lowest_point(primitive_shape(primitive), R_WP)
        X_WP = RigidTransform(R_WP, [xy[0], xy[1], z_P])
    X_WO = X_WP @ scenario.object.get_X_PO()
    # The real object is where X_PO puts it, resting on a support that
    # meets its lowest point (so a vertical offset raises or lowers the
    # support), 20 µm into it: a face lying exactly on compliant geometry
    # at t = 0 aborts Drake, and 0.5 mm into it (the first choice) pushed a
    # 1 cm thin box up with ~90 N at t = 0 and toppled it off its pedestal.
    p = X_WO.translation().copy()
    support_top = p[2] - lowest_point(shape, X_WO.rotation())
    X_rest = X_WO  # resting exactly on the support
    p[2] -= 2e-5
    X_WO = RigidTransform(X_WO.rotation(), p)
    if kind == "auto":
        kind = SUPPORT_FOR_GRASP[grasp_type]
        if is_lying(primitive, X_WP):
            kind = "lying"
    # A mesh's cradles meet its hull's underside (objects.hull_underside).
    is_mesh = isinstance(shape, (Mesh, Convex))
    # A top pinch's pedestal is narrow across the box's thin axis.
    thin_W = (
        X_WP.rotation().col(primitive.thin_axis)
        if kind == TOP_PINCH_SUPPORT and isinstance(primitive, FlatBox)
        else None
    )
    if kind == "lying" and isinstance(primitive, Cylinder):
        if isinstance(shape, CylinderShape):
            pieces = end_cradles(shape.radius(), shape.length(), X_rest)
        else:
            pieces = end_cradles(
                primitive.radius,
                primitive.length,
                X_WP,
                hull_underside(shape, X_rest) if is_mesh else None,
            )
    elif kind == "lying" and is_mesh:
        # A lying mesh planned as another shape (a camera's fit of it, say):
        # the cradles of its own extent, along its longer horizontal side.
        pieces = end_cradles(
            *_lying_extent(shape, X_rest), hull_underside(shape, X_rest)
        )
    elif kind == "lying":
        raise ValueError(
            "SupportSpec.kind 'lying' holds a lying cylinder or mesh; the "
            f"primitive is a {type(primitive).__name__}"
        )
    elif kind == "pedestal" and isinstance(shape, Box):
        pieces = box_pedestal(shape, X_rest)
    elif kind == "table" and isinstance(shape, CylinderShape) and _tilted(X_rest):
        pieces = cylinder_post(shape, X_rest)
    elif kind == TOP_PINCH_SUPPORT and is_mesh:
        # A mesh stands on its footprint (a bowl on its foot ring): the
        # pedestal is narrower than that, under it.
        V = hull_vertices_W(shape, X_rest)
        foot = V[V[:, 2] < V[:, 2].min() + FOOTPRINT_HEIGHT]
        lo, hi = foot.min(axis=0), foot.max(axis=0)
        centre = np.array([*(0.5 * (lo + hi))[:2], p[2]])
        pieces = support_pieces(
            # (An object on an edge has a footprint of no width: it will not
            # stand, but the pedestal needs one.)
            np.maximum(0.5 * (hi - lo), FOOTPRINT_HEIGHT),
            centre,
            support_top,
            kind,
            thin_W=thin_W,
        )
    else:
        pieces = support_pieces(
            half_extents_W(shape, X_WO.rotation()),
            p,
            support_top,
            kind,
            hull_underside(shape, X_rest) if is_mesh and kind == "post" else None,
            thin_W=thin_W,
        )
    return ObjectPlacement(X_WP, X_WO, support_top, kind, pieces)


def build_station(
    scenario: ValidationScenario,
    meshcat: Meshcat | None = None,
    *,
    plan: GraspPlan | None = None,
    extend=None,
) -> Station:
    """Builds the station of ``scenario`` (see ``MakeValidationStation``).

    ``plan``, when given, is the plan the hand replays (or, online, whose
    primitive, grasp and parameters the streaming planner uses): it
    overrides the scenario's primitive, grasp, parameters and reference
    file. ``extend(builder, plant, scene_graph)``, when given, is called
    before the diagram is built (to add cameras or forces, say).
    """
    config: ValidationConfig = scenario.validation
    source = scenario.hand_reference
    if plan is None and source == "plan_file":
        plan = GraspPlan.load(scenario.plan_file)
    if plan is not None:
        primitive, g, params, X_PH = (
            plan.primitive,
            plan.grasp_type,
            plan.params,
            plan.X_PH,
        )
    else:
        primitive = scenario.make_primitive()
        g = scenario.make_grasp_type()
        params = scenario.make_params()
        X_PH = default_X_PH(primitive, g, params)
        if source == "plan":
            plan = plan_grasp(primitive, g, params, config=scenario.planner)
    model = _object_model(scenario, primitive)
    shape = model.shape

    placed = place_object(scenario, primitive, g, X_PH, shape)
    X_WP, X_WO, support_top = placed.X_WP, placed.X_WO, placed.support_top
    R_WH = (X_WP @ X_PH).rotation()
    X_WH = _raise_wrap_above_support(
        X_WP @ X_PH, X_WP, primitive, g, params, support_top, config
    )

    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlant(_plant_config(config), builder)
    plant.set_name("plant")
    scene_graph.set_name("scene_graph")
    arm, hand = AddUr10eWithHand(plant)
    body = _add_object(plant, model, config)
    pieces = placed.support_pieces
    support_ids = _add_support(plant, pieces, config)
    # The arm and the hand carry their own links' weight (their controllers
    # compensate gravity); the object does not.
    plant.set_gravity_enabled(arm, False)
    plant.set_gravity_enabled(hand, False)
    _set_gains(plant, arm, config)
    plant.Finalize()
    _filter_arm_contacts(plant, scene_graph, arm, hand)
    plant.SetDefaultFloatingBaseBodyPose(body, X_WO)

    # The arm: IK along the approach path and 10 cm above the grasp.
    d_W = R_WH @ approach_direction_H(g, config)
    X_pre = RigidTransform(R_WH, X_WH.translation() - config.approach_distance * d_W)
    close_time = config.close_time
    if source == "online":
        close_time = max(
            close_time,
            plan.closure_duration if plan is not None else config.online_close_time,
        )
    t_app = config.settle_time
    t_close = t_app + config.approach_time
    phases = TrialPhases(
        approach=t_app,
        close=t_close,
        lift=t_close + close_time + config.grip_settle_time,
        hold=t_close + close_time + config.grip_settle_time + config.lift_time,
        end=t_close
        + close_time
        + config.grip_settle_time
        + config.lift_time
        + config.hold_time,
    )
    # Waypoints at the cubic time scaling sampled uniformly in time (denser
    # where the hand moves slowly).
    path_s = smooth_fraction(np.linspace(0.0, 1.0, APPROACH_WAYPOINTS))
    # Solved from the grasp back to the pre-grasp, each posture seeded from
    # the next: the whole path then lies on the grasp's IK branch (solving
    # the pre-grasp first once put it on another branch, and the joint
    # interpolation to the path swung the hand through the table).
    q_path = solve_cartesian_path(plant, arm, X_pre, X_WH, path_s[::-1])[::-1]
    q_pre = q_path[0]
    # The lift, from wherever the guarded approach stops: postures
    # lift_height above the path at four fractions, solved from the grasp
    # back (GuardedArmTrajectory interpolates between them).
    up = [0.0, 0.0, config.lift_height]
    lift_s = np.linspace(0.0, 1.0, 4)
    q_lift = solve_cartesian_path(
        plant,
        arm,
        RigidTransform(R_WH, X_pre.translation() + up),
        RigidTransform(R_WH, X_WH.translation() + up),
        lift_s[::-1],
        q_path[-1],
        what="the lift",
    )[::-1]
    arm_traj = GuardedArmTrajectory(
        q_path,
        path_s,
        q_lift,
        lift_s,
        phases,
        stop_force=config.approach_stop_force,
        period=config.time_step,
    )
    if scenario.arm_reference == "input_port":
        builder.ExportInput(
            plant.get_desired_state_input_port(arm), "arm_desired_state"
        )
    else:
        arm_src = builder.AddNamedSystem("arm_trajectory", arm_traj)
        builder.Connect(
            arm_src.get_arm_desired_state_output_port(),
            plant.get_desired_state_input_port(arm),
        )
    plant.SetDefaultPositions(arm, q_pre)

    # The hand: references (24, Shadow order) -> the coupled hand's desired
    # state; desired velocities zero (a position reference, as the real
    # hand's controller receives).
    act = [
        plant.get_joint_actuator(a).joint().name()
        for a in plant.GetJointActuatorIndices(hand)
    ]
    G = np.vstack([coupled_reference_matrix(act), np.zeros((len(act), 24))])
    hand_gain = builder.AddNamedSystem("hand_reference_to_desired_state", MatrixGain(G))
    builder.Connect(
        hand_gain.get_output_port(), plant.get_desired_state_input_port(hand)
    )
    if source == "input_port":
        builder.ExportInput(hand_gain.get_input_port(), "hand_position_reference")
        q_hand0 = preshape_vector(params)
    elif source == "online":
        # The virtual hand starts closing when the approach ends.
        planner = builder.AddNamedSystem(
            "planner",
            MakeGraspPlanner(primitive, g, params, X_PH=X_PH, start_time=phases.close),
        )
        builder.Connect(
            planner.GetOutputPort("hand_position_reference"), hand_gain.get_input_port()
        )
        q_hand0 = preshape_vector(params)
    else:
        src = builder.AddNamedSystem(
            "hand_trajectory",
            TrajectorySource(
                replay_trajectory(
                    plan, phases.close, close_time, config.synchronous_closure
                )
            ),
        )
        builder.Connect(src.get_output_port(), hand_gain.get_input_port())
        q_hand0 = plan.q_trajectory.value(plan.q_trajectory.start_time()).ravel()
    plant.SetDefaultPositions(hand, coupled_reference(q_hand0))

    builder.ExportOutput(plant.get_state_output_port(), "plant_state")
    builder.ExportOutput(plant.get_contact_results_output_port(), "contact_results")
    builder.ExportOutput(plant.get_body_poses_output_port(), "body_poses")
    sensor = builder.AddNamedSystem(
        "object_contact_sensor",
        ObjectContactSensor(
            set(plant.GetCollisionGeometriesForBody(body)),
            support_ids,
            {
                g: d
                for b in plant.GetBodyIndices(hand)
                if (d := digit_of(plant.get_body(b).name())) is not None
                for g in plant.GetCollisionGeometriesForBody(plant.get_body(b))
            },
        ),
    )
    builder.Connect(
        plant.get_contact_results_output_port(),
        sensor.get_contact_results_input_port(),
    )
    builder.ExportOutput(sensor.get_object_contact_output_port(), "object_contact")
    builder.ExportOutput(sensor.get_digit_forces_output_port(), "digit_forces")
    if scenario.arm_reference != "input_port":
        builder.Connect(
            sensor.get_object_contact_output_port(),
            arm_src.get_object_contact_input_port(),
        )
    builder.ExportOutput(
        plant.get_net_actuation_output_port(hand), "hand_net_actuation"
    )
    if meshcat is not None:
        MeshcatVisualizer.AddToBuilder(
            builder,
            scene_graph,
            meshcat,
            MeshcatVisualizerParams(role=Role.kIllustration, prefix="station"),
        )
        # The primitive the plan believes in, translucent where it was
        # planned (the real object may lie elsewhere), and the contact
        # forces on the hand.
        meshcat.SetObject(
            "planned_primitive", primitive_shape(primitive), Rgba(0.2, 0.55, 1.0, 0.3)
        )
        meshcat.SetTransform("planned_primitive", X_WP)
        ContactVisualizer.AddToBuilder(
            builder,
            plant,
            meshcat,
            ContactVisualizerParams(
                prefix="station/contact_forces", newtons_per_meter=200.0
            ),
        )
        # The hand and the object, from the far side of the object.
        look_at_grasp(meshcat, X_WO.translation())
    if extend is not None:
        extend(builder, plant, scene_graph)
    diagram = builder.Build()
    diagram.set_name("validation_station")
    clearance, overlap = _approach_geometry(
        diagram, plant, arm, hand, support_ids, arm_traj, phases
    )
    if clearance < config.support_clearance:
        raise UnreachableError(
            f"the approach path comes {clearance * 1e3:.1f} mm from the support "
            f"(support_clearance {config.support_clearance * 1e3:.1f} mm): "
            "change the approach direction or the support"
        )
    return Station(
        diagram=diagram,
        plant=plant,
        arm=arm,
        hand=hand,
        grasp_type=g,
        primitive=primitive,
        plan=plan,
        object_model=model,
        support_ids=support_ids,
        support_top=support_top,
        X_WP=X_WP,
        X_WH=X_WH,
        X_WH_pregrasp=X_pre,
        X_WO0=X_WO,
        q_arm_path=q_path,
        phases=phases,
        approach_clearance=clearance,
        approach_overlap=overlap,
    )


def MakeValidationStation(
    scenario: ValidationScenario | None = None,
    meshcat: Meshcat | None = None,
    *,
    plan: GraspPlan | None = None,
    extend=None,
) -> Diagram:
    """The validation station of ``scenario`` (default: the shipped default
    scenario) as a Diagram whose default context is ready to simulate:
    ``Simulator(MakeValidationStation(s)).AdvanceTo(t)`` runs the trial.

    Systems (named): ``plant``, ``scene_graph``, ``arm_trajectory`` (a
    ``GuardedArmTrajectory``), ``object_contact_sensor``,
    ``hand_reference_to_desired_state`` and, by ``hand_reference``,
    ``hand_trajectory`` (plan, plan_file) or ``planner`` (online).
    Input ports, only when the scenario asks for them:
    ``hand_position_reference`` (hand_reference "input_port"; 24, Shadow
    order) and ``arm_desired_state`` (arm_reference "input_port"; 12, UR10e
    positions then velocities). Output ports: ``plant_state``,
    ``contact_results``, ``body_poses``, ``object_contact`` (hand force,
    hand contacts, support contact), ``digit_forces`` (the hand force by
    digit: ff, mf, rf, lf, th, palm) and ``hand_net_actuation`` (the hand's
    joint torques, actuator order). Raises ValueError on a bad scenario and
    ``arm_ik.UnreachableError`` when the arm cannot reach the pre-grasp,
    the path or the lift, or the path would come closer to the support
    than ``support_clearance``.
    """
    if scenario is None:
        from drake_vmc.scenario import default_scenario

        scenario = default_scenario()
    return build_station(scenario, meshcat, plan=plan, extend=extend).diagram


def _approach_geometry(
    diagram, plant, arm, hand, support_ids, arm_traj, phases: TrialPhases
) -> tuple[float, float]:
    """(clearance, overlap): the least signed distance between the robot and
    the support along the approach and the lift (sampled every 1/20 of each),
    and the deepest overlap of the hand at its grasp pose with the object at
    its start."""
    ctx = diagram.CreateDefaultContext()
    pctx = plant.GetMyMutableContextFromRoot(ctx)
    robot = {
        g
        for model in (arm, hand)
        for b in plant.GetBodyIndices(model)
        for g in plant.GetCollisionGeometriesForBody(plant.get_body(b))
    }
    obj = set(plant.GetCollisionGeometriesForBody(plant.GetBodyByName("object")))
    hand_ids = {
        g
        for b in plant.GetBodyIndices(hand)
        for g in plant.GetCollisionGeometriesForBody(plant.get_body(b))
    }
    clearance = np.inf
    times = np.concatenate(
        [
            np.linspace(phases.approach, phases.close, 21),
            np.linspace(phases.lift, phases.hold, 6),
        ]
    )
    # Pairs farther apart than this are not reported (only the least
    # distance matters, and it is checked against a few millimetres).
    reach = 0.05
    for t in times:
        plant.SetPositions(pctx, arm, arm_traj.q_at(t))
        query = plant.get_geometry_query_input_port().Eval(pctx)
        for pair in query.ComputeSignedDistancePairwiseClosestPoints(reach):
            a, b = pair.id_A, pair.id_B
            if (a in robot and b in support_ids) or (b in robot and a in support_ids):
                clearance = min(clearance, pair.distance)
    overlap = 0.0
    plant.SetPositions(pctx, arm, arm_traj.q_at(phases.close))
    query = plant.get_geometry_query_input_port().Eval(pctx)
    for pair in query.ComputePointPairPenetration():
        a, b = pair.id_A, pair.id_B
        if (a in obj and b in hand_ids) or (b in obj and a in hand_ids):
            overlap = max(overlap, pair.depth)
    return float(min(clearance, reach)), float(overlap)


def _add_support(
    plant: MultibodyPlant, pieces, config: ValidationConfig
) -> set[GeometryId]:
    """Welds the support pieces and the floor, compliant hydroelastic against
    the rigid object (a compliant box is meshed coarsely whatever its size,
    so the 6 m floor costs no more than the table)."""

    def props_for(resolution: float) -> ProximityProperties:
        props = ProximityProperties()
        AddCompliantHydroelasticProperties(resolution, config.support_modulus, props)
        AddContactMaterial(
            dissipation=5.0, friction=CoulombFriction(0.5, 0.5), properties=props
        )
        return props

    sprops = props_for(0.02)
    ids = set()
    for k, (sup_shape, X_WS) in enumerate(pieces):
        # The cradle's small spheres need a mesh finer than their size.
        piece_props = (
            props_for(0.5 * sup_shape.radius())
            if isinstance(sup_shape, SphereShape)
            else sprops
        )
        ids.add(
            plant.RegisterCollisionGeometry(
                plant.world_body(), X_WS, sup_shape, f"support_{k}", piece_props
            )
        )
        plant.RegisterVisualGeometry(
            plant.world_body(),
            X_WS,
            sup_shape,
            f"support_visual_{k}",
            np.array([0.55, 0.45, 0.35, 1.0]),
        )
    # The floor, so that a dropped object comes to rest (the UR10e base is
    # on it at z = 0): a box, not a half-space (Drake warns on those), 1 m
    # thick (a falling 1 cm box passed through a 10 cm one).
    ids.add(
        plant.RegisterCollisionGeometry(
            plant.world_body(),
            RigidTransform([0, 0, -0.5]),
            Box(6.0, 6.0, 1.0),
            "ground",
            sprops,
        )
    )
    return ids


def _plant_config(config: ValidationConfig) -> MultibodyPlantConfig:
    """The validation plant: discrete at ``config.time_step``, SAP,
    hydroelastic contact (point contact where a pair has no compliant
    side)."""
    return MultibodyPlantConfig(
        time_step=config.time_step,
        discrete_contact_approximation="sap",
        contact_model="hydroelastic_with_fallback",
    )


def _object_model(scenario: ValidationScenario, primitive: Primitive) -> ObjectModel:
    """The scenario's real object (``primitive`` when it is "primitive")."""
    return make_object_model(
        scenario.object.make(primitive),
        density=scenario.validation.object_density,
        mass=scenario.object.mass,
    )


def _add_object(plant: MultibodyPlant, model: ObjectModel, config: ValidationConfig):
    """Adds the real object, body "object", and returns its body."""
    body = plant.AddRigidBody("object", plant.AddModelInstance("object"), model.inertia)
    props = ProximityProperties()
    # The object is rigid (a 3D-printed part is stiffer than the finger
    # pads by three orders of magnitude), its support compliant.
    AddRigidHydroelasticProperties(model.resolution, props)
    AddContactMaterial(
        dissipation=config.object_dissipation,
        friction=CoulombFriction(config.object_friction, config.object_friction),
        properties=props,
    )
    shape = model.shape
    plant.RegisterCollisionGeometry(body, RigidTransform(), shape, "object", props)
    plant.RegisterVisualGeometry(
        body, RigidTransform(), shape, "object_visual", np.array([0.9, 0.55, 0.1, 1.0])
    )
    return body


def resting_turn(
    scenario: ValidationScenario, primitive: Primitive, duration: float = 0.3
) -> float:
    """How far (deg) the scenario's object turns in ``duration`` s on its
    support with no robot near it: whether the presentation stands (an
    object on edge on a narrow pedestal may topple before the hand
    arrives). The object and the support are those ``build_station``
    makes for ``primitive`` planned with the scenario's grasp and
    parameters, on the same plant step."""
    config = scenario.validation
    g = scenario.make_grasp_type()
    X_PH = default_X_PH(primitive, g, scenario.make_params())
    model = _object_model(scenario, primitive)
    placed = place_object(scenario, primitive, g, X_PH, model.shape)
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlant(_plant_config(config), builder)
    body = _add_object(plant, model, config)
    _add_support(plant, placed.support_pieces, config)
    plant.Finalize()
    plant.SetDefaultFloatingBaseBodyPose(body, placed.X_WO)
    simulator = Simulator(builder.Build())
    simulator.AdvanceTo(duration)
    X_WO = plant.EvalBodyPoseInWorld(
        plant.GetMyContextFromRoot(simulator.get_context()), body
    )
    R = placed.X_WO.rotation().inverse() @ X_WO.rotation()
    return float(np.degrees(R.ToAngleAxis().angle()))


def _filter_arm_contacts(plant, scene_graph, arm, hand) -> None:
    """Excludes the arm's contacts with itself and with the hand it carries:
    the UR10e follows a path planned clear of them, and its own controller
    keeps it so; their contact pairs only cost time (7 % of a trial,
    measured, with the same verdicts and slips). The arm's contacts with
    the support (checked along the path) and the object stay."""
    geoms = lambda m: GeometrySet(  # noqa: E731
        [
            g
            for b in plant.GetBodyIndices(m)
            for g in plant.GetCollisionGeometriesForBody(plant.get_body(b))
        ]
    )
    manager = scene_graph.collision_filter_manager()
    manager.Apply(CollisionFilterDeclaration().ExcludeWithin(geoms(arm)))
    manager.Apply(CollisionFilterDeclaration().ExcludeBetween(geoms(arm), geoms(hand)))


def _set_gains(plant, arm, config: ValidationConfig) -> None:
    # Iterate over every actuator explicitly: before Finalize(),
    # GetJointActuatorIndices(model) is empty and gains set through it are
    # silently skipped (measured with drake 1.58).
    for i in range(plant.num_actuators()):
        a = plant.get_mutable_joint_actuator(JointActuatorIndex(i))
        name = a.joint().name()
        if a.model_instance() == arm:
            a.set_controller_gains(PdControllerGains(p=config.arm_kp, d=config.arm_kd))
        elif name.startswith("rh_WR"):
            a.set_controller_gains(
                PdControllerGains(p=config.wrist_kp, d=config.wrist_kd)
            )
        else:
            a.set_controller_gains(
                PdControllerGains(p=config.finger_kp, d=config.finger_kd)
            )
            a.set_effort_limit(config.finger_effort)
