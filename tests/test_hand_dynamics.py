"""HandDynamics: the linearly implicit step against a fine explicit
reference, the joint-limit active set at long steps, divergence reporting,
the distal coupling spring."""

import numpy as np
import pytest
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.systems.analysis import Simulator

from drake_vmc.common.grasps import GraspParams, GraspType
from drake_vmc.common.primitives import Cylinder
from drake_vmc.common.robots import HAND_JOINT_NAMES
from drake_vmc.vmc.forces import GeneralizedForce
from drake_vmc.vmc.hand_dynamics import (
    HandDynamics,
    distal_coupling_matrix,
    joint_springs,
    make_virtual_hand_plant,
)
from drake_vmc.vmc.placement import preshape_vector

G = GraspType.MEDIUM_WRAP
# Joint damping raised from 2e-5 so that the test motion is overdamped.
PARAMS = GraspParams.default(G).replace(joint_damping=2.5e-4)
FFJ3 = HAND_JOINT_NAMES.index("rh_FFJ3")
N = len(HAND_JOINT_NAMES)


def _dut(time_step: float, f: np.ndarray, D: np.ndarray):
    """HandDynamics with a constant generalized force f and damper D on its
    virtual-object input (the interface input at zero)."""
    plant = make_virtual_hand_plant(Cylinder(radius=0.02, length=0.1), RigidTransform())
    dut = HandDynamics(plant, G, PARAMS, preshape_vector(PARAMS), time_step=time_step)
    ctx = dut.CreateDefaultContext()
    dut.get_virtual_object_force_input_port().FixValue(
        ctx, AbstractValue.Make(GeneralizedForce(f, D, np.zeros((N, N))))
    )
    dut.get_virtual_interface_force_input_port().FixValue(
        ctx, AbstractValue.Make(GeneralizedForce.Zero(N))
    )
    return dut, plant, ctx


def _step(simulator: Simulator, n: int, h: float) -> np.ndarray:
    """The state after n more steps of length h."""
    ctx = simulator.get_context()
    simulator.AdvanceTo(ctx.get_time() + n * h)
    return ctx.get_discrete_state(0).get_value().copy()


def _explicit_reference(plant, f, D, T: float, h: float) -> np.ndarray:
    """The same replica (mass matrix, joint springs and damping, ReLU
    joint-limit springs) under f − D v, by semi-implicit Euler at step h."""
    pctx = plant.CreateDefaultContext()
    k_j, q_rest = joint_springs(G, PARAMS)
    lo, hi = plant.GetPositionLowerLimits(), plant.GetPositionUpperLimits()
    q, v = preshape_vector(PARAMS), np.zeros(N)
    for _ in range(int(round(T / h))):
        plant.SetPositions(pctx, q)
        M = plant.CalcMassMatrix(pctx)
        excess = q - np.clip(q, lo, hi)
        u = f - D @ v - k_j * (q - q_rest) - PARAMS.joint_damping * v
        u -= PARAMS.joint_limit_stiffness * excess
        v = v + h * np.linalg.solve(M, u)
        q = q + h * v
    return np.concatenate([q, v])


def _drive_ffj3():
    # A constant torque on FFJ3 (index flexion), every joint against the
    # joint damper (time constant M/c ~ 0.2 s): a motion at f/c = 2 rad/s
    # that carries FFJ3 into its upper limit (90°) in about a second, where
    # the dead-zone spring stops it at f/k = 0.05 rad beyond.
    f = np.zeros(N)
    f[FFJ3] = 5e-4
    return f, np.zeros((N, N))


def test_implicit_step_matches_fine_explicit_reference():
    f, D = _drive_ffj3()
    dut, plant, ctx = _dut(0.02, f, D)
    simulator = Simulator(dut, ctx)
    # Mid-motion (1 s, FFJ3 near its limit) the first-order step is within
    # 1.5 % of the 1 rad travelled; at rest beyond the limit (4 s) FFJ3
    # within 0.2 mrad, and the joints its reaction drags along within 10 mrad.
    x1 = _step(simulator, 50, 0.02)
    ref1 = _explicit_reference(plant, f, D, T=1.0, h=1e-4)
    assert abs(x1[FFJ3] - ref1[FFJ3]) < 0.015 * abs(ref1[FFJ3])
    x = _step(simulator, 150, 0.02)
    ref = _explicit_reference(plant, f, D, T=4.0, h=1e-4)
    hi = plant.GetPositionUpperLimits()[FFJ3]
    assert ref[FFJ3] > hi  # beyond its limit, held by the dead-zone spring
    print(
        f"\nFFJ3 at 1 s {x1[FFJ3]:.4f} / {ref1[FFJ3]:.4f}, 4 s {x[FFJ3]:.4f} / "
        f"{ref[FFJ3]:.4f}; max |dq| {np.abs(x[:N] - ref[:N]).max():.2e}"
    )
    assert abs(x[FFJ3] - ref[FFJ3]) < 2e-4
    np.testing.assert_allclose(x[:N], ref[:N], atol=1e-2)


