"""Meshcat drawing shared by the planner and the validation station."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from pydrake.geometry import Meshcat, StartMeshcat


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


def look_at_grasp(
    meshcat: Meshcat,
    p_WO: np.ndarray,
    p_WB: np.ndarray | None = None,
    *,
    distance: float = 0.19,
    azimuth_deg: float = 50.0,
    height: float = 0.07,
    rise: float = 0.08,
) -> None:
    """Frames the hand and the object: the camera looks at ``rise`` above
    the object (most of the 10 cm lift: the hand and the object fill the
    view while it is held, and stay in it from the approach on) from
    ``distance`` away on the far side from the robot base
    ``p_WB`` (turned ``azimuth_deg`` about the vertical, so that the arm
    runs into the view from one side instead of filling it) and ``height``
    above it."""
    p_WO = np.asarray(p_WO, dtype=float)
    p_WB = np.zeros(3) if p_WB is None else np.asarray(p_WB, dtype=float)
    d = p_WO - p_WB
    d[2] = 0.0
    n = np.linalg.norm(d)
    d = d / n if n > 1e-6 else np.array([1.0, 0.0, 0.0])
    a = np.radians(azimuth_deg)
    c, s = np.cos(a), np.sin(a)
    d = np.array([c * d[0] - s * d[1], s * d[0] + c * d[1], 0.0])
    look_at(meshcat, p_WO + [0.0, 0.0, rise], distance * d + [0.0, 0.0, height])
