"""The choice of a grasp among a mesh's candidates.

``choose(path)`` fits the mesh (``candidates.fit_all``), asks the registry
for its candidates (``candidates.mesh_candidates``), plans each on its
primitive, measures it on the mesh's points (``scoring.candidate_terms``)
and ranks them by cost (``scoring.cost``). The best is then checked, in
order, until one passes: it must stand on its support before the hand
comes (``presentation.falls``, ``presentation.stands``: a short settle
without the robot) and the arm must reach it (the station's IK). What
decides is only what a robot would know: the fitted primitives, the
points, the mass (given, else estimated from the points' volume), the
robot and its fixtures; never a trial on the object.

Frames (the package key): W world, P the primitive, O the object (its
mesh's frame M).
"""

from __future__ import annotations

import dataclasses
import functools
import time

import numpy as np

from drake_vmc.objects.candidates import (
    CANDIDATE_RESTS,
    DISPOSITIONS,
    Candidate,
    MeshFits,
    fit_all,
    mesh_candidates,
    presentation_named,
)
from drake_vmc.objects.fitting import FIT_SAMPLE, FitError
from drake_vmc.objects.meshes import (
    load_mesh,
    mesh_com,
    resting_ups,
    sampled_rest,
    surface_samples,
)
from drake_vmc.objects.presentation import (
    DEFAULT_RULES,
    MeshPresentation,
    PresentationRules,
    present_by_rules,
    presented_scenario,
    why_unstable,
)
from drake_vmc.objects.rehearsal import counts_against, rehearse
from drake_vmc.objects.scoring import (
    CandidateTerms,
    ScoreWeights,
    SurfaceDistance,
    candidate_terms,
    cost,
    unopposed,
    weight_unsupported,
)
from drake_vmc.station.arm_ik import UnreachableError
from drake_vmc.station.reach import check_reach
from drake_vmc.station.scenario import ValidationConfig
from drake_vmc.vmc.placement import (
    default_params,
    default_X_PH,
    placed_over_plane,
)
from drake_vmc.vmc.plan import GraspPlan, primitive_to_dict
from drake_vmc.vmc.planning import plan_grasp

# Surface points the terms are measured on: the fit's own sample size, so
# that the presentations that refit a shape read the same points
# (``meshes.surface_samples``).
SCORE_SAMPLES = FIT_SAMPLE
# How many candidates of the chosen grasp are rehearsed on their own
# primitives, at most, before the cheapest is taken all the same
# (``_first_passing``): a bound on cost, each rehearsal being a whole trial
# on a primitive (about a second on two cores), three keeping the whole
# grasp of a mesh within a few seconds.
REHEARSALS = 3

# The weights of the terms (per metre; ``load``, ``overhang``, ranks and
# scores per unit): minus the log-odds that a candidate holds, fitted on
# the tune halves of the development sets alone (``tools/candidate_table.py``
# tries every candidate, ``tools/choice_weights.py`` fits them; each term's
# reason is in ``scoring``). ``other_shape`` fitted with the wrong sign
# (more of it helping) and was dropped.
DEFAULT_WEIGHTS = ScoreWeights(
    bulge=8.48,
    hollow=23.4,
    approach_hit=5.94,
    com_arm=153.0,
    load=26.3,
    residual=321.0,
    overhang=0.112,
    rest_rank=0.0298,
    fit_score=2.64,
    other_shape=0.0,
    # Refitted with it, the tune halves held no more (results/choice/).
    aperture=0.0,
    # The tip pinch is never a stand's candidate.
    grasp={"power_sphere": -6.30, "medium_wrap": -6.28, "lateral_pinch": -6.36},
)


# The table's weights: fitted as the stands' are, on the tune halves of
# the table's candidate tables alone (every candidate of an object found
# on the table in seed 0's rest, tried), with the L2 penalty (100) that a
# two-fold split of those tune halves chose. The stands' weights were
# fitted where no object lay on a table and no tip pinch was tried; the
# two sets compared on the table's tune halves: ``results/table/``.
TABLE_WEIGHTS = ScoreWeights(
    bulge=0.0,
    hollow=0.0,
    approach_hit=8.58,
    com_arm=12.4,
    load=0.0,
    residual=4.24,
    overhang=0.0,
    rest_rank=0.0,
    fit_score=0.0,
    other_shape=0.0,
    # Refitted with it, the tune halves held no more (results/table/).
    aperture=0.0,
    grasp={
        "power_sphere": 0.00373,
        "medium_wrap": 0.0565,
        "lateral_pinch": 0.0,
        "tip_pinch": -0.382,
    },
)


