"""The Drake-native Shadow Hand and UR10e models (issue: foundation)."""

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from conftest import run_cli
from pydrake.geometry import HydroelasticContactRepresentation
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import (
    AddMultibodyPlant,
    MultibodyPlant,
    MultibodyPlantConfig,
)
from pydrake.multibody.tree import JointActuatorIndex
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from drake_vmc.common.robots import (
    COUPLED_JOINTS,
    HAND_COUPLED_URL,
    HAND_JOINT_NAMES,
    HAND_URL,
    UR10E_JOINT_NAMES,
    UR10E_URL,
    X_FH,
    AddShadowHand,
    AddUr10eWithHand,
    ConfigureParser,
)

REPO = Path(__file__).resolve().parent.parent
DEG = np.pi / 180

# Published limits (deg) of the Shadow E3M5, in Shadow's joint order.
LIMITS_DEG = dict(
    rh_WRJ2=(-30, 10),
    rh_WRJ1=(-40, 28),
    rh_LFJ5=(0, 45),
    rh_THJ5=(-60, 60),
    rh_THJ4=(0, 70),
    rh_THJ3=(-12, 12),
    rh_THJ2=(-40, 40),
    rh_THJ1=(-15, 90),
    **{f"rh_{f}J4": (-20, 20) for f in ("FF", "MF", "RF", "LF")},
    **{f"rh_{f}J3": (-15, 90) for f in ("FF", "MF", "RF", "LF")},
    **{f"rh_{f}J2": (0, 90) for f in ("FF", "MF", "RF", "LF")},
    **{f"rh_{f}J1": (0, 90) for f in ("FF", "MF", "RF", "LF")},
)

# Fingertip positions in the palm frame with all joints at 0, computed once
# from Shadow's sr_description/robots/sr_hand.urdf (chain of joint origins
# from rh_palm to rh_*tip).
URDF_TIPS_IN_PALM = dict(
    rh_fftip=(0.033, 0.0, 0.191),
    rh_mftip=(0.011, 0.0, 0.195),
    rh_rftip=(-0.011, 0.0, 0.191),
    rh_lftip=(-0.033, 0.0, 0.1826),
    rh_thtip=(0.10294, -0.00858, 0.09794),
)
# Palm origin in the forearm frame, same source.
URDF_PALM_IN_FOREARM = (0.0, -0.010, 0.24701)


def _hand_plant(coupled: bool, time_step: float = 0.001):
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlant(
        MultibodyPlantConfig(
            time_step=time_step,
            discrete_contact_approximation="sap",
            contact_model="hydroelastic_with_fallback",
        ),
        builder,
    )
    hand = AddShadowHand(plant, coupled=coupled, X_WH=RigidTransform())
    return builder, plant, scene_graph, hand


@pytest.mark.parametrize("url", [HAND_URL, HAND_COUPLED_URL, UR10E_URL])
def test_models_parse_strictly(url):
    """Strict parsing turns every parser warning into an error."""
    plant = MultibodyPlant(time_step=0.001)
    parser = ConfigureParser(Parser(plant))
    parser.SetStrictParsing()
    parser.AddModels(url=url)
    plant.Finalize()
    assert plant.num_positions() > 0


def test_directives_load():
    from pydrake.multibody.parsing import LoadModelDirectives, ProcessModelDirectives

    for name in ("hand_fixed", "ur10e_hand", "table_scene"):
        plant = MultibodyPlant(time_step=0.001)
        parser = ConfigureParser(Parser(plant))
        directives = LoadModelDirectives(
            str(REPO / "models" / "scenes" / f"{name}.dmd.yaml")
        )
        ProcessModelDirectives(directives, plant, parser)
        plant.Finalize()
        expected = 24 + (6 if name != "hand_fixed" else 0)
        assert plant.num_positions() == expected, name


def test_generated_files_are_committed():
    rc = subprocess.run(
        [sys.executable, str(REPO / "tools" / "generate_models.py"), "--check"],
        capture_output=True,
        text=True,
    )
    assert rc.returncode == 0, rc.stderr


@pytest.mark.parametrize("coupled", [False, True])
def test_joints_names_order_limits(coupled):
    builder, plant, _, hand = _hand_plant(coupled)
    plant.Finalize()
    assert plant.num_positions(hand) == 24
    joints = [plant.get_joint(j) for j in plant.GetJointIndices(hand)]
    names = [j.name() for j in joints if j.num_positions() == 1]
    assert tuple(names) == HAND_JOINT_NAMES
    for j in joints:
        if j.num_positions() != 1:
            continue
        lo, hi = LIMITS_DEG[j.name()]
        np.testing.assert_allclose(
            [j.position_lower_limits()[0], j.position_upper_limits()[0]],
            [lo * DEG, hi * DEG],
            atol=1e-4,
            err_msg=j.name(),
        )
    actuated = {
        plant.get_joint_actuator(a).joint().name()
        for a in plant.GetJointActuatorIndices(hand)
    }
    coupled_j1 = {j1 for j1, _ in COUPLED_JOINTS}
    if coupled:
        assert plant.num_constraints() == 4
        assert actuated == set(HAND_JOINT_NAMES) - coupled_j1
    else:
        assert plant.num_constraints() == 0
        assert actuated == set(HAND_JOINT_NAMES)


