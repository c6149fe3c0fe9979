"""The validation station as users compose it: a scenario (YAML), a Diagram
whose default context is ready, user diagrams, plan files, online stopping."""

import dataclasses

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from drake_vmc.common.grasps import GraspParams, GraspType
from drake_vmc.common.primitives import Cylinder, FlatBox, Sphere
from drake_vmc.station.arm_ik import UnreachableError
from drake_vmc.station.reach import REACH, check_reach, reach_clearance
from drake_vmc.station.scenario import (
    PrimitiveSpec,
    SupportSpec,
    ValidationScenario,
    default_scenario,
    default_scenario_path,
    load_scenario,
)
from drake_vmc.station.setup import resolve_station
from drake_vmc.station.station import MakeValidationStation, build_station
from drake_vmc.station.trial import grasp_scenario, run_trial
from drake_vmc.vmc.plan import GraspPlan, primitive_to_dict
from drake_vmc.vmc.planner import MakeGraspPlanner
from drake_vmc.vmc.planning import plan_grasp


def _object_height(diagram, context) -> float:
    plant = diagram.GetSubsystemByName("plant")
    pctx = plant.GetMyContextFromRoot(context)
    return plant.EvalBodyPoseInWorld(pctx, plant.GetBodyByName("object")).translation()[
        2
    ]


def test_default_scenario_is_shipped_and_loads():
    assert default_scenario_path().is_file()
    s = default_scenario()
    prim = s.primitive.make()
    assert isinstance(prim, Cylinder) and (prim.radius, prim.length) == (0.025, 0.12)
    assert s.make_params() == GraspParams.default(GraspType.MEDIUM_WRAP)
    assert s.object.get_X_PO().IsExactlyIdentity()


def test_user_diagram_planner_into_station():
    """A user diagram: MakeGraspPlanner's references streamed into
    MakeValidationStation(scenario) through its input port, simulated with
    no setup beyond the scenario: the object is lifted by the arm's 10 cm."""
    scenario = ValidationScenario(
        primitive=PrimitiveSpec(kind="cylinder", radius=0.025, length=0.12),
        hand_reference="input_port",
    )
    scenario.validation.close_time = 5.0  # the closure lasts 3.9 s
    builder = DiagramBuilder()
    planner = builder.AddNamedSystem(
        "planner", MakeGraspPlanner(scenario.make_primitive())
    )
    station = builder.AddNamedSystem("station", MakeValidationStation(scenario))
    builder.Connect(
        planner.GetOutputPort("hand_position_reference"),
        station.GetInputPort("hand_position_reference"),
    )
    diagram = builder.Build()
    simulator = Simulator(diagram)
    ctx = simulator.get_mutable_context()
    z0 = _object_height(station, ctx)
    v = scenario.validation
    simulator.AdvanceTo(
        v.settle_time + v.approach_time + v.close_time + v.lift_time + 1.0
    )
    assert _object_height(station, ctx) - z0 > 0.09


def test_station_default_context_runs_the_default_trial():
    """Simulator(MakeValidationStation()).AdvanceTo(t) just works: the
    default scenario's cylinder rises with the hand."""
    station = MakeValidationStation()
    simulator = Simulator(station)
    ctx = simulator.get_mutable_context()
    z0 = _object_height(station, ctx)
    simulator.AdvanceTo(5.0)  # settle, approach, close, lift (ends at 4.15 s), hold
    assert _object_height(station, ctx) - z0 > 0.09


