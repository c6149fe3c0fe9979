"""Hand placement rules: each rule's geometry, and the hand clear of the
primitive at the preshape on all nine planning sizes."""

import numpy as np
import pytest
from pydrake.geometry import Role

import drake_vmc.vmc.placement as placement
from drake_vmc.common.grasps import GraspParams, GraspType
from drake_vmc.common.primitives import Cylinder, FlatBox, Sphere, planning_primitives
from drake_vmc.vmc.placement import (
    CYLINDER_CLEARANCE,
    KNUCKLE_DROP,
    SPHERE_PALM_OFFSET,
    _hand_points_at,
    default_X_PH,
    preshape_vector,
)
from drake_vmc.vmc.planner import MakeGraspPlanner


def _dist_to_line(p, a, b) -> float:
    """Distance of p from the line through a and b (2D)."""
    d = (b - a) / np.linalg.norm(b - a)
    r = p - a
    return abs(r[0] * d[1] - r[1] * d[0])


@pytest.mark.parametrize("radius", [0.025, 0.035])
def test_wrap_centre_tangent_to_index_and_thumb_lines(radius):
    params = GraspParams.default(GraspType.MEDIUM_WRAP)
    prim = Cylinder(radius=radius, length=0.12)
    X_HP = default_X_PH(prim, GraspType.MEDIUM_WRAP, params).inverse()
    # The cylinder axis (P's z) is along H's x.
    np.testing.assert_allclose(X_HP.rotation().matrix()[:, 2], [1, 0, 0], atol=1e-12)
    p = _hand_points_at(
        preshape_vector(params),
        ["rh_ffknuckle", "rh_fftip", "rh_thproximal", "rh_thtip"],
    )
    yz = {k: v[1:] for k, v in p.items()}
    c = X_HP.translation()
    assert c[0] == 0.0
    rho = radius + CYLINDER_CLEARANCE
    assert _dist_to_line(c[1:], yz["rh_ffknuckle"], yz["rh_fftip"]) == pytest.approx(
        rho
    )
    assert _dist_to_line(c[1:], yz["rh_thproximal"], yz["rh_thtip"]) == pytest.approx(
        rho
    )


def test_wrap_small_cylinder_kept_below_the_knuckle():
    params = GraspParams.default(GraspType.MEDIUM_WRAP)
    c = (
        default_X_PH(Cylinder(radius=0.015, length=0.12), GraspType.MEDIUM_WRAP, params)
        .inverse()
        .translation()
    )
    knuckle = _hand_points_at(preshape_vector(params), ["rh_ffknuckle"])["rh_ffknuckle"]
    assert c[2] >= knuckle[2] - KNUCKLE_DROP - 1e-12


@pytest.mark.parametrize("radius", [0.03, 0.045])
def test_sphere_centre_below_the_palm(radius):
    X_HP = default_X_PH(
        Sphere(radius=radius),
        GraspType.POWER_SPHERE,
        GraspParams.default(GraspType.POWER_SPHERE),
    ).inverse()
    np.testing.assert_allclose(
        X_HP.translation(), [0.0, -radius - SPHERE_PALM_OFFSET, 0.33], atol=1e-12
    )


@pytest.mark.parametrize("t", [0.005, 0.02])
def test_box_thin_axis_along_thumb_side_and_inner_face_beside_index(t):
    box = FlatBox(size=(0.075, 2 * t, 0.075))  # thin along P's y
    X_HP = default_X_PH(
        box, GraspType.LATERAL_PINCH, GraspParams.default(GraspType.LATERAL_PINCH)
    ).inverse()
    R = X_HP.rotation().matrix()
    np.testing.assert_allclose(np.abs(R[:, 1]), [1, 0, 0], atol=1e-12)
    c = X_HP.translation()
    assert c[0] - t == pytest.approx(0.042)  # inner face at H's x = 4.2 cm
    assert c[2] == pytest.approx(max(0.37, 0.335 + 0.0375))


PLANNING = planning_primitives()


