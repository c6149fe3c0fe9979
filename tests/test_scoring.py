"""Each scoring term of a candidate grasp, on points whose answer is known:
the primitive's own surface, the object larger or smaller than it, a bump
in the open hand's way, the centre of mass off the grasp, a heavier
object."""

import numpy as np
import pytest

from drake_vmc.common.grasps import GraspType
from drake_vmc.common.primitives import Cylinder, FlatBox, Sphere
from drake_vmc.common.support_plane import SupportPlane
from drake_vmc.objects.hand_clearance import digit_of, hand_shapes
from drake_vmc.objects.scoring import (
    CandidateTerms,
    ScoreWeights,
    SurfaceDistance,
    candidate_terms,
    cost,
    grip_centre,
    primitive_samples,
    unopposed,
    unseen_side,
)
from drake_vmc.perception.cloud_choice import CloudCandidate
from drake_vmc.station.scenario import ValidationConfig, grip_capacity
from drake_vmc.vmc.planning import plan_grasp


@pytest.fixture(scope="module")
def wrap():
    """The medium wrap planned on a 3 cm by 15 cm cylinder."""
    return plan_grasp(Cylinder(radius=0.03, length=0.15))


def _can(radius=0.03, length=0.15, n=3000):
    """Points and outward normals on a cylinder of ``radius`` x ``length``."""
    p = primitive_samples(Cylinder(radius=radius, length=length), n)
    cap = np.isclose(np.abs(p[:, 2]), 0.5 * length)
    nrm = np.column_stack([p[:, 0], p[:, 1], np.zeros(len(p))])
    nrm /= np.maximum(np.linalg.norm(nrm, axis=1, keepdims=True), 1e-12)
    nrm[cap] = np.column_stack([np.zeros((cap.sum(), 2)), np.sign(p[cap, 2])])
    return p, nrm


def _ball(centre, radius, n=400):
    v = np.random.default_rng(1).normal(size=(n, 3))
    v /= np.linalg.norm(v, axis=1, keepdims=True)
    return centre + radius * v, v


def _terms(plan, surface, com=None, mass=0.1, support="table"):
    com = np.zeros(3) if com is None else com
    return candidate_terms(
        plan, SurfaceDistance(*surface), com, mass=mass, support_kind=support
    )


def test_the_hand_shapes_are_signed_distances():
    """A point on a fingertip's axis is a capsule radius inside it; the
    digits are named from their bodies."""
    hand = hand_shapes()
    body, digit, X_BG, shape = next(
        g for g in hand.geometries if g[0].name() == "rh_ffdistal"
    )
    assert digit == "ff" and digit_of("rh_lfmetacarpal") == "palm"
    plan = plan_grasp(Sphere(radius=0.04))
    q = plan.q_final
    # The capsule's centre, in P, from the plant's own kinematics.
    hand.distances(np.zeros((1, 3)), plan.X_PH, q)
    X_HG = hand._plant.EvalBodyPoseInWorld(hand._plant_context, body) @ X_BG
    p_P = plan.X_PH @ X_HG.translation()
    d = hand.distances(p_P[None, :], plan.X_PH, q)["ff"]
    assert d[0] == pytest.approx(-shape.radius(), abs=1e-9)


def test_the_primitive_itself_neither_bulges_nor_is_hollow(wrap):
    """Its own surface, sampled: the tangent planes make the depths exact
    to a fraction of a millimetre, whatever the spacing of the points."""
    terms = _terms(wrap, _can(n=1500))
    assert terms.bulge < 0.0005 and terms.hollow < 0.0005
    assert terms.touching == 5
    assert terms.residual < 1e-9
    assert terms.approach_hit < 0.001


def test_an_object_larger_than_its_primitive_bulges_into_the_fingers(wrap):
    """Scaled out radially by 4 mm, the object sits about 4 mm deeper in
    each closed digit than the primitive: bulge ~4 mm, residual 4 mm."""
    terms = _terms(wrap, _can(radius=0.034))
    assert terms.bulge == pytest.approx(0.004, abs=0.001)
    assert terms.residual == pytest.approx(0.004, abs=0.0015)
    assert terms.hollow < 0.001


