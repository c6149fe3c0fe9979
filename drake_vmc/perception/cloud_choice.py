"""The grasp of an object the cameras see, chosen as a mesh's is: each
graspable fit of the cloud is a candidate, planned and measured on the
cloud's own points with the terms and weights of the mesh pipeline
(``objects.scoring``, ``objects.choice.DEFAULT_WEIGHTS``), the cheapest
chosen. The object stays where it is (the cameras cannot re-present it),
so a candidate is a fit and its grasp at the fitted pose; its centre of
mass is that of the hull of the cloud and the best fit's far side
(``cloud_com``),
its mass the one given or the density times the cloud's hull.

Frames (the package key): W world, P the fitted primitive.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from pydrake.common.eigen_geometry import AngleAxis
from pydrake.math import RigidTransform, RotationMatrix

from drake_vmc.common.grasps import GraspParams, GraspType, resolve_grasp_type
from drake_vmc.common.primitives import Cylinder, FlatBox, Primitive
from drake_vmc.common.support_plane import SupportPlane
from drake_vmc.objects.choice import DEFAULT_STRATEGY, DEFAULT_WEIGHTS, cached_plan
from drake_vmc.objects.fitting import PrimitiveFit, planning_primitive
from drake_vmc.objects.orientation import wrap_shift
from drake_vmc.objects.presentation import takes_top_pinch, thumb_pad_shift
from drake_vmc.objects.scoring import (
    CandidateTerms,
    ScoreWeights,
    SurfaceDistance,
    candidate_terms,
    cost,
    unopposed,
    unseen_side,
    weight_unsupported,
)
from drake_vmc.objects.tip_pinch import (
    fit_footprints,
    pinch_sites,
    takes_tip_pinch,
)
from drake_vmc.station.object_placement import (
    TOP_PINCH_SUPPORT,
    fixture_takes,
    is_lying,
)
from drake_vmc.station.scenario import ValidationConfig
from drake_vmc.vmc.placement import default_params
from drake_vmc.vmc.plan import GraspPlan


@dataclasses.dataclass
class CloudCandidate:
    """One fit of the cloud as a grasp: the fitted primitive in W in the
    frame the grasp takes it (``prim``), the pose the hand approaches
    (``X_WP``), the primitive planned at P's origin and its plan."""

    kind: str
    grasp_type: GraspType
    params: GraspParams
    prim: Primitive
    X_WP: RigidTransform
    planned: Primitive
    plan: GraspPlan
    terms: CandidateTerms
    cost: float
    # "" unchecked, "ok" when the arm reaches it, else why not
    # (``unknown_object.grasp_unknown_object`` checks them in turn).
    check: str = ""
    # The verdict of its rehearsal on its own primitive ("" not rehearsed).
    rehearsal: str = ""

    def unsupported(self, support_kind: str) -> str:
        """Why it is not tried on ``support_kind`` ("" when it is): no pad
        of its plan carries the weight (``scoring.weight_unsupported``) or
        a pinch's pads do not meet the cloud's points on both sides
        (``scoring.unopposed``), as the mesh's check leaves such a
        candidate out. (A side the cameras do not see has no points to
        meet; on the 39 everyday meshes from the table the check changed
        no camera verdict.)"""
        lying = isinstance(self.planned, Cylinder) and is_lying(self.prim, self.X_WP)
        return weight_unsupported(
            self.terms, self.grasp_type, lying, support_kind
        ) or unopposed(self.terms, self.grasp_type)

    def to_dict(self) -> dict:
        return dict(
            kind=self.kind,
            grasp_type=self.grasp_type.value,
            cost=self.cost,
            terms=self.terms.to_dict(),
            check=self.check,
            rehearsal=self.rehearsal,
        )


def pinched_from_top(box: Primitive, support_kind: str = "") -> bool:
    """Whether the fitted ``box`` is pinched from the top: as its fixture
    is made for (the top pinch's pedestal, ``TOP_PINCH_SUPPORT``; the side
    pinch's, "pedestal"), elsewhere as its size says (``takes_top_pinch``)."""
    if not isinstance(box, FlatBox):
        return False
    if support_kind in (TOP_PINCH_SUPPORT, "pedestal"):
        return support_kind == TOP_PINCH_SUPPORT
    return takes_top_pinch(box.size)


