"""The support plane in the virtual mechanism (``VirtualPlane``): its force
law, its passivity, and plans whose fingers stop on the table."""

import json

import numpy as np
import pytest
from conftest import run_cli
from pydrake.math import RigidTransform

from drake_vmc.common.grasps import GraspParams, GraspType
from drake_vmc.common.primitives import Cylinder, Sphere, primitive_shape
from drake_vmc.common.support_plane import SupportPlane
from drake_vmc.station.object_placement import primitive_orientation
from drake_vmc.station.real_objects import lowest_point
from drake_vmc.vmc.hand_dynamics import make_virtual_hand_plant
from drake_vmc.vmc.hand_points import HAND_POINTS, HandPointKinematics, PointKinematics
from drake_vmc.vmc.placement import clear_of_plane, default_X_PH
from drake_vmc.vmc.planner import MakeGraspPlanner
from drake_vmc.vmc.planning import plan_grasp
from drake_vmc.vmc.virtual_plane import PLANE_CLEARANCE, VirtualPlane

PARAMS = GraspParams.default(GraspType.POWER_SPHERE)
N = len(HAND_POINTS)
RHO = np.array([p.rho for p in HAND_POINTS])


def _kin(p, v=None, nv=3):
    """Point kinematics whose Jacobian moves point i by q[...] directly
    (J_i = [I 0 ...] for the first point, zero for the others)."""
    v = np.zeros_like(p) if v is None else v
    J = np.zeros((len(p), 3, nv))
    J[0] = np.eye(3)[:, :nv]
    return PointKinematics(np.asarray(p, float), np.asarray(v, float), J)


def test_support_plane_rejects_bad_input():
    with pytest.raises(ValueError, match="unit vector"):
        SupportPlane((0.0, 0.0, 2.0), 0.0)
    with pytest.raises(ValueError, match="3 finite"):
        SupportPlane((0.0, np.nan, 1.0), 0.0)
    with pytest.raises(ValueError, match="offset must be finite"):
        SupportPlane((0.0, 0.0, 1.0), np.inf)
    with pytest.raises(ValueError, match="SupportPlane"):
        VirtualPlane("table", PARAMS)


def test_plane_under_a_turned_primitive():
    # P turned a quarter about x, 5 cm above a table at 0.2 m: W's up is
    # P's −y... and the table 5 cm below P's origin along it.
    X_WP = RigidTransform(
        RigidTransform.Identity().rotation().MakeXRotation(np.pi / 2), [0.7, 0, 0.25]
    )
    plane = SupportPlane.under(X_WP, 0.2)
    np.testing.assert_allclose(plane.normal_P, [0, 1, 0], atol=1e-12)
    assert plane.offset == pytest.approx(-0.05)
    # A point of P 1 cm above the table (in W) is 1 cm above the plane.
    p_P = X_WP.inverse().multiply(np.array([0.7, 0.0, 0.21]))
    assert plane.heights(p_P)[0] == pytest.approx(0.01)


def test_force_law_normal_spring_and_damper():
    plane = SupportPlane((0.0, 0.0, 1.0), 0.0)
    vp = VirtualPlane(plane, PARAMS, nv=3)
    z_rest = RHO[0] + PLANE_CLEARANCE
    # Point 0 2 mm inside its rest height, the others far above.
    p = np.tile([0.0, 0.0, 1.0], (N, 1))
    p[0] = [0.1, -0.2, z_rest - 0.002]
    f = vp.CalcForce(_kin(p, nv=3))
    np.testing.assert_allclose(f.f, [0.0, 0.0, PARAMS.k_s * 0.002], atol=1e-12)
    # Stiffness along the normal only: a finger slides freely on the table.
    np.testing.assert_allclose(f.K, np.diag([0.0, 0.0, PARAMS.k_s]), atol=1e-12)
    # A tangential velocity is not damped; a normal one is, by Eq. (3).
    v = np.zeros((N, 3))
    v[0] = [0.3, -0.1, 0.0]
    assert np.abs(vp.CalcForce(_kin(p, v, 3)).f[:2]).max() == 0.0
    v[0] = [0.0, 0.0, -0.1]
    c = PARAMS.c_max / (PARAMS.gamma * z_rest) * (PARAMS.gamma * z_rest - p[0, 2])
    got = vp.CalcForce(_kin(p, v, 3)).f[2]
    assert got == pytest.approx(PARAMS.k_s * 0.002 + c * 0.1)
    # Above γ·z_rest nothing acts.
    p[0, 2] = PARAMS.gamma * z_rest + 1e-4
    assert not vp.CalcForce(_kin(p, v, 3)).f.any()


