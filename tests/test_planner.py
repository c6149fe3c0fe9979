"""The VMC grasp planner as a system: convergence, contact depths, adaptation,
ordering, passivity, determinism, step accuracy and bad input."""

import json

import numpy as np
import pytest
from conftest import run_cli
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.systems.analysis import Simulator

from drake_vmc.common.grasps import GraspParams, GraspType
from drake_vmc.common.primitives import Cylinder, FlatBox, Sphere, planning_primitives
from drake_vmc.common.robots import HAND_JOINT_NAMES
from drake_vmc.vmc.digit_arrivals import attractor_arrival_times
from drake_vmc.vmc.hand_points import HAND_POINTS
from drake_vmc.vmc.planner import MakeGraspPlanner, PlanningError
from drake_vmc.vmc.planner_config import PlannerConfig
from drake_vmc.vmc.planning import plan_grasp
from drake_vmc.vmc.virtual_object import rest_lengths, surface_offset

FINGERS = ("ff", "mf", "rf", "lf")

# The planning sizes of DESIGN.md 1.4 (E1).
PLANNING = planning_primitives()


@pytest.fixture(scope="module")
def plans(planning_plans):
    return planning_plans


@pytest.mark.parametrize("name", list(PLANNING))
def test_planning_sizes(plans, name):
    plan = plans[name]
    err = plan.attractor_depth_error
    print(
        f"\n{name}: closure {plan.closure_duration:.1f} s, settle "
        f"{plan.settle_duration:.0f} s, wall {plan.wall_time:.2f} s"
    )
    for point, e in err.items():
        print(f"  {point:<12} {e * 1e3:+6.1f} mm from its rest depth")
    print(
        f"  deepest entry {plan.max_penetration * 1e3:.2f} mm "
        f"(squeeze {plan.squeeze_depth * 1e3:.1f} mm)"
    )
    assert plan.converged, plan.end_reason
    assert np.all(np.isfinite(plan.q_final))
    used = [f for f in FINGERS if f"{f}_distal" in err]
    if plan.grasp_type is GraspType.LATERAL_PINCH:
        assert used == ["ff"]
    q = plan.q_final_by_name()
    for f in used:
        # A finger wrapped as far as it flexes (J2 and J1 at their 90°
        # limits: the 1.5 cm cylinder at 15 mm squeeze) stops short.
        flexed = min(q[f"rh_{f.upper()}J2"], q[f"rh_{f.upper()}J1"]) > 1.56
        for seg in ("distal", "middle"):
            assert abs(err[f"{f}_{seg}"]) < (1e-2 if flexed else 5e-3), f"{f}_{seg}"
    # The thumb's pad reaches the surface in every grasp. (Its middle
    # phalanx ends on the surface in the power sphere; in the wrap and pinch
    # THJ5 reaches its 60° limit first, so it is reported, not asserted.)
    assert abs(err["th_distal"]) < 5e-3
    # The collision geometry enters by the designed squeeze depth (shallower
    # where the primitive is thinner than it: virtual_object.rest_lengths),
    # no deeper than 2 mm beyond it.
    pads = [p for p in HAND_POINTS if p.rho > 0]
    designed = float(
        np.max(
            surface_offset(plan.primitive)
            + np.array([p.rho for p in pads])
            - rest_lengths(plan.primitive, tuple(pads), plan.squeeze_depth)
        )
    )
    assert designed - 1e-3 < plan.max_penetration < designed + 2e-3
    # Joint limits: the references are within them, the replica barely out.
    lo, hi = _limits()
    assert np.all(plan.q_final >= lo) and np.all(plan.q_final <= hi)
    assert plan.max_limit_violation < 5e-3


def _limits():
    from pydrake.math import RigidTransform
    from pydrake.multibody.plant import MultibodyPlant

    from drake_vmc.common.robots import AddShadowHand

    plant = MultibodyPlant(0.0)
    AddShadowHand(plant, coupled=False, X_WH=RigidTransform(), hydroelastic=False)
    plant.Finalize()
    return plant.GetPositionLowerLimits(), plant.GetPositionUpperLimits()


