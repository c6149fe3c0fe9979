"""The physical approach: pre-grasp, straight guarded Cartesian path, lift
from wherever the approach stopped, clearance from the support."""

import dataclasses

import numpy as np
import pytest

from drake_vmc.common.primitives import Sphere, planning_primitives
from drake_vmc.station.arm_ik import UnreachableError
from drake_vmc.station.arm_motion import (
    GuardedArmTrajectory,
    TrialPhases,
    smooth_fraction,
)
from drake_vmc.station.object_placement import approach_direction_H
from drake_vmc.station.scenario import (
    ObjectSpec,
    PrimitiveSpec,
    ValidationConfig,
    ValidationScenario,
)
from drake_vmc.station.station import build_station
from drake_vmc.station.trial import run_trial

PLANNING = planning_primitives()


def _scenario(prim, **validation) -> ValidationScenario:
    return ValidationScenario(
        primitive=PrimitiveSpec.of(prim),
        hand_reference="input_port",
        validation=ValidationConfig(**validation),
    )


def _hand_base_along(station, times, s_stop=1.0):
    """p_WH of the commanded arm postures at ``times`` (forward kinematics)."""
    plant = station.plant
    arm = station.diagram.GetSubsystemByName("arm_trajectory")
    ctx = plant.CreateDefaultContext()
    frame = plant.GetFrameByName("rh_forearm")
    out = []
    for t in times:
        plant.SetPositions(ctx, station.arm, arm.q_at(t, s_stop))
        out.append(frame.CalcPoseInWorld(ctx))
    return out


@pytest.mark.parametrize("name", ["cylinder_2.5", "sphere_3.75", "box_1.25"])
def test_pregrasp_is_backed_off_and_the_path_is_straight(name):
    """The hand starts approach_distance back along the grasp's approach
    direction and moves to the grasp pose along a straight line (within 1
    mm), keeping its orientation (within 0.1°)."""
    station = build_station(_scenario(PLANNING[name]))
    cfg = ValidationConfig()
    d_W = station.X_WH.rotation().matrix() @ approach_direction_H(
        station.grasp_type, cfg
    )
    p_pre = station.X_WH.translation() - cfg.approach_distance * d_W
    np.testing.assert_allclose(station.X_WH_pregrasp.translation(), p_pre, atol=1e-9)
    ph = station.phases
    times = np.linspace(ph.approach, ph.close, 61)
    p0, p1 = p_pre, station.X_WH.translation()
    for X in _hand_base_along(station, times):
        p = X.translation()
        s = np.clip((p - p0) @ (p1 - p0) / np.sum((p1 - p0) ** 2), 0, 1)
        assert np.linalg.norm(p - (p0 + s * (p1 - p0))) < 1e-3
        R = X.rotation().inverse() @ station.X_WH.rotation()
        assert np.degrees(R.ToAngleAxis().angle()) < 0.1
    assert _hand_base_along(station, [ph.close])[0].IsNearlyEqualTo(station.X_WH, 2e-4)


@pytest.mark.parametrize("s_stop", [0.3, 0.7, 0.92, 1.0])
def test_lift_rises_lift_height_from_wherever_the_approach_stopped(s_stop):
    station = build_station(_scenario(PLANNING["sphere_3.75"]))
    ph = station.phases
    a, b = _hand_base_along(station, [ph.lift, ph.end], s_stop)
    d = b.translation() - a.translation()
    assert d[2] == pytest.approx(ValidationConfig().lift_height, abs=5e-4)
    assert np.linalg.norm(d[:2]) < 2e-3


@pytest.mark.parametrize("name", list(PLANNING))
def test_approach_and_lift_never_touch_the_support(name):
    """Signed distance between every robot geometry and the support (and
    floor) along the approach and the lift, sampled every 3 mm of path: > 0
    (and the station's own check agrees)."""
    station = build_station(_scenario(PLANNING[name]))
    plant, ph = station.plant, station.phases
    arm = station.diagram.GetSubsystemByName("arm_trajectory")
    ctx = station.diagram.CreateDefaultContext()
    pctx = plant.GetMyMutableContextFromRoot(ctx)
    robot = {
        g
        for m in (station.arm, station.hand)
        for b in plant.GetBodyIndices(m)
        for g in plant.GetCollisionGeometriesForBody(plant.get_body(b))
    }
    least = np.inf
    times = np.concatenate(
        [np.linspace(ph.approach, ph.close, 41), np.linspace(ph.lift, ph.hold, 34)]
    )
    for t in times:
        plant.SetPositions(pctx, station.arm, arm.q_at(t))
        query = plant.get_geometry_query_input_port().Eval(pctx)
        for pair in query.ComputeSignedDistancePairwiseClosestPoints(0.1):
            ids = {pair.id_A, pair.id_B}
            if ids & robot and ids & station.support_ids:
                least = min(least, pair.distance)
    assert least > 0.0
    assert station.approach_clearance > 0.0
    assert abs(min(least, 0.05) - station.approach_clearance) < 3e-3


