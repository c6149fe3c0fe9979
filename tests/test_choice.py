"""The candidates and the choice among them, on synthetic shapes whose right
grasp is known: a standing can, a mug with a handle, a disc, a heavy bar,
a box too thick to pinch, an object larger than the hand; and a
presentation a user registers."""

import dataclasses

import numpy as np
import pytest
import trimesh

from drake_vmc.common.grasps import GraspType
from drake_vmc.objects.candidates import (
    Presentation,
    StandingWrap,
    mesh_candidates,
    presentation_named,
    register_presentation,
    registered_presentations,
    unregister_presentation,
)
from drake_vmc.objects.choice import choose, present_object
from drake_vmc.objects.fitting import FitError
from drake_vmc.objects.mesh_grasp import grasp_mesh
from drake_vmc.station.scenario import ValidationConfig


def _export(mesh, tmp_path, name):
    path = tmp_path / f"{name}.obj"
    mesh.export(path)
    return str(path)


def can(tmp_path):
    """A 6.6 cm can, 12 cm tall."""
    return _export(
        trimesh.creation.cylinder(radius=0.033, height=0.12, sections=48),
        tmp_path,
        "can",
    )


def mug(tmp_path):
    """An 8 cm mug, 9.5 cm tall, its handle a 3 cm loop on +x."""
    parts = [trimesh.creation.cylinder(radius=0.04, height=0.095, sections=48)]
    for z in (-0.03, 0.03):
        b = trimesh.creation.box([0.03, 0.012, 0.01])
        b.apply_translation([0.054, 0.0, z])
        parts.append(b)
    v = trimesh.creation.box([0.01, 0.012, 0.07])
    v.apply_translation([0.069, 0.0, 0.0])
    parts.append(v)
    return _export(trimesh.util.concatenate(parts), tmp_path, "mug")


def test_every_builtin_presentation_is_registered():
    names = {p.name for p in registered_presentations()}
    assert names >= {
        "ball upright",
        "ball on pedestal",
        "lying wrap",
        "standing wrap",
        "stood up",
        "settled on end",
        "side pinch",
        "top pinch",
        "rim pinch",
    }


def test_a_standing_can_has_wraps_standing_and_lying(tmp_path):
    """A can stands on either end and lies: the standing wrap in each
    standing rest and each turn about its axis, the lying wrap."""
    labels = [c.label for c in mesh_candidates(can(tmp_path))]
    standing = [x for x in labels if x.startswith("standing wrap")]
    assert len(standing) >= 4
    assert any(x.startswith("lying wrap") for x in labels)


def slanted_rod(tmp_path):
    """A 4 cm rod 10-12 cm long, one end cut square, the other on a 31°
    slant: it lies on its side in every one of its most probable rests,
    and stands only on its square end."""
    v = trimesh.creation.cylinder(radius=0.02, height=0.14, sections=32).vertices
    top = v[:, 2] > 0
    v[top, 2] = 0.04 + 0.6 * v[top, 0]
    return _export(trimesh.convex.convex_hull(v), tmp_path, "slanted_rod")


def test_a_rod_that_never_rests_on_its_end_is_also_stood_up(tmp_path):
    """No rest tried stands the rod: it is stood on either end, at each
    turn, with its fitted axis vertical; on its square end it stands, on
    its slanted end it topples (the check's ``stands``). On the table it is
    taken as it lies, and a can, which rests on its ends, is not stood
    up again."""
    from drake_vmc.objects.presentation import stands, why_unstable

    path = slanted_rod(tmp_path)
    stood = [c for c in mesh_candidates(path) if c.source == "stood up"]
    assert len(stood) == 8
    standing = {}
    for c in stood:
        m = c.presentation
        axis_W = m.X_PO.inverse().rotation().col(2)
        assert abs(abs(axis_W[2]) - 1.0) < 1e-6
        up = "flipped" in c.variant
        standing.setdefault(up, stands(path, m, GraspType.MEDIUM_WRAP))
    assert sorted(standing.values()) == [False, True], standing
    # On its square end it stands until the fingers have closed, too.
    square = next(c for c in stood if standing["flipped" in c.variant])
    hold = presentation_named("stood up").stand_time(ValidationConfig())
    assert hold == pytest.approx(3.1)
    assert why_unstable(path, square.presentation, GraspType.MEDIUM_WRAP, hold) == ""
    table = mesh_candidates(path, disposition="table", rest=0)
    assert not any(c.source == "stood up" for c in table)
    assert not any(c.source == "stood up" for c in mesh_candidates(can(tmp_path)))


