"""What the planner knows of a candidate grasp, measured before any trial.

``candidate_terms`` measures a candidate (``candidates.Candidate``) with its
plan on the object's points (a mesh's surface samples; nothing else of the
object; a camera's cloud, with its fit where the cameras did not see,
``unseen_side``): each term is a number with a physical reason, and
``score`` weighs them (``ScoreWeights``). The terms:

- ``bulge``: how much deeper the object's points sit in the closed hand
  than the primitive's own surface does (m, the worst digit). The plan
  closes each digit onto the primitive; where the object stands out of
  it, that digit meets the object early and pushes it.
- ``hollow``: how much less deep the object reaches into the closed hand
  than the primitive (m, the mean over the digits the primitive touches):
  a digit that closes on air holds nothing.
- ``approach_hit``: the deepest object point in the open hand along its
  straight approach (m): the hand knocks the object before it closes.
- ``com_arm``: the horizontal distance from the object's centre of mass to
  the grip's centre (m): the weight's lever, which the grip must resist as
  a torque. The grip is the opposition of the thumb and the fingers: its
  centre is midway between the thumb's planned pad and the mean of the
  fingers' (``grip_centre``).
- ``load``: the weight over the grip's friction capacity
  (``scenario.grip_capacity``).
- ``residual``: the RMS distance of the object's points near the closed
  hand to the primitive (m): how well the primitive stands for the object
  where it is held.
- ``overhang``: 1 minus the most that a planned fingertip (a distal
  terminal) pushes up: the upward share of the inward normal of the
  primitive where that pad closes (0: a pad right under the object, which
  rests on it; 1: pads that only press sideways, so that friction alone
  carries the weight; up to 2: pads that all press down).
- ``rest_rank``: which of the object's resting poses it is presented in (0
  the most probable): a less probable rest is a shallower basin, which the
  approach and the closing fingers tip it out of more easily.
- ``fit_score``: how badly the candidate's shape fits the whole object (its
  RMS residual over the points' spread, ``fitting.ShapeFit.score``): a
  shape that stands poorly for the object puts the fixture's contacts and
  the plan's far from where the object is.
- ``aperture``: how far the planned grip is open, the distance from the
  thumb's distal terminal to the mean of the fingers' (m; terminals sit a
  fixed depth inside the primitive, where the plan's springs pull the
  pads, so it is the opening less a constant). The wider the hand must
  open, the more extended its digits: each joint's torque limit gives
  less force at a pad farther from it, and the pads meet the object's
  sides at a shallower angle, so that more of their push is along the
  surface; a wide pinch squeezes less and turns the object out more
  easily than a narrow one.
- ``other_shape``: 1 when the candidate's shape is not the one the fit
  chose for the whole object (``fitting.fit_primitive``: the graspable
  shape that fits it best, a near tie going to the simpler), else 0.

A candidate whose closure lies across the object's weight and whose plan
has no pad under it (``weight_unsupported``) is not tried at all: the
choice's check leaves it out, the camera's as well.

Frames (the package key): W world, P the primitive, H the hand base, O the
object (a mesh's own frame).
"""

from __future__ import annotations

import dataclasses

import numpy as np
from pydrake.math import RigidTransform, RotationMatrix

from drake_vmc.common.grasps import GraspType
from drake_vmc.common.primitives import Cylinder, Primitive, Sphere, primitive_shape
from drake_vmc.objects.hand_clearance import hand_shapes, shape_sdf
from drake_vmc.station.object_placement import (
    approach_direction_H,
    primitive_orientation,
)
from drake_vmc.station.scenario import ValidationConfig, grip_capacity
from drake_vmc.vmc.plan import GraspPlan

