"""Whether the arm reaches a grasp: the arm's IK (``setup.resolve_station``)
and its approach's clearance from the support, measured on a plant of the
robot and the fixture alone (``check_reach``), as the station measures it
on its own plant (``station.check_approach``).

A grasp choice asks this of each candidate it would try, and tries one:
assembling a whole station for each (the object, the hand's references, the
contact sensor) costs several times the measurement.

Frames (the package key): W world, H the hand base.
"""

from __future__ import annotations

import numpy as np
from pydrake.geometry import GeometryId
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlant
from pydrake.systems.framework import DiagramBuilder

from drake_vmc.common.robots import AddUr10eWithHand, coupled_reference
from drake_vmc.station.arm_ik import UnreachableError
from drake_vmc.station.plant_parts import add_support, filter_arm_contacts, plant_config
from drake_vmc.station.scenario import ONLINE_REFERENCES, ValidationScenario
from drake_vmc.station.setup import StationSetup, resolve_station
from drake_vmc.vmc.closure_replay import replay_start
from drake_vmc.vmc.placement import preshape_vector
from drake_vmc.vmc.plan import GraspPlan

# m; pairs farther apart than this are not reported (only the least
# distance matters, and it is checked against a few millimetres).
REACH = 0.05


def robot_geometries(plant: MultibodyPlant, *models) -> set[GeometryId]:
    """The collision geometries of the bodies of ``models``."""
    return {
        g
        for model in models
        for b in plant.GetBodyIndices(model)
        for g in plant.GetCollisionGeometriesForBody(plant.get_body(b))
    }


def path_times(phases) -> np.ndarray:
    """When the path's clearance is sampled: every 1/20 of the approach and
    every 1/5 of the lift."""
    return np.concatenate(
        [
            np.linspace(phases.approach, phases.close, 21),
            np.linspace(phases.lift, phases.hold, 6),
        ]
    )


def support_clearance(
    plant, plant_context, arm, robot, support_ids, arm_trajectory, phases
) -> float:
    """The least signed distance (m, at most REACH) between the ``robot``'s
    geometries and the support's along the arm's path (``path_times``),
    the arm set to ``arm_trajectory`` in ``plant_context``."""
    clearance = REACH
    for t in path_times(phases):
        plant.SetPositions(plant_context, arm, arm_trajectory.q_at(t))
        query = plant.get_geometry_query_input_port().Eval(plant_context)
        for pair in query.ComputeSignedDistancePairwiseClosestPoints(REACH):
            a, b = pair.id_A, pair.id_B
            if (a in robot and b in support_ids) or (b in robot and a in support_ids):
                clearance = min(clearance, pair.distance)
    return float(clearance)


def raise_if_too_close(clearance: float, support_clearance: float) -> None:
    """Raises ``arm_ik.UnreachableError`` when the path comes closer to the
    support than ``support_clearance``."""
    if clearance < support_clearance:
        raise UnreachableError(
            f"the approach path comes {clearance * 1e3:.1f} mm from the support "
            f"(support_clearance {support_clearance * 1e3:.1f} mm): "
            "change the approach direction or the support"
        )


def hand_start(setup: StationSetup) -> np.ndarray:
    """The hand's first references (24, Shadow order), as the station
    starts it: the preshape when it streams them (an input port, the
    online planner), else the replayed plan's first sample."""
    scenario, grasp = setup.scenario, setup.grasp
    if scenario.hand_reference == "input_port" or (
        scenario.hand_reference in ONLINE_REFERENCES
    ):
        return preshape_vector(grasp.params)
    return replay_start(grasp.plan, scenario.validation.free_wrist)


def reach_clearance(setup: StationSetup) -> float:
    """The least signed distance (m, at most REACH) between the robot and
    the support along the arm's path of ``setup``, on a plant of the arm,
    the hand and the fixture: the same geometry, poses and samples as the
    station's own measurement (``station.approach_geometry``), without the
    object and the systems a trial needs."""
    config = setup.scenario.validation
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlant(plant_config(config), builder)
    arm, hand = AddUr10eWithHand(plant, coupled=config.finger_coupling == "rigid")
    support_ids = add_support(plant, setup.placement.support_pieces, config)
    plant.Finalize()
    filter_arm_contacts(plant, scene_graph, arm, hand)
    plant.SetDefaultPositions(hand, coupled_reference(hand_start(setup)))
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    arm_trajectory = setup.arm.trajectory(
        setup.phases, stop_force=config.approach_stop_force, period=config.time_step
    )
    return support_clearance(
        plant,
        plant.GetMyMutableContextFromRoot(context),
        arm,
        robot_geometries(plant, arm, hand),
        set(support_ids),
        arm_trajectory,
        setup.phases,
    )


def check_reach(
    scenario: ValidationScenario, plan: GraspPlan | None = None
) -> StationSetup:
    """``scenario`` resolved (``setup.resolve_station``, with ``plan``) and
    its ``reach_clearance`` checked against ``support_clearance``. Raises
    ``arm_ik.UnreachableError`` where ``station.build_station`` does."""
    setup = resolve_station(scenario, plan)
    clearance = reach_clearance(setup)
    raise_if_too_close(clearance, scenario.validation.support_clearance)
    return setup