def test_an_object_smaller_than_its_primitive_is_hollow_in_the_hand(wrap):
    """Scaled in by 6 mm: the digits, closed onto the 3 cm primitive, reach
    about 6 mm less deep into the object."""
    terms = _terms(wrap, _can(radius=0.024))
    assert terms.hollow == pytest.approx(0.006, abs=0.0015)
    assert terms.bulge < 0.001


def test_a_point_in_the_open_hands_way_is_an_approach_hit(wrap):
    """A 15 mm lump on the primitive under the open index finger: the
    open hand meets it on the way in, the primitive alone not."""
    p, nrm = _can()
    base = _terms(wrap, (p, nrm)).approach_hit
    q0 = wrap.q_trajectory.value(0.0).ravel()
    ff = np.vstack(
        [pts for d, pts, _ in hand_shapes().probes(wrap.X_PH, q0) if d == "ff"]
    )
    near = ff[np.argmin(np.linalg.norm(ff[:, :2], axis=1))]
    radial = np.array([near[0], near[1], 0.0]) / np.linalg.norm(near[:2])
    q, qn = _ball(np.array([0, 0, near[2]]) + 0.03 * radial, 0.015)
    hit = _terms(wrap, (np.vstack([p, q]), np.vstack([nrm, qn]))).approach_hit
    assert hit > base + 0.005


def test_the_centre_of_mass_lever_is_its_horizontal_distance(wrap):
    """The wrap stands the cylinder upright: a centre of mass 3 cm up the
    axis is no lever, 3 cm across it is (less the grasp's own offset)."""
    p = _can(n=1000)
    centre = grip_centre(wrap)
    up = _terms(wrap, p, com=centre + [0, 0, 0.03]).com_arm
    across = _terms(wrap, p, com=centre + [0.03, 0, 0]).com_arm
    assert up == pytest.approx(0.0, abs=1e-9)
    assert across == pytest.approx(0.03, abs=1e-9)


def test_the_load_is_the_weight_over_the_grip_capacity(wrap):
    p = _can(n=500)
    light, heavy = _terms(wrap, p, mass=0.2), _terms(wrap, p, mass=0.4)
    assert heavy.load == pytest.approx(2 * light.load)
    assert light.load == pytest.approx(9.81 * 0.2 / grip_capacity(ValidationConfig()))


def test_the_cost_weighs_each_term_and_the_grasp_prior():
    t = CandidateTerms(
        bulge=0.01,
        hollow=0.002,
        approach_hit=0.0,
        com_arm=0.05,
        load=0.5,
        residual=0.001,
        touching=5,
    )
    w = ScoreWeights(
        bulge=100.0,
        com_arm=10.0,
        load=1.0,
        grasp={"power_sphere": 2.0},
        presentation={"mine": -1.0},
    )
    assert cost(t, GraspType.MEDIUM_WRAP, w) == pytest.approx(1.0 + 0.5 + 0.5)
    assert cost(t, GraspType.POWER_SPHERE, w) == pytest.approx(4.0)
    assert cost(t, GraspType.MEDIUM_WRAP, w, "mine") == pytest.approx(1.0)


def test_a_ball_grasped_from_the_top_rests_on_the_fingertips():
    """The power sphere from the top curls its fingertips under the ball's
    equator, so that a pad pushes up on it (overhang under 1); the same
    grasp turned upside down only presses down (overhang over 1)."""
    from pydrake.math import RotationMatrix

    from drake_vmc.station.object_placement import primitive_orientation

    plan = plan_grasp(Sphere(radius=0.04))
    v = np.random.default_rng(2).normal(size=(800, 3))
    v /= np.linalg.norm(v, axis=1, keepdims=True)
    surface = SurfaceDistance(0.04 * v, v)
    R_WP = primitive_orientation(GraspType.POWER_SPHERE, plan.X_PH)
    kw = dict(mass=0.1, support_kind="post")
    top = candidate_terms(plan, surface, np.zeros(3), R_WP=R_WP, **kw)
    flipped = RotationMatrix.MakeXRotation(np.pi) @ R_WP
    under = candidate_terms(plan, surface, np.zeros(3), R_WP=flipped, **kw)
    assert top.overhang < 0.9
    assert under.overhang > 1.0