def weights_for(disposition: str) -> ScoreWeights:
    """The scoring weights of the ``disposition``'s candidates: the
    table's (TABLE_WEIGHTS) or the stands' (DEFAULT_WEIGHTS)."""
    return TABLE_WEIGHTS if disposition == "table" else DEFAULT_WEIGHTS


@dataclasses.dataclass
class RankedCandidate:
    """A candidate with its plan, terms, cost and, once checked, whether it
    stands and is reached ("" unchecked, else "ok" or why not)."""

    candidate: Candidate
    plan: GraspPlan | None
    terms: CandidateTerms | None
    cost: float
    check: str = ""
    # The verdict of its rehearsal on its own primitive ("" not rehearsed).
    rehearsal: str = ""

    def to_dict(self, *, poses: bool = False) -> dict:
        """Its label, grasp, presentation, support, cost, check and terms;
        with ``poses`` also the presented primitive (in P), the object's
        pose in P and the hand's planned pose in P (4x4 nested lists)."""
        shown = self.candidate.presentation
        d = dict(
            label=self.candidate.label,
            presentation=self.candidate.source,
            grasp_type=self.candidate.grasp_type.value,
            presented=shown.how,
            support=shown.support.kind,
            cost=self.cost if np.isfinite(self.cost) else None,
            check=self.check,
            rehearsal=self.rehearsal,
            terms=self.terms.to_dict() if self.terms is not None else None,
        )
        if poses:
            d["primitive"] = primitive_to_dict(shown.primitive)
            d["X_PO"] = shown.X_PO.GetAsMatrix4().tolist()
            if self.plan is not None:
                d["X_PH"] = self.plan.X_PH.GetAsMatrix4().tolist()
            if shown.X_WP is not None:
                d["X_WP"] = shown.X_WP.GetAsMatrix4().tolist()
            if shown.support_plane is not None:
                d["support_plane"] = shown.support_plane.to_dict()
        return d


@dataclasses.dataclass
class MeshChoice:
    """The fits, every candidate ranked, and the chosen one (None when no
    candidate passes: ``why`` says so)."""

    fits: MeshFits
    ranked: list[RankedCandidate]
    chosen: RankedCandidate | None
    why: str
    wall_time: float
    # Wall time (s) of each stage: fit, candidates, score (plans and
    # terms), check (stands, reached).
    stage_times: dict = dataclasses.field(default_factory=dict)
    # Where the object was ("stand" or "table") and, on the table, the
    # resting pose it was found in: its index among the mesh's stable
    # poses (most probable first), its up in M and its probability.
    disposition: str = "stand"
    rest: dict | None = None

    @property
    def presentation(self) -> MeshPresentation | None:
        if self.chosen is None:
            return None
        return dataclasses.replace(
            self.chosen.candidate.presentation, plan=self.chosen.plan
        )

    def to_dict(self) -> dict:
        return dict(
            chosen=(
                self.chosen.to_dict(poses=True) if self.chosen is not None else None
            ),
            candidates=[r.to_dict() for r in self.ranked],
            why=self.why,
            choice_wall_s=self.wall_time,
            stage_wall_s=self.stage_times,
            disposition=self.disposition,
            rest=self.rest,
        )


