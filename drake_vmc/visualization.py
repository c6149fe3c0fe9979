"""Meshcat drawing shared by the planner and the validation station."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from pydrake.geometry import Meshcat, Rgba, StartMeshcat
from pydrake.geometry import Sphere as SphereShape
from pydrake.math import RigidTransform
from pydrake.systems.framework import LeafSystem


def get_meshcat(meshcat: Meshcat | None = None) -> Meshcat:
    """The given Meshcat, or a new one (one local port; no network needed)."""
    return meshcat if meshcat is not None else StartMeshcat()


def write_static_html(meshcat: Meshcat, path: str | Path) -> Path:
    """Writes Meshcat's recorded scene and animation to a standalone HTML file."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(meshcat.StaticHtml())
    return path


def look_at(meshcat: Meshcat, p_WTarget: np.ndarray, offset: np.ndarray) -> None:
    """Points Meshcat's camera at ``p_WTarget`` from ``p_WTarget + offset``."""
    target = np.asarray(p_WTarget, dtype=float)
    meshcat.SetCameraPose(target + np.asarray(offset, dtype=float), target)


class TerminalVisualizer(LeafSystem):
    r"""Draws the interface terminals as small spheres in Meshcat.

    .. pydrake_system::

        name: TerminalVisualizer
        input_ports:
        - terminal_positions

    ``terminal_positions`` (3 per terminal, in P) are drawn at X_WP · p_PT.
    """

    def __init__(
        self,
        meshcat: Meshcat,
        num_terminals: int,
        X_WP: RigidTransform,
        period: float = 0.04,
        prefix: str = "terminals",
    ):
        super().__init__()
        self._meshcat, self._n, self._X_WP = meshcat, num_terminals, X_WP
        self._prefix = prefix
        self._port = self.DeclareVectorInputPort(
            "terminal_positions", 3 * num_terminals
        )
        self.DeclarePeriodicPublishEvent(period, 0.0, self._publish)
        self.DeclareInitializationPublishEvent(self._publish)
        for k in range(num_terminals):
            meshcat.SetObject(
                f"{prefix}/{k}", SphereShape(0.004), Rgba(0.1, 0.8, 0.2, 1)
            )

    def get_terminal_positions_input_port(self):
        return self._port

    def _publish(self, context):
        p_PT = self._port.Eval(context).reshape(self._n, 3)
        t = context.get_time()
        for k in range(self._n):
            X_WT = self._X_WP @ RigidTransform(p_PT[k])
            self._meshcat.SetTransform(f"{self._prefix}/{k}", X_WT, t)