# Points within this distance of the closed hand count as where it holds
# (m): a pad's hydroelastic layer and the fit's noise.
NEAR_HAND = 0.01
# Poses sampled along the approach (path fractions; 1 is the grasp pose,
# where the open hand's designed clearance is a few millimetres).
APPROACH_FRACTIONS = (0.0, 0.25, 0.5, 0.75, 1.0)
# Points sampled on a primitive by ``primitive_samples`` (tests, tools).
PRIMITIVE_SAMPLES = 2000
# Within this distance of its nearest point (m), a probe's distance to the
# surface is taken to that point's tangent plane (several point spacings).
NEAR_PLANE = 0.01
# Farther, its side of the surface is that of the mean of the tangent-plane
# distances of this many nearest points: about a centimetre's patch of a
# mesh's samples (a few millimetres apart), every face round an edge.
SIGN_NEIGHBOURS = 16
# A digit's gap to the object counts up to this (m) in ``hollow``: beyond,
# it holds nothing either way.
GAP_CAP = 0.02
# A fitted primitive's sample is on the seen side of a cloud when a cloud
# point within this (m) faces its way (their normals' cosine over
# SEEN_FACING, 60 degrees): about twice the fits' RMS residual, so that a
# fit standing off the seen surface adds no second surface in front of it
# (``unseen_side``).
SEEN_RADIUS = 0.02
SEEN_FACING = 0.5
# The primitive's samples ``unseen_side`` chooses from: about a camera
# cloud's spacing over an object of the hand's size.
UNSEEN_SAMPLES = 1000


def primitive_samples(primitive: Primitive, n: int = PRIMITIVE_SAMPLES) -> np.ndarray:
    """``n`` points spread over the primitive's surface, in P (a fixed
    pattern: deterministic)."""
    rng = np.random.default_rng(0)
    if isinstance(primitive, Sphere):
        v = rng.normal(size=(n, 3))
        return primitive.radius * v / np.linalg.norm(v, axis=1, keepdims=True)
    if isinstance(primitive, Cylinder):
        r, L = primitive.radius, primitive.length
        side = int(n * L / (L + r))
        th = rng.uniform(0, 2 * np.pi, n)
        z = np.where(
            np.arange(n) < side,
            rng.uniform(-0.5 * L, 0.5 * L, n),
            np.sign(rng.uniform(-1, 1, n)) * 0.5 * L,
        )
        rho = np.where(np.arange(n) < side, r, r * np.sqrt(rng.uniform(0, 1, n)))
        return np.column_stack([rho * np.cos(th), rho * np.sin(th), z])
    h = 0.5 * np.asarray(primitive.size)
    p = rng.uniform(-1, 1, (n, 3)) * h
    axis = rng.integers(0, 3, n)
    p[np.arange(n), axis] = np.sign(rng.uniform(-1, 1, n)) * h[axis]
    return p


class SurfaceDistance:
    """The signed distance (m, negative inside) to a surface known by its
    points and outward normals: the distance to the nearest point's tangent
    plane within NEAR_PLANE of it (exact on a smooth surface, whatever the
    spacing of the points), farther the distance to the point, signed by
    the mean tangent-plane distance of the SIGN_NEIGHBOURS nearest points.
    Far from the surface the nearest point is most often on an edge or a
    corner, and its normal one face's (or a sliver's, askew): its plane
    alone can put a probe that faces the other face inside, where the
    faces all round the edge, the one that looks at the probe among them,
    put it outside.

    ``unseen``: (points, normals) standing in for the surface where the
    object was not seen (``unseen_side``); the distance is to both,
    ``points`` (what the residual is measured on) stays the object's."""

    def __init__(
        self,
        points: np.ndarray,
        normals: np.ndarray,
        unseen: tuple[np.ndarray, np.ndarray] | None = None,
    ):
        from scipy.spatial import cKDTree

        self.points, self.normals = points, normals
        if unseen is not None and len(unseen[0]):
            self._p = np.vstack([points, unseen[0]])
            self._n = np.vstack([normals, unseen[1]])
        else:
            self._p, self._n = points, normals
        self._tree = cKDTree(self._p)

    def __call__(self, x: np.ndarray) -> np.ndarray:
        if np.ndim(x) == 1:
            return self(np.asarray(x)[None, :])[0]
        x = np.asarray(x, dtype=float)
        k = min(SIGN_NEIGHBOURS, len(self._p))
        dist, nb = self._tree.query(x, k=k)
        dist, nb = dist.reshape(len(x), k)[:, 0], nb.reshape(len(x), k)
        i = nb[:, 0]
        plane = np.einsum("ij,ij->i", x - self._p[i], self._n[i])
        d = x[:, None, :] - self._p[nb]
        side = np.einsum("ikj,ikj->ik", d, self._n[nb]).mean(axis=1)
        far = np.where(side < 0.0, -dist, dist)
        return np.where(dist < NEAR_PLANE, plane, far)


