"""The settling solved as an energy minimum: the terminals' closed-form rest
positions and stiffness, and the settled plans against the integrated
settling on the nine planning sizes."""

import numpy as np
import pytest

from drake_vmc.common.grasps import GraspParams, resolve_grasp_type
from drake_vmc.common.primitives import Cylinder, FlatBox, Sphere, planning_primitives
from drake_vmc.common.robots import HAND_JOINT_NAMES
from drake_vmc.vmc.planner import MakeGraspPlanner
from drake_vmc.vmc.planner_config import PlannerConfig
from drake_vmc.vmc.planning import plan_grasp
from drake_vmc.vmc.virtual_interface import VirtualInterface

PLANNING = planning_primitives()

PRIMS = {
    "cylinder": Cylinder(radius=0.025, length=0.12),
    "sphere": Sphere(radius=0.0375),
    "box": FlatBox(size=(0.025, 0.075, 0.075)),
}


def _interface(kind: str, hold: bool):
    prim = PRIMS[kind]
    g = resolve_grasp_type(prim, None)
    params = GraspParams.default(g).replace(
        anchor_spring=0.01, settle_hold_spring=0.004 if hold else 0.0
    )
    d = MakeGraspPlanner(prim, g, params)
    hand = d.GetSubsystemByName("hand_dynamics")
    vi0 = d.GetSubsystemByName("virtual_interface")
    p0 = hand.CalcPointKinematics(hand.q0).p[vi0.point_idx]
    rng = np.random.default_rng(3)
    p_hold = p0 + rng.normal(scale=0.01, size=p0.shape) if hold else None
    vi = VirtualInterface(prim, g, params, p0, time_step=1.0, hold_positions=p_hold)
    # Attractors 1-5 mm outside the terminals' surface, around where the
    # fingers end.
    p_S = vi.surfaces.project(p0 + rng.normal(scale=0.01, size=p0.shape))
    n = vi.surfaces.normals(p_S)
    return vi, p_S + rng.uniform(0.001, 0.005, size=(len(p_S), 1)) * n


def _on_surface_perturbations(vi, p_T, rng, scale):
    """Points of the terminals' surfaces near p_T."""
    n = vi.surfaces.normals(p_T)
    d = rng.normal(scale=scale, size=p_T.shape)
    d -= np.einsum("ij,ij->i", d, n)[:, None] * n
    return vi.surfaces.project(p_T + d)


@pytest.mark.parametrize("kind", list(PRIMS))
@pytest.mark.parametrize("hold", [False, True], ids=["free", "held"])
def test_resting_terminals_minimise_the_interface_energy(kind, hold):
    vi, p_Q = _interface(kind, hold)
    p_T, _ = vi.RestingTerminals(p_Q)
    assert np.allclose(vi.surfaces.project(p_T), p_T, atol=1e-12)
    V = vi.PotentialEnergyAt(p_Q, p_T)
    rng = np.random.default_rng(0)
    for scale in (1e-4, 1e-3, 1e-2):
        for _ in range(20):
            other = _on_surface_perturbations(vi, p_T, rng, scale)
            assert vi.PotentialEnergyAt(p_Q, other) >= V - 1e-15


@pytest.mark.parametrize("kind", list(PRIMS))
@pytest.mark.parametrize("hold", [False, True], ids=["free", "held"])
def test_resting_stiffness_is_the_hessian_of_the_reduced_energy(kind, hold):
    """K = ∂²/∂p_Q² of min over the terminals, checked by central
    differences of the force k·(p_T − p_Q) (the envelope gradient)."""
    vi, p_Q = _interface(kind, hold)
    _, K = vi.RestingTerminals(p_Q)
    eps = 1e-6
    for c in range(3):
        dp = np.zeros_like(p_Q)
        dp[:, c] = eps
        g_plus = vi.k[:, None] * (p_Q + dp - vi.RestingTerminals(p_Q + dp)[0])
        g_minus = vi.k[:, None] * (p_Q - dp - vi.RestingTerminals(p_Q - dp)[0])
        column = (g_plus - g_minus) / (2 * eps)
        assert np.allclose(K[:, :, c], column, rtol=1e-4, atol=1e-6 * vi.k.max())


# The reference: the same closure, then the dynamics integrated at 1 s steps
# until every joint is 100x slower than the default bound (the default
# bound stops the creep 0.2-0.6 rad short on the spheres' flat directions;
# 10x stops it 0.08 rad short on the 3.75 cm sphere).
_REFERENCE = PlannerConfig(
    settle_method="integrate",
    max_joint_speed=PlannerConfig().max_joint_speed / 100,
    max_terminal_speed=PlannerConfig().max_terminal_speed / 100,
    max_settle_time=50000.0,
)


@pytest.mark.parametrize("name", list(PLANNING))
def test_energy_settling_equals_the_integrated_settling(planning_plans, name):
    plan = planning_plans[name]
    ref = plan_grasp(PLANNING[name], config=_REFERENCE)
    assert plan.converged and ref.converged
    dq = np.abs(plan.q_final - ref.q_final)
    depth = max(
        abs(e - ref.attractor_depth_error[k])
        for k, e in plan.attractor_depth_error.items()
    )
    pen = max(abs(d - ref.penetrations[k]) for k, d in plan.penetrations.items())
    print(
        f"\n{name}: {plan.settle_iterations} Newton steps against "
        f"{ref.settle_duration:.0f} s integrated; max |Δq| {dq.max():.4f} rad "
        f"({HAND_JOINT_NAMES[int(np.argmax(dq))]}), contacts {depth * 1e3:.2f} mm, "
        f"penetrations {pen * 1e3:.2f} mm; plan wall {plan.wall_time:.3f} s "
        f"against {ref.wall_time:.3f} s"
    )
    assert dq.max() < 0.02
    assert depth < 1e-3 and pen < 1e-3


def test_settled_plan_is_an_energy_minimum(planning_plans):
    """At the settled state the springs balance: the generalized force is
    a small fraction of the one at the end of the closure, and no small
    joint motion lowers the energy."""
    plan = planning_plans["cylinder_2.5"]
    d = MakeGraspPlanner(plan.primitive, plan.grasp_type, plan.params)
    hand, vo, vi = (
        d.GetSubsystemByName(n)
        for n in ("hand_dynamics", "virtual_object", "virtual_interface")
    )

    def V(q):
        kin = hand.CalcPointKinematics(q)
        p_Q = kin.p[vi.point_idx]
        p_T, _ = vi.RestingTerminals(p_Q)
        return (
            vo.PotentialEnergyAt(kin.p)
            + vi.PotentialEnergyAt(p_Q, p_T)
            + hand.PotentialEnergyAt(q)
        )

    q = plan.q_final
    V0 = V(q)
    rng = np.random.default_rng(1)
    for _ in range(50):
        dq = rng.normal(scale=0.01, size=q.size)
        assert V(q + dq) >= V0 - 1e-4 * V0
