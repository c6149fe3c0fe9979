"""Meshcat helpers shared by the planner and the validation station."""

from __future__ import annotations

from pathlib import Path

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