def unseen_side(
    points: np.ndarray, normals: np.ndarray, primitive: Primitive
) -> tuple[np.ndarray, np.ndarray]:
    """The fitted ``primitive``'s surface samples (and outward normals, in
    its frame P, as ``points`` and ``normals``, a cloud's) where the cloud
    did not see the object: no cloud point within SEEN_RADIUS faces the
    sample's way (normals within 60 degrees). A camera sees one side; far
    from it every probe's nearest points are the seen side's, whose
    normals face the camera, so a digit beyond the object (a pinch's
    fingers behind it) counted as deep inside it as the object is wide.
    There the fit is all the planner knows of the object, and it stands
    for it."""
    from scipy.spatial import cKDTree

    s = primitive_samples(primitive, UNSEEN_SAMPLES)
    m = _outward_normals(primitive_shape(primitive), s)
    k = min(SIGN_NEIGHBOURS, len(points))
    dist, nb = cKDTree(points).query(s, k=k, distance_upper_bound=SEEN_RADIUS)
    dist, nb = dist.reshape(len(s), k), nb.reshape(len(s), k)
    found = np.isfinite(dist)
    n_nb = np.asarray(normals)[np.where(found, nb, 0)]
    facing = found & (np.einsum("ikj,ij->ik", n_nb, m) > SEEN_FACING)
    keep = ~facing.any(axis=1)
    return s[keep], m[keep]


def _digit_depths(probes, sdf) -> dict[str, float]:
    """Per digit, how deep its deepest geometry is inside the body whose
    signed distance is ``sdf`` (m; negative: the gap to it)."""
    out: dict[str, float] = {}
    for digit, p, r in probes:
        depth = float(np.max(r - sdf(p)))
        out[digit] = max(out.get(digit, -np.inf), depth)
    return out


@dataclasses.dataclass(frozen=True, kw_only=True)
class CandidateTerms:
    """The terms of one candidate (see the module docstring), in metres
    except ``load`` (a ratio); ``touching`` the digits the object's points
    enter at the planned grasp, ``opposed`` 1 when the thumb and another
    digit are among them (0: no two pads squeeze it between them)."""

    bulge: float
    hollow: float
    approach_hit: float
    com_arm: float
    load: float
    residual: float
    touching: int
    overhang: float = 0.0
    rest_rank: int = 0
    fit_score: float = 0.0
    other_shape: int = 0
    aperture: float = 0.0
    opposed: int = 1

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)


def _outward_normals(shape, p: np.ndarray, h: float = 1e-5) -> np.ndarray:
    """The unit gradients (n, 3) of the shape's signed distance at the
    points ``p`` (n, 3; central differences): its outward normals where
    they lie on it."""
    p = np.atleast_2d(np.asarray(p, dtype=float))
    g = np.column_stack(
        [
            (shape_sdf(shape, p + h * e) - shape_sdf(shape, p - h * e)) / (2 * h)
            for e in np.eye(3)
        ]
    )
    return g / np.maximum(np.linalg.norm(g, axis=1, keepdims=True), 1e-12)


def _thumb_and_fingers(plan: GraspPlan) -> tuple[np.ndarray, np.ndarray]:
    """The thumb's planned pad and the fingers' (their distal terminals), in P."""
    names = plan.terminal_points
    p = np.asarray(plan.terminal_positions)
    fingers = [
        i for i, n in enumerate(names) if n.endswith("_distal") and n != "th_distal"
    ]
    return p[names.index("th_distal")], p[fingers]


