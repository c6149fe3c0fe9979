"""A candidate's rehearsal on its own primitive, and the choice that
passes over a candidate whose rehearsal fails."""

import dataclasses

import numpy as np
import pytest
import trimesh
from pydrake.math import RigidTransform

from drake_vmc.common.primitives import FlatBox, Sphere
from drake_vmc.objects.choice import REHEARSALS, choose
from drake_vmc.objects.presentation import MeshPresentation
from drake_vmc.objects.rehearsal import counts_against, rehearsal_scenario, rehearse
from drake_vmc.station.scenario import SupportSpec, ValidationConfig
from drake_vmc.station.trial import no_trial
from drake_vmc.station.verdict import Reason

TABLE = SupportSpec(kind="table", height=0.2)


def _shown(primitive, z: float) -> MeshPresentation:
    """``primitive`` presented on the table with its centre ``z`` high."""
    X_WP = RigidTransform([0.75, 0.0, z])
    return MeshPresentation(
        primitive, RigidTransform(), TABLE, "from the top", None, X_WP=X_WP
    )


def test_the_rehearsal_object_is_the_primitive_resting_on_the_table():
    """A fitted ball 1 cm into the table (rounder than the object it
    stands for) is raised by that 1 cm; a box whose bottom is on the table
    is left where it is; the object is the primitive, of the mass given."""
    ball = Sphere(radius=0.03)
    sc = rehearsal_scenario(_shown(ball, 0.2 + 0.02), mass=0.05)
    assert sc.object.kind == "primitive"
    assert sc.object.mass == pytest.approx(0.05)
    assert np.asarray(sc.object.X_PO.translation) == pytest.approx([0, 0, 0.01])
    box = FlatBox(size=(0.04, 0.05, 0.1))
    sc = rehearsal_scenario(_shown(box, 0.2 + 0.05), mass=None)
    assert np.asarray(sc.object.X_PO.translation) == pytest.approx([0, 0, 0])
    assert sc.object.mass is None


def test_a_box_chosen_from_the_table_holds_its_own_box_in_rehearsal(tmp_path):
    """A 4 x 5 x 10 cm block of 80 g found on the table: the chosen
    candidate's plan, rehearsed on its own primitive, lifts and holds it,
    and the choice records that rehearsal."""
    path = tmp_path / "block.obj"
    trimesh.creation.box([0.1, 0.05, 0.04]).export(path)
    got = choose(str(path), mass=0.08, disposition="table")
    shown = got.chosen.candidate.presentation
    outcome = rehearse(shown, got.chosen.plan, mass=0.08)
    assert outcome.success, outcome.to_dict()
    assert REHEARSALS > 0
    assert got.chosen.rehearsal == "held"
    assert got.to_dict()["chosen"]["rehearsal"] == "held"


@pytest.mark.parametrize(
    "reason, against",
    [
        (Reason.HELD, False),
        (Reason.DROPPED, True),
        (Reason.SLIPPED, True),
        (Reason.PUSHED_AWAY, True),
        (Reason.FELL, False),
        (Reason.UNREACHABLE, False),
    ],
)
def test_what_a_rehearsal_says_of_its_plan(reason, against):
    """A rehearsal that drops, lets slip or pushes away its own primitive
    tells against its plan; one whose primitive left its support before
    the hand came, or that the arm cannot reach, says nothing of the
    grip."""
    outcome = no_trial(reason, "", ValidationConfig())
    outcome = dataclasses.replace(outcome, success=reason is Reason.HELD)
    assert counts_against(outcome) is against


def test_the_stands_choice_is_not_rehearsed(tmp_path):
    """On the stands (the published fixtures, made for the primitives) no
    candidate is rehearsed: the choice there is as measured before."""
    path = tmp_path / "can.obj"
    trimesh.creation.cylinder(radius=0.03, height=0.12, sections=32).export(path)
    got = choose(str(path), mass=0.2, disposition="stand")
    assert got.chosen is not None
    assert all(r.rehearsal == "" for r in got.ranked)


