"""The virtual elements against independent hand calculations: Eqs. (1)-(5)."""

import math

import numpy as np
import pytest
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.multibody.plant import MultibodyPlant

from drake_vmc.common.grasps import GraspParams, GraspType
from drake_vmc.common.primitives import Cylinder, FlatBox, Sphere, planning_primitives
from drake_vmc.common.robots import AddShadowHand
from drake_vmc.vmc.hand_points import (
    HAND_POINTS,
    DrakePointKinematics,
    HandPointKinematics,
    PointKinematics,
)
from drake_vmc.vmc.virtual_interface import (
    VirtualInterface,
    active_attractors,
    interface_damping,
    interface_stiffness,
)
from drake_vmc.vmc.virtual_object import (
    MIN_REST_LENGTH,
    VirtualObject,
    core_vector,
    relu_damping,
    relu_spring_force,
    rest_lengths,
    surface_offset,
)

# --- Eq. (2) and (3) -------------------------------------------------------


def test_eq2_relu_spring_inside_at_and_outside():
    k_s, z_rest = 5.0, 0.03
    n = np.array([0.6, 0.8, 0.0])
    for r, expected in [(0.01, 5.0 * 0.02), (0.03, 0.0), (0.05, 0.0)]:
        F = relu_spring_force(r * n, z_rest, k_s)[0]
        # Outward along z with magnitude k_s (z_rest − |z|) when compressed.
        np.testing.assert_allclose(F, expected * n, atol=1e-15)
    # Continuous at the rest length: the force goes to zero linearly.
    eps = 1e-9
    F_in = relu_spring_force((z_rest - eps) * n, z_rest, k_s)[0]
    assert np.linalg.norm(F_in) == pytest.approx(k_s * eps, rel=1e-6)


def test_eq3_relu_damping_profile():
    c_max, gamma, z_rest = 5.0, 1.05, 0.02
    # c = c_max/(γ z_rest)·max(γ z_rest − |z|, 0): c_max at the core, zero
    # from γ z_rest on, and c_max (γ − 1)/γ at the rest length.
    assert relu_damping(0.0, z_rest, c_max, gamma) == pytest.approx(c_max)
    assert relu_damping(gamma * z_rest, z_rest, c_max, gamma) == 0.0
    assert relu_damping(0.05, z_rest, c_max, gamma) == 0.0
    assert relu_damping(z_rest, z_rest, c_max, gamma) == pytest.approx(
        c_max * 0.05 / 1.05
    )
    eps = 1e-9
    assert relu_damping(gamma * z_rest - eps, z_rest, c_max, gamma) == pytest.approx(
        c_max / (gamma * z_rest) * eps, rel=1e-6
    )
    # Damping starts before the spring (γ > 1).
    r = 1.02 * z_rest
    assert relu_damping(r, z_rest, c_max, gamma) > 0
    assert np.linalg.norm(relu_spring_force([r, 0, 0], z_rest, 5.0)) == 0.0


# --- Eq. (4) and (5) -------------------------------------------------------


def test_eq4_stiffness_table_all_fifteen():
    k0, alpha, beta = 0.05, 1.5, 0.5
    for i in range(1, 6):  # 1 little ... 5 thumb
        for j in range(1, 4):  # 1 distal ... 3 proximal
            expected = k0 * alpha ** ((i - 1) / 4) * beta ** ((j - 1) / 2)
            assert interface_stiffness(k0, alpha, beta, i, j) == pytest.approx(expected)
    # α > 1 makes the thumb stiffest and the little finger softest; β < 1
    # makes proximal phalanges softer than distal ones.
    assert interface_stiffness(k0, alpha, beta, 5, 1) == pytest.approx(k0 * 1.5)
    assert interface_stiffness(k0, alpha, beta, 1, 1) == pytest.approx(k0)
    assert interface_stiffness(k0, alpha, beta, 1, 3) == pytest.approx(k0 * 0.5)
    with pytest.raises(ValueError, match="finger index i=6"):
        interface_stiffness(k0, alpha, beta, 6, 1)