def cloud_com(
    fit: PrimitiveFit,
    points: np.ndarray,
    normals: np.ndarray,
    table_z: float | None = None,
) -> np.ndarray:
    """The object's centre of mass as far as the cameras can tell (in W):
    the volume centroid of the convex hull of what they saw (``points``,
    with their ``normals``) and of the best fit's surface where they saw
    nothing (``scoring.unseen_side``: the fit stands for the far side);
    for an object resting on a table whose top is at ``table_z`` (m), also
    of the seen points dropped onto it: what lies under a seen surface,
    down to the table the object rests on, is the object's. The fit's own
    centre leaves out what it does not fit (a handle, a lump, a hammer's
    head, whose underside the fit of the handle does not stand for), and
    the points' centroid is pulled towards the camera by up to half the
    object's depth. On the tune halves' clouds this was the closest of
    these to the mesh's centre of mass, on the stands and from the table
    (``results/table/README.md``). The centroid only where no shape fits,
    or where the hull is flat."""
    import trimesh
    from scipy.spatial import QhullError

    f = fit.fits.get(fit.kind) if fit.kind else None
    points = np.asarray(points, dtype=float)
    m = points.mean(axis=0)
    if f is None or f.primitive is None:
        return m
    X_WP = f.primitive.X_WP
    R_PW = X_WP.rotation().inverse().matrix()
    p_P = (R_PW @ (points - X_WP.translation()).T).T
    n_P = (R_PW @ np.asarray(normals, dtype=float).T).T
    parts = [p_P, unseen_side(p_P, n_P, f.primitive)[0]]
    if table_z is not None and np.isfinite(table_z):
        under = points.copy()
        under[:, 2] = table_z
        parts.append((R_PW @ (under - X_WP.translation()).T).T)
    try:
        hull = trimesh.convex.convex_hull(np.vstack(parts))
    except (QhullError, ValueError):
        return m
    if not hull.volume > 0:
        return m
    return X_WP.multiply(np.asarray(hull.center_mass, dtype=float))


def cloud_mass(points: np.ndarray, config: ValidationConfig) -> float:
    """The density times the volume of the points' convex hull (kg): what
    the cameras can tell of a mass nobody gave."""
    from scipy.spatial import ConvexHull

    try:
        return config.object_density * float(ConvexHull(points).volume)
    except Exception:  # noqa: BLE001 - flat or degenerate: a thin object
        return 0.0