def test_a_standing_wrap_holds_by_friction_alone(wrap):
    """The wrap of a standing cylinder presses on its side: no pad pushes
    up on it (overhang 1)."""
    terms = _terms(wrap, _can(n=1000))
    assert terms.overhang == pytest.approx(1.0, abs=0.05)


def test_the_aperture_is_the_planned_grips_opening():
    """A tip pinch opened for a 7 cm box is wider than one for a 3 cm box,
    by about the difference of the widths; a wrap round a thicker cylinder
    opens wider too."""
    from drake_vmc.common.primitives import FlatBox
    from drake_vmc.objects.scoring import grip_aperture

    def pinch(width):
        box = FlatBox(size=np.array([0.03, width, 0.08]))
        return grip_aperture(plan_grasp(box, GraspType.TIP_PINCH))

    narrow, wide = pinch(0.03), pinch(0.07)
    assert wide - narrow == pytest.approx(0.04, abs=0.01)
    assert 0.0 < narrow < 0.03  # terminals sit inside the faces
    thin = grip_aperture(plan_grasp(Cylinder(radius=0.02, length=0.15)))
    thick = grip_aperture(plan_grasp(Cylinder(radius=0.035, length=0.15)))
    assert thick > thin + 0.01


def test_the_aperture_is_in_the_terms_and_weighed(wrap):
    """``candidate_terms`` reports the plan's aperture, and the cost weighs it."""
    from drake_vmc.objects.scoring import grip_aperture

    t = _terms(wrap, _can(n=500))
    assert t.aperture == pytest.approx(grip_aperture(wrap))
    w = ScoreWeights(aperture=10.0)
    assert cost(t, GraspType.MEDIUM_WRAP, w) == pytest.approx(10.0 * t.aperture)


def _box_surface(half: float = 0.02, n: int = 12):
    """Samples (a grid on each face) of a cube of half-size ``half`` and
    their outward normals."""
    g = np.linspace(-half, half, n)
    u, v = (a.ravel() for a in np.meshgrid(g, g))
    pts, nrm = [], []
    for axis in range(3):
        for sign in (-1.0, 1.0):
            p = np.zeros((len(u), 3))
            p[:, axis] = sign * half
            p[:, [a for a in range(3) if a != axis]] = np.column_stack([u, v])
            pts.append(p)
            nrm.append(np.tile(sign * np.eye(3)[axis], (len(u), 1)))
    return np.vstack(pts), np.vstack(nrm)


def test_a_far_probe_is_outside_whatever_its_nearest_points_normal():
    """A probe far above an edge of a cube is outside it, its distance the
    gap to the cube, even when the nearest sample (on that edge) carries a
    normal askew, as a mesh's sliver of a face gives; a probe inside the
    cube is still inside."""
    pts, nrm = _box_surface()
    edge = np.array([0.02, 0.0, 0.02])
    pts = np.vstack([pts, edge])
    nrm = np.vstack([nrm, [0.6, 0.0, -0.8]])
    surface = SurfaceDistance(pts, nrm)
    probe = edge + np.array([0.01, 0.0, 0.15])
    # The askew normal alone puts the probe on the inside.
    assert (probe - edge) @ nrm[-1] < 0
    assert surface(probe) == pytest.approx(np.linalg.norm(probe - edge), rel=1e-6)
    assert surface(np.array([0.0, 0.0, 0.005])) < 0
    far_inside = SurfaceDistance(3.0 * pts, nrm)(np.zeros((1, 3)))
    assert far_inside[0] < -0.05


