"""The parts of the validation plant: its configuration, the real object,
the welded fixtures and floor, the robot's gains and contact filters.

Frames (the package key): W world, O the real object, S a support piece.
"""

from __future__ import annotations

import numpy as np
from pydrake.geometry import (
    AddCompliantHydroelasticProperties,
    AddContactMaterial,
    AddRigidHydroelasticProperties,
    Box,
    CollisionFilterDeclaration,
    GeometryId,
    GeometrySet,
    ProximityProperties,
)
from pydrake.geometry import Sphere as SphereShape
from pydrake.math import RigidTransform
from pydrake.multibody.plant import (
    CoulombFriction,
    MultibodyPlant,
    MultibodyPlantConfig,
)
from pydrake.multibody.tree import JointActuatorIndex, PdControllerGains

from drake_vmc.common.primitives import Primitive
from drake_vmc.common.robots import COUPLED_JOINTS, TENDON_SPLIT
from drake_vmc.station.real_objects import ObjectModel, make_object_model
from drake_vmc.station.scenario import ValidationConfig, ValidationScenario


def add_support(
    plant: MultibodyPlant, pieces, config: ValidationConfig
) -> set[GeometryId]:
    """Welds the support pieces and the floor, compliant hydroelastic against
    the rigid object (a compliant box is meshed coarsely whatever its size,
    so the 6 m floor costs no more than the table)."""

    def props_for(resolution: float) -> ProximityProperties:
        props = ProximityProperties()
        AddCompliantHydroelasticProperties(resolution, config.support_modulus, props)
        AddContactMaterial(
            dissipation=5.0, friction=CoulombFriction(0.5, 0.5), properties=props
        )
        return props

    sprops = props_for(0.02)
    ids = set()
    for k, (sup_shape, X_WS) in enumerate(pieces):
        # The cradle's small spheres need a mesh finer than their size.
        piece_props = (
            props_for(0.5 * sup_shape.radius())
            if isinstance(sup_shape, SphereShape)
            else sprops
        )
        ids.add(
            plant.RegisterCollisionGeometry(
                plant.world_body(), X_WS, sup_shape, f"support_{k}", piece_props
            )
        )
        plant.RegisterVisualGeometry(
            plant.world_body(),
            X_WS,
            sup_shape,
            f"support_visual_{k}",
            np.array([0.55, 0.45, 0.35, 1.0]),
        )
    # The floor, so that a dropped object comes to rest (the UR10e base is
    # on it at z = 0): a box, not a half-space (Drake warns on those), 1 m
    # thick (a falling 1 cm box passed through a 10 cm one).
    ids.add(
        plant.RegisterCollisionGeometry(
            plant.world_body(),
            RigidTransform([0, 0, -0.5]),
            Box(6.0, 6.0, 1.0),
            "ground",
            sprops,
        )
    )
    return ids


def plant_config(config: ValidationConfig) -> MultibodyPlantConfig:
    """The validation plant: discrete at ``config.time_step``, SAP,
    hydroelastic contact (point contact where a pair has no compliant
    side)."""
    return MultibodyPlantConfig(
        time_step=config.time_step,
        discrete_contact_approximation="sap",
        contact_model="hydroelastic_with_fallback",
    )


def object_model(scenario: ValidationScenario, primitive: Primitive) -> ObjectModel:
    """The scenario's real object (``primitive`` when it is "primitive")."""
    return make_object_model(
        scenario.object.make(primitive),
        density=scenario.validation.object_density,
        mass=scenario.object.mass,
    )


def add_object(plant: MultibodyPlant, model: ObjectModel, config: ValidationConfig):
    """Adds the real object, body "object", and returns its body."""
    body = plant.AddRigidBody("object", plant.AddModelInstance("object"), model.inertia)
    props = ProximityProperties()
    # The object is rigid (a 3D-printed part is stiffer than the finger
    # pads by three orders of magnitude), its support compliant.
    AddRigidHydroelasticProperties(model.resolution, props)
    AddContactMaterial(
        dissipation=config.object_dissipation,
        friction=CoulombFriction(config.object_friction, config.object_friction),
        properties=props,
    )
    shape = model.shape
    plant.RegisterCollisionGeometry(body, RigidTransform(), shape, "object", props)
    plant.RegisterVisualGeometry(
        body, RigidTransform(), shape, "object_visual", np.array([0.9, 0.55, 0.1, 1.0])
    )
    return body


def filter_arm_contacts(plant, scene_graph, arm, hand) -> None:
    """Excludes the arm's contacts with itself and with the hand it carries:
    the UR10e follows a path planned clear of them, and its own controller
    keeps it so; their contact pairs only cost time, with the same
    verdicts and slips. The arm's contacts with
    the support (checked along the path) and the object stay."""
    geoms = lambda m: GeometrySet(  # noqa: E731
        [
            g
            for b in plant.GetBodyIndices(m)
            for g in plant.GetCollisionGeometriesForBody(plant.get_body(b))
        ]
    )
    manager = scene_graph.collision_filter_manager()
    manager.Apply(CollisionFilterDeclaration().ExcludeWithin(geoms(arm)))
    manager.Apply(CollisionFilterDeclaration().ExcludeBetween(geoms(arm), geoms(hand)))


_PAIRED = {j for pair in COUPLED_JOINTS for j in pair}


def set_gains(plant, arm, config: ValidationConfig) -> None:
    # Iterate over every actuator explicitly: before Finalize(),
    # GetJointActuatorIndices(model) is empty and gains set through it are
    # silently skipped (measured with drake 1.58).
    for i in range(plant.num_actuators()):
        a = plant.get_mutable_joint_actuator(JointActuatorIndex(i))
        name = a.joint().name()
        if a.model_instance() == arm:
            a.set_controller_gains(PdControllerGains(p=config.arm_kp, d=config.arm_kd))
        elif name.startswith("rh_WR"):
            a.set_controller_gains(
                PdControllerGains(p=config.wrist_kp, d=config.wrist_kd)
            )
        else:
            # A tendon-coupled J1 and J2 share their pair's gain and torque:
            # bent together the pair is as stiff as the rigid pair's one
            # actuator (each joint's gain k, split s: 2·k·2s = kp) and as
            # strong (half the torque each); they differ only in how the
            # pair bends.
            tendon = config.finger_coupling == "tendon" and name in _PAIRED
            gain = 1.0 / (4.0 * TENDON_SPLIT) if tendon else 1.0
            a.set_controller_gains(
                PdControllerGains(p=gain * config.finger_kp, d=gain * config.finger_kd)
            )
            a.set_effort_limit((0.5 if tendon else 1.0) * config.finger_effort)
