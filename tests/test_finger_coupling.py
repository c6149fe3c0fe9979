"""The fingers' J1/J2 coupling in the station: rigid (J1 mimics J2) or the
real hand's tendon (``ValidationConfig.finger_coupling``)."""

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from drake_vmc.common.robots import (
    HAND_JOINT_NAMES,
    TENDON_SPLIT,
    tendon_reference_matrices,
)
from drake_vmc.station.scenario import (
    PrimitiveSpec,
    ValidationConfig,
    ValidationScenario,
)
from drake_vmc.station.station import build_station
from drake_vmc.station.trial import run_trial

FF1, FF2 = HAND_JOINT_NAMES.index("rh_FFJ1"), HAND_JOINT_NAMES.index("rh_FFJ2")


def _desired(G_r, G_q, r, q):
    return G_r @ r + G_q @ q


def test_tendon_split_by_hand():
    """Free, the pair settles at J0/2 each (the fixed point of the split);
    with J2 stopped at 0 the distal is driven to s·J0; the other joints
    follow their references."""
    names = list(HAND_JOINT_NAMES)
    s = TENDON_SPLIT
    G_r, G_q = tendon_reference_matrices(names, s)
    r = np.zeros(24)
    r[FF1] = r[FF2] = 0.6  # J0 = 1.2
    r[0] = 0.1
    q = np.zeros(24)
    for _ in range(60):  # each joint on its desired position, in turn
        q = _desired(G_r, G_q, r, q)
    np.testing.assert_allclose(q[[FF1, FF2]], [0.6, 0.6], atol=1e-9)
    assert q[0] == pytest.approx(0.1)
    q = np.zeros(24)
    np.testing.assert_allclose(_desired(G_r, G_q, r, q)[FF1], s * 1.2)
    with pytest.raises(ValueError, match="finger_coupling"):
        ValidationConfig(finger_coupling="elastic")


def test_tendon_station_drives_the_pair_through_the_split():
    """The station's hand (24 joints, each actuated) is commanded the
    split's desired positions from its measured joints, at half the pair's
    gain and torque each."""
    scenario = ValidationScenario(
        primitive=PrimitiveSpec(kind="cylinder", radius=0.025, length=0.12),
        hand_reference="input_port",
        validation=ValidationConfig(finger_coupling="tendon"),
    )
    station = build_station(scenario)
    plant, hand, dut = station.plant, station.hand, station.diagram
    assert plant.num_actuated_dofs(hand) == 24
    ctx = dut.CreateDefaultContext()
    r = np.zeros(24)
    r[FF1] = r[FF2] = 0.6
    dut.GetInputPort("hand_position_reference").FixValue(ctx, r)
    pctx = plant.GetMyMutableContextFromRoot(ctx)
    q = plant.GetPositions(pctx, hand)
    q[FF2] = 0.3
    plant.SetPositions(pctx, hand, q)
    desired = plant.get_desired_state_input_port(hand).Eval(pctx)
    actuators = [
        plant.get_joint_actuator(a) for a in plant.GetJointActuatorIndices(hand)
    ]
    q_d = {
        a.joint().name(): x
        for a, x in zip(actuators, desired[: len(actuators)], strict=True)
    }
    s = TENDON_SPLIT
    assert q_d["rh_FFJ1"] == pytest.approx(s * 1.2 + (1 - 2 * s) * 0.3)
    assert q_d["rh_FFJ2"] == pytest.approx(s * 1.2 + (1 - 2 * s) * q[FF1])
    limit = {a.joint().name(): a.effort_limit() for a in actuators}
    v = scenario.validation
    assert limit["rh_FFJ1"] == pytest.approx(0.5 * v.finger_effort)
    assert limit["rh_FFJ2"] == pytest.approx(0.5 * v.finger_effort)
    assert limit["rh_FFJ3"] == pytest.approx(v.finger_effort)
    # Bent together, the pair is as stiff as the rigid pair's actuator:
    # each joint's gain k with 2 k (2 s) = kp.
    kp = {a.joint().name(): a.get_controller_gains().p for a in actuators}
    assert 2 * kp["rh_FFJ1"] * 2 * s == pytest.approx(v.finger_kp)
    assert kp["rh_FFJ3"] == pytest.approx(v.finger_kp)


@pytest.mark.slow
def test_the_tendon_lets_the_distal_curl_round_the_object():
    """Closing on the default cylinder, a rigid pair keeps J1 = J2; with the
    tendon, the middle phalanges stop on the cylinder and the distal ones
    curl on past them (J1 > J2 on some finger)."""
    curl = {}
    for coupling in ("rigid", "tendon"):
        scenario = ValidationScenario(
            validation=ValidationConfig(finger_coupling=coupling)
        )
        station = build_station(scenario)
        sim = Simulator(station.diagram)
        sim.AdvanceTo(station.phases.lift)
        plant = station.plant
        q = plant.GetPositions(
            plant.GetMyContextFromRoot(sim.get_context()), station.hand
        )
        curl[coupling] = max(
            q[HAND_JOINT_NAMES.index(f"rh_{f}J1")]
            - q[HAND_JOINT_NAMES.index(f"rh_{f}J2")]
            for f in ("FF", "MF", "RF", "LF")
        )
    print(curl)
    assert abs(curl["rigid"]) < 1e-3
    assert curl["tendon"] > 0.1


@pytest.mark.slow
def test_tendon_hand_holds_the_default_cylinder():
    out = run_trial(
        ValidationScenario(validation=ValidationConfig(finger_coupling="tendon"))
    )
    assert out.success, out.reason
    assert out.slip < 0.01


def test_experiments_carry_the_hand_options():
    """A spec's hand options reach every trial and its record (and only
    when they are not the defaults, so older records compare equal)."""
    from drake_vmc.experiments.specs import ExperimentSpec, resolve_spec, trials

    spec = ExperimentSpec.load(resolve_spec("e2_pose_tendon_tactile", quick=True))
    todo = trials(spec)
    assert todo and all(t.finger_coupling == "tendon" for t in todo)
    assert all(t.hand_reference == "online_tactile" for t in todo)
    assert todo[0].to_dict()["finger_coupling"] == "tendon"
    plain = trials(ExperimentSpec.load(resolve_spec("e2_pose", quick=True)))
    assert "finger_coupling" not in plain[0].to_dict()
    with pytest.raises(ValueError, match="finger_coupling"):
        ExperimentSpec(kind="size", finger_coupling="loose")
    with pytest.raises(ValueError, match="hand_reference"):
        ExperimentSpec(kind="size", hand_reference="input_port")