def test_plane_is_passive():
    """Its spring is conservative (the force is −∇V, checked by finite
    differences) and its damper takes power out at every velocity."""
    plane = SupportPlane((0.0, 0.6, 0.8), -0.01)
    vp = VirtualPlane(plane, PARAMS, nv=3)
    rng = np.random.default_rng(3)
    for _ in range(20):
        p = rng.uniform(-0.03, 0.03, (N, 3))
        f = vp.CalcForce(_kin(p, nv=3)).f
        grad = np.zeros(3)
        for k in range(3):
            dp = np.zeros((N, 3))
            dp[0, k] = 1e-7
            grad[k] = (vp.PotentialEnergyAt(p + dp) - vp.PotentialEnergyAt(p - dp)) / (
                2e-7
            )
        np.testing.assert_allclose(f, -grad, atol=1e-7)
        v = rng.normal(size=(N, 3))
        damped = vp.CalcForce(_kin(p, v, 3)).f - f
        assert damped @ v[0] <= 1e-12


def test_published_planner_has_no_plane():
    prim = Sphere(radius=0.035)
    d = MakeGraspPlanner(prim, GraspType.POWER_SPHERE)
    assert not d.HasSubsystemNamed("virtual_plane")
    plane = SupportPlane((0.0, 1.0, 0.0), -0.035)
    d = MakeGraspPlanner(prim, GraspType.POWER_SPHERE, support_plane=plane)
    assert d.HasSubsystemNamed("virtual_plane")


def _ball_on_table(radius=0.03):
    g = GraspType.POWER_SPHERE
    prim = Sphere(radius=radius)
    X_PH = default_X_PH(prim, g, PARAMS)
    R_WP = primitive_orientation(g, X_PH)
    z = lowest_point(primitive_shape(prim), R_WP)
    X_WP = RigidTransform(R_WP, [0.75, 0.0, 0.2 + z])
    return prim, X_PH, SupportPlane.under(X_WP, 0.2)


def _least_clearance(plan, plane) -> float:
    """The least height (m) of any virtual pad's surface above the plane
    over the recorded closure and at the settled plan."""
    kin = HandPointKinematics(make_virtual_hand_plant(plan.primitive, plan.X_PH))
    traj = plan.q_trajectory
    qs = [traj.value(t).ravel() for t in np.linspace(0, traj.end_time(), 120)]
    qs.append(plan.q_final)
    return min(
        float((plane.heights(kin.CalcFromState(q, np.zeros(24)).p) - RHO).min())
        for q in qs
    )


def test_virtual_fingers_stop_above_the_table_closing_on_a_ball():
    """The power sphere closing on a 6 cm ball that rests on the table:
    with the plane every virtual pad stays at least 1 mm above the table
    through the closure and at the settled plan."""
    prim, X_PH, plane = _ball_on_table()
    X_PH = clear_of_plane(X_PH, PARAMS, plane, 0.005)
    plan = plan_grasp(prim, GraspType.POWER_SPHERE, X_PH=X_PH, support_plane=plane)
    assert plan.converged
    assert plan.support_plane == plane
    assert _least_clearance(plan, plane) >= 0.001


def _bar_on_table():
    """(a 4 cm bar lying on the table at 0.2 m, the wrap's default params,
    its hand pose, the table as a plane in P)."""
    g = GraspType.MEDIUM_WRAP
    params = GraspParams.default(g)
    prim = Cylinder(radius=0.02, length=0.15)
    X_PH = default_X_PH(prim, g, params)
    R_WP = primitive_orientation(g, X_PH, True)
    z = lowest_point(primitive_shape(prim), R_WP)
    plane = SupportPlane.under(RigidTransform(R_WP, [0.75, 0.0, 0.2 + z]), 0.2)
    return prim, params, X_PH, plane


def test_plane_stops_the_wrap_of_a_lying_bar():
    """The medium wrap from the top of a 4 cm bar lying on the table: the
    published mechanism closes the fingers 5 mm and more into the table
    (its terminals slide round under the bar); with the plane they stop
    at least 1 mm above it."""
    g = GraspType.MEDIUM_WRAP
    prim, params, X_PH, plane = _bar_on_table()
    X_PH = clear_of_plane(X_PH, params, plane, 0.005)
    stopped = plan_grasp(prim, g, X_PH=X_PH, support_plane=plane)
    assert _least_clearance(stopped, plane) >= 0.001
    assert _least_clearance(plan_grasp(prim, g, X_PH=X_PH), plane) < -0.005