def test_power_sphere_thumb_middle_on_surface(plans):
    for name in ("sphere_3.0", "sphere_3.75", "sphere_4.5"):
        assert abs(plans[name].attractor_depth_error["th_middle"]) < 5e-3, name


def _flexion(q, finger):
    i = [HAND_JOINT_NAMES.index(f"rh_{finger.upper()}J{k}") for k in (1, 2, 3)]
    return q[i].sum()


def test_adaptation_to_size_is_monotone_and_continuous():
    radii = np.arange(0.015, 0.0351, 0.002)
    flex = np.array(
        [
            [
                _flexion(plan_grasp(Cylinder(radius=r, length=0.12)).q_final, f)
                for f in FINGERS
            ]
            for r in radii
        ]
    )
    print("\nsummed flexion J1+J2+J3 (rad) per radius:")
    for r, row in zip(radii, flex, strict=True):
        print(f"  r = {r * 100:.1f} cm: " + " ".join(f"{x:.3f}" for x in row))
    steps = np.diff(flex, axis=0)
    assert np.all(steps < 0), "flexion must decrease as the cylinder grows"
    # Continuous: refine the largest 2 mm step at its midpoint. A jump would
    # put all of the change on one side; a continuous trend splits it.
    k, f = np.unravel_index(np.argmax(np.abs(steps)), steps.shape)
    r_mid = 0.5 * (radii[k] + radii[k + 1])
    mid = _flexion(plan_grasp(Cylinder(radius=r_mid, length=0.12)).q_final, FINGERS[f])
    share = (flex[k, f] - mid) / (flex[k, f] - flex[k + 1, f])
    print(
        f"  largest step {FINGERS[f]} at r = {radii[k] * 100:.1f} cm; "
        f"midpoint takes {share:.0%} of it"
    )
    assert 0.25 < share < 0.75
    assert np.abs(steps).max() < 0.6


def test_alpha_orders_the_fingers():
    cyl = Cylinder(radius=0.025, length=0.12)
    p = GraspParams.default(GraspType.MEDIUM_WRAP)
    t15 = attractor_arrival_times(plan_grasp(cyl, params=p))
    t10 = attractor_arrival_times(plan_grasp(cyl, params=p.replace(alpha=1.0)))
    print("\narrival of each pad at the surface (s), alpha 1.5 / 1.0:")
    for k in t15:
        print(f"  {k:<12} {t15[k]:6.2f} {t10[k]:6.2f}")
    # α = 1.5: thumb and index first, then middle, ring, little.
    assert t15["th_distal"] < t15["lf_distal"]
    assert t15["ff_distal"] < t15["mf_distal"] < t15["rf_distal"] < t15["lf_distal"]
    # α = 1: the four fingers' distal pads arrive within 0.25 s of each
    # other (the thumb starts 1 cm from the surface at the preshape).
    distal = [t10[f"{f}_distal"] for f in FINGERS]
    assert max(distal) - min(distal) < 0.25
    assert t15["lf_distal"] - t15["ff_distal"] > 2 * (max(distal) - min(distal))


def _energy(diagram, root):
    total = 0.0
    for name in ("hand_dynamics", "virtual_object", "virtual_interface"):
        sys_ = diagram.GetSubsystemByName(name)
        ctx = sys_.GetMyContextFromRoot(root)
        total += sys_.CalcPotentialEnergy(ctx)
        if hasattr(sys_, "CalcKineticEnergy"):
            total += sys_.CalcKineticEnergy(ctx)
    return total


