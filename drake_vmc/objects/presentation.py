"""How an object given as a mesh is put before the hand: the ways of the
presentation registry (``candidates``), and the fixed rules they replace.

Each way places the mesh in one of its stable resting poses on a plane,
with the fitted primitive where the grasp puts its primitive (the mesh at
X_PO = X_MP⁻¹, so that the planned and the fitted primitive coincide), on
the fixture it rests on. ``present_by_rules(path)`` is the decision tree
the scored choice (``choice.present_object``) replaced, kept to measure
against: it fits the mesh's primitive (``meshes.fit_mesh``) and presents
it (``present_mesh``): the mesh in its most probable stable
resting pose on a plane, with the fitted primitive where the grasp puts its
primitive (the mesh at X_PO = X_MP⁻¹, so that the planned and the fitted
primitive coincide), and the fixture it rests on. A cylinder that lies is
presented lying on end cradles and wrapped from the top at its centre of
mass; one that stands, on its table; a ball upright on its cradle; a box
on edge on its pedestal, a large one pinched at its top edge from above;
an open container that no primitive fits whole, pinched by its rim.

Frames (the package key): W world, P the primitive, M the mesh's frame, O
the real object (here O = M).
"""

from __future__ import annotations

import dataclasses

import numpy as np
from pydrake.common.eigen_geometry import AngleAxis
from pydrake.common.schema import Transform
from pydrake.math import RigidTransform, RotationMatrix

from drake_vmc.common.grasps import GRASP_FOR_PRIMITIVE, GraspType
from drake_vmc.common.primitives import Cylinder, FlatBox, Primitive, Sphere
from drake_vmc.common.support_plane import SupportPlane
from drake_vmc.objects.fitting import (
    FitError,
    PrimitiveFit,
    ShapeFit,
    planning_primitive,
)
from drake_vmc.objects.meshes import (
    fit_mesh,
    load_mesh,
    mesh_com,
    resting_ups,
    sample_surface,
)
from drake_vmc.objects.orientation import (
    about_z,
    axial_shift_to_com,
    fingers_side_worse,
    long_side_along_fingers,
    up_in_P,
)
from drake_vmc.objects.rim import RIM_BOX_LENGTH, fit_rim, rim_box_pose
from drake_vmc.station.object_placement import (
    TOP_PINCH_SUPPORT,
    is_lying_axis,
    is_standing_axis,
    primitive_orientation,
)
from drake_vmc.station.real_objects import MeshObject
from drake_vmc.station.scenario import (
    PrimitiveSpec,
    SupportSpec,
    ValidationConfig,
    ValidationScenario,
)
from drake_vmc.station.standing import resting_motion, resting_motions
from drake_vmc.station.trial import object_spec, primitive_scenario
from drake_vmc.station.verdict import FALL_DROP
from drake_vmc.vmc.plan import GraspPlan, thumb_pad
from drake_vmc.vmc.planning import plan_grasp

# The wrap from the top takes a lying cylinder of at most this radius (m)
# and at least this length (m): thicker, the fingers close less than half
# around it; shorter, the end cradles stand in the hand's way. Out of that
# range a lying object goes to its sphere fit when that is graspable, else
# it is stood on end.
LYING_MAX_RADIUS = 0.0275
LYING_MIN_LENGTH = 0.10

# m; a box at least this tall on edge (its shorter in-plane side) and longer
# than SIDE_PINCH_MAX_DEPTH is pinched at its top edge from above
# (``takes_top_pinch``): the side pinch leaves its centre of mass half its
# length beyond the grip, while from the top it hangs under the grip. The
# thumb and index reach about this far down the box's faces from the top.
TOP_PINCH_MIN_HEIGHT = 0.09
SIDE_PINCH_MAX_DEPTH = 0.12

# deg; a presentation whose object turns more than this on its support in
# TOPPLE_CHECK_TIME s, with no robot near, does not stand. (A mesh settles
# a few degrees from its computed resting pose; what topples turns tens of
# degrees.)
TOPPLE_TURN_DEG = 10.0
TOPPLE_CHECK_TIME = 0.6
# The most probable resting poses tried for a presentation that falls: the
# rest are rare (trimesh's quasi-static probabilities) and each try costs a
# short simulation.
MAX_RESTING_POSES = 4

# Surface samples for the rim (its top band is a few millimetres).
RIM_SAMPLES = 12000