def cached_plan(
    primitive, grasp_type, params=None, planner=None, plane=None
) -> GraspPlan:
    """``plan_grasp`` of a primitive at P's origin, shared by the candidates
    that present the same primitive (a ball in each of its rests, a
    standing cylinder turned about its axis): the plan depends on the
    primitive's sizes, the grasp, its parameters and the support ``plane``
    (a ``SupportPlane`` in P; None: the published mechanism) alone (a
    ``planner`` config of one's own is planned afresh). With a plane the
    hand starts clear of it (``placement.placed_over_plane``)."""
    X_PH = None
    if plane is not None:
        params = params or default_params(primitive, grasp_type)
        X_PH = default_X_PH(primitive, grasp_type, params)
        params, X_PH = placed_over_plane(grasp_type, params, X_PH, plane)
    if planner is not None:
        return plan_grasp(
            primitive,
            grasp_type,
            params,
            X_PH=X_PH,
            config=planner,
            support_plane=plane,
        )
    key = (
        grasp_type.value,
        primitive.kind,
        tuple(np.round(primitive.half_extents(), 12)),
        tuple(np.round(primitive.X_WP.GetAsMatrix4().ravel(), 12)),
        repr(params),
        None
        if plane is None
        else (tuple(np.round(plane.normal_P, 9)), round(plane.offset, 9)),
    )
    if key not in _PLANS:
        if len(_PLANS) >= 64:
            _PLANS.pop(next(iter(_PLANS)))
        _PLANS[key] = plan_grasp(
            primitive, grasp_type, params, X_PH=X_PH, support_plane=plane
        )
    return _PLANS[key]


_PLANS: dict = {}


@functools.lru_cache(maxsize=64)
def _points(path: str) -> tuple[np.ndarray, np.ndarray, float]:
    """(surface samples in O, their normals, the mesh's volume in m³)."""
    points, normals = surface_samples(path, SCORE_SAMPLES, 1)
    return points, normals, float(abs(load_mesh(path).volume))


def measure(
    path: str,
    candidate: Candidate,
    *,
    mass: float | None = None,
    config: ValidationConfig | None = None,
    fitted_kind: str | None = None,
) -> RankedCandidate:
    """``candidate`` planned on its primitive and measured on the mesh's
    points (cost not yet weighed: 0). A plan that fails is an infinite
    cost."""
    config = config or ValidationConfig()
    shown = candidate.presentation
    points, normals, volume = _points(str(path))
    mass = mass if mass else config.object_density * volume
    try:
        plan = shown.plan or cached_plan(
            shown.primitive, candidate.grasp_type, plane=shown.support_plane
        )
    except (RuntimeError, ValueError) as e:
        return RankedCandidate(candidate, None, None, float("inf"), f"no plan: {e}")
    X_PO = shown.X_PO
    R_PO = X_PO.rotation().matrix()
    surface = SurfaceDistance(
        (R_PO @ points.T).T + X_PO.translation(), (R_PO @ normals.T).T
    )
    R_WP = None if shown.X_WP is None else shown.X_WP.rotation()
    terms = candidate_terms(
        plan,
        surface,
        X_PO @ mesh_com(str(path)),
        mass=mass,
        support_kind=shown.support.kind,
        R_WP=R_WP,
        config=config,
    )
    fit = shown.fit
    terms = dataclasses.replace(
        terms,
        rest_rank=max(candidate.rest, 0),
        fit_score=float(fit.chosen.score) if fit is not None else 0.0,
        other_shape=int(
            fitted_kind is not None and fit is not None and fit.kind != fitted_kind
        ),
    )
    return RankedCandidate(candidate, plan, terms, 0.0)


def check(
    path: str,
    ranked: RankedCandidate,
    *,
    mass: float | None = None,
    config: ValidationConfig | None = None,
) -> str:
    """Why the candidate cannot be tried ("ok" when it can): no pad of its
    plan carries the weight (``scoring.weight_unsupported``), a pinch's
    planned pads do not meet the object on both sides
    (``scoring.unopposed``), it does not
    stand on its support without the robot for its presentation's
    ``stand_time`` (``presentation.why_unstable``), or the arm cannot reach it
    (the station's IK and its approach's clearance from the support, as
    the trial's station measures them: ``reach.check_reach``)."""
    shown = ranked.candidate.presentation
    if ranked.terms is not None:
        why = weight_unsupported(
            ranked.terms,
            ranked.candidate.grasp_type,
            shown.how == "lying",
            shown.support.kind,
        )
        why = why or unopposed(ranked.terms, ranked.candidate.grasp_type)
        if why:
            return why
    entry = presentation_named(ranked.candidate.source)
    hold = entry.stand_time(config or ValidationConfig()) if entry else 0.0
    unstable = why_unstable(path, shown, ranked.candidate.grasp_type, hold)
    if unstable:
        return unstable
    scenario = presented_scenario(path, shown, mass=mass, config=config)
    try:
        check_reach(scenario, ranked.plan)
    except UnreachableError as e:
        return f"unreachable: {e}"
    return "ok"


