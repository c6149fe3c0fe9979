"""Meshcat drawing of the virtual mechanism: its terminals and springs."""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.geometry import Cylinder as CylinderShape
from pydrake.geometry import Meshcat, Rgba
from pydrake.geometry import Sphere as SphereShape
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.systems.framework import LeafSystem


class TerminalVisualizer(LeafSystem):
    r"""Draws the interface terminals as small spheres in Meshcat, and on
    demand the interface springs as thin rods from each attractor point to
    its terminal.

    .. pydrake_system::

        name: TerminalVisualizer
        input_ports:
        - terminal_positions
        - point_kinematics (with springs)

    ``terminal_positions`` (3 per terminal, in P) are drawn at X_WP · p_PT.
    ``point_kinematics`` (a ``PointKinematics`` in P, declared when
    ``attractor_idx`` is given: the index of each terminal's point) gives
    the springs' other ends.
    """

    def __init__(
        self,
        meshcat: Meshcat,
        num_terminals: int,
        X_WP: RigidTransform,
        period: float = 0.04,
        prefix: str = "terminals",
        attractor_idx: list[int] | None = None,
    ):
        super().__init__()
        self._meshcat, self._n, self._X_WP = meshcat, num_terminals, X_WP
        self._prefix = prefix
        self._port = self.DeclareVectorInputPort(
            "terminal_positions", 3 * num_terminals
        )
        self._idx = None if attractor_idx is None else list(attractor_idx)
        if self._idx is not None:
            from drake_vmc.vmc.hand_points import PointKinematics

            self._kin = self.DeclareAbstractInputPort(
                "point_kinematics", AbstractValue.Make(PointKinematics.Empty(24))
            )
        self.DeclarePeriodicPublishEvent(period, 0.0, self._publish)
        self.DeclareInitializationPublishEvent(self._publish)
        for k in range(num_terminals):
            meshcat.SetObject(
                f"{prefix}/{k}", SphereShape(0.004), Rgba(0.1, 0.8, 0.2, 1)
            )
            if self._idx is not None:
                # A unit-length rod along z, scaled to the spring's length.
                meshcat.SetObject(
                    f"{prefix}/springs/{k}/rod",
                    CylinderShape(0.0012, 1.0),
                    Rgba(0.95, 0.75, 0.1, 0.9),
                )

    def get_terminal_positions_input_port(self):
        return self._port

    def get_point_kinematics_input_port(self):
        return self._kin

    def _publish(self, context):
        p_PT = self._port.Eval(context).reshape(self._n, 3)
        t = context.get_time()
        for k in range(self._n):
            X_WT = self._X_WP @ RigidTransform(p_PT[k])
            self._meshcat.SetTransform(f"{self._prefix}/{k}", X_WT, t)
        if self._idx is None:
            return
        p_PQ = self._kin.Eval(context).p[self._idx]
        for k in range(self._n):
            z = p_PT[k] - p_PQ[k]
            length = max(float(np.linalg.norm(z)), 1e-6)
            R = RotationMatrix.MakeFromOneVector(z / length, 2)
            X_WS = self._X_WP @ RigidTransform(R, 0.5 * (p_PT[k] + p_PQ[k]))
            path = f"{self._prefix}/springs/{k}"
            self._meshcat.SetTransform(path, X_WS, t)
            self._meshcat.SetProperty(f"{path}/rod", "scale", [1.0, 1.0, length], t)