@pytest.mark.parametrize(
    "prim",
    [
        Cylinder(radius=0.025, length=0.12),
        Sphere(radius=0.0375),
        FlatBox(size=(0.025, 0.075, 0.075)),
    ],
    ids=["wrap", "sphere", "pinch"],
)
def test_passivity_energy_never_increases(prim):
    for settle in (False, True):
        diagram = MakeGraspPlanner(prim, settle=settle)
        sim = Simulator(diagram)
        sim.Initialize()
        h = PlannerConfig().settle_time_step if settle else PlannerConfig().time_step
        E = [_energy(diagram, sim.get_context())]
        for k in range(1, 301):
            sim.AdvanceTo(k * h)
            E.append(_energy(diagram, sim.get_context()))
        E = np.array(E)
        rises = np.diff(E)
        print(
            f"\nsettle={settle}: E {E[0]:.3e} -> {E[-1]:.3e} J, "
            f"largest rise {rises.max():.2e} J"
        )
        assert E[-1] < 0.5 * E[0]
        # The step is implicit in each system but couples hand and terminals
        # explicitly; allow a rise of 1e-4 of the initial energy per step.
        assert rises.max() < 1e-4 * E[0]


def test_a_still_estimate_keeps_the_mechanism_passive():
    """With the primitive moved and held still (no new touch), the virtual
    hand's energy only falls, as the published mechanism's does."""
    prim = Sphere(radius=0.0375)
    diagram = MakeGraspPlanner(prim, primitive_pose_input=True)
    sim = Simulator(diagram)
    ctx = sim.get_mutable_context()
    diagram.GetInputPort("primitive_pose").FixValue(
        ctx, AbstractValue.Make(RigidTransform([0.01, -0.005, 0.0]))
    )
    sim.Initialize()
    h = PlannerConfig().time_step
    E = [_energy(diagram, ctx)]
    for k in range(1, 301):
        sim.AdvanceTo(k * h)
        E.append(_energy(diagram, ctx))
    E = np.array(E)
    assert E[-1] < 0.5 * E[0]
    assert np.diff(E).max() < 1e-4 * E[0]


def test_deterministic():
    a = plan_grasp(Sphere(radius=0.0375))
    b = plan_grasp(Sphere(radius=0.0375))
    assert np.array_equal(a.q_final, b.q_final)
    assert np.array_equal(a.terminal_positions, b.terminal_positions)


# Integration accuracy of the closure: the default step against a 4x finer
# one, each settled into its energy minimum.
@pytest.mark.parametrize("name", ["cylinder_1.5", "cylinder_2.5", "box_1.25"])
def test_step_accuracy_against_four_times_finer(name):
    cfg = PlannerConfig()
    a = plan_grasp(PLANNING[name], config=cfg)
    b = plan_grasp(
        PLANNING[name], config=dataclass_replace(cfg, time_step=cfg.time_step / 4)
    )
    diff = np.abs(a.q_final - b.q_final)
    print(
        f"\n{name}: max |Δq| vs 4x finer steps = {diff.max():.4f} rad "
        f"({HAND_JOINT_NAMES[int(np.argmax(diff))]})"
    )
    assert diff.max() < 0.02


def test_step_accuracy_power_sphere():
    """The sphere's closure dynamics are as accurate; its settled plan
    starts from where the closure ends (the settling holds the terminals
    there), and the contacts it settles into are the same."""
    prim = PLANNING["sphere_3.75"]
    closure_only = PlannerConfig(
        settle_method="integrate",
        min_closure_time=10.0,
        max_closure_time=10.0,
        max_settle_time=PlannerConfig().settle_time_step,
    )
    fine = dict(time_step=closure_only.time_step / 4)
    a = plan_grasp(prim, config=closure_only)
    b = plan_grasp(prim, config=dataclass_replace(closure_only, **fine))
    assert np.abs(a.q_final - b.q_final).max() < 0.03
    a = plan_grasp(prim)
    b = plan_grasp(prim, config=PlannerConfig(time_step=0.0025))
    for k, e in a.attractor_depth_error.items():
        assert abs(e - b.attractor_depth_error[k]) < 1e-3, k


def dataclass_replace(obj, **kw):
    import dataclasses

    return dataclasses.replace(obj, **kw)