def choose(
    path: str,
    *,
    mass: float | None = None,
    config: ValidationConfig | None = None,
    weights: ScoreWeights | None = None,
    fits: MeshFits | None = None,
    disposition: str = "stand",
    seed: int = 0,
) -> MeshChoice:
    """The mesh's candidates of ``disposition`` (``candidates.
    DISPOSITIONS``; on the table, in the resting pose ``seed`` draws)
    ranked by ``weights``' cost (None: ``weights_for`` the disposition),
    the first that passes ``check`` chosen; on the table, passed over for
    the next of its grasp while its plan fails to hold its own primitive
    in a rehearsal (``_first_passing``, REHEARSALS): one grasp's
    candidates differ in where it takes the object (its sites, rests,
    frames), and a plan that does not hold even the shape it was made for
    has no reason to hold the object. Another grasp is not preferred on
    its rehearsal: a fitted ball, held far more easily than the lumpy
    piece it stands for, would win over every pinch. On
    stands the fixtures are made for the published grasps' primitives and
    their choice is measured without it (E1-E5 keep their verdicts).

    On stands, when none passes, the object is put down on the plain table
    and the table's candidates in each of its CANDIDATE_RESTS most probable
    resting poses (as the stands' are tried in them) are ranked
    (TABLE_WEIGHTS) and checked in turn: a resting pose stands, and the
    table's grasps take what no fixture holds (a lumpy piece that rolls off
    its cradles, one whose cradles are in the hand's way). ``rest`` then
    says so (``fallback``) and which rest; the stage "check" includes that
    second ranking."""
    weights = weights or weights_for(disposition)
    t0 = time.perf_counter()
    path = str(path)
    fits = fits or fit_all(path)
    t1 = time.perf_counter()
    made = mesh_candidates(path, fits, disposition=disposition, seed=seed)
    fitted = fits.whole.kind if fits.whole is not None else None
    t2 = time.perf_counter()
    ranked = _ranked(path, made, weights, mass, config, fitted)
    t3 = time.perf_counter()
    rehearsals = REHEARSALS if disposition == "table" else 0
    chosen = _first_passing(path, ranked, mass, config, rehearsals)
    rest = None
    if disposition == "table":
        k, up, prob = sampled_rest(path, seed)
        rest = dict(index=k, up_M=up.tolist(), probability=prob)
    elif chosen is None:
        # No fixture holds it: put down on the table, it rests.
        ups = resting_ups(path)
        table = [
            c
            for k in range(min(CANDIDATE_RESTS, len(ups)))
            for c in mesh_candidates(path, fits, disposition="table", rest=k)
        ]
        more = _ranked(path, table, TABLE_WEIGHTS, mass, config, fitted)
        chosen = _first_passing(path, more, mass, config)
        ranked += more
        if chosen is not None:
            k = chosen.candidate.rest
            rest = dict(index=k, up_M=ups[k].tolist(), fallback="table")
    why = _no_grasp_reason(fits, ranked) if chosen is None else ""
    t4 = time.perf_counter()
    stages = dict(fit=t1 - t0, candidates=t2 - t1, score=t3 - t2, check=t4 - t3)
    return MeshChoice(
        fits, ranked, chosen, why, t4 - t0, stages, disposition=disposition, rest=rest
    )


def _ranked(path, made, weights, mass, config, fitted) -> list[RankedCandidate]:
    """The candidates measured and sorted by their cost under ``weights``."""
    ranked = []
    for c in made:
        r = measure(path, c, mass=mass, config=config, fitted_kind=fitted)
        if r.terms is not None:
            r.cost = cost(r.terms, c.grasp_type, weights, c.source)
        ranked.append(r)
    ranked.sort(key=lambda r: r.cost)
    return ranked