def test_eq4_assignment_follows_design_index_order():
    vi = _interface(Cylinder(radius=0.025, length=0.12), GraspType.MEDIUM_WRAP)
    by_name = dict(zip([HAND_POINTS[k].name for k in vi.point_idx], vi.k, strict=True))
    p = GraspParams.default(GraspType.MEDIUM_WRAP)
    assert by_name["lf_distal"] == pytest.approx(p.k0)
    assert by_name["ff_distal"] == pytest.approx(p.k0 * p.alpha**0.75)
    assert by_name["th_middle"] == pytest.approx(p.k0 * p.alpha * p.beta**0.5)
    assert by_name["mf_proximal"] == pytest.approx(p.k0 * p.alpha**0.5 * p.beta)


def test_eq5_damping_at_distance_d():
    c0, c1, d = 0.05, 0.1, 0.01
    assert interface_damping(d, c0, c1, d) == pytest.approx(c0 + 0.2 * c1)
    assert interface_damping(0.0, c0, c1, d) == pytest.approx(c0 + c1)
    assert interface_damping(1.0, c0, c1, d) == pytest.approx(c0, abs=1e-12)


# --- Kinematics --------------------------------------------------------------


_X_SKEW = RigidTransform(RollPitchYaw(0.3, -0.2, 1.0), [0.05, 0.1, -0.3])


def _plant(X=_X_SKEW):
    plant = MultibodyPlant(0.0)
    AddShadowHand(plant, coupled=False, X_WH=X, hydroelastic=False)
    plant.Finalize()
    return plant


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_vectorised_kinematics_matches_multibody_plant(seed):
    plant = _plant()
    ctx = plant.CreateDefaultContext()
    x = np.random.default_rng(seed).uniform(-1.0, 1.0, 48)
    plant.SetPositionsAndVelocities(ctx, x)
    dut = HandPointKinematics(plant).Calc(ctx)
    ref = DrakePointKinematics(plant).Calc(ctx)
    np.testing.assert_allclose(dut.p, ref.p, atol=1e-12)
    np.testing.assert_allclose(dut.J, ref.J, atol=1e-12)
    np.testing.assert_allclose(dut.v, ref.v, atol=1e-12)


# --- Eq. (1): generalized forces are −∂V/∂q -----------------------------------


def _kin_at(plant, q):
    return HandPointKinematics(plant).CalcFromState(q, np.zeros(24))


def _primitive_near_hand(kind):
    # Primitives placed so that several hand points are compressed at q0.
    if kind == "cylinder":
        return Cylinder(radius=0.03, length=0.12)
    if kind == "sphere":
        return Sphere(radius=0.04)
    return FlatBox(size=(0.02, 0.08, 0.08))


@pytest.mark.parametrize("kind", ["cylinder", "sphere", "box"])
def test_eq1_virtual_object_force_is_minus_gradient(kind):
    prim = _primitive_near_hand(kind)
    # The hand base sits so the primitive's core cuts through the fingers.
    plant = _plant(RigidTransform([0.0, 0.03, -0.36]))
    dut = VirtualObject(prim, GraspParams())
    ctx = dut.CreateDefaultContext()
    q = np.random.default_rng(3).uniform(0.0, 0.6, 24)

    def V(qq):
        dut.get_point_kinematics_input_port().FixValue(ctx, _kin_at(plant, qq))
        return dut.CalcPotentialEnergy(ctx)

    kin = _kin_at(plant, q)
    dut.get_point_kinematics_input_port().FixValue(ctx, kin)
    f = dut.get_generalized_force_output_port().Eval(ctx).f
    assert V(q) > 1e-7, "the test configuration must compress some springs"
    h = 1e-7
    grad = np.array([(V(q + h * e) - V(q - h * e)) / (2 * h) for e in np.eye(24)])
    np.testing.assert_allclose(f, -grad, atol=1e-7 * max(1.0, np.abs(f).max()))


