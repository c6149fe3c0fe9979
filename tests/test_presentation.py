"""How objects are put before the hand: a cylinder lying on end cradles and
wrapped from the top, cradles that meet the object's underside, and a mesh
presented the right way up (its resting pose's up direction)."""

import json
from pathlib import Path

import numpy as np
import pytest
import trimesh
from conftest import run_cli
from pydrake.common.schema import Transform
from pydrake.geometry import Convex
from pydrake.geometry import Sphere as SphereShape
from pydrake.math import RigidTransform, RollPitchYaw

import drake_vmc.objects.orientation as orientation
import drake_vmc.objects.presentation as presentation
import drake_vmc.station.standing as standing
from drake_vmc.common.grasps import GraspType
from drake_vmc.common.primitives import Cylinder, FlatBox, Sphere, primitive_shape
from drake_vmc.objects.fitting import SPHERE_PLAN_MIN_RADIUS, planning_primitive
from drake_vmc.objects.mesh_grasp import grasp_mesh
from drake_vmc.objects.meshes import fit_mesh, resting_up
from drake_vmc.objects.orientation import axial_shift_to_com
from drake_vmc.objects.presentation import (
    LYING_MAX_RADIUS,
    PresentationRules,
    present_mesh,
)
from drake_vmc.station.fixtures import CradlePost, EndCradles
from drake_vmc.station.object_placement import (
    hand_orientation,
    is_lying,
    place_object,
    primitive_orientation,
)
from drake_vmc.station.real_objects import half_extents_W, hull_underside
from drake_vmc.station.scenario import (
    ObjectSpec,
    PrimitiveSpec,
    SupportSpec,
    ValidationConfig,
    ValidationScenario,
)
from drake_vmc.station.standing import resting_motions, resting_turn
from drake_vmc.station.trial import validate_grasp
from drake_vmc.vmc.planning import plan_grasp

SHARED = Path(__file__).resolve().parents[2] / "shared" / "objects" / "meshes"


def test_lying_means_a_cylinder_within_30_degrees_of_horizontal():
    cyl = Cylinder(radius=0.02, length=0.1)

    def tilt(deg):
        return RigidTransform(RollPitchYaw(np.radians([deg, 0, 0])), np.zeros(3))

    assert not is_lying(cyl, tilt(0.0)) and not is_lying(cyl, tilt(55.0))
    assert is_lying(cyl, tilt(65.0)) and is_lying(cyl, tilt(90.0))
    assert not is_lying(Sphere(radius=0.03), tilt(90.0))


def test_lying_wrap_comes_from_the_top_with_the_axis_along_y():
    R = hand_orientation(GraspType.MEDIUM_WRAP, lying=True).matrix()
    np.testing.assert_allclose(R[:, 1], [0, 0, 1])  # palm down
    np.testing.assert_allclose(R[:, 2], [1, 0, 0])  # fingers away from the robot
    plan = plan_grasp(Cylinder(radius=0.025, length=0.12))
    scenario = ValidationScenario(
        primitive=PrimitiveSpec.of(plan.primitive),
        support=SupportSpec(kind="lying"),
        hand_reference="input_port",
        validation=ValidationConfig(),
    )
    placed = place_object(
        scenario,
        plan.primitive,
        plan.grasp_type,
        plan.X_PH,
        primitive_shape(plan.primitive),
    )
    axis = placed.X_WP.rotation().matrix()[:, 2]
    assert abs(axis[1]) == pytest.approx(1.0, abs=1e-9)
    # The cradles hold the cylinder at its ends, the middle free for the
    # hand: every ball is within 1 cm of an end and meets the surface.
    balls = [(s, X) for s, X in placed.support_pieces if isinstance(s, SphereShape)]
    assert len(balls) == 4
    c = placed.X_WP.translation()
    for s, X in balls:
        q = X.translation() - c
        along = abs(q @ axis)
        assert 0.06 - 0.012 < along < 0.06
        radial = np.linalg.norm(q - (q @ axis) * axis)
        assert radial == pytest.approx(0.025 + s.radius(), abs=1e-3)
        assert q[2] < 0


