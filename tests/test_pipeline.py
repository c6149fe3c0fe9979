"""One pipeline for a mesh: the whole-mesh grasp and the camera lay the
object out the same way, and an object no grasp suits is an outcome."""

import json

import numpy as np
import trimesh
from conftest import run_cli

from drake_vmc.objects.choice import present_object
from drake_vmc.objects.mesh_grasp import grasp_mesh
from drake_vmc.objects.presentation import presented_scenario
from drake_vmc.perception.unknown_object import mesh_scenario, true_placement
from drake_vmc.station.object_placement import place_object
from drake_vmc.station.plant_parts import object_model
from drake_vmc.vmc.placement import default_X_PH


def test_an_object_larger_than_the_hand_is_no_grasp(tmp_path):
    """A 30 cm cube: every fit is too large for its grasp. No trial runs,
    and the outcome says why, with exit 0."""
    path = tmp_path / "big.obj"
    trimesh.creation.box([0.3, 0.3, 0.3]).export(path)
    got = grasp_mesh(str(path))
    assert got.plan is None and got.outcome.reason == "no_grasp"
    assert not got.outcome.success and got.outcome.sim_time == 0.0
    assert "no graspable primitive" in got.outcome.detail
    r = run_cli("grasp", "--object-mesh", str(path), "--json")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert (d["success"], d["reason"]) == (False, "no_grasp")


def test_the_camera_sees_the_object_where_the_mesh_grasp_puts_it(tmp_path):
    """``mesh_scenario`` (the camera's world) and ``grasp_mesh``'s trial put
    the mesh at the same pose on the same fixture."""
    path = tmp_path / "can.obj"
    trimesh.creation.cylinder(radius=0.03, height=0.11, sections=48).export(path)
    shown = present_object(str(path))
    mine = presented_scenario(str(path), shown)
    theirs = mesh_scenario(str(path))
    truth = true_placement(theirs, mesh_as_planned=True)
    g = mine.make_grasp_type()
    model = object_model(mine, shown.primitive)
    placed = place_object(
        mine,
        shown.primitive,
        g,
        default_X_PH(shown.primitive, g, mine.make_params()),
        model.shape,
    )
    np.testing.assert_allclose(
        truth.X_WO.GetAsMatrix4(), placed.X_WO.GetAsMatrix4(), atol=1e-12
    )
    assert truth.support_kind == placed.support_kind