def _interface(prim, g, q0=None, plant=None):
    plant = plant or _plant(RigidTransform([0.0, 0.03, -0.36]))
    q0 = np.zeros(24) if q0 is None else q0
    p0 = _kin_at(plant, q0).p[list(active_attractors(g))]
    return VirtualInterface(prim, g, GraspParams.default(g), p0, time_step=0.01)


@pytest.mark.parametrize(
    "kind, g",
    [
        ("cylinder", GraspType.MEDIUM_WRAP),
        ("sphere", GraspType.POWER_SPHERE),
        ("box", GraspType.LATERAL_PINCH),
        ("box", GraspType.TIP_PINCH),
    ],
)
def test_eq1_virtual_interface_force_is_minus_gradient(kind, g):
    prim = _primitive_near_hand(kind)
    plant = _plant(RigidTransform([0.0, 0.03, -0.36]))
    dut = _interface(prim, g, plant=plant)
    ctx = dut.CreateDefaultContext()
    # Terminals displaced along their surfaces; the hand at rest.
    x = ctx.get_discrete_state(0).get_value().copy()
    n = dut.num_terminals
    p_T = dut.surfaces.project(x[: 3 * n].reshape(n, 3) + 0.01)
    x[: 3 * n] = p_T.ravel()
    x[3 * n :] = 0.0
    ctx.SetDiscreteState(0, x)
    q = np.random.default_rng(4).uniform(0.0, 0.6, 24)

    def V(qq):
        dut.get_point_kinematics_input_port().FixValue(ctx, _kin_at(plant, qq))
        return dut.CalcPotentialEnergy(ctx)

    dut.get_point_kinematics_input_port().FixValue(ctx, _kin_at(plant, q))
    f = dut.get_generalized_force_output_port().Eval(ctx).f
    h = 1e-7
    grad = np.array([(V(q + h * e) - V(q - h * e)) / (2 * h) for e in np.eye(24)])
    assert np.abs(grad).max() > 1e-6
    np.testing.assert_allclose(f, -grad, atol=1e-7 * max(1.0, np.abs(f).max()))


def test_virtual_object_damping_opposes_velocity():
    prim = Sphere(radius=0.04)
    plant = _plant(RigidTransform([0.0, 0.03, -0.36]))
    dut = VirtualObject(prim, GraspParams())
    ctx = dut.CreateDefaultContext()
    q = np.full(24, 0.3)
    v = np.random.default_rng(5).normal(size=24)
    kin0 = HandPointKinematics(plant).CalcFromState(q, np.zeros(24))
    kin = HandPointKinematics(plant).CalcFromState(q, v)
    dut.get_point_kinematics_input_port().FixValue(ctx, kin0)
    f0 = dut.get_generalized_force_output_port().Eval(ctx).f.copy()
    dut.get_point_kinematics_input_port().FixValue(ctx, kin)
    out = dut.get_generalized_force_output_port().Eval(ctx)
    f_damp = out.f - f0
    # The damping force is −D v with D = Σ c Jᵀ J (dissipative: vᵀ f ≤ 0).
    np.testing.assert_allclose(f_damp, -out.D @ v, atol=1e-12)
    assert v @ f_damp <= 0


def test_box_core_vector_is_per_face_and_continuous():
    box = FlatBox(size=(0.02, 0.08, 0.06))  # t = 0.01 along x
    # Beside a large face: the per-axis distance from the mid-plane.
    z = core_vector(box, np.array([[0.013, 0.01, -0.02], [-0.004, 0.0, 0.0]]))
    np.testing.assert_allclose(z, [[0.013, 0, 0], [-0.004, 0, 0]], atol=1e-15)
    # Beyond an edge: Euclidean distance to the box plus t, continuous.
    p = np.array([[0.015, 0.045, 0.0]])
    np.testing.assert_allclose(
        np.linalg.norm(core_vector(box, p)), math.hypot(0.005, 0.005) + 0.01
    )
    a = core_vector(box, np.array([[0.015, 0.04 - 1e-9, 0.0]]))
    b = core_vector(box, np.array([[0.015, 0.04 + 1e-9, 0.0]]))
    np.testing.assert_allclose(a, b, atol=1e-8)