@pytest.mark.parametrize("radius", [0.015, 0.025])
def test_a_lying_cylinder_is_held_from_the_top(radius):
    """Measured: r 1.5-2.5 cm held (slip 0.7-8.8 mm), r 3.0 and 3.5 cm
    slip 12-14 mm (the fingers close less than half around them from the
    top, and they turn out on lift)."""
    plan = plan_grasp(Cylinder(radius=radius, length=0.12))
    out = validate_grasp(plan, support=SupportSpec(kind="lying"))
    print(f"\nlying r {radius}: {out.to_dict()}")
    assert out.success, out.reason
    assert out.approach_displacement < 0.005


def test_cli_grasps_a_lying_cylinder():
    r = run_cli(
        "grasp", "cylinder", "--radius", "0.02", "--length", "0.15",
        "--support", "lying", "--json",
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert d["success"] and d["reason"] == "held", d["reason"]


def test_end_cradles_meet_a_given_underside():
    """With the object's underside given, each ball's top is 0.5 mm into it
    (a bottle's narrow neck is not left hanging above its cradle)."""
    X = RigidTransform(RollPitchYaw(np.pi / 2, 0, 0), [0.7, 0.0, 0.3])

    def underside(xy):
        return 0.27 + 0.01 * (xy[1] > 0)

    pieces = EndCradles(0.02, 0.12, X, underside).pieces()
    for s, X_WS in pieces:
        if isinstance(s, SphereShape):
            top = X_WS.translation()[2] + s.radius()
            want = underside(X_WS.translation()[:2]) + 5e-4
            assert top == pytest.approx(want, abs=1e-9)


def test_hull_underside_of_a_turned_box():
    box = trimesh.creation.box([0.04, 0.06, 0.02])
    path = Path(__file__).parent / "_box_for_underside.obj"
    try:
        box.export(path)
        X = RigidTransform(RollPitchYaw(0.0, 0.0, 0.7), [0.1, -0.2, 0.5])
        z_at = hull_underside(Convex(str(path)), X)
        assert z_at([0.1, -0.2]) == pytest.approx(0.49, abs=1e-9)
        assert z_at([0.105, -0.195]) == pytest.approx(0.49, abs=1e-9)
    finally:
        path.unlink(missing_ok=True)


def test_post_cradle_meets_a_flat_underside(tmp_path):
    """The sphere grasp's three-point cradle under a flat-bottomed object
    (a cup fitted as a ball): the balls' tops at its bottom, not sunk into
    it by the ball formula (1 cm into a 6.5 cm cup, which then jumped off)."""
    cup = trimesh.creation.cylinder(radius=0.027, height=0.065, sections=48)
    path = tmp_path / "cup.obj"
    cup.export(path)
    shape = Convex(str(path))
    X_WO = RigidTransform([0.75, 0.0, 0.2325])
    p = X_WO.translation()
    half = half_extents_W(shape, X_WO.rotation())
    under = hull_underside(shape, X_WO)
    pieces = CradlePost(half, p, 0.2, under).pieces()
    tops = [X.translation()[2] + s.radius() for s, X in pieces[1:]]
    assert len(tops) == 3
    np.testing.assert_allclose(tops, 0.2 + 5e-4, atol=1e-9)
    # Without it, the ball formula: the tops 1 cm above the bottom.
    plain = CradlePost(half, p, 0.2).pieces()
    assert min(X.translation()[2] + s.radius() for s, X in plain[1:]) > 0.205


@pytest.mark.skipif(not SHARED.is_dir(), reason="../shared/objects absent")
@pytest.mark.parametrize(
    "name, how",
    [
        ("rs_can", "standing"),
        ("gr_pen", "lying"),
        ("mw_soccer", "upright"),
        # Fitted a lying cylinder 8.9 cm long, too short for the end
        # cradles: presented as its sphere fit.
        ("pb_bunny", "upright"),
    ],
)
def test_meshes_are_presented_the_right_way_up(name, how):
    path = str(SHARED / f"{name}.obj")
    fit = fit_mesh(path)
    shown = present_mesh(path, fit)
    assert shown.how == how
    assert shown.fit.kind == ("cylinder" if how in ("standing", "lying") else "sphere")
    # The mesh's rest up direction, carried to W by the presentation, is
    # the presented primitive's up (within the fit's tilt).
    g = {"standing": GraspType.MEDIUM_WRAP, "lying": GraspType.MEDIUM_WRAP}.get(
        how, GraspType.POWER_SPHERE
    )
    plan = plan_grasp(shown.primitive, g)
    R_WP = hand_orientation(g, lying=how == "lying") @ plan.X_PH.rotation().inverse()
    up_W = (R_WP @ shown.X_PO.rotation()).matrix() @ resting_up(path)
    angle = np.degrees(np.arccos(np.clip(up_W[2], -1, 1)))
    print(f"\n{name}: {how}, rest up {angle:.1f} deg from vertical")
    assert angle < 5.0


@pytest.mark.skipif(not SHARED.is_dir(), reason="../shared/objects absent")
def test_a_mug_is_held_by_its_real_geometry_and_compared_with_its_hull():
    """The mug (a ball grasp from the top) is held by its own non-convex
    surface (slip 7.8 mm in E5); on its
    convex hull (its hollow filled, 2.8 times as heavy, rim and handle one
    smooth shell) it slipped 11.2 mm."""
    path = str(SHARED / "pb_mug.obj")
    mesh = grasp_mesh(path, strategy="rules")
    hull = grasp_mesh(path, collision="hull", strategy="rules")
    print(f"\nmug: mesh {mesh.outcome.reason}, hull {hull.outcome.reason}")
    assert mesh.outcome.success, mesh.outcome.reason
    # The hull fills the mug's hollow: same density, 2.8 times the mass.
    ratio = hull.outcome.object_mass / mesh.outcome.object_mass
    assert 2.5 < ratio < 3.1


def test_a_small_ball_is_planned_on_the_smallest_planning_sphere():
    """A 2 cm ball: the power sphere planned on it drops it (the virtual
    fingers close past it); planned on the 3 cm sphere about the same
    centre (``fitting.planning_primitive``) it holds it."""
    ball = Sphere(radius=0.02, X_WP=RigidTransform([0.1, 0.2, 0.3]))
    planned = planning_primitive(ball)
    assert planned.radius == SPHERE_PLAN_MIN_RADIUS == 0.03
    assert planned.X_WP.IsExactlyEqualTo(ball.X_WP)
    assert planning_primitive(Sphere(radius=0.035)).radius == 0.035
    cyl = Cylinder(radius=0.01, length=0.1)
    assert planning_primitive(cyl) is cyl
    at = Sphere(radius=0.02)
    own = validate_grasp(plan_grasp(at))
    big = validate_grasp(plan_grasp(planning_primitive(at)), at)
    print(f"\n2 cm ball: own plan {own.reason}, 3 cm plan {big.reason}")
    assert not own.success and big.success, (own.reason, big.reason)


def test_a_lying_mesh_planned_as_another_shape_gets_cradles_of_its_own_extent(
    tmp_path,
):
    """The camera may fit a lying piece as a box or a ball: its cradles then
    come from the mesh's own extent (along its longer horizontal side),
    their balls on its underside."""
    bar = trimesh.creation.box([0.03, 0.14, 0.03])
    path = tmp_path / "bar.obj"
    bar.export(path)
    scenario = ValidationScenario(
        primitive=PrimitiveSpec.of(Sphere(radius=0.03)),
        object=ObjectSpec(kind="mesh", mesh=str(path)),
        primitive_pose=Transform(RigidTransform([0.75, 0.0, 0.23])),
        support=SupportSpec(kind="lying"),
        hand_reference="input_port",
    )
    shape = Convex(str(path))
    placed = place_object(
        scenario,
        Sphere(radius=0.03),
        GraspType.POWER_SPHERE,
        RigidTransform(),
        shape,
    )
    balls = [
        X.translation() for s, X in placed.support_pieces if isinstance(s, SphereShape)
    ]
    assert len(balls) == 4
    bottom = 0.23 - 0.015
    for p in balls:
        assert abs(p[1]) == pytest.approx(0.07 - 0.008, abs=1e-9)  # along y
        assert p[2] + 0.006 == pytest.approx(bottom + 5e-4, abs=1e-6)


def _hammer(tmp_path, head_radius: float) -> str:
    """A 25 cm handle (r 1.5 cm) with a 10 cm head across its end."""
    handle = trimesh.creation.cylinder(radius=0.015, height=0.25, sections=32)
    head = trimesh.creation.cylinder(radius=head_radius, height=0.10, sections=32)
    head.apply_transform(trimesh.transformations.rotation_matrix(np.pi / 2, [1, 0, 0]))
    head.apply_translation([0.0, 0.0, 0.125 + head_radius])
    path = tmp_path / f"hammer_{head_radius}.obj"
    trimesh.util.concatenate([handle, head]).export(path)
    return str(path)


def test_a_lying_cylinder_is_wrapped_at_its_centre_of_mass(tmp_path):
    """A lying object is wrapped where its centre of mass projects on the
    fitted axis, the primitive shortened so that its far end stays at the
    fitted end (the cradles stay under the object); the shift is clamped
    so that the fingers stay 5 cm inside the fitted ends."""
    path = _hammer(tmp_path, 0.018)
    fit = fit_mesh(path)
    shown = present_mesh(path, fit)
    assert shown.how == "lying" and fit.kind == "cylinder"
    L = fit.primitive.length
    X_MP = shown.X_PO.inverse()  # the presented primitive's frame, in M
    a = X_MP.rotation().matrix()[:, 2]
    c0 = fit.primitive.X_WP.translation()
    shift = float(a @ (X_MP.translation() - c0))
    com = trimesh.load(path).center_mass
    want = float(a @ (com - c0))
    print(f"\nhammer: shift {shift * 100:.2f} cm, centre of mass {want * 100:.2f}")
    assert abs(want) > 0.03  # the head moves the centre of mass
    assert abs(want) < 0.5 * L - 0.05
    assert shift == pytest.approx(want, abs=1e-9)
    # On a shorter fit the clamp holds the fingers 5 cm inside its ends.
    X_fit = fit.primitive.X_WP
    assert axial_shift_to_com(path, X_fit, 0.15) == pytest.approx(
        np.sign(want) * 0.025, abs=1e-12
    )
    # Shortened by twice the shift: the far end is the fitted one.
    assert shown.primitive.length == pytest.approx(L - 2 * abs(shift), abs=1e-12)
    far = X_MP.translation() + np.sign(shift) * 0.5 * shown.primitive.length * a
    np.testing.assert_allclose(far, c0 + np.sign(shift) * 0.5 * L * a, atol=1e-9)


@pytest.mark.skipif(not SHARED.is_dir(), reason="../shared/objects absent")
def test_a_hammer_wrapped_at_its_centre_of_mass_does_not_turn_out_of_the_hand():
    """The hammer's head puts its centre of mass 2.2 cm from the middle of
    its fitted cylinder: wrapped at the middle it turned about 16 degrees
    and slipped 11 mm as it was lifted; wrapped at its centre of mass it is
    held."""
    path = str(SHARED / "gr_adroit_hammer.obj")
    at_com = grasp_mesh(path, rules=PresentationRules()).outcome
    middle = grasp_mesh(path, rules=PresentationRules(wrap_at_com=False)).outcome
    print(
        f"\nhammer: at com {at_com.reason} slip {at_com.slip * 1e3:.1f} mm; "
        f"middle {middle.reason} slip {middle.slip * 1e3:.1f} mm"
    )
    assert at_com.success, at_com.reason
    assert at_com.slip < 0.5 * middle.slip


def _on_edge(tmp_path, mesh, name, size):
    """The scenario of ``mesh`` (its thin axis along its z) presented as
    the pinch puts a FlatBox of ``size`` (thin axis x), on its pedestal."""
    path = tmp_path / f"{name}.obj"
    mesh.export(path)
    box = FlatBox(size=size)
    X_PO = RigidTransform(RollPitchYaw(0.0, np.pi / 2, 0.0), np.zeros(3))
    scenario = ValidationScenario(
        primitive=PrimitiveSpec.of(box),
        grasp_type="lateral_pinch",
        object=ObjectSpec(kind="mesh", mesh=str(path), X_PO=Transform(X_PO)),
    )
    return scenario, box


def _triangle(point_down: bool) -> trimesh.Trimesh:
    """A right-triangle plate, legs 8 cm, 1 cm thick (along z), centred on
    its bounding box: a leg at the bottom (along -y), or with
    ``point_down`` a corner."""
    s = -1.0 if point_down else 1.0
    tri = [(-0.04, -0.04 * s), (0.04, -0.04 * s), (-0.04, 0.04 * s)]
    v = [(x, y, z) for z in (-0.005, 0.005) for x, y in tri]
    f = [(0, 2, 1), (3, 4, 5), (0, 1, 4), (0, 4, 3), (1, 2, 5), (1, 5, 4)]
    f += [(2, 0, 3), (2, 3, 5)]
    mesh = trimesh.Trimesh(v, f)
    mesh.fix_normals()
    return mesh


def test_a_plate_on_its_edge_stands_and_one_on_its_corner_topples(tmp_path):
    """``station.resting_turn``: on edge on the pinch's pedestal, with no
    robot near, a triangular plate standing on a leg stands; on a corner,
    its centre of mass beside it, it falls over."""
    box = (0.01, 0.08, 0.08)
    s1, b1 = _on_edge(tmp_path, _triangle(False), "leg", box)
    s2, b2 = _on_edge(tmp_path, _triangle(True), "corner", box)
    stood, fell = resting_turn(s1, b1, 0.3), resting_turn(s2, b2, 0.3)
    print(f"\nturned in 0.3 s: on a leg {stood:.2f} deg, on a corner {fell:.1f} deg")
    assert stood < 1.0
    assert fell > 10.0


def _prism(tmp_path, lean: float) -> str:
    """A 4 cm square prism 12 cm tall whose top is ``lean`` (m) off its
    base along x: at 5 cm its centre of mass lies outside the base."""
    base = [(-0.02, -0.02), (0.02, -0.02), (0.02, 0.02), (-0.02, 0.02)]
    v = [(x, y, -0.06) for x, y in base] + [(x + lean, y, 0.06) for x, y in base]
    path = tmp_path / f"prism_{lean}.obj"
    trimesh.convex.convex_hull(np.array(v)).export(path)
    return str(path)


def test_an_object_turned_about_the_vertical_on_the_table_moves_alike(tmp_path):
    """``standing.resting_motions`` on a plain table: a prism standing
    square on its base stays, and one leaning past its base topples, as
    made and turned a quarter about the vertical (what is kept: the turned
    presentation's settle is the first one's; stopped once it has toppled,
    the motion up to then); on a pedestal (not a plane beyond the
    footprint) every settle is run."""
    cylinder = Cylinder(radius=0.02, length=0.12)

    def scenario(path, turn):
        X_PO = RigidTransform(RollPitchYaw(0.0, 0.0, turn), np.zeros(3))
        return ValidationScenario(
            primitive=PrimitiveSpec.of(cylinder),
            grasp_type="medium_wrap",
            object=ObjectSpec(kind="mesh", mesh=path, X_PO=Transform(X_PO)),
            support=SupportSpec(kind="table"),
        )

    times = (0.3, 0.6)
    for lean, stays in ((0.0, True), (0.05, False)):
        path = _prism(tmp_path, lean)
        standing._ON_TABLE.clear()
        first = resting_motions(scenario(path, 0.0), cylinder, times)
        standing._ON_TABLE.clear()
        turned = resting_motions(scenario(path, np.pi / 2), cylinder, times)
        print(f"\nlean {lean}: (turn deg, drop m) {first}, turned {turned}")
        for a, b in zip(first, turned, strict=True):
            if stays:
                assert a[0] < 1.0 and b[0] < 1.0
            else:
                assert a[0] > 10.0 and b[0] > 10.0
        kept = len(standing._ON_TABLE)
        assert resting_motions(scenario(path, np.pi), cylinder, times) == turned
        assert len(standing._ON_TABLE) == kept
        # Stopped once toppled: the same motion, up to the first time it has.
        standing._ON_TABLE.clear()
        stopped = resting_motions(scenario(path, 0.0), cylinder, times, 10.0)
        assert stopped == (first if stays else first[:1])
        kept = len(standing._ON_TABLE)
    s, b = _on_edge(tmp_path, _triangle(False), "leg", (0.01, 0.08, 0.08))
    resting_turn(s, b, 0.3)
    assert len(standing._ON_TABLE) == kept


@pytest.mark.skipif(not SHARED.is_dir(), reason="../shared/objects absent")
def test_a_box_fit_that_does_not_stand_is_presented_turned_and_held():
    """The paddle's fitted box stands on its long side as fitted and
    topples off the pedestal before the hand arrives (it was pushed away);
    turned a quarter about its thin axis it stands, and the pinch holds
    it. A Jenga block, which stands as fitted, is presented as fitted."""
    paddle = str(SHARED / "myo_paddle.obj")
    fit = fit_mesh(paddle)
    shown = present_mesh(paddle, fit)
    assert shown.primitive.size == pytest.approx(
        (fit.primitive.size[0], fit.primitive.size[2], fit.primitive.size[1])
    )
    out = grasp_mesh(paddle).outcome
    print(f"\npaddle: {out.reason}, slip {out.slip * 1e3:.1f} mm")
    assert out.success, out.reason
    jenga = str(SHARED / "pb_jenga.obj")
    fit = fit_mesh(jenga)
    assert present_mesh(jenga, fit).primitive.size == fit.primitive.size


def test_an_elongated_ball_is_presented_along_the_fingers_and_held(tmp_path):
    """An ellipsoid 6.8 by 4 cm (a lemon's size) is fitted as a 2.4 cm
    ball and presented with its long axis along the fingers (the hand's
    z): held. Turned a quarter, across the fingers, the outer fingers
    knock it off its cradle: not held."""
    from pydrake.common.eigen_geometry import AngleAxis
    from pydrake.math import RotationMatrix

    from drake_vmc.station.real_objects import MeshObject

    mesh = trimesh.creation.icosphere(subdivisions=3, radius=1.0)
    mesh.apply_scale([0.034, 0.02, 0.02])
    path = str(tmp_path / "ellipsoid.obj")
    mesh.export(path)
    fit = fit_mesh(path)
    shown = present_mesh(path, fit)
    assert fit.kind == "sphere" and shown.how == "upright"
    plan = plan_grasp(shown.primitive)
    long_P = shown.X_PO.rotation().matrix()[:, 0]  # the ellipsoid's long axis
    z_H = plan.X_PH.rotation().matrix()[:, 2]
    angle = np.degrees(np.arccos(min(abs(long_P @ z_H), 1.0)))
    assert angle < 2.0
    along = validate_grasp(plan, MeshObject(path=path), X_PO=shown.X_PO)
    # The vertical, in P.
    up = primitive_orientation(GraspType.POWER_SPHERE, plan.X_PH).matrix()[2, :]
    quarter = RigidTransform(RotationMatrix(AngleAxis(np.pi / 2, up)), np.zeros(3))
    across = validate_grasp(plan, MeshObject(path=path), X_PO=quarter @ shown.X_PO)
    print(
        f"\nellipsoid: along {along.reason} slip {along.slip * 1e3:.1f} mm, "
        f"across {across.reason}"
    )
    assert along.success, along.reason
    assert not across.success


def _rounded_box(path, hx: float, hz: float, r: float) -> str:
    """A box 2hx square and 2hz tall, its edges rounded by r."""
    corners = []
    for sx in (-1, 1):
        for sy in (-1, 1):
            for sz in (-1, 1):
                ball = trimesh.creation.icosphere(subdivisions=2, radius=r)
                ball.apply_translation([sx * (hx - r), sy * (hx - r), sz * (hz - r)])
                corners.append(ball.vertices)
    trimesh.convex.convex_hull(np.vstack(corners)).export(path)
    return str(path)


def test_a_square_sectioned_ball_fit_points_its_diagonal_along_the_fingers(
    tmp_path,
):
    """A box 8.7 cm square and 6.5 cm tall, its edges rounded by 2.5 cm,
    is fitted as a ball and presented with a diagonal along the fingers:
    held. Square to the hand it is dropped. A 5 cm cube (its ball no larger
    than the largest planning sphere) stays square to the hand."""
    from pydrake.common.eigen_geometry import AngleAxis
    from pydrake.math import RotationMatrix

    from drake_vmc.station.real_objects import MeshObject

    small = _rounded_box(tmp_path / "small_cube.obj", 0.025, 0.025, 0.008)
    shown = present_mesh(small, fit_mesh(small))
    assert shown.how == "upright"
    z_H = plan_grasp(shown.primitive).X_PH.rotation().matrix()[:, 2]
    c = abs(shown.X_PO.rotation().matrix()[:, 0] @ z_H)
    assert min(c, 1 - c) < 1e-3, c  # a face normal along or across the fingers
    path = _rounded_box(tmp_path / "rounded_cube.obj", 0.0435, 0.0325, 0.025)
    fit = fit_mesh(path)
    shown = present_mesh(path, fit)
    assert fit.kind == "sphere" and shown.how == "upright"
    plan = plan_grasp(shown.primitive)
    z_H = plan.X_PH.rotation().matrix()[:, 2]
    face_P = shown.X_PO.rotation().matrix()[:, 0]  # a face normal of the box
    angle = np.degrees(np.arccos(min(abs(face_P @ z_H), 1.0)))
    assert abs(angle - 45.0) < 2.0
    diagonal = validate_grasp(plan, MeshObject(path=path), X_PO=shown.X_PO)
    up = primitive_orientation(GraspType.POWER_SPHERE, plan.X_PH).matrix()[2, :]
    eighth = RigidTransform(RotationMatrix(AngleAxis(np.pi / 4, up)), np.zeros(3))
    # Turned an eighth, square to the hand.
    X_PO = eighth @ shown.X_PO
    face = X_PO.rotation().matrix()[:, 0]
    assert min(abs(face @ z_H), 1 - abs(face @ z_H)) < 1e-3
    square = validate_grasp(plan, MeshObject(path=path), X_PO=X_PO)
    print(f"\nrounded cube: diagonal {diagonal.reason}, square {square.reason}")
    assert diagonal.success, diagonal.reason
    assert not square.success


@pytest.mark.parametrize("radius", [0.034, 0.036])
def test_a_thick_lying_bar_is_stood_on_its_end_and_held(tmp_path, radius):
    """Hexagonal bars 15 cm long rest lying; fitted r 3.1 and 3.3 cm, they
    are out of the top wrap's range (lying they slipped 13 and 17 mm) and
    their ball fits are too large to grasp: stood on end they are held
    (measured 3.9 and 3.0 mm)."""
    path = str(tmp_path / "bar.obj")
    trimesh.creation.cylinder(radius, 0.15, sections=6).export(path)
    fit = fit_mesh(path)
    assert fit.kind == "cylinder" and fit.primitive.radius > LYING_MAX_RADIUS
    assert not fit.fits["sphere"].graspable
    got = grasp_mesh(path)
    assert got.presentation.how == "standing"
    # The bar's axis (its mesh's z) along the primitive's, which the wrap
    # stands up.
    R_PO = got.presentation.X_PO.rotation().matrix()
    assert abs(R_PO[2, 2]) > np.cos(np.radians(1.0))  # within the fit's error
    print(f"\nr {fit.primitive.radius * 100:.1f} cm: {got.outcome.reason}")
    assert got.outcome.success, got.outcome.reason
    assert got.outcome.slip < 0.008


def _rod_with(tmp_path, name: str, slabs) -> str:
    """A rod (r 2 cm, 14 cm, its axis the mesh's z) with boxes beside it:
    ``slabs`` are (centre, size) in the mesh's frame."""
    rod = trimesh.creation.cylinder(radius=0.02, height=0.14, sections=32)
    parts = [rod]
    for centre, size in slabs:
        box = trimesh.creation.box(size)
        box.apply_translation(centre)
        parts.append(box)
    path = tmp_path / f"{name}.obj"
    trimesh.util.concatenate(parts).export(path)
    return str(path)


def test_the_side_the_fingers_wrap_is_the_one_with_less_above_the_axis(tmp_path):
    """Presented lying, a piece is turned half round the vertical when more
    of it stands off the cylinder above the axis on the fingers' side than
    on the thumb's; below the axis it does not count, and with the sides
    even its centre of mass goes to the fingers' side."""
    prim = Cylinder(radius=0.02, length=0.14)
    up = orientation.up_in_P(prim, GraspType.MEDIUM_WRAP, lying=True)
    side = orientation.fingers_side(prim)
    assert abs(side @ up) < 1e-12 and abs(side[2]) < 1e-12
    # The plan's finger middles are on that side, the thumb's on the other.
    plan = plan_grasp(prim)
    middles = dict(zip(plan.terminal_points, plan.terminal_positions, strict=True))
    for f in ("ff", "mf", "rf", "lf"):
        assert middles[f"{f}_middle"] @ side > 0.005
    assert middles["th_middle"] @ side < -0.01
    slab = np.array([0.012, 0.03, 0.05])  # across, out, along (before turning)

    def worse(name, out_sign, height):
        # The slab's out direction along ±side, its height along up.
        centre = out_sign * (0.02 + 0.015 - 0.002) * side + height * up
        R = np.column_stack([up, side, [0, 0, 1.0]])
        size = np.abs(R @ slab)
        path = _rod_with(tmp_path, name, [(centre, size)])
        return orientation.fingers_side_worse(path, RigidTransform(), prim)

    assert worse("fingers_top", +1, 0.012)
    assert not worse("thumb_top", -1, 0.012)
    # Below the axis: even, so the centre of mass (the slab's side) decides.
    assert not worse("fingers_foot", +1, -0.012)
    assert worse("thumb_foot", -1, -0.012)


def _footed_rod(tmp_path, sign: int) -> str:
    """A rod (r 2 cm, 14 cm) lying along the mesh's x, up z, with a flange
    3 cm wide and 1 cm thick along its foot on its ±y side."""
    rod = trimesh.creation.cylinder(radius=0.02, height=0.14, sections=32)
    rod.apply_transform(trimesh.transformations.rotation_matrix(np.pi / 2, [0, 1, 0]))
    flange = trimesh.creation.box([0.06, 0.03, 0.01])
    flange.apply_translation([0.0, sign * 0.033, -0.015])
    path = tmp_path / f"footed_{sign}.obj"
    trimesh.util.concatenate([rod, flange]).export(path)
    return str(path)


def _as_the_rule_and_turned(path: str, name: str):
    """The outcomes of the mesh at ``path`` presented as the lying-side
    rule turns it and turned half round the other way."""
    held = grasp_mesh(path, rules=PresentationRules()).outcome
    turned = grasp_mesh(path, rules=PresentationRules(lying_side="reversed")).outcome
    print(
        f"\n{name}: {held.reason} {held.slip * 1e3:.1f} mm; turned "
        f"{turned.reason} {turned.slip * 1e3:.1f} mm"
    )
    return held, turned


def test_a_rod_with_a_foot_is_held_with_the_foot_to_the_fingers(tmp_path):
    """A rod with a flange along its foot, lying: the flange is presented
    on the fingers' side whichever way the mesh is given, and held
    (measured 0.6 mm); turned half round, the thumb comes up onto the
    flange and the hand pushes the rod over (pushed_away)."""
    for sign in (1, -1):
        path = _footed_rod(tmp_path, sign)
        shown = presentation.present_by_rules(path)
        assert shown.how == "lying"
        p_P = shown.X_PO @ np.array([0.0, sign * 0.033, -0.015])
        assert p_P @ orientation.fingers_side(shown.primitive) > 0.02
    held, turned = _as_the_rule_and_turned(path, "foot to the fingers")
    assert held.success, held.reason
    assert held.slip < 0.005
    assert not turned.success


@pytest.mark.skipif(not SHARED.is_dir(), reason="../shared/objects absent")
def test_a_random_piece_is_held_with_its_taller_slab_to_the_thumb():
    """pb_random_002, a rod between slabs as tall as it, more of them on
    one side: with that side to the fingers it slipped 15 mm; presented
    turned, as the rule has it, it is held."""
    path = str(SHARED / "pb_random_002.obj")
    held, turned = _as_the_rule_and_turned(path, "random_002")
    assert held.success, held.reason
    assert not turned.success


PROCEDURAL = SHARED.parent.parent / "procedural_objects" / "meshes"


@pytest.mark.skipif(
    not PROCEDURAL.is_dir(), reason="../shared/procedural_objects absent"
)
def test_a_presentation_that_falls_is_replaced_by_one_that_stands():
    """A lumpy procedural piece (of the tune half) rolls off the end cradles
    of its most probable resting pose before the hand would arrive; with
    the rule it is presented in a pose where it stays on its fixture."""
    from drake_vmc.objects.presentation import falls, present_by_rules

    path = str(PROCEDURAL / "pr_213.obj")
    plain = present_by_rules(path, rules=PresentationRules(must_stand=False))
    assert falls(path, plain)
    shown = present_by_rules(path)
    assert not falls(path, shown)
