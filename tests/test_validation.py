"""Grasp validation: the second plant, hydroelastic contact, lift and hold."""

import dataclasses
import json

import numpy as np
import pytest
from conftest import MIDDLE_NAMES, SHARED_MESHES, run_cli
from pydrake.multibody.tree import JointActuatorIndex
from pydrake.trajectories import PiecewisePolynomial

from drake_vmc.common.primitives import Cylinder, FlatBox, Sphere, planning_primitives
from drake_vmc.common.robots import HAND_JOINT_NAMES
from drake_vmc.station.arm_ik import UnreachableError
from drake_vmc.station.real_objects import MeshObject, ObjectError
from drake_vmc.station.scenario import (
    ObjectSpec,
    PrimitiveSpec,
    SupportSpec,
    ValidationConfig,
    ValidationScenario,
)
from drake_vmc.station.station import build_station
from drake_vmc.station.trial import validate_grasp
from drake_vmc.vmc.planning import plan_grasp

_CFG = ValidationConfig()
# When the lift starts and when the trial ends (s).
LIFT_START = (
    _CFG.settle_time + _CFG.approach_time + _CFG.close_time + _CFG.grip_settle_time
)
TRIAL_TIME = LIFT_START + _CFG.lift_time + _CFG.hold_time

MIDDLE = list(MIDDLE_NAMES)


@pytest.fixture(scope="module")
def plans(middle_plans):
    return middle_plans


@pytest.fixture(scope="module")
def outcomes(middle_outcomes):
    return middle_outcomes


def _scenario_of(plan, **changes) -> ValidationScenario:
    """The scenario that validates ``plan`` on its own primitive."""
    return ValidationScenario(
        primitive=PrimitiveSpec.of(plan.primitive),
        grasp_type=plan.grasp_type.value,
        params=plan.params,
        **changes,
    )


@pytest.mark.parametrize("g", MIDDLE)
def test_each_grasp_lifts_and_holds(outcomes, g):
    out = outcomes[g]
    print(f"\n{g}: {out.to_dict()}")
    assert out.success, out.reason
    assert out.slip <= 0.01
    assert out.lift >= 0.09  # the arm lifts 10 cm
    # settle + approach + close + grip settling + lift + hold
    assert out.sim_time == pytest.approx(TRIAL_TIME)
    # The histories cover the whole trial.
    assert out.times[0] == 0.0
    assert out.times[-1] == pytest.approx(TRIAL_TIME, abs=0.06)
    assert len(out.lift_history) == len(out.tilt_history) == len(out.times)
    k_lift = int(np.searchsorted(out.times, LIFT_START + 1e-9)) - 1
    assert out.lift_history[-1] - out.lift_history[k_lift] == pytest.approx(
        out.lift, abs=1e-9
    )
    # The fingers push within their torque limit.
    assert 0.0 < out.max_finger_torque <= out.finger_torque_limit + 1e-9
    # Contact is really hydroelastic: surfaces between pads and object.
    assert out.hydroelastic_contacts >= 2
    assert out.point_contacts == 0
    # Held by contacts of at least two digits (a top-grasped ball may hang
    # in the fingers with the thumb off it).
    assert sum(1 for d in ("ff", "mf", "rf", "lf", "th") if out.contacts[d]) >= 2


def _open_hand(plan):
    q0 = plan.q_trajectory.value(plan.q_trajectory.start_time()).ravel()
    traj = PiecewisePolynomial.ZeroOrderHold([0.0, 1.0], np.column_stack([q0, q0]))
    return dataclasses.replace(plan, q_trajectory=traj, q_final=q0)


def test_diverging_simulation_is_a_failed_outcome(plans):
    """A trial whose physics fails (here a NaN force pushed on the object)
    is recorded as failed with the simulator's message, not raised."""
    from pydrake.common.value import AbstractValue
    from pydrake.multibody.math import SpatialForce
    from pydrake.multibody.plant import ExternallyAppliedSpatialForce
    from pydrake.systems.primitives import ConstantValueSource

    def push_nan(builder, plant, scene_graph):
        f = ExternallyAppliedSpatialForce()
        f.body_index = plant.GetBodyByName("object").index()
        f.F_Bq_W = SpatialForce(np.zeros(3), np.full(3, np.nan))
        src = builder.AddSystem(ConstantValueSource(AbstractValue.Make([f])))
        builder.Connect(
            src.get_output_port(), plant.get_applied_spatial_force_input_port()
        )

    out = validate_grasp(plans["lateral_pinch"], extend=push_nan)
    assert (out.success, out.reason) == (False, "diverged")
    assert "NaN" in out.detail
    assert out.to_dict()["slip_m"] is None
    json.dumps(out.to_dict(), allow_nan=False)