def gently_slanted_rod(tmp_path):
    """A 4 cm rod 11-13 cm long, one end cut square, the other on a 12°
    slant: it lies on its side in its most probable rests; on its slanted
    end it rests on that face, its axis 12° off the vertical."""
    v = trimesh.creation.cylinder(radius=0.02, height=0.14, sections=32).vertices
    top = v[:, 2] > 0
    v[top, 2] = 0.05 + np.tan(np.radians(12.0)) * v[top, 0]
    return _export(trimesh.convex.convex_hull(v), tmp_path, "gently_slanted_rod")


def test_a_rod_stood_on_a_slanted_end_is_set_in_its_rest_there(tmp_path):
    """Stood with its fitted axis vertical on its 12° end, the rod balances
    on that face's edge and topples; "settled on end" sets it in its rest
    on that face instead, the cylinder refitted about that rest's vertical
    (a little wider than the rod, which leans in it), and there it stands
    until the fingers have closed."""
    from drake_vmc.objects.meshes import resting_ups
    from drake_vmc.objects.presentation import why_unstable

    path = gently_slanted_rod(tmp_path)
    made = mesh_candidates(path)
    assert not any(c.source == "standing wrap" for c in made)
    settled = [c for c in made if c.source == "settled on end"]
    assert len(settled) == 8  # each end's rest, at four turns
    ups = resting_ups(path)
    hold = presentation_named("settled on end").stand_time(ValidationConfig())
    for end in ("", "flipped"):
        c = next(c for c in settled if c.variant == end)
        m = c.presentation
        # P's axis is the rest's up: in the world the rod is in that rest.
        z_M = m.X_PO.inverse().rotation().col(2)
        np.testing.assert_allclose(z_M, ups[c.rest], atol=1e-9)
        assert why_unstable(path, m, GraspType.MEDIUM_WRAP, hold) == ""
    # The slanted end's rest is the one 12° off the rod's axis (the mesh's
    # z); on the square end the refitted cylinder is the rod, on the
    # slanted one wider: the rod leans in it.
    tilt = {c.variant: np.degrees(np.arccos(abs(ups[c.rest][2]))) for c in settled}
    slanted = next(c for c in settled if tilt[c.variant] > 6.0)
    square = next(c for c in settled if tilt[c.variant] < 1.0)
    assert tilt[slanted.variant] == pytest.approx(12.0, abs=1.0)
    assert square.presentation.primitive.radius == pytest.approx(0.02, abs=1e-3)
    r_slanted = slanted.presentation.primitive.radius
    assert square.presentation.primitive.radius + 3e-4 < r_slanted < 0.025
    # Stood on that end with its axis vertical, the rod does not stand.
    stood = next(
        c
        for c in made
        if c.source == "stood up"
        and c.variant.startswith("flipped") == slanted.variant.startswith("flipped")
    )
    assert why_unstable(path, stood.presentation, GraspType.MEDIUM_WRAP, hold) != ""
    assert not any(
        c.source == "settled on end"
        for c in mesh_candidates(path, disposition="table", rest=0)
    )


def test_the_can_is_wrapped(tmp_path):
    """A can is a cylinder: the chosen candidate is a wrap that stands and
    is reached, and the trial holds it."""
    got = grasp_mesh(can(tmp_path), strategy="scored")
    chosen = got.presentation.choice["chosen"]
    assert chosen["grasp_type"] == "medium_wrap", chosen
    assert chosen["check"] == "ok"
    assert got.outcome.success, got.outcome.reason


def test_the_mugs_handle_is_kept_out_of_the_approach(tmp_path):
    """Standing, the mug's handle meets the open hand on its way in when
    it faces it; the turns that put it there cost more than those that
    keep it away, and the chosen standing turn is one of the latter."""
    path = mug(tmp_path)
    made = choose(path)
    standing = [r for r in made.ranked if r.candidate.source == "standing wrap"]
    hits = {r.candidate.label: r.terms.approach_hit for r in standing}
    assert max(hits.values()) > 0.005 > min(hits.values())
    # The mug's handle is in the way at some turns, never at the best one.
    best = min(standing, key=lambda r: r.cost)
    assert best.terms.approach_hit < 0.002