def _box_points(size, n=4000):
    """Points and outward normals on a box of ``size`` at P's origin."""
    box = FlatBox(size=size)
    p = primitive_samples(box, n)
    h = 0.5 * np.asarray(size)
    k = np.argmax(np.abs(p) / h, axis=1)
    nrm = np.zeros_like(p)
    nrm[np.arange(len(p)), k] = np.sign(p[np.arange(len(p)), k])
    return p, nrm


def test_a_pinch_on_an_object_missing_under_its_thumb_is_unopposed():
    """The tip pinch planned on a 3 x 5 x 10 cm box: on the box's own
    points its thumb and fingers both enter it (opposed); on a box half
    as wide on the fingers' side (the object narrower under the pads than
    the box it was pinched as), the thumb closes on air 1.5 cm short of
    it and the check says so. The wrap is not asked."""
    size = (0.03, 0.05, 0.1)
    plan = plan_grasp(
        FlatBox(size=size),
        GraspType.TIP_PINCH,
        support_plane=SupportPlane((1.0, 0.0, 0.0), -0.5 * size[0]),
    )
    whole = _terms(plan, _box_points(size))
    assert whole.opposed == 1 and whole.touching >= 2
    assert unopposed(whole, GraspType.TIP_PINCH) == ""
    # The fingers press the +y face (``placement``): the object is the
    # half of the box on their side.
    p, nrm = _box_points((0.03, 0.025, 0.1))
    half = _terms(plan, (p + [0.0, 0.0125, 0.0], nrm))
    assert half.opposed == 0 and half.touching >= 1
    why = unopposed(half, GraspType.TIP_PINCH)
    assert why.startswith("no opposition")
    assert unopposed(half, GraspType.MEDIUM_WRAP) == ""
    # One rule for both pipelines: the camera's candidate is not tried.
    box = FlatBox(size=size)
    for terms, why in ((whole, ""), (half, "no opposition")):
        seen = CloudCandidate(
            kind="box",
            grasp_type=GraspType.TIP_PINCH,
            params=plan.params,
            prim=box,
            X_WP=box.X_WP,
            planned=box,
            plan=plan,
            terms=terms,
            cost=0.0,
        )
        assert seen.unsupported("table").startswith(why)


def test_the_fit_stands_for_the_side_a_camera_did_not_see():
    """A 3 x 5 x 10 cm box seen from +y and above (its top and its +y
    face, as one camera gives): a probe 2 cm beyond its unseen -y face
    counts as over 2 cm deep inside it on those points alone (its nearest
    points, the top's far edge, face away from it); with the box's own samples where
    no seen point faces their way, it is 2 cm outside, and a probe in the
    box is still inside. No sample is added on the seen faces."""
    size = (0.03, 0.05, 0.1)
    p, nrm = _box_points(size)
    seen = (nrm[:, 0] > 0.5) | (nrm[:, 1] > 0.5)
    p, nrm = p[seen], nrm[seen]
    box = FlatBox(size=size)
    behind = np.array([[0.0, -0.045, 0.0]])
    assert SurfaceDistance(p, nrm)(behind)[0] < -0.02
    far = unseen_side(p, nrm, box)
    surface = SurfaceDistance(p, nrm, unseen=far)
    assert surface(behind)[0] == pytest.approx(0.02, abs=0.002)
    assert surface(np.array([[0.0, 0.0, 0.0]]))[0] < -0.01
    assert len(far[0]) > 0
    # The added samples face away from what was seen (-y, -x, the ends),
    # and lie on the box.
    assert not np.any((far[1][:, 0] > 0.5) | (far[1][:, 1] > 0.5))
    h = 0.5 * np.asarray(size)
    assert np.allclose(np.max(np.abs(far[0]) / h, axis=1), 1.0, atol=1e-6)
    # The residual stays the seen points': the added ones are not measured.
    assert surface.points is p