def test_open_hand_does_not_lift_the_object(plans):
    """The hand that never closes: the object stays on its table (missed,
    or dropped if a finger brushed it)."""
    out = validate_grasp(_open_hand(plans["medium_wrap"]))
    print(f"\nopen hand: {out.to_dict()}")
    assert not out.success
    assert out.reason in ("missed", "dropped")
    assert abs(out.lift) < 0.005


def test_small_plan_on_large_cylinder_is_judged_by_physics():
    """A 4 cm cylinder where the hand expects 1.5 cm: the grasp pose cuts
    2 cm into it. There is no verdict before motion: the approach meets it
    (the overlap stays a diagnostic), the guard stops the arm, and the
    hand holds it."""
    plan = plan_grasp(Cylinder(radius=0.015, length=0.12))
    out = validate_grasp(plan, Cylinder(radius=0.04, length=0.12))
    print(f"\n1.5 cm plan on a 4 cm cylinder: {out.to_dict()}")
    assert out.approach_overlap > 0.01
    assert out.sim_time == pytest.approx(TRIAL_TIME)
    assert np.isfinite(out.slip) and np.max(out.grip_history) > 1.0
    # The guard stops the palm at the cylinder and the small plan's deep
    # closure wraps it (E1: the 1.5 cm plan holds 1-4 cm cylinders).
    assert out.success, out.reason


def test_online_mode_holds(plans):
    out = validate_grasp(plans["medium_wrap"], online=True)
    print(f"\nonline: {out.to_dict()}")
    assert out.success, out.reason
    assert out.slip <= 0.01


def test_repeated_trial_is_identical(plans, outcomes):
    again = validate_grasp(plans["lateral_pinch"])
    first = outcomes["lateral_pinch"]
    assert again.reason == first.reason
    assert again.slip == first.slip
    assert np.array_equal(again.slip_history, first.slip_history)


def test_station_ports_and_controller_gains(plans):
    cfg = ValidationConfig()
    plan = plans["medium_wrap"]
    station = build_station(
        _scenario_of(plan, hand_reference="input_port", arm_reference="input_port"),
        plan=plan,
    )
    dut = station.diagram
    inputs = {dut.get_input_port(i).get_name() for i in range(dut.num_input_ports())}
    assert inputs == {"hand_position_reference", "arm_desired_state"}
    assert dut.GetInputPort("hand_position_reference").size() == 24
    assert dut.GetInputPort("arm_desired_state").size() == 12
    plant = station.plant
    for i in range(plant.num_actuators()):
        a = plant.get_joint_actuator(JointActuatorIndex(i))
        assert a.has_controller(), a.name()
        if a.joint().name().startswith("rh_FF"):
            assert a.get_controller_gains().p == cfg.finger_kp
            assert a.effort_limit() == cfg.finger_effort
    # The coupled distal joints take the mean of J1 and J2 references: feed
    # J1 = 0.2, J2 = 0.6 and read the desired state of the J2 actuator.
    gain = dut.GetSubsystemByName("hand_reference_to_desired_state")
    ctx = gain.CreateDefaultContext()
    q = np.zeros(24)
    q[HAND_JOINT_NAMES.index("rh_FFJ1")] = 0.2
    q[HAND_JOINT_NAMES.index("rh_FFJ2")] = 0.6
    gain.get_input_port().FixValue(ctx, q)
    x_d = gain.get_output_port().Eval(ctx)
    names = [
        plant.get_joint_actuator(a).joint().name()
        for a in plant.GetJointActuatorIndices(station.hand)
    ]
    assert x_d[names.index("rh_FFJ2")] == pytest.approx(0.4)
    assert np.all(x_d[len(names) :] == 0.0)  # position references: v_d = 0