def takes_top_pinch(size) -> bool:
    """Whether a box of ``size`` is pinched from the top
    (TOP_PINCH_MIN_HEIGHT, SIDE_PINCH_MAX_DEPTH)."""
    s = sorted(size)
    return s[1] >= TOP_PINCH_MIN_HEIGHT and s[2] > SIDE_PINCH_MAX_DEPTH


def thumb_pad_shift(plan: GraspPlan, com_P: np.ndarray) -> np.ndarray:
    """How far (in P, m) to move an object along the box's top edge (P's y)
    to hang its centre of mass ``com_P`` under the thumb's planned pad: the
    point about which a box pinched from the top swings as it leaves its
    support."""
    return np.array([0.0, float(thumb_pad(plan)[1]) - float(com_P[1]), 0.0])


@dataclasses.dataclass(frozen=True, kw_only=True)
class PresentationRules:
    """Which of the presentation's rules apply (each on by default; off, or
    reversed, to measure what it does)."""

    # Slide the wrap along the axis to the centre of mass
    # (``orientation.axial_shift_to_com``); False: wrap the fitted middle.
    wrap_at_com: bool = True
    # Which way round the lying cylinder is turned about the vertical:
    # "rule" (``orientation.fingers_side_worse``), "reversed" (the other
    # way) or "as_fitted" (never turned).
    lying_side: str = "rule"
    # A ball or a lying cylinder that falls off its fixture is presented in
    # another resting pose or as its other fit (``present_mesh``).
    must_stand: bool = True

    def __post_init__(self):
        if self.lying_side not in ("rule", "reversed", "as_fitted"):
            raise ValueError(
                "PresentationRules.lying_side must be 'rule', 'reversed' or "
                f"'as_fitted', got {self.lying_side!r}"
            )


DEFAULT_RULES = PresentationRules()


@dataclasses.dataclass
class MeshPresentation:
    """How a mesh is put before the hand: the primitive to plan on (at the
    origin of its own frame P), the mesh's pose in P and its support."""

    primitive: Primitive
    X_PO: RigidTransform
    support: SupportSpec
    # "lying", "standing", "upright" (a ball), "from the top" (a box), "by
    # its rim" or "as planned".
    how: str
    # The fit it presents.
    fit: PrimitiveFit | None = None
    # The plan on ``primitive`` when the presentation needed it.
    plan: GraspPlan | None = None
    # The primitive's pose in W when the presentation sets it (a rim's box
    # leans with the wall); None: the grasp's placement.
    X_WP: RigidTransform | None = None
    # How it was chosen (``choice.MeshChoice.to_dict``: the chosen candidate
    # and the runner-ups with their terms and costs); None by the rules.
    choice: dict | None = None
    # The support as a plane in P, for a plan whose fingers stop on it (an
    # object found on a table: ``virtual_plane.VirtualPlane``); None: the
    # published mechanism.
    support_plane: SupportPlane | None = None


def present_mesh(
    path: str, fit: PrimitiveFit, rules: PresentationRules = DEFAULT_RULES
) -> MeshPresentation:
    """The presentation of the mesh at ``path`` with its fitted primitive
    (see the module docstring), in its most probable resting pose. A
    presentation must stand: a ball or a lying cylinder that would roll or
    fall off its fixture before the hand comes (``falls``) is presented in
    its next probable resting pose, or as its other graspable fit, the
    first of those that stands (``rules.must_stand``)."""
    ups = resting_ups(path)
    shown = _present_in(path, fit, rules, ups[0])
    if not rules.must_stand or shown.how not in ("upright", "lying"):
        return shown
    if not falls(path, shown):
        return shown
    for alt_fit, up in _alternatives(fit, ups):
        alt = _present_in(path, alt_fit, rules, up)
        if not falls(path, alt):
            return alt
    return shown


def _alternatives(fit: PrimitiveFit, ups):
    """(fit, up) to try when the first presentation falls: the same fit in
    the next MAX_RESTING_POSES - 1 probable resting poses, then each other
    graspable fit in each of the MAX_RESTING_POSES."""
    ups = ups[:MAX_RESTING_POSES]
    out = [(fit, up) for up in ups[1:]]
    for kind in ("sphere", "cylinder"):
        other = fit.fits.get(kind)
        if kind == fit.kind or other is None or not other.graspable:
            continue
        alt = dataclasses.replace(
            fit,
            kind=kind,
            primitive=other.primitive,
            runner_up=fit.kind,
            reason=f"{fit.reason}; presented as its {kind} fit (the {fit.kind} "
            "did not stand)",
        )
        out += [(alt, up) for up in ups]
    return out