def test_a_disc_is_pinched_by_its_edge(tmp_path):
    path = _export(
        trimesh.creation.cylinder(radius=0.05, height=0.012, sections=64),
        tmp_path,
        "disc",
    )
    made = choose(path)
    assert made.chosen is not None, made.why
    assert made.chosen.candidate.grasp_type is GraspType.LATERAL_PINCH


def test_a_heavy_bar_is_wrapped_at_its_centre_of_mass(tmp_path):
    """A 25 cm bar of 1 kg: a wrap (the pinch's two digits would carry a
    kilogram half the bar out), its centre of mass within 2 cm of the
    grip's centre (the thumb closes off the fingers' middle along the bar),
    and the load term a quarter of the grip's capacity or more."""
    path = _export(trimesh.creation.box([0.03, 0.03, 0.25]), tmp_path, "bar")
    made = choose(path, mass=1.0)
    assert made.chosen is not None, made.why
    assert made.chosen.candidate.grasp_type is GraspType.MEDIUM_WRAP
    assert made.chosen.terms.com_arm < 0.02
    assert made.chosen.terms.load > 0.25


def test_a_box_too_thick_to_pinch_and_too_big_to_wrap_is_taken_from_the_table(
    tmp_path,
):
    """6 x 10 x 15 cm: too thick for the pinch, too wide for the wrap and
    the ball, so no fixture's candidate applies. Put down on the table in
    its most probable rest (on its broad face, 6 cm tall), the tip pinch
    takes it across its 10 cm side and holds it at its 0.36 kg."""
    path = _export(trimesh.creation.box([0.06, 0.10, 0.15]), tmp_path, "thick")
    made = choose(path)
    assert made.chosen is not None and made.rest["fallback"] == "table"
    assert all(r.candidate.presentation.support.kind == "table" for r in made.ranked)
    assert made.chosen.candidate.grasp_type is GraspType.TIP_PINCH
    got = grasp_mesh(path, strategy="scored")
    assert got.outcome.reason == "held", got.outcome.detail


class _Standing45(Presentation):
    """A user's own presentation: the standing wrap, turned 45 degrees."""

    name = "standing wrap at 45"
    grasp_type = GraspType.MEDIUM_WRAP

    def candidates(self, path, fits, ups):
        from drake_vmc.objects.orientation import about_z

        out = []
        for c in StandingWrap().candidates(path, fits, ups):
            if c.variant:
                continue
            shown = dataclasses.replace(
                c.presentation, X_PO=about_z(np.pi / 4) @ c.presentation.X_PO
            )
            out.append(self._made(shown, c.rest, "45"))
        return out


def test_a_registered_presentation_is_a_candidate_and_can_be_chosen(tmp_path):
    """A presentation registered by the user joins every object's
    candidates, is scored like the built-in ones, and, preferred by a
    weight of its own, is chosen; unregistered, it is gone."""
    from drake_vmc.objects.scoring import ScoreWeights

    path = can(tmp_path)
    register_presentation(_Standing45())
    try:
        labels = [c.label for c in mesh_candidates(path)]
        assert any(x.startswith("standing wrap at 45") for x in labels)
        made = choose(path)
        ours = [r for r in made.ranked if r.candidate.source == "standing wrap at 45"]
        assert ours and all(r.terms is not None for r in ours)
        w = ScoreWeights(presentation={"standing wrap at 45": -10.0})
        made = choose(path, weights=w)
        assert made.chosen.candidate.source == "standing wrap at 45"
        assert made.chosen.check == "ok"
    finally:
        unregister_presentation("standing wrap at 45")
    assert "standing wrap at 45" not in {p.name for p in registered_presentations()}


def test_register_presentation_refuses_what_is_not_one():
    with pytest.raises(TypeError, match="Presentation with a name"):
        register_presentation(object())