def cloud_candidates(
    fit: PrimitiveFit,
    points: np.ndarray,
    normals: np.ndarray,
    *,
    support_z: float,
    support_kind: str,
    present,
    params: GraspParams | None = None,
    mass: float | None = None,
    config: ValidationConfig | None = None,
    weights: ScoreWeights = DEFAULT_WEIGHTS,
    strategy: str = DEFAULT_STRATEGY,
    planner=None,
    found_on_table: bool = False,
) -> list[CloudCandidate]:
    """Each graspable fit of ``fit`` as a candidate, cheapest first
    (``strategy`` "rules": the fit's own choice alone, measured all the
    same; "scored": every graspable fit, a box's side pinch also in its
    frame turned a quarter about the thin axis, ``quarter_turned``, as the
    mesh's scored choice tries both).
    ``present(primitive_W, grasp_type, params, support_z, support_kind)``
    rests a fit on the support at ``support_z`` and puts it in the frame
    its grasp takes it on that fixture (``unknown_object``'s
    ``rest_on_support`` and ``present_for_grasp``). On a stand, only the
    grasps its fixture is made for are candidates
    (``object_placement.fixture_takes``): the object is where it was put
    for one of them (where the cloud offers none of them, the others).
    ``planner``: a ``PlannerConfig`` of one's own (None: the default's,
    whose plans the candidates share). ``found_on_table``: the object lies
    on a plain table where it was found (``candidates.DISPOSITIONS``), the
    table each plan's support plane, its fingers stopping on it
    (``choice.cached_plan``), and the box no lateral pinch's candidate
    (it takes a flat object on edge, which no table holds so) but the tip
    pinch's (``_tip_pinches``, with ``strategy`` "scored")."""
    config = config or ValidationConfig()
    mass = mass if mass else cloud_mass(points, config)
    on_table = found_on_table and np.isfinite(support_z)
    com = cloud_com(fit, points, normals, support_z if on_table else None)
    out = []
    kinds = [fit.kind] if fit.kind else []
    if strategy == "scored":
        kinds += [k for k, f in fit.fits.items() if k != fit.kind and f.graspable]
    kinds = [k for k in kinds if fit.fits[k].primitive and fit.fits[k].graspable]
    suited = [
        k
        for k in kinds
        if fixture_takes(support_kind, resolve_grasp_type(fit.fits[k].primitive, None))
    ]
    if not found_on_table and suited:
        kinds = suited
    for kind in kinds:
        f = fit.fits[kind]
        g = resolve_grasp_type(f.primitive, None)
        if on_table and g is GraspType.LATERAL_PINCH:
            continue
        p = params if params is not None and params.grasp_type is g else None
        p = p or GraspParams.default(g)
        prim = present(f.primitive, g, p, support_z, support_kind)
        frames = [(kind, prim)]
        side = g is GraspType.LATERAL_PINCH and not pinched_from_top(prim, support_kind)
        if side and strategy == "scored":
            frames.append((f"{kind} turned", quarter_turned(prim)))
        for label, shown in frames:
            out += _fit_candidate(
                label,
                shown,
                g,
                p,
                (points, normals, com),
                (support_z, support_kind, on_table),
                mass,
                config,
                weights,
                planner,
            )
    if on_table and strategy == "scored":
        out += _tip_pinches(
            fit, points, normals, com, support_z, mass, config, weights, planner
        )
    out.sort(key=lambda c: c.cost)
    return out


def quarter_turned(box: FlatBox) -> FlatBox:
    """``box`` (in W) in its frame turned a quarter about its thin axis, its
    two other sizes swapped: the side pinch's other edge, which the mesh's
    side pinch also tries (``presentation.box_presentations``)."""
    k = box.thin_axis
    axis = np.eye(3)[k]
    R = RotationMatrix(AngleAxis(np.pi / 2, axis))
    size = list(box.size)
    i, j = [a for a in range(3) if a != k]
    size[i], size[j] = size[j], size[i]
    return dataclasses.replace(
        box, size=tuple(size), X_WP=box.X_WP @ RigidTransform(R, np.zeros(3))
    )


def _fit_candidate(
    kind, prim, g, p, cloud, support, mass, config, weights, planner
) -> list[CloudCandidate]:
    """The grasp ``g`` (parameters ``p``) of the fit ``prim`` presented in W
    on ``support`` (its height, kind and whether it is the plain table),
    planned and scored on ``cloud`` (points, normals, centre of mass; none
    when its plan fails). A lying cylinder's wrap is slid along the axis to
    the centre of mass, the cylinder shortened by twice the slide, as a
    mesh's is (``presentation.present_lying``); a box pinched from the top
    is slid along its top edge to hang the centre of mass under the
    thumb's pad (``presentation.hung_under_thumb``)."""
    com = cloud[2]
    support_z, support_kind, on_table = support
    X_WP = prim.X_WP
    planned = planning_primitive(dataclasses.replace(prim, X_WP=RigidTransform()))
    if isinstance(planned, Cylinder) and is_lying(prim, X_WP):
        shift = wrap_shift(float((X_WP.inverse() @ com)[2]), planned.length)
        X_WP = X_WP @ RigidTransform([0.0, 0.0, shift])
        planned = dataclasses.replace(planned, length=planned.length - 2.0 * abs(shift))
    plane = SupportPlane.under(X_WP, support_z) if on_table else None
    try:
        plan = cached_plan(planned, g, p, planner=planner, plane=plane)
    except (RuntimeError, ValueError):
        return []
    if pinched_from_top(planned, support_kind):
        X_WP = X_WP @ RigidTransform(-thumb_pad_shift(plan, X_WP.inverse() @ com))
    terms = _terms(plan, *cloud, X_WP, mass, support_kind, config)
    c = cost(terms, g, weights, f"cloud {kind}")
    return [CloudCandidate(kind, g, p, prim, X_WP, planned, plan, terms, c)]


