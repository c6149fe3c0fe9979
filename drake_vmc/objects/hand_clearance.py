"""The object's points against the hand's collision geometry.

``HandShapes`` holds the Shadow Hand's collision shapes (capsules, boxes and
the forearm's cylinder) on a kinematics-only MultibodyPlant; ``distances``
gives each point's signed distance to the hand at a hand pose X_PH and
joint positions q (negative: inside). The candidates' scoring uses it for
what the planner cannot see on the primitive: the object's own points that
protrude into the fingers where the plan closes them, or that the open
hand meets on its way in.

Frames (the package key): P the primitive, H the hand base, B a hand body,
G one collision geometry.
"""

from __future__ import annotations

import functools

import numpy as np
from pydrake.geometry import Box, Capsule, Cylinder, Role
from pydrake.math import RigidTransform
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph
from pydrake.systems.framework import DiagramBuilder

from drake_vmc.common.primitives import shape_sdf
from drake_vmc.common.robots import (
    HAND_JOINT_NAMES,
    AddShadowHand,
    joint_position_indices,
)

# The digits a collision geometry belongs to, by its body's name prefix.
DIGITS = ("ff", "mf", "rf", "lf", "th")
# Points along a capsule's axis that stand for it (``HandShapes.probes``):
# the pads' capsules are 7-27 mm long, so 5 points are at most 7 mm apart.
PROBES_PER_AXIS = 5


def digit_of(body_name: str) -> str:
    """ "ff", "mf", "rf", "lf", "th" or "palm" (the palm, the little finger's
    metacarpal, the wrist and the forearm)."""
    name = body_name.removeprefix("rh_")
    for d in DIGITS:
        if name.startswith(d) and not name.startswith("lfmetacarpal"):
            return d
    return "palm"


class HandShapes:
    """The hand's collision shapes, posable at (X_PH, q)."""

    def __init__(self):
        builder = DiagramBuilder()
        plant, scene_graph = AddMultibodyPlantSceneGraph(builder, 0.0)
        model = AddShadowHand(
            plant, coupled=False, X_WH=RigidTransform(), hydroelastic=False
        )
        plant.Finalize()
        self._diagram = builder.Build()
        self._plant = plant
        self._context = self._diagram.CreateDefaultContext()
        self._plant_context = plant.GetMyContextFromRoot(self._context)
        self._q_index = joint_position_indices(plant, model, HAND_JOINT_NAMES)
        inspector = scene_graph.model_inspector()
        self.geometries = []
        for gid in inspector.GetAllGeometryIds(Role.kProximity):
            body = plant.GetBodyFromFrameId(inspector.GetFrameId(gid))
            self.geometries.append(
                (
                    body,
                    digit_of(body.name()),
                    inspector.GetPoseInFrame(gid),
                    inspector.GetShape(gid),
                )
            )

    def _set_joints(self, q: np.ndarray) -> None:
        positions = np.zeros(self._plant.num_positions())
        positions[self._q_index] = q
        self._plant.SetPositions(self._plant_context, positions)

    def distances(
        self, p_PQ: np.ndarray, X_PH: RigidTransform, q: np.ndarray
    ) -> dict[str, np.ndarray]:
        """Per digit ("ff" … "th", "palm"), each point's signed distance (m)
        to that digit's geometry with the hand base at X_PH and joints q
        (24, Shadow order)."""
        self._set_joints(q)
        X_HP = X_PH.inverse()
        p_HQ = (X_HP.rotation().matrix() @ p_PQ.T).T + X_HP.translation()
        out: dict[str, np.ndarray] = {}
        for body, digit, X_BG, shape in self.geometries:
            X_HG = self._plant.EvalBodyPoseInWorld(self._plant_context, body) @ X_BG
            X_GH = X_HG.inverse()
            p_GQ = (X_GH.rotation().matrix() @ p_HQ.T).T + X_GH.translation()
            d = shape_sdf(shape, p_GQ)
            out[digit] = d if digit not in out else np.minimum(out[digit], d)
        return out

    def probes(
        self, X_PH: RigidTransform, q: np.ndarray
    ) -> list[tuple[str, np.ndarray, float]]:
        """Each geometry as (digit, points in P, radius): a capsule's axis
        sampled at PROBES_PER_AXIS points with its radius, a box's or a
        cylinder's centre with its smallest half-extent. A geometry is at
        least its radius deep in a body where a probe is that deep inside."""
        self._set_joints(q)
        out = []
        for body, digit, X_BG, shape in self.geometries:
            X_PG = (
                X_PH @ self._plant.EvalBodyPoseInWorld(self._plant_context, body) @ X_BG
            )
            if isinstance(shape, Capsule):
                z = np.linspace(-0.5, 0.5, PROBES_PER_AXIS) * shape.length()
                p_G = np.column_stack([np.zeros((len(z), 2)), z])
                r = shape.radius()
            elif isinstance(shape, Box):
                p_G = np.zeros((1, 3))
                r = 0.5 * min(shape.width(), shape.depth(), shape.height())
            elif isinstance(shape, Cylinder):
                p_G = np.zeros((1, 3))
                r = min(shape.radius(), 0.5 * shape.length())
            else:
                p_G, r = np.zeros((1, 3)), shape.radius()
            p_P = (X_PG.rotation().matrix() @ p_G.T).T + X_PG.translation()
            out.append((digit, p_P, float(r)))
        return out


@functools.lru_cache(maxsize=1)
def hand_shapes() -> HandShapes:
    """The one ``HandShapes`` of a process (its plant costs ~0.1 s)."""
    return HandShapes()