def test_an_object_larger_than_the_hand_has_no_candidate(tmp_path):
    path = _export(trimesh.creation.box([0.3, 0.3, 0.3]), tmp_path, "big")
    made = choose(path)
    assert made.chosen is None and not made.ranked
    assert "no graspable primitive fits" in made.why
    with pytest.raises(FitError, match="no presentation applies"):
        present_object(path, strategy="scored")
    got = grasp_mesh(path, strategy="scored")
    assert got.outcome.reason == "no_grasp" and got.outcome.sim_time == 0.0


def test_the_camera_scores_each_fit_of_its_cloud_as_the_mesh_pipeline_does():
    """A cloud of a standing can's visible half: each graspable fit is a
    candidate measured on the cloud's points, cheapest first; the can is
    wrapped, and its cost is the mesh pipeline's weighing of its terms."""
    from drake_vmc.objects.choice import DEFAULT_WEIGHTS
    from drake_vmc.objects.scoring import cost

    _, ranked = _ranked_on(*_can_cloud())
    assert ranked[0].kind == "cylinder"
    assert ranked[0].grasp_type is GraspType.MEDIUM_WRAP
    costs = [c.cost for c in ranked]
    assert costs == sorted(costs)
    for c in ranked:
        assert c.cost == pytest.approx(
            cost(c.terms, c.grasp_type, DEFAULT_WEIGHTS, f"cloud {c.kind}")
        )
    # Its centre of mass is the fitted can's centre: a lever of the grasp's
    # own offset, under the can's radius.
    assert ranked[0].terms.com_arm < 0.033


def test_present_object_refuses_an_unknown_strategy(tmp_path):
    with pytest.raises(ValueError, match="strategy must be one of rules, scored"):
        present_object(can(tmp_path), strategy="best")


def test_every_entry_point_defaults_to_the_scored_choice():
    """The command line spells the strategies without loading Drake; its
    default, the sweep's and the camera's are the library's."""
    import inspect

    from drake_vmc.cli.main import build_parser
    from drake_vmc.experiments.specs import ExperimentSpec, TrialSpec
    from drake_vmc.objects.choice import DEFAULT_STRATEGY, STRATEGIES
    from drake_vmc.perception.unknown_object import grasp_unknown_mesh

    assert DEFAULT_STRATEGY == "scored"
    parser = build_parser()
    for command in ("grasp", "auto"):
        args = parser.parse_args([command, "--object-mesh", "x.obj"])
        assert args.choice == DEFAULT_STRATEGY, command
    action = next(
        a
        for a in parser._subparsers._group_actions[0].choices["grasp"]._actions
        if a.dest == "choice"
    )
    assert set(action.choices) == set(STRATEGIES)
    assert ExperimentSpec.__dataclass_fields__["choice"].default == DEFAULT_STRATEGY
    assert TrialSpec.__dataclass_fields__["choice"].default == DEFAULT_STRATEGY
    default = inspect.signature(grasp_unknown_mesh).parameters["strategy"].default
    assert default == DEFAULT_STRATEGY


def test_what_no_fixture_holds_is_taken_from_the_table(tmp_path, monkeypatch):
    """When no stand's candidate stands (here every fixture is made to
    fail its check), the object is put down on the table in its most
    probable rest and the table's candidates are tried: the can is chosen
    and held from there, the record saying it fell back."""
    import drake_vmc.objects.choice as choice_module

    real = choice_module.why_unstable

    def fixtures_fail(path, m, grasp_type, hold=0.0):
        if m.support.kind != "table":
            return "falls off its fixture"
        return real(path, m, grasp_type, hold)

    monkeypatch.setattr(choice_module, "why_unstable", fixtures_fail)
    path = can(tmp_path)
    made = choose(path, mass=0.2)
    assert made.chosen is not None
    assert made.chosen.candidate.presentation.support.kind == "table"
    assert made.rest["fallback"] == "table" and made.rest["index"] == 0
    stands = [
        r for r in made.ranked if r.candidate.presentation.support.kind != "table"
    ]
    checked = [r.check for r in stands if r.check]
    assert checked and set(checked) == {"falls off its fixture"}
    got = grasp_mesh(path, mass=0.2, strategy="scored")
    assert got.outcome.reason == "held", got.outcome.detail


def test_a_rest_the_mesh_does_not_have_is_a_clear_error(tmp_path):
    path = can(tmp_path)
    with pytest.raises(ValueError, match="rest must be in"):
        mesh_candidates(path, disposition="table", rest=99)