def test_bad_input(plans, tmp_path):
    plan = plans["medium_wrap"]
    with pytest.raises(ObjectError, match="does not exist"):
        MeshObject(path=str(tmp_path / "missing.obj"), mass=0.1)
    corrupt = tmp_path / "corrupt.obj"
    corrupt.write_text("v 0 0 0\nthis is not an obj file\n")
    with pytest.raises(ObjectError, match="could not be read|has no faces"):
        validate_grasp(plan, MeshObject(path=str(corrupt), mass=0.1))
    with pytest.raises(ObjectError, match=r"mass must be in \(0, 8\] kg"):
        MeshObject(path=str(corrupt), mass=0.0)
    with pytest.raises(ValueError, match=r"ObjectSpec.mass must be in \(0, 8\]"):
        ObjectSpec(mass=-1.0)
    bad = np.eye(4)
    bad[0, 3] = np.nan
    with pytest.raises(ValueError, match="X_PO has non-finite entries"):
        validate_grasp(plan, X_PO=bad)
    far = SupportSpec(primitive_position=[2.5, 0.0])
    with pytest.raises(UnreachableError, match="unreachable for the UR10e"):
        build_station(_scenario_of(plan, support=far), plan=plan)
    # A trial records it (a sweep goes on): no physics, the solver's message.
    out = validate_grasp(plan, support=far)
    assert (out.success, out.reason) == (False, "unreachable")
    assert "unreachable for the UR10e" in out.detail


def test_mesh_object_is_non_convex_and_weighs_its_volume(tmp_path):
    """A U-shaped mesh keeps its hollow (rigid non-convex Mesh, not its
    hull), and without a mass weighs density x its own volume."""
    import trimesh

    from drake_vmc.station.real_objects import make_object_model

    # A base and two uprights, touching, not overlapping.
    mesh = trimesh.util.concatenate(
        [
            trimesh.creation.box([0.06, 0.02, 0.02], transform=_shift(0, 0, -0.02)),
            trimesh.creation.box([0.01, 0.02, 0.04], transform=_shift(-0.025, 0, 0.01)),
            trimesh.creation.box([0.01, 0.02, 0.04], transform=_shift(0.025, 0, 0.01)),
        ]
    )
    path = tmp_path / "u.obj"
    mesh.export(path)
    model = make_object_model(MeshObject(path=str(path)), density=400.0)
    from pydrake.geometry import Mesh

    assert isinstance(model.shape, Mesh)
    hull = mesh.convex_hull.volume
    assert model.mass == pytest.approx(400.0 * 4.0e-5, rel=1e-3)
    assert model.mass < 0.6 * 400.0 * hull


def _shift(x, y, z):
    T = np.eye(4)
    T[:3, 3] = [x, y, z]
    return T


@pytest.mark.skipif(not SHARED_MESHES.is_dir(), reason="../shared/objects not present")
def test_mesh_object_can():
    plan = plan_grasp(Cylinder(radius=0.025, length=0.08))
    out = validate_grasp(
        plan, MeshObject(path=str(SHARED_MESHES / "rs_can.obj"), mass=0.13)
    )
    print(f"\nrs_can: {out.to_dict()}")
    assert out.success, out.reason
    assert out.hydroelastic_contacts >= 2


def test_cli_grasp_json():
    r = run_cli("grasp", "box", "--size", "0.025", "0.075", "0.075", "--json")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    for key in (
        "grasp_type",
        "success",
        "reason",
        "slip_m",
        "tilt_deg",
        "plan_wall_s",
        "validation_sim_s",
        "validation_wall_s",
    ):
        assert key in d, key
    assert d["grasp_type"] == "lateral_pinch" and d["success"] is True


@pytest.mark.parametrize(
    "args, message",
    [
        (
            ("grasp", "sphere", "--radius", "0.03", "--offset", "nan", "0", "0"),
            "--offset must be in [-0.3, 0.3] m",
        ),
        (
            (
                "grasp",
                "sphere",
                "--radius",
                "0.03",
                "--object-mesh",
                "/no/such.obj",
                "--object-mass",
                "0.1",
            ),
            "does not exist",
        ),
        (
            ("grasp", "sphere", "--radius", "0.03", "--object-mass", "-2"),
            "--object-mass must be in (0, 8] kg",
        ),
        (
            ("grasp", "sphere", "--radius", "0.03", "--support", "lying"),
            "--support lying holds a lying cylinder",
        ),
        (
            ("grasp", "sphere", "--radius", "0.03", "--support", "shelf"),
            "SupportSpec.kind must be one of",
        ),
    ],
)
def test_cli_grasp_bad_input_exits_2(args, message):
    r = run_cli(*args)
    assert r.returncode == 2, r.stderr
    assert message in r.stderr
    assert "Traceback" not in r.stderr


