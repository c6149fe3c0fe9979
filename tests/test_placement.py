"""Hand placement rules: each rule's geometry, and the hand clear of the
primitive at the preshape on all nine planning sizes."""

import numpy as np
import pytest
from pydrake.geometry import Role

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