def _ranked_on(points, normals, support_kind="table", **kw):
    """(the cloud's fit, its candidates) on a ``support_kind`` support whose
    top is at z 0.2 m (``cloud_choice.cloud_candidates``)."""
    from drake_vmc.objects.fitting import fit_primitive
    from drake_vmc.perception.cloud_choice import cloud_candidates
    from drake_vmc.perception.unknown_object import _present_fit

    fit = fit_primitive(points, normals=normals)
    ranked = cloud_candidates(
        fit,
        points,
        normals,
        support_z=0.2,
        support_kind=support_kind,
        present=_present_fit,
        **kw,
    )
    return fit, ranked


def _can_cloud():
    """The visible half (facing +x) of a standing can (r 3.3 cm, 12 cm
    tall): its points and normals."""
    rng = np.random.default_rng(0)
    th = rng.uniform(-np.pi / 2, np.pi / 2, 3000)
    z = rng.uniform(0.0, 0.12, 3000)
    normals = np.column_stack([np.cos(th), np.sin(th), np.zeros_like(th)])
    points = np.array([0.75, 0.0, 0.2]) + np.column_stack([0.033 * normals[:, :2], z])
    return points, normals


def _ball_cloud():
    """The visible half (facing +x) of a 3.5 cm ball: its sphere and its box
    both graspable fits."""
    d = np.random.default_rng(0).normal(size=(3000, 3))
    d /= np.linalg.norm(d, axis=1)[:, None]
    d[:, 0] = np.abs(d[:, 0])
    return np.array([0.75, 0.0, 0.25]) + 0.035 * d, d


def test_the_camera_takes_only_the_grasps_its_fixture_is_made_for():
    """On a stand the object was put for a grasp: the cloud's candidates
    are the grasps that fixture leaves room for (a post's ball the power
    sphere, the pinch's pedestals the pinch), the table any."""
    from drake_vmc.station.object_placement import FIXTURE_GRASPS, fixture_takes

    grasps = {}
    for kind in ("table", *FIXTURE_GRASPS):
        _, ranked = _ranked_on(*_ball_cloud(), kind, strategy="scored")
        grasps[kind] = {c.grasp_type for c in ranked}
    both = {GraspType.POWER_SPHERE, GraspType.LATERAL_PINCH}
    assert grasps["table"] == both and grasps["pedestal"] == both
    assert grasps["post"] == {GraspType.POWER_SPHERE}
    assert grasps["pedestal_top"] == {GraspType.LATERAL_PINCH}
    # Where the cloud offers none of the fixture's grasps, the others.
    assert grasps["lying"] == both
    assert fixture_takes("table", GraspType.TIP_PINCH)
    assert not fixture_takes("lying", GraspType.POWER_SPHERE)


def test_the_camera_passes_over_a_candidate_the_arm_cannot_reach(monkeypatch):
    """As the mesh's choice checks its candidates, the camera's tries them
    in turn until the arm reaches one: the first made unreachable is passed
    over, its check saying why; each trial stands on the world's fixture,
    not one built round the fit. None reached, the cheapest's outcome."""
    import drake_vmc.perception.cloud_trials as ct
    import drake_vmc.perception.unknown_object as uo
    from drake_vmc.station.scenario import ValidationConfig, ValidationScenario
    from drake_vmc.station.trial import no_trial
    from drake_vmc.station.verdict import Reason

    _, ranked = _ranked_on(*_ball_cloud(), strategy="scored")
    assert len(ranked) >= 2
    first, tried = ranked[0], []

    def trial(setup, *, plan=None, meshcat=None):
        tried.append(setup)
        if plan is first.plan:
            return no_trial(
                Reason.UNREACHABLE, "the pre-grasp is out of reach", ValidationConfig()
            )
        return no_trial(Reason.DROPPED, "", ValidationConfig())

    monkeypatch.setattr(ct, "run_trial", trial)
    scenario = ValidationScenario()
    truth = uo.true_placement(scenario)
    best, outcome = ct.first_reached(scenario, truth, ranked)
    assert best is ranked[1] and best.check == "ok"
    assert outcome.reason is Reason.DROPPED
    assert first.check == "unreachable: the pre-grasp is out of reach"
    assert [s.grasp.plan for s in tried] == [first.plan, best.plan]
    assert all(s.placement.fixture is truth.fixture for s in tried)
    assert tried[1].placement.X_WP.IsNearlyEqualTo(best.X_WP, 1e-12)

    def never(setup, *, plan=None, meshcat=None):
        return no_trial(Reason.UNREACHABLE, "nothing reached", ValidationConfig())

    monkeypatch.setattr(ct, "run_trial", never)
    best, outcome = ct.first_reached(scenario, truth, ranked)
    assert best is ranked[0] and outcome.reason is Reason.UNREACHABLE
    assert all(c.check == "unreachable: nothing reached" for c in ranked)