def _first_passing(
    path, ranked, mass, config, rehearsals: int = 0
) -> RankedCandidate | None:
    """The cheapest of ``ranked`` that passes ``check`` (each checked in
    order until one does), passed over for the next of its grasp that
    passes ``check`` while its rehearsal fails to hold its own primitive
    (``rehearsal.rehearse``, at most ``rehearsals`` of them, ``rehearsal.
    counts_against``); the cheapest that passes ``check`` when none of
    those holds; None when none passes. The cheapest is not rehearsed
    when no candidate of its grasp follows it: whatever its verdict, it
    would be chosen (its ``rehearsal`` stays "")."""
    first = None
    tried = 0
    for i, r in enumerate(ranked):
        if not np.isfinite(r.cost):
            break
        if (
            first is not None
            and r.candidate.grasp_type is not first.candidate.grasp_type
        ):
            continue
        r.check = check(path, r, mass=mass, config=config)
        if r.check != "ok":
            continue
        first = first or r
        if tried >= rehearsals or r.plan is None:
            break
        if r is first and not any(
            np.isfinite(o.cost) and o.candidate.grasp_type is r.candidate.grasp_type
            for o in ranked[i + 1 :]
        ):
            break
        tried += 1
        got = rehearse(r.candidate.presentation, r.plan, mass=mass, config=config)
        r.rehearsal = got.reason.value
        if not counts_against(got):
            return r
    return first


def _no_grasp_reason(fits: MeshFits, ranked: list[RankedCandidate]) -> str:
    if not ranked:
        sizes = "; ".join(
            f"{k} {f.size * 100:.1f} cm{'' if f.graspable else ' (not graspable)'}"
            for k, f in fits.fits.items()
        )
        base = str(fits.error) if fits.error is not None else sizes
        return f"no presentation applies to the object: {base}"
    return "no candidate stands and is reached: " + "; ".join(
        f"{r.candidate.label}: {r.check or 'not planned'}" for r in ranked
    )


# How a mesh's presentation is chosen: "scored", the cheapest candidate
# that stands and is reached (``choose``), or "rules", the fixed rules
# (``presentation.present_by_rules``). The default is "scored": on the
# procedural shapes' test half, which no rule or weight was chosen on, it
# holds half as many again as the rules, whose constants were set on the
# everyday meshes themselves (the measured records: the README's results).
STRATEGIES = ("rules", "scored")
DEFAULT_STRATEGY = "scored"


def present_object(
    path: str,
    *,
    mass: float | None = None,
    kind: str | None = None,
    seed: int = 0,
    rules: PresentationRules | None = None,
    config: ValidationConfig | None = None,
    strategy: str = DEFAULT_STRATEGY,
    disposition: str = "stand",
) -> MeshPresentation:
    """How the mesh at ``path`` (of ``mass`` kg; None: estimated) is put
    before the hand, by ``strategy`` (``STRATEGIES``): "scored", the chosen
    candidate (``choose``), its record in the presentation's ``choice``;
    "rules", the fixed rules (``presentation.present_by_rules``), as also
    when ``kind`` (force a primitive) or ``rules`` is given. ``disposition``
    "table" (``candidates.DISPOSITIONS``) finds the object on a plain
    table in the resting pose ``seed`` draws, its candidates the table's:
    the rules know only the stands, so that the choice there is scored.
    Raises FitError when nothing applies (scored: no candidate applies or
    none stands and is reached; its message lists each candidate and
    why)."""
    if strategy not in STRATEGIES:
        raise ValueError(
            f"present_object: strategy must be one of {', '.join(STRATEGIES)}, "
            f"got {strategy!r}"
        )
    if disposition not in DISPOSITIONS:
        raise ValueError(
            f"present_object: disposition must be one of {', '.join(DISPOSITIONS)}, "
            f"got {disposition!r}"
        )
    on_stands = disposition == "stand"
    if not on_stands and (kind is not None or rules is not None):
        raise ValueError(
            "present_object: kind and rules are the stands' fixed rules; on the "
            "table the choice is scored among the table's candidates"
        )
    if on_stands and (kind is not None or rules is not None or strategy == "rules"):
        return present_by_rules(
            str(path), kind=kind, seed=seed, rules=rules or DEFAULT_RULES
        )
    made = choose(path, mass=mass, config=config, disposition=disposition, seed=seed)
    shown = made.presentation
    if shown is None:
        raise FitError(made.why, made.fits.fits)
    return dataclasses.replace(shown, choice=made.to_dict())