@pytest.mark.parametrize("coupled", [False, True])
def test_steps_without_nan(coupled):
    builder, plant, _, hand = _hand_plant(coupled, time_step=0.002)
    plant.Finalize()
    diagram = builder.Build()
    simulator = Simulator(diagram)
    simulator.AdvanceTo(0.5)
    ctx = plant.GetMyContextFromRoot(simulator.get_context())
    x = plant.GetPositionsAndVelocities(ctx)
    assert np.all(np.isfinite(x))


def test_coupled_distal_joints_follow_under_random_torque():
    builder, plant, _, hand = _hand_plant(True, time_step=0.001)
    plant.Finalize()
    diagram = builder.Build()
    simulator = Simulator(diagram)
    root = simulator.get_mutable_context()
    ctx = plant.GetMyMutableContextFromRoot(root)
    rng = np.random.default_rng(0)
    u = rng.uniform(-0.05, 0.05, plant.num_actuators())
    plant.get_actuation_input_port().FixValue(ctx, u)
    simulator.AdvanceTo(0.3)
    moved = 0.0
    for j1, j2 in COUPLED_JOINTS:
        q1 = plant.GetJointByName(j1).get_angle(ctx)
        q2 = plant.GetJointByName(j2).get_angle(ctx)
        assert abs(q1 - q2) < 1e-6, (j1, q1, q2)
        moved = max(moved, abs(q2))
    assert moved > 1e-3  # the torque really moved the coupled joints


def test_open_hand_fingertips_match_shadow_urdf():
    plant = MultibodyPlant(0.0)
    AddShadowHand(plant, coupled=False, X_WH=RigidTransform())
    plant.Finalize()
    ctx = plant.CreateDefaultContext()
    palm = plant.GetFrameByName("rh_palm")
    X_AH = palm.CalcPoseInWorld(ctx)
    np.testing.assert_allclose(X_AH.translation(), URDF_PALM_IN_FOREARM, atol=1e-3)
    for tip, p_ref in URDF_TIPS_IN_PALM.items():
        p = plant.GetFrameByName(tip).CalcPose(ctx, palm).translation()
        assert abs(np.linalg.norm(p) - np.linalg.norm(p_ref)) < 3e-3, tip
        np.testing.assert_allclose(p, p_ref, atol=3e-3, err_msg=tip)


FIST = dict(
    **{f"rh_{f}J{k}": 1.35 for f in ("FF", "MF", "RF", "LF") for k in (1, 2, 3)},
    rh_LFJ5=0.0,
    rh_THJ4=0.3,
    rh_THJ1=0.8,
    rh_WRJ1=-0.5,
)


@pytest.mark.parametrize("pose", ["open", "fist"])
def test_no_self_collision(pose):
    builder, plant, scene_graph, hand = _hand_plant(False)
    plant.Finalize()
    diagram = builder.Build()
    root = diagram.CreateDefaultContext()
    ctx = plant.GetMyMutableContextFromRoot(root)
    if pose == "fist":
        for name, q in FIST.items():
            plant.GetJointByName(name).set_angle(ctx, q)
    query = plant.get_geometry_query_input_port().Eval(ctx)
    pairs = query.ComputePointPairPenetration()
    inspector = query.inspector()
    names = [(inspector.GetName(p.id_A), inspector.GetName(p.id_B)) for p in pairs]
    assert not names


def test_fingertip_pressing_box_makes_hydroelastic_surface():
    from pydrake.geometry import (
        AddCompliantHydroelasticProperties,
        Box,
        ProximityProperties,
    )
    from pydrake.multibody.plant import CoulombFriction

    builder, plant, scene_graph, hand = _hand_plant(False)
    # A compliant box whose face sits 2 mm inside the index fingertip.
    props = ProximityProperties()
    AddCompliantHydroelasticProperties(0.01, 1e6, props)
    props.AddProperty("material", "coulomb_friction", CoulombFriction(0.5, 0.5))
    p_tip = np.array([0.033, -0.010, 0.247 + 0.191])  # palm + URDF tip offset
    X_WBox = RigidTransform(p_tip + [0, 0, 0.05 - 0.002])
    plant.RegisterCollisionGeometry(
        plant.world_body(), X_WBox, Box(0.1, 0.1, 0.1), "box", props
    )
    plant.Finalize()
    diagram = builder.Build()
    root = diagram.CreateDefaultContext()
    ctx = plant.GetMyContextFromRoot(root)
    query = plant.get_geometry_query_input_port().Eval(ctx)
    surfaces = query.ComputeContactSurfaces(HydroelasticContactRepresentation.kPolygon)
    inspector = query.inspector()
    involved = {inspector.GetName(g) for s in surfaces for g in (s.id_M(), s.id_N())}
    assert any("ffdistal" in n for n in involved), involved
    # A discrete plant reports the contact of its last step: take a few.
    simulator = Simulator(diagram, root)
    simulator.AdvanceTo(0.01)
    results = plant.get_contact_results_output_port().Eval(ctx)
    assert results.num_hydroelastic_contacts() >= 1
    assert results.num_point_pair_contacts() == 0