def _terms(
    plan, points, normals, com_W, X_WP, mass, support_kind, config
) -> CandidateTerms:
    """``scoring.candidate_terms`` of a plan at X_WP on the cloud's points
    and normals (in W), its centre of mass at ``com_W``; where the cameras
    did not see the object, on its planned primitive's surface
    (``scoring.unseen_side``)."""
    X_PW = X_WP.inverse()
    R = X_PW.rotation().matrix()
    p_P = (R @ points.T).T + X_PW.translation()
    n_P = (R @ normals.T).T
    return candidate_terms(
        plan,
        SurfaceDistance(p_P, n_P, unseen=unseen_side(p_P, n_P, plan.primitive)),
        R @ np.asarray(com_W) + X_PW.translation(),
        mass=mass,
        support_kind=support_kind,
        R_WP=X_WP.rotation(),
        config=config,
    )


def _tip_pinches(fit, points, normals, com, support_z, mass, config, weights, planner):
    """The tip pinch's candidates of a cloud on the table: the box round
    the footprint of each shape fitted to it (``tip_pinch.fit_footprints``;
    the cloud's own footprint stops where the camera's view does, and
    each shape is a guess at the far side it does not see: which fits the
    seen side best says little of how wide the object is behind it, a
    lemon's ball twice its width, a cube's ball a third lower than its
    top; the points the pads would meet are measured on each and the
    score weighs them), each box standing on the table (its
    bottom at ``support_z``: the lowest points the cameras see are above
    it) and turned half round the vertical if need be so that the fingers
    point away from the robot (+x) rather than at it, as the hand's
    canonical pose (``object_placement.hand_orientation``), then cut to
    what the pads meet of the fit's samples and the cloud's points
    (``tip_pinch.pinch_sites``), at its centre and through ``com`` (its
    centre of mass as far as the cameras can tell, ``cloud_com``); planned
    with ``planner`` as the fits' candidates are."""
    out = []
    for variant, X_WP, dims, samples in fit_footprints(fit.fits, [0.0, 0.0, 1.0]):
        R = X_WP.rotation().matrix()
        if R[0, 1] < 0:
            R = R @ np.diag([1.0, -1.0, -1.0])
        h, w, length = dims
        top = X_WP.translation()[2] + 0.5 * h
        h = top - support_z
        centre = np.array([*X_WP.translation()[:2], support_z + 0.5 * h])
        X_box = RigidTransform(RotationMatrix(R), centre)
        seen = np.vstack([samples, points])
        for suffix, (X_WS, size) in pinch_sites(seen, X_box, (h, w, length), com):
            if not takes_tip_pinch(size):
                continue
            out += _tip_pinch_candidate(
                variant + suffix,
                X_WS,
                size,
                (points, normals, com),
                support_z,
                mass,
                config,
                weights,
                planner,
            )
    return out


def _tip_pinch_candidate(
    variant, X_WP, dims, cloud, support_z, mass, config, weights, planner
) -> list[CloudCandidate]:
    """The tip pinch of the box ``dims`` at X_WP, planned and scored on
    ``cloud`` (its points, normals and centre of mass; none when its plan
    fails)."""
    g = GraspType.TIP_PINCH
    planned = FlatBox(size=dims)
    plane = SupportPlane.under(X_WP, support_z)
    p = default_params(planned, g)
    try:
        plan = cached_plan(planned, g, p, planner=planner, plane=plane)
    except (RuntimeError, ValueError):
        return []
    terms = _terms(plan, *cloud, X_WP, mass, "table", config)
    c = cost(terms, g, weights, f"cloud tip pinch {variant}")
    prim = dataclasses.replace(planned, X_WP=X_WP)
    return [CloudCandidate(f"box {variant}", g, p, prim, X_WP, planned, plan, terms, c)]