def test_diagram_ports_and_names():
    dut = MakeGraspPlanner(Cylinder(radius=0.02, length=0.1))
    assert dut.get_name() == "grasp_planner"
    names = {dut.get_output_port(i).get_name() for i in range(dut.num_output_ports())}
    assert names == {"hand_position_reference", "hand_state", "terminal_positions"}
    for s in ("hand_dynamics", "virtual_object", "virtual_interface", "scene_graph"):
        assert dut.HasSubsystemNamed(s)
    ctx = dut.CreateDefaultContext()
    q = dut.GetOutputPort("hand_position_reference").Eval(ctx)
    assert q.shape == (24,) and q[HAND_JOINT_NAMES.index("rh_THJ4")] == 1.2


def test_bad_input():
    cyl = Cylinder(radius=0.02, length=0.1)
    with pytest.raises(ValueError, match="grasp_type 'fist' is not one of"):
        plan_grasp(cyl, "fist")
    with pytest.raises(ValueError, match="power_sphere is planned on a Sphere"):
        plan_grasp(cyl, "power_sphere")
    with pytest.raises(ValueError, match="X_PH rotation is not orthonormal"):
        plan_grasp(cyl, X_PH=np.diag([2.0, 1.0, 1.0, 1.0]))
    with pytest.raises(ValueError, match="PlannerConfig.time_step"):
        PlannerConfig(time_step=0.5)
    with pytest.raises(ValueError, match="primitive must be a Cylinder"):
        plan_grasp("cylinder")


def test_diverging_run_raises_planning_error():
    params = GraspParams.default(GraspType.MEDIUM_WRAP).replace(k0=1e7)
    with pytest.raises(
        PlanningError, match=r"diverged at t = [0-9.]+ s: velocity of rh_"
    ):
        plan_grasp(Cylinder(radius=0.025, length=0.12), params=params)


def test_cli_plan_json(tmp_path):
    out = tmp_path / "plan.npz"
    r = run_cli(
        "plan",
        "cylinder",
        "--radius",
        "0.025",
        "--length",
        "0.12",
        "--json",
        "--out",
        str(out),
    )
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    for key in (
        "grasp_type",
        "converged",
        "plan_virtual_s",
        "plan_wall_s",
        "q_final",
        "squeeze_depth_m",
        "max_penetration_m",
    ):
        assert key in d
    assert d["grasp_type"] == "medium_wrap" and d["converged"]
    assert set(d["q_final"]) == set(HAND_JOINT_NAMES)
    assert d["max_penetration_m"] >= 0
    assert np.load(out)["q_final"].shape == (24,)


@pytest.mark.parametrize(
    "args, message",
    [
        (("plan", "sphere", "--radius", "-1"), "--radius must be > 0"),
        (("plan", "sphere", "--radius", "nan"), "--radius must be > 0"),
        (
            ("plan", "cylinder", "--radius", "0.02"),
            "cylinder needs --radius and --length",
        ),
        (
            ("plan", "box", "--size", "0.02", "0.07", "0.07", "--grasp-type", "x"),
            "grasp_type 'x' is not one of",
        ),
    ],
)
def test_cli_plan_bad_input_exits_2(args, message):
    r = run_cli(*args)
    assert r.returncode == 2
    assert message in r.stderr
    assert "Traceback" not in r.stderr


@pytest.mark.parametrize("radius", [0.025, 0.035])
def test_clearance_choice(radius, monkeypatch):
    """The placement's tangent-circle clearance (ours 1.5 cm, the reference's
    1 cm) does not change the grasp's contacts from r = 2.5 cm on."""
    from drake_vmc.vmc import placement

    errors = []
    for clearance in (0.01, 0.015):
        monkeypatch.setattr(placement, "CYLINDER_CLEARANCE", clearance)
        plan = plan_grasp(Cylinder(radius=radius, length=0.12))
        assert plan.converged
        errors.append(
            max(
                abs(plan.attractor_depth_error[f"{f}_{s}"])
                for f in FINGERS
                for s in ("distal", "middle")
            )
        )
    print(f"\nr = {radius}: worst finger contact error {np.round(errors, 4)} m")
    assert max(errors) < 2e-3