def test_joint_limit_active_set_exact_at_long_steps():
    """At 1 s steps (50x the closure step) the dead-zone spring's implicit
    step lands on its equilibrium q = q_upper + f/k and stays: no period-2
    jump across the limit and back."""
    f, D = _drive_ffj3()
    dut, plant, ctx = _dut(1.0, f, D)
    hi = plant.GetPositionUpperLimits()[FFJ3]
    simulator = Simulator(dut, ctx)
    history = [_step(simulator, 1, 1.0)[FFJ3] for _ in range(30)]
    expected = hi + f[FFJ3] / PARAMS.joint_limit_stiffness
    assert history[-1] == pytest.approx(expected, abs=1e-6)
    assert abs(history[-1] - history[-2]) < 1e-9
    # Once beyond the limit it never comes back inside.
    first = next(i for i, q in enumerate(history) if q > hi)
    assert all(q > hi for q in history[first:])


def test_divergence_is_described_with_time_and_joint():
    f, D = _drive_ffj3()
    dut, plant, ctx = _dut(0.02, f, D)
    assert dut.DescribeDivergence(ctx) is None
    x = ctx.get_discrete_state(0).get_value().copy()
    x[N + FFJ3] = 5e3
    ctx.SetDiscreteState(x)
    msg = dut.DescribeDivergence(ctx)
    assert "velocity of rh_FFJ3 = 5e+03 rad/s" in msg
    x[N + FFJ3] = np.nan
    ctx.SetDiscreteState(x)
    assert "rh_FFJ3" in dut.DescribeDivergence(ctx)


def test_distal_coupling_spring_force_law():
    """The coupling pulls each finger's J1 and J2 together with a torque
    k (q_J2 - q_J1) on J1 and its opposite on J2, none when they are equal,
    and stores ½ k (q_J1 - q_J2)²; nothing on the thumb or the wrist."""
    k = 0.02
    K = distal_coupling_matrix(PARAMS.replace(distal_coupling_stiffness=k))
    np.testing.assert_array_equal(K, K.T)
    assert np.linalg.eigvalsh(K).min() > -1e-12
    q = np.zeros(N)
    j1, j2 = HAND_JOINT_NAMES.index("rh_MFJ1"), HAND_JOINT_NAMES.index("rh_MFJ2")
    q[j1], q[j2] = 0.1, 0.5
    tau = -K @ q
    assert tau[j1] == pytest.approx(k * 0.4)
    assert tau[j2] == pytest.approx(-k * 0.4)
    assert np.count_nonzero(tau) == 2
    assert 0.5 * q @ K @ q == pytest.approx(0.5 * k * 0.4**2)
    q[j1] = 0.5
    np.testing.assert_allclose(K @ q, 0.0, atol=1e-15)
    assert not distal_coupling_matrix(PARAMS).any()


def test_distal_coupling_dissipates_without_input():
    """Started with every finger's J1 and J2 apart and no input, the
    replica with the coupling (and its joint damping) loses energy at every
    step and ends with J1 = J2: the element is passive."""
    params = PARAMS.replace(distal_coupling_stiffness=0.01)
    plant = make_virtual_hand_plant(Cylinder(radius=0.02, length=0.1), RigidTransform())
    q0 = preshape_vector(params)
    for f in ("FF", "MF", "RF", "LF"):
        q0[HAND_JOINT_NAMES.index(f"rh_{f}J2")] = 0.8
        q0[HAND_JOINT_NAMES.index(f"rh_{f}J1")] = 0.2
    dut = HandDynamics(plant, G, params, q0, time_step=0.02)
    ctx = dut.CreateDefaultContext()
    for port in (
        dut.get_virtual_object_force_input_port(),
        dut.get_virtual_interface_force_input_port(),
    ):
        port.FixValue(ctx, AbstractValue.Make(GeneralizedForce.Zero(N)))
    simulator = Simulator(dut, ctx)
    energy = []
    for _ in range(300):
        simulator.AdvanceTo(ctx.get_time() + 0.02)
        energy.append(dut.CalcKineticEnergy(ctx) + dut.CalcPotentialEnergy(ctx))
    assert np.all(np.diff(energy) <= 1e-12)
    q = ctx.get_discrete_state(0).get_value()[:N]
    for f in ("FF", "MF", "RF", "LF"):
        a = HAND_JOINT_NAMES.index(f"rh_{f}J1")
        b = HAND_JOINT_NAMES.index(f"rh_{f}J2")
        assert abs(q[a] - q[b]) < 0.01
        assert 0.5 * (q[a] + q[b]) == pytest.approx(0.5, abs=0.02)