def _dh(theta, d, a, alpha):
    ct, st, ca, sa = np.cos(theta), np.sin(theta), np.cos(alpha), np.sin(alpha)
    return np.array(
        [
            [ct, -st * ca, st * sa, a * ct],
            [st, ct * ca, -ct * sa, a * st],
            [0, sa, ca, d],
            [0, 0, 0, 1],
        ]
    )


@pytest.mark.parametrize("seed", [None, 1, 2])
def test_ur10e_forward_kinematics_matches_dh(seed):
    d = (0.1807, 0, 0, 0.17415, 0.11985, 0.11655)
    a = (0, -0.6127, -0.57155, 0, 0, 0)
    alpha = (np.pi / 2, 0, 0, np.pi / 2, -np.pi / 2, 0)
    q = np.zeros(6) if seed is None else np.random.default_rng(seed).uniform(-2, 2, 6)
    T = np.eye(4)
    for i in range(6):
        T = T @ _dh(q[i], d[i], a[i], alpha[i])
    plant = MultibodyPlant(0.0)
    arm, hand = AddUr10eWithHand(plant)
    plant.Finalize()
    ctx = plant.CreateDefaultContext()
    plant.SetPositions(ctx, arm, q)
    X_WF = plant.GetFrameByName("flange").CalcPoseInWorld(ctx)
    np.testing.assert_allclose(X_WF.translation(), T[:3, 3], atol=1e-3)
    np.testing.assert_allclose(X_WF.rotation().matrix(), T[:3, :3], atol=1e-6)
    # The hand's forearm ends on the flange with rpy (pi/2, pi, pi/2).
    X_WH = plant.GetFrameByName("rh_forearm").CalcPoseInWorld(ctx)
    X_FH_measured = X_WF.inverse() @ X_WH
    assert X_FH_measured.IsNearlyEqualTo(X_FH, 1e-9)
    R_ref = RollPitchYaw(np.pi / 2, np.pi, np.pi / 2).ToRotationMatrix().matrix()
    np.testing.assert_allclose(X_FH_measured.rotation().matrix(), R_ref, atol=1e-9)


def test_ur10e_joints_and_actuators():
    plant = MultibodyPlant(0.001)
    arm, hand = AddUr10eWithHand(plant)
    plant.Finalize()
    names = tuple(
        plant.get_joint(j).name()
        for j in plant.GetJointIndices(arm)
        if plant.get_joint(j).num_positions() == 1
    )
    assert names == UR10E_JOINT_NAMES
    efforts = [
        plant.get_joint_actuator(JointActuatorIndex(i)).effort_limit()
        for i in plant.GetJointActuatorIndices(arm)
    ]
    np.testing.assert_allclose(efforts, [330, 330, 150, 56, 56, 56])


def test_cli_models_and_help():
    r = run_cli("models")
    assert r.returncode == 0, r.stderr
    for name in HAND_JOINT_NAMES + UR10E_JOINT_NAMES:
        assert name in r.stdout
    assert "4 coupler constraints" in r.stdout
    assert run_cli("--help").returncode == 0


def test_cli_unknown_subcommand_exits_2():
    r = run_cli("frobnicate")
    assert r.returncode == 2
    assert "invalid choice: 'frobnicate'" in r.stderr


def test_hand_mass_matches_shadow_urdf():
    # Sum of link masses in Shadow's sr_hand.urdf (forearm 3.0, wrist 0.1,
    # palm 0.3, 4 x knuckle 0.008, 4 x (0.030 + 0.017 + 0.012) phalanges,
    # metacarpal 0.030, thumb 0.010 + 0.040 + 0.005 + 0.020 + 0.016), without
    # its 1 g fingertip marker links.
    urdf_total = 3.0 + 0.1 + 0.3 + 4 * 0.008 + 4 * 0.059 + 0.030 + 0.091
    plant = MultibodyPlant(0.0)
    hand = AddShadowHand(plant, coupled=False, X_WH=RigidTransform())
    plant.Finalize()
    ctx = plant.CreateDefaultContext()
    total = plant.CalcTotalMass(ctx, [hand])
    assert total == pytest.approx(urdf_total, rel=0.01)
    palm = plant.GetBodyByName("rh_palm").default_spatial_inertia()
    np.testing.assert_allclose(palm.get_com(), [0, 0, 0.035])