def _present_in(
    path: str, fit: PrimitiveFit, rules: PresentationRules, up: np.ndarray
) -> MeshPresentation:
    """The presentation with the mesh resting with ``up`` (in M) up. A
    cylinder that would lie outside the top wrap's range (LYING_MAX_RADIUS,
    LYING_MIN_LENGTH) is presented as its sphere fit when that is
    graspable, else stood on its end when it stands so (``_stood_up``)."""
    shown = _present(path, fit, rules, up)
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
            return _present(path, alt, rules, up)
        standing = _stood_up(path, fit)
        if standing is not None:
            return standing
    return shown


def falls(path: str, m: MeshPresentation) -> bool:
    """Whether the mesh presented as ``m`` drops more than the verdict's
    ``FALL_DROP`` on its fixture, no robot near, in the time a trial gives
    it before the hand arrives (its settling and approach): a ball rolls in
    its cradle without dropping; one that rolls off it drops."""
    g = GRASP_FOR_PRIMITIVE[m.primitive.kind]
    scenario = _stand_scenario(path, m, g)
    before_hand = scenario.validation.settle_time + scenario.validation.approach_time
    _, drop = resting_motion(scenario, m.primitive, before_hand)
    return drop > FALL_DROP


def _stand_scenario(path: str, m: MeshPresentation, grasp_type: GraspType):
    return ValidationScenario(
        primitive=PrimitiveSpec.of(m.primitive),
        grasp_type=grasp_type.value,
        object=object_spec(MeshObject(path=str(path)), m.X_PO),
        primitive_pose=None if m.X_WP is None else Transform(m.X_WP),
        support=m.support,
    )


def stands(
    path: str,
    m: MeshPresentation,
    grasp_type: GraspType,
    duration: float = TOPPLE_CHECK_TIME,
) -> bool:
    """Whether the mesh presented as ``m`` stays put on its support, no
    robot near (it turns less than TOPPLE_TURN_DEG in ``duration`` s)."""
    return all(t < TOPPLE_TURN_DEG for t in _turns(path, m, grasp_type, (duration,)))


def _turns(path, m, grasp_type, times) -> list[float]:
    """How far (deg) the mesh presented as ``m`` has turned on its support
    at each of ``times`` (s), from one settle that stops once it has
    toppled (TOPPLE_TURN_DEG: the list then ends at that time)."""
    scenario = _stand_scenario(path, m, grasp_type)
    motions = resting_motions(scenario, m.primitive, times, TOPPLE_TURN_DEG)
    return [t for t, _ in motions]


def _stood_up(path: str, fit: PrimitiveFit) -> MeshPresentation | None:
    """A cylinder that lies out of the top wrap's range, stood on its end:
    in the most probable of its stable poses with the fitted axis standing
    in which it stands (``stands``), wrapped from the side on its table;
    None when it stands in none."""
    X_MP = fit.primitive.X_WP
    primitive = planning_primitive(
        dataclasses.replace(fit.primitive, X_WP=RigidTransform())
    )
    axis_M = X_MP.rotation().col(2)
    for up in resting_ups(path):
        along = float(up @ axis_M)
        if not is_standing_axis(along):
            continue
        m = present_standing(primitive, X_MP, along, fit)
        if stands(path, m, GraspType.MEDIUM_WRAP):
            return m
    return None


def why_unstable(
    path: str,
    m: MeshPresentation,
    grasp_type: GraspType,
    hold: float = TOPPLE_CHECK_TIME,
) -> str:
    """Why the mesh presented as ``m`` does not stay on its fixture before
    the hand comes ("" when it does): a ball or a lying cylinder that drops
    off its cradle (``falls``), an object on a table or a pedestal that
    topples (``stands``), in TOPPLE_CHECK_TIME and, when ``hold`` is longer
    (a pose that is not a rest: ``Presentation.stand_time``), still at
    ``hold`` s, from the same settle. A rim's bowl stands on its base as it
    rests."""
    if m.how in ("upright", "lying"):
        return "falls off its fixture" if falls(path, m) else ""
    if m.how == "by its rim":
        return ""
    times = (TOPPLE_CHECK_TIME,) + ((hold,) if hold > TOPPLE_CHECK_TIME else ())
    turns = _turns(path, m, grasp_type, times)
    if turns[0] >= TOPPLE_TURN_DEG:
        return "does not stand on its support"
    if turns[-1] >= TOPPLE_TURN_DEG:
        return f"does not stand for the {hold:.1f} s before the fingers close"
    return ""


