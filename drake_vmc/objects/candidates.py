"""The candidate presentations of a mesh: every way the registry knows to
put it before the hand.

A *presentation* (an entry of the registry) says which fits it applies to
and how it places the object: on which fixture, in which resting pose,
with which primitive and grasp. ``mesh_candidates(path)`` asks every
registered presentation for its candidates over each graspable fit (the
sphere, the cylinder, the box and the rim, a part of the surface) and the
mesh's most probable resting poses. None is checked here to stand or be
reached: the choice (``choice.choose``) scores them first and checks the
best.

Each presentation serves one or both *dispositions*: "stand", the published
evaluation's (balls on cradles, cylinders upright or on end cradles, flat
objects on pedestals), and "table", where a user's robot finds objects:
lying on a plain table in the resting pose they came to, drawn by a seed
with the poses' probabilities (``meshes.sampled_rest``), the table in the
virtual mechanism as a plane the fingers stop on
(``virtual_plane.VirtualPlane``).

A user adds a presentation without editing the pipeline::

    class OnItsSide(Presentation):
        name = "on its side"
        grasp_type = GraspType.MEDIUM_WRAP
        dispositions = ("stand",)
        def candidates(self, path, fits, ups): ...

    register_presentation(OnItsSide())

Frames (the package key): M the mesh's frame, P the primitive.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from pydrake.math import RigidTransform, RotationMatrix

from drake_vmc.common.grasps import GraspParams, GraspType
from drake_vmc.common.support_plane import SupportPlane
from drake_vmc.objects.candidate_types import (
    Candidate,
    MeshFits,
    Presentation,
    fit_all,
    planned_shape,
)
from drake_vmc.objects.fitting import FitError
from drake_vmc.objects.meshes import (
    load_mesh,
    mesh_com,
    resting_ups,
    sample_surface,
    sampled_rest,
)
from drake_vmc.objects.orientation import about_z, cylinder_upright_in_rest
from drake_vmc.objects.presentation import (
    DEFAULT_RULES,
    MeshPresentation,
    box_presentations,
    present_ball,
    present_lying,
    present_rim,
    present_standing,
    takes_top_pinch,
)
from drake_vmc.objects.tip_pinch import PINCH_SITE_SAMPLES, present_tip_pinch
from drake_vmc.station.object_placement import (
    FLAT_PINCH_SUPPORT,
    is_lying_axis,
    is_standing_axis,
    primitive_orientation,
)
from drake_vmc.station.scenario import SupportSpec
from drake_vmc.vmc.placement import default_X_PH, edge_pinch_X_PH
from drake_vmc.vmc.planning import plan_grasp

# rad; two rolls of a lying cylinder this close are one presentation (the
# wrap's fingers span about this much of its circumference between pads).
ROLL_APART = np.radians(20.0)
# A resting up whose part across a cylinder's axis is less than this (its
# axis within 12 degrees of vertical) says no roll.
MIN_ACROSS = 0.2
# deg; the turns about a standing cylinder's axis tried (a quarter apart:
# the wrap's four fingers, the palm and the thumb each face a quarter).
STANDING_TURNS_DEG = (0, 90, 180, 270)
# Where the objects are: on the published evaluation's stands, or found on
# a plain table.
DISPOSITIONS = ("stand", "table")
# The most probable resting poses a presentation is tried in: trimesh's
# quasi-static probabilities fall fast after the first few (a lumpy shape
# has dozens of rests, most of them on an edge a nudge topples).
CANDIDATE_RESTS = 3


class UprightBall(Presentation):
    """The sphere's power grasp from the top, the object in its cradle on a
    post, in each resting pose (its long side along the fingers)."""

    name = "ball upright"
    grasp_type = GraspType.POWER_SPHERE

    def candidates(self, path, fits, ups):
        shape = planned_shape(fits, "sphere")
        if shape is None:
            return []
        fit, primitive, X_MP = shape
        R_PM = X_MP.rotation().inverse()
        return [
            self._made(present_ball(path, fit, primitive, X_MP, R_PM @ up), i)
            for i, up in enumerate(ups)
        ]


class BallOnPedestal(UprightBall):
    """The sphere's power grasp from the top, the object in each resting
    pose on a flat pedestal narrower than it (``fixtures.Pedestal``): a
    lumpy object rolls off the three-point cradle that holds a ball, but
    stands on a flat top in its resting pose, and the fingers, which close
    round its upper half, pass beside the pedestal.

    Registered before the cradle, so that it wins their tie; where it does
    not stand (a ball that rolls off it) or is not reached, the check
    passes to the cradle. On the procedural tune half's 22 cradle choices
    the pedestal held 10 where the cradle held 7 (5 failed its check), and
    the 9 everyday balls the cradle held it held too."""

    name = "ball on pedestal"

    def candidates(self, path, fits, ups):
        return [
            dataclasses.replace(
                c,
                presentation=dataclasses.replace(
                    c.presentation, support=SupportSpec(kind="pedestal")
                ),
                source=self.name,
            )
            for c in super().candidates(path, fits, ups)
        ]


class LyingWrap(Presentation):
    """The medium wrap from the top of a cylinder lying on end cradles. The
    cradles hold it by its ends whatever its roll about the axis, so each
    resting pose gives the roll its up suggests (its up's part across the
    axis; the pose need not lie), a roll within ROLL_APART of one already
    given left out. The rules kept the wrap to a range
    (``presentation.LYING_MAX_RADIUS``, ``LYING_MIN_LENGTH``); here the
    score weighs what a thick or short one costs (fingers that close less
    than half round it, cradles in the hand's way)."""

    name = "lying wrap"
    grasp_type = GraspType.MEDIUM_WRAP

    def candidates(self, path, fits, ups):
        shape = planned_shape(fits, "cylinder")
        if shape is None:
            return []
        fit, primitive, X_MP = shape
        R_PM = X_MP.rotation().inverse()
        out, rolls = [], []
        for i, up in enumerate(ups):
            up_P = R_PM @ up
            if np.hypot(up_P[0], up_P[1]) < MIN_ACROSS:
                continue
            roll = np.arctan2(up_P[1], up_P[0])
            if any(abs(np.angle(np.exp(1j * (roll - r)))) < ROLL_APART for r in rolls):
                continue
            rolls.append(roll)
            across = np.array([up_P[0], up_P[1], 0.0])
            shown = present_lying(path, fit, primitive, X_MP, across, DEFAULT_RULES)
            out.append(self._made(shown, i))
        return out


def _cylinder_axis(fits: MeshFits):
    """``planned_shape``'s cylinder and its axis in M, None when no
    cylinder is graspable."""
    shape = planned_shape(fits, "cylinder")
    if shape is None:
        return None
    return (*shape, shape[2].rotation().col(2))


def _never_standing(fits: MeshFits, ups):
    """``_cylinder_axis`` when none of the resting ``ups`` tried stands the
    cylinder (the stood-up entries' case), else None."""
    shape = _cylinder_axis(fits)
    if shape is None or any(is_standing_axis(float(up @ shape[3])) for up in ups):
        return None
    return shape


class StandingWrap(Presentation):
    """The medium wrap from the side of a cylinder standing on its table,
    in each resting pose whose axis stands, turned about the axis by each
    of STANDING_TURNS_DEG (the cylinder's symmetric frames: the object
    itself is not symmetric, a mug's handle goes to the fingers, the palm,
    the thumb or away)."""

    name = "standing wrap"
    grasp_type = GraspType.MEDIUM_WRAP
    # On its table whether the stands are there or not.
    dispositions = ("stand", "table")

    def candidates(self, path, fits, ups):
        shape = _cylinder_axis(fits)
        if shape is None:
            return []
        fit, primitive, X_MP, axis_M = shape
        out = []
        for i, up in enumerate(ups):
            along = float(up @ axis_M)
            if not is_standing_axis(along):
                continue
            out += self._turned(present_standing(primitive, X_MP, along, fit), i)
        return out

    def _turned(self, shown, rest: int, end: str = "") -> list[Candidate]:
        """``shown`` turned about the standing axis by each of
        STANDING_TURNS_DEG (variant: ``end``, then the turn)."""
        out = []
        for turn in STANDING_TURNS_DEG:
            X_PO = about_z(np.radians(turn)) @ shown.X_PO
            variant = f"{end} turn {turn}".strip() if turn else end
            out.append(self._made(dataclasses.replace(shown, X_PO=X_PO), rest, variant))
        return out


class StoodOnEnd(StandingWrap):
    """The medium wrap from the side of a cylinder stood on either end on
    its table where none of the resting poses tried stands it so (the
    published "cylinders upright"), turned as ``StandingWrap``'s.

    Resting poses are ranked by how often a random drop ends in them, and
    a long or round-ended cylinder seldom lands on its end; a person who
    puts it on the table stands it there. Such a pose need not be a rest:
    balanced on an edge, a slender one stays up for a while in a settle
    with nothing to disturb it, then falls. So it must stand
    (``stand_time``, ``presentation.why_unstable``) until the fingers have
    closed round it: its settling, the approach and the closure."""

    name = "stood up"
    dispositions = ("stand",)

    def stand_time(self, config):
        # Alone until the fingers have closed: settling, approach, closure.
        return config.settle_time + config.approach_time + config.close_time

    def candidates(self, path, fits, ups):
        shape = _never_standing(fits, ups)
        if shape is None:
            return []
        fit, primitive, X_MP, _ = shape
        out = []
        for along, end in ((1.0, ""), (-1.0, "flipped")):
            out += self._turned(present_standing(primitive, X_MP, along, fit), -1, end)
        return out


class SettledOnEnd(StoodOnEnd):
    """The standing wrap of a cylinder that none of the resting poses tried
    stands, in the mesh's most probable rest of all whose up stands either
    end of its fitted axis (``is_standing_axis``), with the cylinder fitted
    anew about that rest's vertical (``orientation.cylinder_upright_in_rest``).

    Stood with its fitted axis exactly vertical (``StoodOnEnd``), a piece
    whose end is not square to that axis balances on an edge and topples;
    set down on its end, it settles into the rest nearby, a few degrees
    off the axis, and stays. Such a rest is one trimesh finds rarely (a
    narrow basin), so it must stand as long as a stood-up one
    (``StoodOnEnd.stand_time``)."""

    name = "settled on end"

    def candidates(self, path, fits, ups):
        shape = _never_standing(fits, ups)
        if shape is None:
            return []
        fit, primitive, X_MP, axis_M = shape
        out = []
        for sign, end in ((1.0, ""), (-1.0, "flipped")):
            rest = next(
                (
                    (k, up)
                    for k, up in enumerate(resting_ups(path))
                    if sign * float(up @ axis_M) > 0
                    and is_standing_axis(float(up @ axis_M))
                ),
                None,
            )
            upright = rest and cylinder_upright_in_rest(path, primitive, X_MP, rest[1])
            if upright:
                shown = MeshPresentation(*upright, SupportSpec(), "standing", fit)
                out += self._turned(shown, rest[0], end)
        return out


class SidePinch(Presentation):
    """The lateral pinch of the published method: the box on edge on a
    narrow pedestal, pinched at its side edge, in the fitted frame and
    turned a quarter about its thin axis."""

    name = "side pinch"
    grasp_type = GraspType.LATERAL_PINCH

    def candidates(self, path, fits, ups):
        fit = fits.as_kind("box")
        if fit is None:
            return []
        return [self._made(m) for m in box_presentations(path, fit, top=False)]


class FlatPinch(SidePinch):
    """The lateral pinch of a box lying flat on a pedestal under its far
    half (``FLAT_PINCH_SUPPORT``: the published "flat objects on raised
    surfaces"), its near edge overhanging: the thumb presses on its top,
    the index's side under the edge. In the fitted frame and turned a
    quarter about the thin axis (which edge comes to the hand), each also
    turned over (a plate on its foot or on its rim: the score and the
    check decide). A box lying flat stands where one on edge (a plate, a
    board) topples.

    Not in the default registry (``register_presentation(FlatPinch())``
    adds it): with it, the tune halves held one procedural shape fewer
    and the same everyday meshes (``results/choice/README.md``); an 18 cm
    plate is reached but its 0.35 kg turns out of the pinch."""

    name = "flat pinch"

    def candidates(self, path, fits, ups):
        over = RigidTransform(RotationMatrix.MakeZRotation(np.pi), np.zeros(3))
        out = []
        # The side pinch's two frames, laid flat.
        sides = [c.presentation for c in super().candidates(path, fits, ups)]
        for side, variant in zip(sides, ("", "turned"), strict=True):
            try:
                plan = plan_grasp(
                    side.primitive,
                    self.grasp_type,
                    X_PH=edge_pinch_X_PH(side.primitive),
                )
            except (RuntimeError, ValueError):
                continue
            for X_OP, v in (
                (side.X_PO.inverse(), variant),
                (side.X_PO.inverse() @ over, f"{variant} over".strip()),
            ):
                shown = dataclasses.replace(
                    side,
                    X_PO=X_OP.inverse(),
                    support=SupportSpec(kind=FLAT_PINCH_SUPPORT),
                    how="flat",
                    plan=plan,
                )
                out.append(self._made(shown, -1, v))
        return out


class TopPinch(Presentation):
    """The lateral pinch at the box's top edge from above, for a box tall
    and long enough (``presentation.takes_top_pinch``): its centre of mass
    hangs under the thumb instead of half its length out."""

    name = "top pinch"
    grasp_type = GraspType.LATERAL_PINCH

    def candidates(self, path, fits, ups):
        fit = fits.as_kind("box")
        if fit is None or not takes_top_pinch(fit.primitive.size):
            return []
        return [self._made(box_presentations(path, fit, top=True)[0])]


class RimPinch(Presentation):
    """A part: the rim of an open container (a cup, a bowl) pinched from
    the top, the thumb inside (``presentation.present_rim``)."""

    name = "rim pinch"
    grasp_type = GraspType.LATERAL_PINCH

    def candidates(self, path, fits, ups):
        if not fits.fits:
            return []
        why = fits.error or FitError(fits.whole.reason, fits.fits)
        shown = present_rim(path, why)
        return [] if shown is None else [self._made(shown)]


def on_the_table(
    path: str, shown: MeshPresentation, grasp_type: GraspType, lying: bool
) -> MeshPresentation:
    """``shown`` (its primitive and the mesh's pose in P) on the plain
    table instead of its fixture: P in the grasp's orientation (the lying
    cylinder's for ``lying``), the mesh's lowest point on the table's top
    (``SupportSpec`` "table": its height and position), and the table as
    the plan's support plane (``SupportPlane.under``)."""
    support = SupportSpec(kind="table")
    params = GraspParams.default(grasp_type)
    X_PH = default_X_PH(shown.primitive, grasp_type, params)
    R_WP = primitive_orientation(grasp_type, X_PH, lying)
    V_M = np.asarray(load_mesh(path).convex_hull.vertices, dtype=float)
    V_W = (R_WP.matrix() @ (shown.X_PO.rotation().matrix() @ V_M.T)).T + (
        R_WP.matrix() @ shown.X_PO.translation()
    )
    xy = support.primitive_position
    X_WP = RigidTransform(R_WP, [xy[0], xy[1], support.height - V_W[:, 2].min()])
    return dataclasses.replace(
        shown,
        support=support,
        X_WP=X_WP,
        support_plane=SupportPlane.under(X_WP, support.height),
        plan=None,
    )


class BallFromTable(UprightBall):
    """The sphere's power grasp from the top of an object lying on the
    table as it came to rest: its fingers close round it and stop on the
    table (the support plane), under its equator where the table leaves
    room. The hand starts clear of the table (``placement.clear_of_plane``)."""

    name = "ball from the table"
    dispositions = ("table",)

    def candidates(self, path, fits, ups):
        return [
            dataclasses.replace(
                c,
                presentation=on_the_table(path, c.presentation, self.grasp_type, False),
                source=self.name,
            )
            for c in super().candidates(path, fits, ups)
        ]


class LyingWrapFromTable(LyingWrap):
    """The medium wrap from the top of a cylinder lying on the table as it
    came to rest (a resting pose whose fitted axis lies): the digits that
    would reach into the table start curled (``placement.
    curled_for_plane``), close round it and stop on the table (the support
    plane) beside it."""

    name = "lying wrap from the table"
    dispositions = ("table",)

    def candidates(self, path, fits, ups):
        shape = planned_shape(fits, "cylinder")
        if shape is None:
            return []
        axis_M = shape[2].rotation().col(2)
        lying = [i for i, u in enumerate(ups) if is_lying_axis(float(u @ axis_M))]
        return [
            dataclasses.replace(
                c,
                presentation=on_the_table(path, c.presentation, self.grasp_type, True),
                source=self.name,
            )
            for c in super().candidates(path, fits, ups)
            if c.rest in lying
        ]


class TipPinchFromTable(Presentation):
    """The tip pinch (ours) from the top of a box lying on the table as it
    came to rest, seen as the box round its footprint and as its fitted
    box where that stands (variants "footprint", "box fit"): the index and
    middle tips against the thumb's across its narrow side, stopping on
    the table (``tip_pinch.present_tip_pinch``). For a low box the wrap's
    thumb ends on its top and the lateral pinch's index cannot pass the
    table; the pads take it by its sides."""

    name = "tip pinch from the table"
    grasp_type = GraspType.TIP_PINCH
    dispositions = ("table",)

    def candidates(self, path, fits, ups):
        mesh = load_mesh(path)
        V_M = np.asarray(mesh.convex_hull.vertices, dtype=float)
        S_M, _ = sample_surface(mesh, PINCH_SITE_SAMPLES, seed=1)
        out = []
        for i, up in enumerate(ups):
            for variant, shown in present_tip_pinch(
                V_M, up, fits.fits, S_M, mesh_com(path)
            ):
                shown = on_the_table(path, shown, self.grasp_type, False)
                out.append(self._made(shown, i, variant))
        return out


# The order breaks ties of cost (the ranking is a stable sort): the ball
# on its pedestal ties with the ball in its cradle (the same plan and
# terms), and comes first (``BallOnPedestal``).
_REGISTRY: list[Presentation] = [
    BallOnPedestal(),
    UprightBall(),
    LyingWrap(),
    StandingWrap(),
    StoodOnEnd(),
    SettledOnEnd(),
    SidePinch(),
    TopPinch(),
    RimPinch(),
    BallFromTable(),
    LyingWrapFromTable(),
    TipPinchFromTable(),
]


def registered_presentations() -> tuple[Presentation, ...]:
    """The presentations the pipeline tries, in registration order."""
    return tuple(_REGISTRY)


def presentation_named(name: str) -> Presentation | None:
    """The registered presentation called ``name`` (a candidate's
    ``source``), None when none is."""
    return next((p for p in _REGISTRY if p.name == name), None)


def register_presentation(entry: Presentation) -> None:
    """Adds ``entry`` to the registry (replacing one of the same name)."""
    if not isinstance(entry, Presentation) or not entry.name:
        raise TypeError(
            f"register_presentation: expected a Presentation with a name, got {entry!r}"
        )
    unregister_presentation(entry.name)
    _REGISTRY.append(entry)


def unregister_presentation(name: str) -> None:
    """Removes the registry's entry ``name`` (nothing when there is none)."""
    _REGISTRY[:] = [p for p in _REGISTRY if p.name != name]


def mesh_candidates(
    path: str,
    fits: MeshFits | None = None,
    *,
    rests: int = CANDIDATE_RESTS,
    disposition: str = "stand",
    seed: int = 0,
    rest: int | None = None,
) -> list[Candidate]:
    """Every registered presentation's candidates for the mesh at ``path``
    of the ``disposition`` (DISPOSITIONS): on stands, in its ``rests`` most
    probable resting poses; on the table, in the one it is found in (the
    ``rest``-th most probable; None: the one ``meshes.sampled_rest`` of
    ``seed`` draws)."""
    if disposition not in DISPOSITIONS:
        raise ValueError(
            f"disposition must be one of {', '.join(DISPOSITIONS)}, got {disposition!r}"
        )
    path = str(path)
    fits = fits or fit_all(path)
    if disposition == "table":
        # Only the rest it was found in (numbered as among all its rests).
        if rest is None:
            k, up, _ = sampled_rest(path, seed)
        else:
            all_ups = resting_ups(path)
            if not 0 <= rest < len(all_ups):
                raise ValueError(
                    f"mesh_candidates: rest must be in [0, {len(all_ups)}) for "
                    f"{path}, got {rest!r}"
                )
            k, up = rest, all_ups[rest]
        ups = (up,)
    else:
        k, ups = 0, resting_ups(path)[:rests]
    out: list[Candidate] = []
    for entry in registered_presentations():
        if disposition not in entry.dispositions:
            continue
        out += [
            c if c.rest < 0 else dataclasses.replace(c, rest=c.rest + k)
            for c in entry.candidates(path, fits, ups)
        ]
    return out