def test_a_pinch_that_drops_its_own_box_is_passed_over(tmp_path, monkeypatch):
    """The rule: where the cheapest candidate's rehearsal drops its own
    box, the next candidate of its grasp is rehearsed and, holding its
    box, chosen; no candidate of another grasp is tried between them. A
    3 x 5 x 13 cm block on the table has several tip pinches (its
    footprint, its box fit); the first rehearsal's verdict is made a drop
    (the tip pinch now holds a perfect box: ``placement``), the others
    run."""
    import drake_vmc.objects.choice as choice_module

    path = tmp_path / "block.obj"
    trimesh.creation.box([0.13, 0.05, 0.03]).export(path)
    calls = []

    def first_drops(shown, plan, **kw):
        calls.append(shown)
        if len(calls) == 1:
            return no_trial(Reason.DROPPED, "made to drop", ValidationConfig())
        return rehearse(shown, plan, **kw)

    monkeypatch.setattr(choice_module, "rehearse", first_drops)
    got = choose(str(path), mass=0.12, disposition="table")
    rehearsed = [r for r in got.ranked if r.rehearsal]
    assert len(rehearsed) == 2
    assert rehearsed[0].rehearsal == "dropped"
    assert got.chosen is rehearsed[1] and got.chosen.rehearsal == "held"
    kinds = {r.candidate.grasp_type for r in rehearsed}
    assert kinds == {rehearsed[0].candidate.grasp_type}
    first, chosen = (got.ranked.index(r) for r in rehearsed)
    between = got.ranked[first + 1 : chosen]
    assert all(not r.rehearsal for r in between)


def test_a_candidate_with_none_of_its_grasp_after_it_is_not_rehearsed(
    tmp_path, monkeypatch
):
    """Whatever its rehearsal said, the cheapest candidate is chosen when
    no other of its grasp follows it, so it is not rehearsed; with another
    of its grasp after it, it is."""
    import drake_vmc.objects.choice as choice_module

    path = tmp_path / "block.obj"
    trimesh.creation.box([0.13, 0.05, 0.03]).export(path)
    got = choose(str(path), mass=0.12, disposition="table")
    g = got.chosen.candidate.grasp_type
    same = [r for r in got.ranked if r.candidate.grasp_type is g]
    others = [r for r in got.ranked if r.candidate.grasp_type is not g]
    assert len(same) >= 2
    calls = []

    def counted(shown, plan, **kw):
        calls.append(shown)
        return rehearse(shown, plan, **kw)

    monkeypatch.setattr(choice_module, "rehearse", counted)
    alone = choice_module._first_passing(
        str(path), [same[0], *others], 0.12, None, REHEARSALS
    )
    assert alone is same[0] and calls == []
    both = choice_module._first_passing(
        str(path), [same[0], same[1], *others], 0.12, None, REHEARSALS
    )
    assert both is not None and len(calls) >= 1


def test_the_cameras_cheapest_alone_of_its_grasp_is_not_rehearsed(monkeypatch):
    """The camera's choice follows the mesh's rule: its cheapest candidate
    is rehearsed only when another of its grasp follows it (a rehearsal
    that fails would pass it over for that one). The trials are counted,
    not run: the rule is which of them it asks for."""
    import drake_vmc.perception.cloud_trials as trials
    from drake_vmc.common.grasps import GraspType

    @dataclasses.dataclass
    class Placement:
        fixture: object = None

    @dataclasses.dataclass
    class Setup:
        placement: Placement

    @dataclasses.dataclass
    class Candidate:
        grasp_type: GraspType
        plan: object = None
        check: str = ""
        rehearsal: str = ""

        def unsupported(self, support_kind):
            return ""

    asked = []

    def run(setup, plan=None, meshcat=None):
        asked.append(setup)
        return no_trial(Reason.HELD, "", ValidationConfig())

    monkeypatch.setattr(trials, "trial_of", lambda s, t, c: "trial")
    monkeypatch.setattr(trials, "resolve_station", lambda t, p: Setup(Placement()))
    monkeypatch.setattr(trials, "rehearsal_of", lambda t, c, z: "rehearsal")
    monkeypatch.setattr(trials, "run_trial", run)
    truth = dataclasses.make_dataclass("Truth", ["support_kind", "fixture"])(
        "table", None
    )
    tip, ball = GraspType.TIP_PINCH, GraspType.POWER_SPHERE
    alone = [Candidate(tip), Candidate(ball)]
    c, _ = trials.first_reached(None, truth, alone, rehearsals=REHEARSALS)
    assert c is alone[0] and asked == [Setup(Placement())]
    asked.clear()
    both = [Candidate(tip), Candidate(ball), Candidate(tip)]
    c, _ = trials.first_reached(None, truth, both, rehearsals=REHEARSALS)
    assert c is both[0] and asked[0] == "rehearsal" and c.rehearsal == "held"