def present_standing(
    primitive: Primitive, X_MP: RigidTransform, along: float, fit: PrimitiveFit
) -> MeshPresentation:
    """The cylinder standing on its table, the primitive's axis up along the
    rest's up (``along``: the up's component on the fitted axis; flipped
    when negative)."""
    flip = RigidTransform(RotationMatrix.MakeXRotation(np.pi), np.zeros(3))
    X_MP2 = X_MP if along > 0 else X_MP @ flip
    return MeshPresentation(primitive, X_MP2.inverse(), SupportSpec(), "standing", fit)


def hung_under_thumb(path: str, m: MeshPresentation) -> MeshPresentation:
    """``m`` with the object slid along the box's top edge so that its
    centre of mass is under the pad of the thumb (``thumb_pad_shift``)."""
    plan = plan_grasp(m.primitive, GraspType.LATERAL_PINCH)
    com_P = m.X_PO @ mesh_com(path)
    X_PO = RigidTransform(thumb_pad_shift(plan, com_P)) @ m.X_PO
    return dataclasses.replace(m, X_PO=X_PO, plan=plan)


def box_presentations(
    path: str, fit: PrimitiveFit, *, top: bool | None = None
) -> list[MeshPresentation]:
    """The ways the pinch takes a box, none checked to stand: from the top
    (on edge on a pedestal, its longer side horizontal, pinched at its top
    edge from above, the centre of mass under the thumb; ``top`` None: when
    ``takes_top_pinch``, True: always, False: never), then the side pinch
    in the fitted frame, then that frame turned a quarter about the thin
    axis (a fitted box is only an approximation of the object's edge)."""

    def shown(X_MP: RigidTransform, size, how: str, support: str = "auto"):
        primitive = dataclasses.replace(fit.primitive, size=size, X_WP=RigidTransform())
        return MeshPresentation(
            primitive, X_MP.inverse(), SupportSpec(kind=support), how, fit
        )

    X_MP, size = fit.primitive.X_WP, fit.primitive.size
    quarter = RigidTransform(RotationMatrix.MakeXRotation(np.pi / 2), np.zeros(3))
    turned_size = (size[0], size[2], size[1])
    out = []
    if takes_top_pinch(size) if top is None else top:
        # From the top the box's y is horizontal: its longer side.
        X_top, size_top = (
            (X_MP, size) if size[1] >= size[2] else (X_MP @ quarter, turned_size)
        )
        out.append(
            hung_under_thumb(
                path, shown(X_top, size_top, "from the top", TOP_PINCH_SUPPORT)
            )
        )
    out.append(shown(X_MP, size, "as planned"))
    out.append(shown(X_MP @ quarter, turned_size, "as planned"))
    return out


def present_box(path: str, fit: PrimitiveFit) -> MeshPresentation:
    """A box as the pinch takes it (``box_presentations``): the first way
    in which the object stands, else the side pinch in the fitted frame."""
    ways = box_presentations(path, fit)
    for m in ways:
        if stands(path, m, GraspType.LATERAL_PINCH):
            return m
    return ways[-2]


def present_ball(path, fit, primitive, X_MP, up_P) -> MeshPresentation:
    """A ball upright on its cradle: its frame turned so that the rest's up
    is the grasp's, then its long side along the fingers."""
    want = up_in_P(primitive, GraspType.POWER_SPHERE)
    R = RotationMatrix.MakeFromOneVector(up_P, 2)
    R_want = RotationMatrix.MakeFromOneVector(want, 2)
    X_MP2 = X_MP @ RigidTransform(R @ R_want.inverse(), np.zeros(3))
    X_PO = long_side_along_fingers(path, X_MP2.inverse(), primitive, want)
    return MeshPresentation(primitive, X_PO, SupportSpec(), "upright", fit)


def present_lying(path, fit, primitive, X_MP, up_P, rules) -> MeshPresentation:
    """A lying cylinder on end cradles: its frame turned about its axis so
    that the lying presentation's up is the rest's, slid along the axis to
    the centre of mass (shortened by twice the shift, so that its far end
    and the cradles stay under the object), and turned half round the
    vertical when its fingers' side is the worse (``fingers_side_worse``)."""
    u = up_in_P(primitive, GraspType.MEDIUM_WRAP, lying=True)
    theta = np.arctan2(up_P[1], up_P[0]) - np.arctan2(u[1], u[0])
    shift = (
        axial_shift_to_com(path, X_MP, fit.primitive.length)
        if rules.wrap_at_com
        else 0.0
    )
    X_MP2 = X_MP @ about_z(theta) @ RigidTransform([0.0, 0.0, shift])
    primitive = dataclasses.replace(
        primitive, length=fit.primitive.length - 2.0 * abs(shift)
    )
    turn = rules.lying_side != "as_fitted" and fingers_side_worse(
        path, X_MP2, primitive
    ) == (rules.lying_side == "rule")
    if turn:
        X_MP2 = X_MP2 @ RigidTransform(RotationMatrix(AngleAxis(np.pi, u)), [0, 0, 0])
    return MeshPresentation(
        primitive, X_MP2.inverse(), SupportSpec(kind="lying"), "lying", fit
    )