def test_the_camera_puts_the_centre_of_mass_at_the_fitted_centre():
    """One view sees the near half of a ball: its points' centroid is half
    the radius towards the camera, the hull of the seen half and of the
    fit's far half is centred where the ball is; with no fit, the centroid
    is all there is."""
    from drake_vmc.objects.fitting import PrimitiveFit, fit_primitive
    from drake_vmc.perception.cloud_choice import cloud_com

    points, normals = _ball_cloud()
    centre = np.array([0.75, 0.0, 0.25])
    fit = fit_primitive(points, normals=normals)
    assert np.linalg.norm(points.mean(axis=0) - centre) > 0.015
    assert np.linalg.norm(cloud_com(fit, points, normals) - centre) < 0.002
    none = PrimitiveFit("", None, fit.fits, "", "nothing graspable")
    assert np.allclose(cloud_com(none, points, normals), points.mean(axis=0))


def _lying_cloud(x, radius):
    """The upper half (seen from above) of a bar lying along x about
    (0.75, 0, 0.25), its surface points at ``x`` (m from the middle) and
    their radii: points and normals."""
    th = np.random.default_rng(1).uniform(0.0, np.pi, x.size)
    slope = np.gradient(radius, x) if np.ptp(radius) > 0 else np.zeros_like(x)
    normals = np.column_stack([-slope, np.cos(th), np.sin(th)])
    normals /= np.linalg.norm(normals, axis=1)[:, None]
    points = np.array([0.75, 0.0, 0.25]) + np.column_stack(
        [x, radius * np.cos(th), radius * np.sin(th)]
    )
    return points, normals


def test_the_cameras_points_are_not_the_objects_mass():
    """A uniform bar lying on the table, seen twice as densely over one
    end: its centre of mass is the bar's middle, on its axis, where its
    points' centroid is 3.5 cm towards the densely seen end; the wrap
    slides there, the planned cylinder shortened by twice the slide, as a
    mesh's lying wrap is."""
    from drake_vmc.perception.cloud_choice import cloud_com

    rng = np.random.default_rng(0)
    x = np.r_[rng.uniform(-0.1, 0.1, 3000), rng.uniform(0.04, 0.1, 3000)]
    points, normals = _lying_cloud(x, np.full(x.size, 0.018))
    fit, ranked = _ranked_on(points, normals, "lying")
    assert fit.kind == "cylinder"
    assert points[:, 0].mean() - 0.75 > 0.03
    for table_z in (None, 0.25 - 0.018):
        com = cloud_com(fit, points, normals, table_z)
        assert abs(com[0] - 0.75) < 0.003
        assert np.hypot(com[1], com[2] - 0.25) < 0.003
    com = cloud_com(fit, points, normals)
    wrap = ranked[0]
    assert wrap.grasp_type is GraspType.MEDIUM_WRAP
    shift = wrap.X_WP.translation() - wrap.prim.X_WP.translation()
    assert np.linalg.norm(shift) == pytest.approx(
        abs(com[0] - wrap.prim.X_WP.translation()[0]), abs=0.003
    )
    assert abs(wrap.X_WP.translation()[0] - com[0]) < 0.003
    assert wrap.planned.length == pytest.approx(
        wrap.prim.length - 2.0 * np.linalg.norm(shift), abs=1e-6
    )