@pytest.mark.parametrize("name", list(PLANNING))
def test_hand_clear_of_primitive_at_preshape(name):
    """The placed hand at its preshape does not enter the primitive: every
    hand collision geometry is > 0.5 mm from it, except that in the lateral
    pinch the index capsules lie on the box face (signed distance 0)."""
    dut = MakeGraspPlanner(PLANNING[name])
    ctx = dut.CreateDefaultContext()
    sg = dut.GetSubsystemByName("scene_graph")
    query = sg.get_query_output_port().Eval(sg.GetMyContextFromRoot(ctx))
    inspector = query.inspector()
    ids = inspector.GetAllGeometryIds(Role.kProximity)
    prim = next(g for g in ids if inspector.GetName(g).endswith("primitive"))
    d = min(
        query.ComputeSignedDistancePairClosestPoints(prim, g).distance
        for g in ids
        if g != prim
    )
    bound = -1e-9 if name.startswith("box") else 5e-4
    assert d > bound, f"{name}: closest hand geometry {d * 1e3:.2f} mm"


def _lying_trial(radius: float, X_PH=None):
    from drake_vmc.station.scenario import SupportSpec
    from drake_vmc.station.trial import validate_grasp
    from drake_vmc.vmc.planning import plan_grasp

    cylinder = Cylinder(radius=radius, length=0.12)
    g = GraspType.MEDIUM_WRAP
    if X_PH == "seated":
        X_PH = placement.lying_wrap_X_PH(cylinder, GraspParams.default(g))
    plan = plan_grasp(cylinder, g, X_PH=X_PH)
    return validate_grasp(plan, support=SupportSpec(kind="lying"), object_mass=0.15)


def test_lying_wrap_is_seated_nearer_the_palm():
    """``lying_wrap_X_PH``: the published wrap's pose with the cylinder
    LYING_SEAT nearer the wrist (H's −z) and LYING_CLEARANCE off the finger
    axes (H's y), its axis still along H's x."""
    c = Cylinder(radius=0.03, length=0.12)
    params = GraspParams.default(GraspType.MEDIUM_WRAP)
    p0 = default_X_PH(c, GraspType.MEDIUM_WRAP, params).inverse()
    p1 = placement.lying_wrap_X_PH(c, params).inverse()
    d = p1.translation() - p0.translation()
    want = [0.0, CYLINDER_CLEARANCE - placement.LYING_CLEARANCE, -placement.LYING_SEAT]
    np.testing.assert_allclose(d, want, atol=1e-12)
    np.testing.assert_allclose(p1.rotation().matrix(), p0.rotation().matrix())


def test_a_thick_lying_cylinder_is_held_seated_and_slips_as_published(monkeypatch):
    """A 3.5 cm cylinder of 0.15 kg on its end cradles, wrapped from the
    top: the published placement lets it slip out of the fingers; seated
    in the palm it is held, as a 2.5 cm one is, and at 3 cm it is held
    with the clearance 2.5 mm and the seat 5 mm either way."""
    published = _lying_trial(0.035)
    print(
        f"\npublished, r 3.5 cm: {published.reason}, slip {published.slip * 1e3:.1f} mm"
    )
    assert not published.success
    for r in (0.025, 0.035):
        seated = _lying_trial(r, "seated")
        print(f"seated, r {r * 100:.1f} cm: {seated.reason} {seated.slip * 1e3:.1f} mm")
        assert seated.success, (r, seated.reason)
    for name, delta in (("LYING_CLEARANCE", 0.0025), ("LYING_SEAT", 0.005)):
        for sign in (-1, 1):
            value = getattr(placement, name) + sign * delta
            monkeypatch.setattr(placement, name, value)
            o = _lying_trial(0.03, "seated")
            print(f"r 3 cm, {name} {value:.4f}: {o.reason} {o.slip * 1e3:.1f} mm")
            assert o.success, (name, value, o.reason)
            monkeypatch.undo()


def test_a_scenario_on_end_cradles_plans_the_seated_wrap():
    """``setup.resolve_plan``: a cylinder on its end cradles (support
    "lying") is planned seated (``lying_wrap_X_PH``); on its table, as
    published."""
    from drake_vmc.station.scenario import (
        PrimitiveSpec,
        SupportSpec,
        ValidationScenario,
    )
    from drake_vmc.station.setup import resolve_plan

    c = Cylinder(radius=0.03, length=0.12)
    params = GraspParams.default(GraspType.MEDIUM_WRAP)
    for kind, want in (
        ("lying", placement.lying_wrap_X_PH(c, params)),
        ("table", default_X_PH(c, GraspType.MEDIUM_WRAP, params)),
    ):
        scenario = ValidationScenario(
            primitive=PrimitiveSpec.of(c),
            support=SupportSpec(kind=kind),
            hand_reference="input_port",
        )
        got = resolve_plan(scenario).X_PH
        np.testing.assert_allclose(got.GetAsMatrix4(), want.GetAsMatrix4(), atol=1e-12)