def test_plan_file_round_trip_and_scenario(tmp_path, middle_plans, middle_outcomes):
    plan = middle_plans["lateral_pinch"]
    path = plan.save(tmp_path / "pinch.npz")
    loaded = GraspPlan.load(path)
    assert loaded.params == plan.params and loaded.grasp_type is plan.grasp_type
    assert primitive_to_dict(loaded.primitive) == primitive_to_dict(plan.primitive)
    assert loaded.X_PH.IsExactlyEqualTo(plan.X_PH)
    np.testing.assert_array_equal(loaded.q_final, plan.q_final)
    t = plan.q_trajectory.get_segment_times()
    for s in (t[0], t[len(t) // 2], t[-1]):
        np.testing.assert_array_equal(
            loaded.q_trajectory.value(s), plan.q_trajectory.value(s)
        )
    # A scenario that replays the file gives the same trial as the plan.
    text = (
        "primitive: {kind: box, radius: null, length: null, "
        "size: [0.025, 0.075, 0.075]}\n"
        f"hand_reference: plan_file\nplan_file: {path}\n"
    )
    (tmp_path / "s.yaml").write_text(text)
    out = run_trial(load_scenario(tmp_path / "s.yaml"))
    ref = middle_outcomes["lateral_pinch"]
    assert (out.reason, out.slip) == (ref.reason, ref.slip)


def test_bad_plan_file(tmp_path):
    bad = tmp_path / "bad.npz"
    np.savez(bad, q=np.zeros(3))
    with pytest.raises(ValueError, match="not a drake_vmc plan"):
        GraspPlan.load(bad)


def test_online_planner_divergence_is_a_diverged_outcome():
    """Online, a virtual mechanism that diverges stops the trial through the
    Simulator monitor: a 'diverged' outcome naming the planner and joint."""
    params = GraspParams.default(GraspType.MEDIUM_WRAP).replace(k0=1e7)
    scenario = ValidationScenario(params=params, hand_reference="online")
    scenario = dataclasses.replace(scenario)
    out = run_trial(scenario)
    assert (out.success, out.reason) == (False, "diverged")
    assert "online planner: virtual hand diverged" in out.detail
    assert "velocity of rh_" in out.detail
    # The virtual hand starts when the approach ends and diverges within its
    # first second.
    cfg = scenario.validation
    t_close = cfg.settle_time + cfg.approach_time
    assert t_close <= out.sim_time < t_close + 1.0


def test_online_hand_holds_its_preshape_until_the_approach_ends():
    """Streamed references: the fingers stay in the preshape while the arm
    approaches, and close after."""
    from drake_vmc.station.station import build_station
    from drake_vmc.vmc.placement import preshape_vector

    scenario = ValidationScenario(hand_reference="online")
    station = build_station(scenario)
    sim = Simulator(station.diagram)
    ctx = sim.get_mutable_context()
    planner = station.diagram.GetSubsystemByName("planner")
    port = planner.GetOutputPort("hand_position_reference")
    q0 = preshape_vector(scenario.make_params())
    sim.AdvanceTo(station.phases.close - 0.05)
    q = port.Eval(planner.GetMyContextFromRoot(ctx))
    assert np.allclose(q, q0, atol=1e-9)
    sim.AdvanceTo(station.phases.close + 1.0)
    q = port.Eval(planner.GetMyContextFromRoot(ctx))
    assert np.abs(q - q0).max() > 0.3


def _reach(check) -> str:
    try:
        check()
    except UnreachableError as e:
        return str(e)
    return "ok"


@pytest.mark.parametrize(
    "shape, support, raised",
    [
        # On its table the wrap is raised clear of the support by the
        # clearance asked for, so a wider one moves the path as well.
        (Cylinder(radius=0.025, length=0.12), "auto", False),
        (Cylinder(radius=0.025, length=0.12), "lying", True),
        (Sphere(radius=0.04), "auto", True),
        (FlatBox(size=(0.02, 0.075, 0.075)), "auto", True),
    ],
)
def test_the_reach_check_measures_the_stations_clearance(shape, support, raised):
    """``reach.check_reach`` on a plant of the robot and the fixture alone:
    the same clearance as the assembled station's own check, and the same
    verdict with a support clearance just wider than the path's."""
    plan = plan_grasp(shape)
    scenario = grasp_scenario(plan, None, support=SupportSpec(kind=support))
    station = build_station(scenario, None, plan=plan)
    light = reach_clearance(resolve_station(scenario, plan))
    assert light == station.approach_clearance
    assert 0.0 < light < REACH
    config = dataclasses.replace(scenario.validation, support_clearance=light + 1e-4)
    wide = dataclasses.replace(scenario, validation=config)
    got = _reach(lambda: check_reach(wide, plan))
    assert got == _reach(lambda: build_station(wide, None, plan=plan))
    assert ("support_clearance" in got) == raised, got