def grip_aperture(plan: GraspPlan) -> float:
    """How far the planned grip is open (m): from the thumb's distal
    terminal to the mean of the fingers' (``grip_centre``'s ends)."""
    thumb, fingers = _thumb_and_fingers(plan)
    return float(np.linalg.norm(fingers.mean(axis=0) - thumb))


def grip_centre(plan: GraspPlan) -> np.ndarray:
    """Midway (in P) between the thumb's planned pad and the mean of the
    fingers' pads (their distal terminals): the middle of the grip's
    opposition."""
    thumb, fingers = _thumb_and_fingers(plan)
    return 0.5 * (thumb + fingers.mean(axis=0))


def candidate_terms(
    plan: GraspPlan,
    surface: SurfaceDistance,
    p_PCm: np.ndarray,
    *,
    mass: float,
    support_kind: str,
    R_WP: RotationMatrix | None = None,
    config: ValidationConfig | None = None,
) -> CandidateTerms:
    """The terms of the grasp ``plan`` of an object whose surface (its
    points and normals in P) is ``surface`` and centre of mass ``p_PCm``
    (in P), of ``mass`` (kg), presented on ``support_kind`` (``R_WP``: the
    primitive's orientation when the presentation sets it, else the
    grasp's)."""
    config = config or ValidationConfig()
    g = plan.grasp_type
    hand = hand_shapes()
    shape = primitive_shape(plan.primitive)

    def primitive_sdf(x):
        return shape_sdf(shape, x)

    probes = hand.probes(plan.X_PH, plan.q_final)
    got = _digit_depths(probes, surface)
    ref = _digit_depths(probes, primitive_sdf)
    digits = [k for k in got if k != "palm"]
    bulge = max(0.0, max(got[k] - ref[k] for k in digits))
    held = [k for k in digits if ref[k] > 0]
    hollow = (
        float(np.mean([max(0.0, ref[k] - max(got[k], -GAP_CAP)) for k in held]))
        if held
        else 0.0
    )
    touching = sum(got[k] > 0 for k in digits)
    opposed = got.get("th", 0.0) > 0 and any(got[k] > 0 for k in digits if k != "th")

    q0 = plan.q_trajectory.value(0.0).ravel()
    R_PH = plan.X_PH.rotation()
    d_P = R_PH @ approach_direction_H(g, config)
    hit = 0.0
    for s in APPROACH_FRACTIONS:
        back = (1.0 - s) * config.approach_distance * d_P
        X = RigidTransform(R_PH, plan.X_PH.translation() - back)
        hit = max(hit, max(_digit_depths(hand.probes(X, q0), surface).values()))

    if R_WP is None:
        R_WP = primitive_orientation(
            g, plan.X_PH, support_kind == "lying", support_kind
        )
    centre = grip_centre(plan)
    lever_W = R_WP @ (np.asarray(p_PCm) - centre)
    com_arm = float(np.hypot(lever_W[0], lever_W[1]))
    tips = [
        np.asarray(plan.terminal_positions[i])
        for i, n in enumerate(plan.terminal_points)
        if n.endswith("_distal")
    ]
    up_P = R_WP.matrix()[2, :]  # the world's up, in P
    pushes_up = float(np.max(-_outward_normals(shape, np.array(tips)) @ up_P))

    p = surface.points
    closed = hand.distances(p, plan.X_PH, plan.q_final)
    near = np.minimum.reduce(list(closed.values())) < NEAR_HAND
    residual = (
        float(np.sqrt(np.mean(primitive_sdf(p[near]) ** 2))) if near.any() else 0.0
    )
    return CandidateTerms(
        bulge=float(bulge),
        hollow=hollow,
        approach_hit=float(hit),
        com_arm=com_arm,
        load=9.81 * mass / grip_capacity(config),
        residual=residual,
        touching=int(touching),
        opposed=int(opposed),
        overhang=1.0 - pushes_up,
        aperture=grip_aperture(plan),
    )