def test_the_camera_weighs_the_thick_end_of_a_tapered_bar():
    """A bar tapering from 2.4 to 1.6 cm radius over 20 cm, lying on the
    table and seen from above: its centre of mass is 1.3 cm towards the
    thick end. The fitted cylinder's centre (the mean radius) and the
    seen points' centroid (half the radius up) both miss it by more than
    the hull of the seen half, the fit's far side and the table under
    them does."""
    from drake_vmc.perception.cloud_choice import cloud_com

    rng = np.random.default_rng(0)
    L, r0, r1 = 0.2, 0.016, 0.024
    x = rng.uniform(-L / 2, L / 2, 12000)
    radius = r0 + (r1 - r0) * (x + L / 2) / L
    # Area-uniform: as many points per length as the radius.
    keep = rng.uniform(0.0, 1.0, x.size) < radius / r1
    points, normals = _lying_cloud(x[keep], radius[keep])
    truth = np.array(
        [
            0.75
            + L / 4 * (r0**2 + 2 * r0 * r1 + 3 * r1**2) / (r0**2 + r0 * r1 + r1**2)
            - L / 2,
            0.0,
            0.25,
        ]
    )
    fit, _ = _ranked_on(points, normals, "table")
    assert fit.kind == "cylinder"
    com = cloud_com(fit, points, normals, 0.25 - r1)
    miss = np.linalg.norm(com - truth)
    assert miss < np.linalg.norm(fit.primitive.X_WP.translation() - truth)
    assert miss < np.linalg.norm(points.mean(axis=0) - truth)
    assert miss < 0.01


def test_a_grasp_across_the_weight_needs_a_pad_under_it():
    """On a stand, the power sphere and the wrap round a lying cylinder
    close across the weight: with no planned pad pushing up (overhang >=
    1) the check leaves them out. The pinches and the standing wrap hold
    by friction along their pads whatever the overhang; on the table the
    pads stop on it by design."""
    from drake_vmc.objects.scoring import CandidateTerms, weight_unsupported

    def terms(overhang):
        return CandidateTerms(
            bulge=0.0,
            hollow=0.0,
            approach_hit=0.0,
            com_arm=0.0,
            load=0.1,
            residual=0.0,
            touching=5,
            overhang=overhang,
        )

    sphere, wrap = GraspType.POWER_SPHERE, GraspType.MEDIUM_WRAP
    on = "pedestal"
    assert "no fingertip under it" in weight_unsupported(terms(1.2), sphere, False, on)
    assert "no fingertip under it" in weight_unsupported(
        terms(1.0), wrap, True, "lying"
    )
    assert weight_unsupported(terms(0.9), sphere, False, on) == ""
    assert weight_unsupported(terms(1.0), wrap, False, "auto") == ""
    assert weight_unsupported(terms(1.0), GraspType.LATERAL_PINCH, False, on) == ""
    # On the table the pads stop on it by design: the score weighs it.
    assert weight_unsupported(terms(1.2), sphere, False, "table") == ""


def test_the_check_leaves_out_a_lying_wrap_with_no_pad_under_it(tmp_path):
    """``choice.check`` of a lying bar's wrap: with its plan's pads all
    pressing sideways it is not tried; as planned (a pad under the bar)
    the check goes on to whether it stands and is reached."""
    from drake_vmc.objects.choice import check, measure

    bar = _export(
        trimesh.creation.cylinder(radius=0.02, height=0.12, sections=48),
        tmp_path,
        "bar",
    )
    wrap = next(c for c in mesh_candidates(bar) if c.source == "lying wrap")
    ranked = measure(bar, wrap, mass=0.1)
    assert ranked.terms.overhang < 1.0
    assert not check(bar, ranked, mass=0.1).startswith("no fingertip")
    flat = dataclasses.replace(
        ranked, terms=dataclasses.replace(ranked.terms, overhang=1.1)
    )
    assert check(bar, flat, mass=0.1).startswith("no fingertip under it")