@pytest.mark.parametrize("g", MIDDLE)
def test_pregrasp_pose_is_collision_free(plans, g):
    """In the station's default context (the arm at its IK pre-grasp pose)
    no arm or hand geometry penetrates the floor, the support or the object
    (the upper arm is kept above the base plane)."""
    station = build_station(_scenario_of(plans[g]), plan=plans[g])
    ctx = station.diagram.CreateDefaultContext()
    plant = station.plant
    pctx = plant.GetMyContextFromRoot(ctx)
    np.testing.assert_allclose(
        plant.GetPositions(pctx, station.arm), station.q_arm_path[0]
    )
    X_WH = plant.GetFrameByName("rh_forearm").CalcPoseInWorld(pctx)
    assert X_WH.IsNearlyEqualTo(station.X_WH_pregrasp, 2e-4)
    query = plant.get_geometry_query_input_port().Eval(pctx)
    inspector = query.inspector()
    robot = [
        (inspector.GetName(p.id_A), inspector.GetName(p.id_B), p.depth)
        for p in query.ComputePointPairPenetration()
        if any(
            inspector.GetName(i).startswith(("ur10e::", "shadow_hand::"))
            for i in (p.id_A, p.id_B)
        )
    ]
    assert not robot


PLANNING = planning_primitives()


@pytest.mark.parametrize("name", list(PLANNING))
def test_hand_clears_its_own_primitive_at_the_grasp_pose(planning_plans, name):
    """On every planning size the preshaped hand at its grasp pose does not
    enter the primitive it is about to grasp (the overlap diagnostic is 0):
    on the exact object the approach ends without pushing it."""
    plan = planning_plans[name]
    station = build_station(_scenario_of(plan), plan=plan)
    assert station.approach_overlap == 0.0


@pytest.mark.parametrize(
    ("prim", "sag", "turn_deg"),
    [
        (Sphere(radius=0.02), 5e-3, 180.0),
        (Sphere(radius=0.045), 5e-3, 180.0),
        (FlatBox(size=(0.01, 0.075, 0.075)), 1e-3, 1.0),
    ],
    ids=["ball_2cm", "ball_4.5cm", "box_1cm"],
)
@pytest.mark.parametrize(
    "time_step", [ValidationConfig().time_step, ValidationConfig().time_step / 4]
)
def test_object_stays_on_its_support(prim, sag, turn_deg, time_step):
    """With the hand away, the object stays where it was put: a ball on its
    cradle, sinking 1-2.5 mm into it (it would roll off a flat post, or a
    coarse-meshed ball off anything), a 1 cm box standing upright on its
    pedestal (it toppled when it started 0.5 mm into it)."""
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import ConstantVectorSource

    scenario = ValidationScenario(
        primitive=PrimitiveSpec.of(prim),
        hand_reference="input_port",
        arm_reference="input_port",
        validation=ValidationConfig(time_step=time_step),
    )
    station = build_station(scenario)
    builder = DiagramBuilder()
    st = builder.AddSystem(station.diagram)
    q = station.q_arm_path[-1].copy()
    q[0] += 0.8  # swing the arm away
    hand = builder.AddSystem(ConstantVectorSource(np.zeros(24)))
    arm = builder.AddSystem(ConstantVectorSource(np.concatenate([q, np.zeros(6)])))
    builder.Connect(hand.get_output_port(), st.GetInputPort("hand_position_reference"))
    builder.Connect(arm.get_output_port(), st.GetInputPort("arm_desired_state"))
    sim = Simulator(builder.Build())
    plant = station.plant
    pctx = plant.GetMyMutableContextFromRoot(sim.get_mutable_context())
    plant.SetPositions(pctx, station.arm, q)
    sim.AdvanceTo(2.0)
    X = plant.EvalBodyPoseInWorld(pctx, plant.GetBodyByName("object"))
    assert np.linalg.norm(X.translation() - station.X_WO0.translation()) < sag
    R = X.rotation().inverse() @ station.X_WO0.rotation()
    assert np.degrees(R.ToAngleAxis().angle()) < turn_deg