def weight_unsupported(
    terms: CandidateTerms, grasp_type: GraspType, lying: bool, support_kind: str
) -> str:
    """Why the grasp cannot carry the object's weight ("" when it can): a
    grasp whose closure lies across the weight (the power sphere; the wrap
    round a lying cylinder, ``lying``) holds it on a pad that pushes up,
    and where no planned fingertip does (``overhang`` >= 1: every pad
    presses sideways or down) the weight pulls the object out through the
    hand's open side, against friction alone. The pinches and the wrap
    round a standing cylinder close across the weight's direction, and
    friction along their pads carries it by design. The bound 1 is the
    term's definition (no pad pushes up), not a fitted constant.

    On a stand only (``support_kind`` not "table"): a fixture leaves room
    under the object (a pedestal narrower than it, cradles at its ends), so
    a plan with no pad under it is a primitive the hand closes on the
    wrong way (a cube's lying cylinder, its pads on top). On the table the
    plan's pads stop on the table by design (the support plane); a low
    object's sides are all they can meet, the grip is a squeeze, as the
    tip pinch's, and the table's score weighs it. Of the tune halves'
    candidates tried with no pad under them, none of the stands' 6 held,
    1 of the table's 11 (a brick squeezed by the ball's fingers)."""
    across = grasp_type is GraspType.POWER_SPHERE or (
        grasp_type is GraspType.MEDIUM_WRAP and lying
    )
    if across and support_kind != "table" and terms.overhang >= 1.0:
        return (
            f"no fingertip under it: the {grasp_type.value} closes across its "
            f"weight and no planned pad pushes up (overhang "
            f"{terms.overhang:.2f} >= 1)"
        )
    return ""


PINCHES = (GraspType.LATERAL_PINCH, GraspType.TIP_PINCH)


def unopposed(terms: CandidateTerms, grasp_type: GraspType) -> str:
    """Why a pinch's plan cannot grip the object ("" when it can): a pinch
    holds by squeezing the object between the thumb's pad and the
    fingers', and where its planned pads do not enter the object's points
    on both sides (the thumb and at least one other digit, ``opposed``)
    they close on air on one side: nothing opposes the other pads' push
    (the object stands narrower under the pads than the box it was
    pinched as, an L-shaped piece whose wide part lies beside them). The
    bound is the term's definition (a pad enters or it does not), not a
    fitted constant; the wraps and the sphere hold with the palm and
    every finger round the object and are not asked."""
    if grasp_type in PINCHES and not terms.opposed:
        return (
            f"no opposition: the {grasp_type.value}'s thumb and fingers do not "
            f"both meet the object ({terms.touching} digits touch it)"
        )
    return ""


@dataclasses.dataclass(frozen=True, kw_only=True)
class ScoreWeights:
    """How much each term costs (per metre, ``load`` per unit ratio); the
    candidate with the lowest cost is tried first. Chosen on the tune half
    of the development sets (see ``choice``); ``grasp`` adds a constant per
    grasp type (its prior reliability on objects it suits)."""

    bulge: float = 0.0
    hollow: float = 0.0
    approach_hit: float = 0.0
    com_arm: float = 0.0
    load: float = 0.0
    residual: float = 0.0
    overhang: float = 0.0
    rest_rank: float = 0.0
    fit_score: float = 0.0
    other_shape: float = 0.0
    aperture: float = 0.0
    grasp: dict = dataclasses.field(default_factory=dict)
    # A constant per presentation (its registry name): a user's preference
    # for a fixture of their own, say.
    presentation: dict = dataclasses.field(default_factory=dict)


def cost(
    terms: CandidateTerms, grasp_type: GraspType, w: ScoreWeights, source: str = ""
) -> float:
    """The weighted sum of ``terms`` plus the grasp's and the presentation's
    (``source``) constants (lower is better)."""
    return (
        w.bulge * terms.bulge
        + w.hollow * terms.hollow
        + w.approach_hit * terms.approach_hit
        + w.com_arm * terms.com_arm
        + w.load * terms.load
        + w.residual * terms.residual
        + w.overhang * terms.overhang
        + w.rest_rank * terms.rest_rank
        + w.fit_score * terms.fit_score
        + w.other_shape * terms.other_shape
        + w.aperture * terms.aperture
        + float(w.grasp.get(grasp_type.value, 0.0))
        + float(w.presentation.get(source, 0.0))
    )
