"""Diagnostics of a plan: how deep the hand enters the primitive (when each
digit arrives at its surface: ``digit_arrivals``)."""

from __future__ import annotations

from pydrake.geometry import Role
from pydrake.systems.framework import Context, Diagram


def hand_geometry_penetrations(diagram: Diagram, root_context: Context) -> dict:
    """Depth (m, >= 0) to which each hand collision geometry enters the
    primitive, by SceneGraph signed distance, in a planner diagram."""
    sg = diagram.GetSubsystemByName("scene_graph")
    query = sg.get_query_output_port().Eval(sg.GetMyContextFromRoot(root_context))
    inspector = query.inspector()
    ids = inspector.GetAllGeometryIds(Role.kProximity)
    prim = next(g for g in ids if inspector.GetName(g).endswith("primitive"))
    depths = {}
    for gid in ids:
        if gid == prim:
            continue
        d = query.ComputeSignedDistancePairClosestPoints(prim, gid).distance
        name = inspector.GetName(gid).split("::")[-1]
        depths[name] = max(0.0, -d)
    return depths
