"""Whether a presentation stands: the object on its fixture, no robot near,
simulated for a moment on the trial's own plant step."""

from __future__ import annotations

import collections

import numpy as np
from pydrake.multibody.plant import AddMultibodyPlant
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from drake_vmc.common.primitives import Primitive
from drake_vmc.station.fixtures import Table
from drake_vmc.station.object_placement import place_object
from drake_vmc.station.plant_parts import (
    add_object,
    add_support,
    object_model,
    plant_config,
)
from drake_vmc.station.scenario import ValidationScenario
from drake_vmc.vmc.placement import default_X_PH


def resting_motion(
    scenario: ValidationScenario, primitive: Primitive, duration: float = 0.3
) -> tuple[float, float]:
    """(turn in deg, drop in m) of the scenario's object after ``duration``
    s on its support with no robot near it: whether the presentation stands
    (an object on edge on a narrow pedestal may topple, a lumpy one roll off
    its cradle, before the hand arrives). The object and the support are
    those ``build_station`` makes for ``primitive`` planned with the
    scenario's grasp and parameters, on the same plant step."""
    return resting_motions(scenario, primitive, (duration,))[0]


def resting_motions(
    scenario: ValidationScenario,
    primitive: Primitive,
    times,
    stop_turn: float | None = None,
) -> list[tuple[float, float]]:
    """``resting_motion`` at each of ``times`` (s, increasing), from one
    simulation (kept for an object on a plain table: ``_on_table_key``).
    With ``stop_turn`` (deg) the simulation stops at the first time the
    object has turned that far, and the list ends there: what has toppled
    does not stand up again."""
    config = scenario.validation
    g = scenario.make_grasp_type()
    X_PH = default_X_PH(primitive, g, scenario.make_params())
    model = object_model(scenario, primitive)
    placed = place_object(scenario, primitive, g, X_PH, model.shape)
    key = _on_table_key(config, model, placed, times, stop_turn)
    if key is not None and key in _ON_TABLE:
        _ON_TABLE.move_to_end(key)
        return list(_ON_TABLE[key])
    out = _simulated(config, model, placed, times, stop_turn)
    if key is not None:
        _ON_TABLE[key] = tuple(out)
        if len(_ON_TABLE) > _ON_TABLE_SIZE:
            _ON_TABLE.popitem(last=False)
    return out


# The motions of objects set down on a plain table, kept by what decides
# them (``_on_table_key``).
_ON_TABLE: collections.OrderedDict = collections.OrderedDict()
_ON_TABLE_SIZE = 256


def _on_table_key(config, model, placed, times, stop_turn) -> tuple | None:
    """What decides the motion of an object set down on a plain table (None
    on any other fixture): the object, the plant, which way is up in the
    object's frame, its height above the top, the times and where it stops.

    A table top is a plane wide beyond the object's footprint, so an object
    turned about the vertical or moved across the top moves as it did, turned
    or moved with it: whether it stands is the same, and the standing
    wrap's quarter turns of one rest need one settle, not four. (The table's
    contact mesh does not turn with the object, so the path of a fall
    differs by the numerics; one that stands turns a tenth of a degree
    either way.)"""
    if not isinstance(placed.fixture, Table):
        return None
    R_WO = placed.X_WO.rotation().matrix()
    up_O = np.round(R_WO[2, :], 9) + 0.0  # (+ 0.0: no negative zero)
    height = round(float(placed.X_WO.translation()[2] - placed.support_top), 9)
    inertia = np.round(model.inertia.CopyToFullMatrix6(), 12) + 0.0
    return (
        repr(model.shape),
        model.mass,
        model.resolution,
        inertia.tobytes(),
        repr(config),
        up_O.tobytes(),
        height,
        tuple(times),
        stop_turn,
    )


def _simulated(
    config, model, placed, times, stop_turn=None
) -> list[tuple[float, float]]:
    """``resting_motions`` of the object ``model`` placed as ``placed``."""
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlant(plant_config(config), builder)
    body = add_object(plant, model, config)
    add_support(plant, placed.support_pieces, config)
    plant.Finalize()
    plant.SetDefaultFloatingBaseBodyPose(body, placed.X_WO)
    simulator = Simulator(builder.Build())
    out = []
    for t in times:
        simulator.AdvanceTo(t)
        X_WO = plant.EvalBodyPoseInWorld(
            plant.GetMyContextFromRoot(simulator.get_context()), body
        )
        R = placed.X_WO.rotation().inverse() @ X_WO.rotation()
        drop = placed.X_WO.translation()[2] - X_WO.translation()[2]
        out.append((float(np.degrees(R.ToAngleAxis().angle())), float(drop)))
        if stop_turn is not None and out[-1][0] >= stop_turn:
            break
    return out


def resting_turn(
    scenario: ValidationScenario, primitive: Primitive, duration: float = 0.3
) -> float:
    """How far (deg) the scenario's object turns (``resting_motion``)."""
    return resting_motion(scenario, primitive, duration)[0]