def test_plan_file_keeps_the_plane(tmp_path):
    prim, X_PH, plane = _ball_on_table(0.035)
    plan = plan_grasp(
        prim,
        GraspType.POWER_SPHERE,
        X_PH=clear_of_plane(X_PH, PARAMS, plane, 0.005),
        support_plane=plane,
    )
    from drake_vmc.vmc.plan import GraspPlan

    back = GraspPlan.load(plan.save(tmp_path / "p.npz"))
    assert back.support_plane == plane
    assert plan.to_dict()["support_plane"]["offset_m"] == pytest.approx(plane.offset)


def test_clear_of_plane_raises_the_hand_only_as_needed():
    prim, X_PH, plane = _ball_on_table()
    up = clear_of_plane(X_PH, PARAMS, plane, 0.005)
    moved = up.translation() - X_PH.translation()
    # Along the plane's normal, and then the preshape is 5 mm clear of it.
    np.testing.assert_allclose(moved / np.linalg.norm(moved), plane.normal_P, atol=1e-9)
    assert clear_of_plane(up, PARAMS, plane, 0.005).IsExactlyEqualTo(up)


def test_a_scenario_on_the_table_plans_with_the_table():
    """A scenario's own planning puts the table in the mechanism for the
    grasps that come down to it (the power sphere on a "table", the tip
    pinch on its default table), at the table's height in P, and the
    hand starts clear of it; the published supports keep the published
    mechanism."""
    from drake_vmc.common.primitives import FlatBox
    from drake_vmc.station.scenario import SupportSpec
    from drake_vmc.station.setup import resolve_plan
    from drake_vmc.station.trial import primitive_scenario

    ball = Sphere(radius=0.035)
    on_table = resolve_plan(
        primitive_scenario(
            ball, support=SupportSpec(kind="table"), grasp_type="power_sphere"
        )
    )
    plane = on_table.support_plane
    assert plane is not None and on_table.plan.support_plane == plane
    # The table touches the ball's bottom: the ball's centre is a radius
    # above it, along the plane's normal.
    assert plane.heights(np.zeros(3))[0] == pytest.approx(0.035, abs=1e-9)
    assert _least_clearance(on_table.plan, plane) >= 0.001
    on_post = resolve_plan(primitive_scenario(ball, grasp_type="power_sphere"))
    assert on_post.support_plane is None and on_post.plan.support_plane is None
    box = FlatBox(size=(0.04, 0.03, 0.08))
    pinch = resolve_plan(primitive_scenario(box, grasp_type="tip_pinch"))
    assert pinch.support_plane is not None
    assert pinch.plan.support_plane == pinch.support_plane
    # The box's lowest face (P's x up: half its height) is on the table.
    assert pinch.support_plane.heights(np.zeros(3))[0] == pytest.approx(0.02, abs=1e-9)
    wrap = resolve_plan(
        primitive_scenario(
            Cylinder(radius=0.025, length=0.12),
            support=SupportSpec(kind="table"),
            grasp_type="medium_wrap",
        )
    )
    assert wrap.support_plane is None


@pytest.mark.parametrize(
    "args",
    [
        ("sphere", "--radius", "0.035", "--support", "table"),
        ("box", "--size", "0.04", "0.03", "0.08", "--grasp-type", "tip_pinch"),
    ],
)
def test_the_cli_grasps_a_primitive_off_the_table(args):
    """``drake-vmc grasp`` of a ball on the table and of a box tip-pinched
    from it lifts each (the published mechanism's fingers would close
    into the table, and the approach that reaches them is refused)."""
    r = run_cli("grasp", *args, "--object-mass", "0.08", "--json")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert d["reason"] == "held", d
    assert d["slip_m"] < 0.01


def test_a_hand_over_the_table_curls_the_wrap_and_raises_the_rest():
    """``placed_over_plane``: the wrap of a bar lying on the table curls
    its fingers (its palm unmoved unless what is left still reaches the
    table); the power sphere's digits stay open and the hand rises as
    ``clear_of_plane`` raises it."""
    from drake_vmc.vmc.placement import placed_over_plane

    prim, X_PH, plane = _ball_on_table()
    params, up = placed_over_plane(GraspType.POWER_SPHERE, PARAMS, X_PH, plane)
    assert params == PARAMS
    assert up.IsExactlyEqualTo(clear_of_plane(X_PH, PARAMS, plane, 0.005))
    _, wrap, X_PH, plane = _bar_on_table()
    curled, X_up = placed_over_plane(GraspType.MEDIUM_WRAP, wrap, X_PH, plane)
    assert curled.preshape != wrap.preshape
    assert X_up.IsExactlyEqualTo(clear_of_plane(X_PH, curled, plane, 0.005))