def _present(
    path: str, fit: PrimitiveFit, rules: PresentationRules, up: np.ndarray
) -> MeshPresentation:
    X_MP = fit.primitive.X_WP
    primitive = planning_primitive(
        dataclasses.replace(fit.primitive, X_WP=RigidTransform())
    )
    if isinstance(fit.primitive, FlatBox):
        return present_box(path, fit)
    plain = MeshPresentation(
        primitive, X_MP.inverse(), SupportSpec(), "as planned", fit
    )
    if not isinstance(fit.primitive, (Cylinder, Sphere)):
        return plain
    up_P = X_MP.rotation().inverse() @ up  # the rest's up, in P
    if isinstance(fit.primitive, Sphere):
        return present_ball(path, fit, primitive, X_MP, up_P)
    along = float(up_P[2])
    if is_standing_axis(along):
        return present_standing(primitive, X_MP, along, fit)
    if not is_lying_axis(along):
        return plain
    return present_lying(path, fit, primitive, X_MP, up_P, rules)


def _rim_fit(
    whole: FitError, box: FlatBox, X_MP: RigidTransform, found
) -> PrimitiveFit:
    """The rim's box as the chosen fit ("box"); the whole object's box fit
    stays in the record as "whole_box"."""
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
    fits = {k: f for k, f in whole.fits.items() if k != "box"}
    if "box" in whole.fits:
        fits["whole_box"] = whole.fits["box"]
    return PrimitiveFit(
        "box",
        shape.primitive,
        {**fits, "box": shape},
        "",
        f"{whole}; its rim (radius {found.radius * 100:.1f} cm, wall "
        f"{found.thickness * 1e3:.1f} mm leaning {np.degrees(found.lean):.0f} "
        f"degrees) fitted as a box {box.size[0] * 1e3:.1f} mm thick",
    )


def present_rim(path: str, whole: FitError) -> MeshPresentation | None:
    """The mesh pinched by its rim from the top (``rim``), resting opening
    up on a pedestal, the thumb inside; None when it has no rim to pinch in
    any of its stable poses. ``whole`` is why no primitive fits the whole
    object."""
    points, normals = sample_surface(load_mesh(path), RIM_SAMPLES, seed=0)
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
    fit = _rim_fit(whole, box, X_PO.inverse(), found)
    return MeshPresentation(box, X_PO, support, "by its rim", fit, plan=plan, X_WP=X_WP)


def present_by_rules(
    path: str,
    *,
    kind: str | None = None,
    seed: int = 0,
    rules: PresentationRules = DEFAULT_RULES,
) -> MeshPresentation:
    """The mesh's fitted primitive and its presentation (``fit_mesh``,
    ``present_mesh``); an object that no graspable primitive fits as a
    whole is pinched by its rim when it is an open container
    (``present_rim``). Raises FitError otherwise."""
    try:
        fit = fit_mesh(path, kind=kind, seed=seed)
    except FitError as e:
        shown = present_rim(str(path), e) if kind is None and e.fits else None
        if shown is None:
            raise
        return shown
    return present_mesh(str(path), fit, rules)


def presented_scenario(
    path: str,
    shown: MeshPresentation,
    *,
    mass: float | None = None,
    collision: str = "mesh",
    config: ValidationConfig | None = None,
) -> ValidationScenario:
    """The trial of the mesh at ``path`` presented as ``shown``: the plan's
    primitive where the presentation puts it, the mesh at its X_PO on its
    support (the one scenario every pipeline runs: ``mesh_grasp.
    grasp_mesh``, the E5 sweep, the camera's ``grasp_unknown_mesh``)."""
    return primitive_scenario(
        shown.primitive,
        MeshObject(path=str(path), mass=mass, collision=collision),
        X_PO=shown.X_PO,
        X_WP=shown.X_WP,
        support=shown.support,
        config=config,
    )