def test_point_velocities_are_jacobian_times_v_and_match_motion():
    """PointKinematics carries v_Q = J_Q v, and J_Q is the derivative of the
    point positions: p(q + ε v) − p(q) ≈ ε J v (central differences)."""
    plant = _plant()
    kin = HandPointKinematics(plant)
    rng = np.random.default_rng(3)
    q, v = rng.uniform(-0.3, 0.8, 24), rng.normal(size=24)
    k = kin.CalcFromState(q, v)
    assert isinstance(k, PointKinematics) and k.p.shape == (len(HAND_POINTS), 3)
    np.testing.assert_allclose(k.v, np.einsum("pij,j->pi", k.J, v), atol=1e-12)
    eps = 1e-6
    dp = kin.CalcFromState(q + eps * v, v).p - kin.CalcFromState(q - eps * v, v).p
    np.testing.assert_allclose(dp / (2 * eps), k.v, atol=1e-6)


@pytest.mark.parametrize("name", ["cylinder_2.5", "sphere_3.75", "box_1.25"])
def test_terminals_stay_on_their_surfaces(name):
    """Through the closure every terminal stays on its sliding surface: the
    cylinder of radius R_i, the sphere of radius R_i, the plane of its box
    face (to 1e-12 m), while sliding centimetres over it."""
    from pydrake.systems.analysis import Simulator

    from drake_vmc.common.primitives import planning_primitives
    from drake_vmc.vmc.planner import MakeGraspPlanner

    prim = planning_primitives()[name]
    dut = MakeGraspPlanner(prim)
    vi = dut.GetSubsystemByName("virtual_interface")
    R, s = vi.surfaces.R, vi.surfaces
    simulator = Simulator(dut)
    ctx = simulator.get_mutable_context()
    port = dut.GetOutputPort("terminal_positions")
    p0 = port.Eval(ctx).reshape(-1, 3).copy()
    travel = 0.0
    for t in np.arange(0.5, 4.01, 0.5):
        simulator.AdvanceTo(t)
        p = port.Eval(ctx).reshape(-1, 3)
        if isinstance(prim, Cylinder):
            err = np.linalg.norm(p[:, :2], axis=1) - R
        elif isinstance(prim, Sphere):
            err = np.linalg.norm(p, axis=1) - R
        else:
            err = p[:, s.axis] - s.side * R
        np.testing.assert_allclose(err, 0.0, atol=1e-12)
        travel = max(travel, float(np.linalg.norm(p - p0, axis=1).max()))
    assert travel > 0.005  # they did slide


@pytest.mark.parametrize("name", list(planning_primitives()))
def test_rest_lengths_stay_out_of_the_core(name):
    """At each grasp's default squeeze the rest length is the designed
    ``surface + rho - squeeze`` where that leaves the pad's centre at least
    max(rho/2, MIN_REST_LENGTH) from the core, and that floor where the
    primitive is thinner than the squeeze (the 1 cm box at 22 mm): never at
    or behind the core, where Eq. (2)-(3) would not repel."""
    prim = planning_primitives()[name]
    g = {"cylinder": "medium_wrap", "sphere": "power_sphere", "box": "lateral_pinch"}
    params = GraspParams.default(g[prim.kind])
    rho = np.array([p.rho for p in HAND_POINTS])
    z_rest = rest_lengths(prim, HAND_POINTS, params.squeeze_depth)
    designed = surface_offset(prim) + rho - params.squeeze_depth
    floor = np.maximum(0.5 * rho, MIN_REST_LENGTH)
    np.testing.assert_array_equal(z_rest, np.maximum(designed, floor))
    assert np.all(z_rest > 0)
    # A point halfway between the core and its rest length is pushed out.
    k = int(np.argmax(rho))
    r = np.array([0.5 * z_rest[k]])
    z = r[:, None] * np.array([[1.0, 0.0, 0.0]])
    assert relu_spring_force(z, z_rest[[k]], 5.0)[0, 0] > 0