def test_path_too_close_to_the_support_is_unreachable():
    """A clearance the path cannot keep (30 cm from the table) is refused
    before simulating: 'unreachable' with the measured distance."""
    scenario = dataclasses.replace(
        _scenario(PLANNING["cylinder_2.5"]), hand_reference="plan"
    )
    scenario.validation.support_clearance = 0.3
    out = run_trial(scenario)
    assert (out.success, out.reason) == (False, "unreachable")
    assert "from the support" in out.detail and out.sim_time == 0.0
    with pytest.raises(UnreachableError, match="support_clearance"):
        build_station(scenario)


def test_guard_freezes_the_path_at_first_contact():
    """GuardedArmTrajectory alone: with no contact it follows the path to
    its end; a hand force above stop_force during the approach freezes the
    path fraction reached, and the lift starts from there."""
    from pydrake.systems.analysis import Simulator

    phases = TrialPhases(approach=0.2, close=1.2, lift=2.0, hold=3.0, end=3.5)
    s = smooth_fraction(np.linspace(0, 1, 5))
    q_path = [np.full(6, v) for v in s]  # joint i = path fraction
    q_lift = [np.full(6, v) + 1.0 for v in (0.0, 1.0)]

    def run(force_at):
        sys = GuardedArmTrajectory(
            q_path, s, q_lift, np.array([0.0, 1.0]), phases, stop_force=2.0, period=0.01
        )
        sim = Simulator(sys)
        ctx = sim.get_mutable_context()
        port = sys.get_object_contact_input_port()
        port.FixValue(ctx, [0.0, 0.0, 0.0])
        sim.AdvanceTo(force_at)
        port.FixValue(ctx, [5.0, 1.0, 0.0])
        sim.AdvanceTo(phases.lift - 0.01)
        q_before_lift = sys.get_arm_desired_state_output_port().Eval(ctx)[:6].copy()
        sim.AdvanceTo(phases.end)
        q_end = sys.get_arm_desired_state_output_port().Eval(ctx)[:6].copy()
        return sys.stop_fraction(ctx), q_before_lift, q_end

    s_stop, q_stop, q_end = run(force_at=0.7)  # halfway through the approach
    expected = float(smooth_fraction((0.7 - 0.2) / 1.0))
    assert s_stop == pytest.approx(expected, abs=0.02)
    np.testing.assert_allclose(q_stop, s_stop, atol=1e-6)
    np.testing.assert_allclose(q_end, s_stop + 1.0, atol=1e-6)
    s_stop, q_stop, _ = run(force_at=1.5)  # touched only after the approach
    assert s_stop == 1.0
    np.testing.assert_allclose(q_stop, 1.0, atol=1e-9)


def test_a_larger_ball_stops_the_approach_short():
    """A 4.5 cm ball where the plan expects 3.75 cm: the palm meets it before
    the grasp pose and the guarded approach stops there (it would press the
    ball into its post by the 7.5 mm the radii differ)."""
    scenario = ValidationScenario(
        primitive=PrimitiveSpec.of(Sphere(radius=0.0375)),
        object=ObjectSpec(kind="sphere", radius=0.045),
    )
    station = build_station(scenario)
    from pydrake.systems.analysis import Simulator

    sim = Simulator(station.diagram)
    sim.AdvanceTo(station.phases.close)
    arm = station.diagram.GetSubsystemByName("arm_trajectory")
    s_stop = arm.stop_fraction(arm.GetMyContextFromRoot(sim.get_context()))
    assert 0.8 < s_stop < 1.0
    assert station.approach_overlap > 0.005


def test_guard_ignores_a_one_step_spike():
    """The guard reads the hand force low-pass filtered (20 ms): a 2.55 N
    spike for one 7.5 ms step, as a pushed object's impact gives at that
    step, does not stop the approach; the same force held does."""
    from pydrake.systems.analysis import Simulator

    phases = TrialPhases(approach=0.2, close=1.2, lift=2.0, hold=3.0, end=3.5)
    s = smooth_fraction(np.linspace(0, 1, 5))
    q_path = [np.full(6, v) for v in s]
    q_lift = [np.full(6, v) + 1.0 for v in (0.0, 1.0)]

    def stop_after(duration):
        h = 0.0075
        sys = GuardedArmTrajectory(
            q_path, s, q_lift, np.array([0.0, 1.0]), phases, stop_force=2.0, period=h
        )
        sim = Simulator(sys)
        ctx = sim.get_mutable_context()
        port = sys.get_object_contact_input_port()
        port.FixValue(ctx, [0.0, 0.0, 0.0])
        sim.AdvanceTo(0.7)
        port.FixValue(ctx, [2.55, 1.0, 0.0])
        sim.AdvanceTo(0.7 + duration)
        port.FixValue(ctx, [0.3, 1.0, 0.0])
        sim.AdvanceTo(phases.close)
        return sys.stop_fraction(ctx)

    assert stop_after(0.0075) == 1.0
    assert stop_after(0.2) < 1.0