def test_the_camera_leaves_out_a_ball_with_no_pad_under_it(monkeypatch):
    """The camera's candidates pass the same check: a power sphere whose
    pads all press sideways is not tried and the pinch is; none left, a
    NoGraspError saying why."""
    import drake_vmc.perception.cloud_trials as ct
    import drake_vmc.perception.unknown_object as uo
    from drake_vmc.perception.cameras import NoGraspError
    from drake_vmc.station.scenario import (
        SupportSpec,
        ValidationConfig,
        ValidationScenario,
    )
    from drake_vmc.station.trial import no_trial
    from drake_vmc.station.verdict import Reason

    _, ranked = _ranked_on(*_ball_cloud(), "pedestal", strategy="scored")
    for c in ranked:
        if c.grasp_type is GraspType.POWER_SPHERE:
            c.terms = dataclasses.replace(c.terms, overhang=1.2)
    tried = []

    def trial(setup, *, plan=None, meshcat=None):
        tried.append(plan)
        return no_trial(Reason.DROPPED, "", ValidationConfig())

    monkeypatch.setattr(ct, "run_trial", trial)
    scenario = ValidationScenario(support=SupportSpec(kind="pedestal"))
    truth = uo.true_placement(scenario)
    best, _ = ct.first_reached(scenario, truth, ranked)
    assert best.grasp_type is GraspType.LATERAL_PINCH and tried == [best.plan]
    balls = [c for c in ranked if c.grasp_type is GraspType.POWER_SPHERE]
    assert balls and all(c.check.startswith("no fingertip under it") for c in balls)
    with pytest.raises(NoGraspError, match="no candidate of the cloud can be tried"):
        ct.first_reached(scenario, truth, balls)


def test_the_camera_passes_over_a_candidate_that_drops_its_own_primitive(
    monkeypatch,
):
    """On the table the camera's candidates are rehearsed as the mesh's
    are: the cheapest, whose rehearsal drops its primitive, gives way to
    the next of its grasp, whose rehearsal holds (one of another grasp
    between them is not tried); only that one is tried on the object.
    When every rehearsal drops, the cheapest is tried."""
    import copy

    import drake_vmc.perception.cloud_trials as ct
    import drake_vmc.perception.unknown_object as uo
    from drake_vmc.station.scenario import ValidationConfig, ValidationScenario
    from drake_vmc.station.trial import no_trial
    from drake_vmc.station.verdict import Reason

    _, ranked = _ranked_on(*_ball_cloud(), strategy="scored")
    first = ranked[0]
    other = next(c for c in ranked if c.grasp_type is not first.grasp_type)
    twin = dataclasses.replace(first, kind=first.kind + " twin")
    twin.plan = copy.copy(first.plan)
    candidates = [first, other, twin]
    runs, state = [], {"drops_all": False}

    def trial(setup, *, plan=None, meshcat=None):
        sc = setup if isinstance(setup, ValidationScenario) else setup.scenario
        rehearsal = sc.object.kind == "primitive"
        runs.append((plan, rehearsal))
        held = not rehearsal or (plan is not first.plan and not state["drops_all"])
        reason = Reason.HELD if held else Reason.DROPPED
        return dataclasses.replace(
            no_trial(reason, "", ValidationConfig()), success=held
        )

    monkeypatch.setattr(ct, "run_trial", trial)
    scenario = ValidationScenario()
    truth = uo.true_placement(scenario)
    best, outcome = ct.first_reached(scenario, truth, candidates, rehearsals=3)
    assert best is twin and outcome.success
    assert first.rehearsal == "dropped" and twin.rehearsal == "held"
    assert other.rehearsal == "" and other.check == ""
    assert runs == [(first.plan, True), (twin.plan, True), (twin.plan, False)]

    state["drops_all"], runs[:] = True, []
    for c in candidates:
        c.rehearsal = c.check = ""
    best, _ = ct.first_reached(scenario, truth, candidates, rehearsals=3)
    assert best is first and first.rehearsal == twin.rehearsal == "dropped"
    assert runs[-1] == (first.plan, False)


def test_the_cameras_tip_pinch_tries_each_shapes_footprint():
    """One view leaves the far side unseen, and each fitted shape is a
    guess at it: on the table the cloud's tip pinch is offered on the
    footprint of every shape fitted to it, not only the one that fits the
    seen side best, each box its own width."""
    points, normals = _ball_cloud()
    fit, ranked = _ranked_on(points, normals, strategy="scored", found_on_table=True)
    tips = {c.kind: c for c in ranked if c.grasp_type is GraspType.TIP_PINCH}
    fitted = {k for k, f in fit.fits.items() if f.primitive is not None}
    assert {"sphere", "box"} <= fitted
    assert {"box sphere fit", "box box fit"} <= set(tips)
    ball = tips["box sphere fit"].planned.size[1]
    assert ball == pytest.approx(2 * fit.fits["sphere"].primitive.radius, abs=0.01)
