"""An open container pinched by its rim: the rim found on its surface
points (radius, wall, lean) and none on closed or solid shapes; a bowl no
primitive fits as a whole is presented opening up, pinched from the top by
a box that leans with its wall, and held by its real (non-convex)
geometry."""

import json
from pathlib import Path

import numpy as np
import pytest
import trimesh
from conftest import run_cli
from pydrake.math import RigidTransform

from drake_vmc.objects.choice import present_object
from drake_vmc.objects.fitting import FitError
from drake_vmc.objects.mesh_grasp import grasp_mesh
from drake_vmc.objects.meshes import fit_mesh, sample_surface
from drake_vmc.objects.rim import fit_rim
from drake_vmc.station.real_objects import MeshObject
from drake_vmc.station.trial import validate_grasp

SHARED = Path(__file__).resolve().parents[2] / "shared" / "objects" / "meshes"
UP = np.array([0.0, 0.0, 1.0])


def bowl(r_top=0.07, height=0.06, wall=0.004, lean_deg=17.0, r_foot=0.035):
    """A bowl of revolution: its outer wall leans ``lean_deg`` out over its
    top 3 cm, ``wall`` thick (horizontally), on a flat foot."""
    r_mid = r_top - np.tan(np.radians(lean_deg)) * 0.03
    profile = [
        (0.0, 0.0),
        (r_foot, 0.0),
        (r_mid, height - 0.03),
        (r_top, height),
        (r_top - wall, height),
        (r_mid - wall, height - 0.03),
        (r_foot - wall, wall),
        (0.0, wall),
    ]
    return trimesh.creation.revolve(np.array(profile), sections=64)


def _points(mesh, seed=0):
    return sample_surface(mesh, 12000, seed=seed)


@pytest.mark.parametrize("lean", [0.0, 17.0, 25.0])
@pytest.mark.parametrize("wall", [0.003, 0.006])
def test_the_rim_of_a_bowl_is_found_with_its_wall_and_lean(lean, wall):
    p, n = _points(bowl(wall=wall, lean_deg=lean))
    rim = fit_rim(p, n, UP)
    assert rim is not None
    # The wall's middle a few millimetres down, across the wall, the lean.
    across = wall * np.cos(np.radians(lean))
    assert abs(rim.thickness - across) < 0.5e-3
    assert abs(np.degrees(rim.lean) - lean) < 1.5
    r_mid = 0.07 - 0.5 * wall - np.tan(np.radians(lean)) * 0.006
    assert abs(rim.radius - r_mid) < 2e-3
    assert abs(rim.height - 0.06) < 1e-3
    # R: on the axis, at the rim's top, z up.
    np.testing.assert_allclose(rim.X_MR.translation(), [0, 0, 0.06], atol=1e-3)
    np.testing.assert_allclose(rim.X_MR.rotation().col(2), UP, atol=1e-9)


def test_a_bowl_seen_upside_down_and_closed_or_solid_shapes_have_no_rim():
    p, n = _points(bowl())
    assert fit_rim(p, n, -UP) is None  # opening down
    for mesh in (
        trimesh.creation.cylinder(0.05, 0.08),  # closed top
        trimesh.creation.icosphere(3, 0.07),
        trimesh.creation.annulus(0.035, 0.05, 0.06),  # a thick tube's flat top
        bowl(r_top=0.025, r_foot=0.015),  # a cup too small for the thumb
        bowl(height=0.035),  # too shallow to pinch
    ):
        p, n = _points(mesh)
        assert fit_rim(p, n, UP) is None


@pytest.mark.parametrize(
    "shape",
    [dict(), dict(lean_deg=0.0, r_top=0.06), dict(r_top=0.085, r_foot=0.04)],
    ids=["bowl", "straight_wall", "wide"],
)
def test_a_bowl_is_pinched_by_its_rim_and_held(tmp_path, shape):
    """Bowls 12-17 cm across, their wall straight or leaning 17 degrees, no
    primitive graspable as a whole: held by the rim (measured slips 0.9,
    2.2 and 5.3 mm)."""
    path = str(tmp_path / "bowl.obj")
    bowl(**shape).export(path)
    with pytest.raises(FitError):
        fit_mesh(path)
    got = grasp_mesh(path)
    shown = got.presentation
    assert shown.how == "by its rim"
    assert shown.support.kind == "pedestal_top"
    assert got.plan.grasp_type.value == "lateral_pinch"
    # The box leans with the wall and the object stands opening up.
    X_WO = shown.X_WP @ shown.X_PO
    np.testing.assert_allclose(X_WO.rotation().col(2), UP, atol=1e-9)
    out = got.outcome
    print(f"\n{shape}: {out.reason} slip {out.slip * 1e3:.1f} mm")
    assert out.success, out.reason
    assert out.slip < 0.008
    assert out.contacts["th"] > 0 and out.contacts["ff"] > 0


@pytest.mark.parametrize("offset", [(0.01, 0.0), (-0.01, 0.0), (0.0, 0.01)])
def test_the_rim_pinch_holds_a_bowl_a_centimetre_off(tmp_path, offset):
    """The plan of the rim pinch, the bowl 1 cm off where it was planned,
    across the wall (x, both signs) or along the rim (y): held (measured
    slips 0.9-1.5 mm here, 0.8-1.1 mm on E5's 14.7 cm bowl; 2 cm across
    the wall, that bowl was lost)."""
    path = str(tmp_path / "bowl.obj")
    bowl().export(path)
    shown = present_object(path)
    X_WO = shown.X_WP @ shown.X_PO
    X_WO_off = RigidTransform(X_WO.rotation(), X_WO.translation() + [*offset, 0.0])
    out = validate_grasp(
        shown.plan,
        MeshObject(path=path),
        X_PO=shown.X_WP.inverse() @ X_WO_off,
        X_WP=shown.X_WP,
        support=shown.support,
    )
    print(f"\n{offset}: {out.reason} slip {out.slip * 1e3:.1f} mm")
    assert out.success, out.reason


def test_the_thumb_goes_inside_the_bowl(tmp_path):
    path = str(tmp_path / "bowl.obj")
    bowl().export(path)
    shown = present_object(path)
    plan = shown.plan
    k = plan.terminal_points.index("th_distal")
    p_WT = shown.X_WP @ plan.terminal_positions[k]
    X_WO = shown.X_WP @ shown.X_PO
    # In the bowl's frame (its axis at the origin), the thumb's pad is
    # nearer the axis than the rim.
    p_OT = X_WO.inverse() @ p_WT
    assert np.hypot(p_OT[0], p_OT[1]) < 0.066


@pytest.mark.skipif(not SHARED.is_dir(), reason="../shared/objects absent")
def test_an_everyday_bowl_is_held_by_its_rim_on_its_mesh_not_on_its_hull():
    """A 14.7 cm plastic bowl (E5's dish_evo_bowl): no primitive fits it
    whole; pinched by its rim it is held on its own geometry (1.0 mm); on
    its convex hull, the thumb's side of the rim is solid and it is not."""
    path = str(SHARED / "dish_evo_bowl.obj")
    mesh = grasp_mesh(path)
    hull = grasp_mesh(path, collision="hull")
    assert mesh.presentation.how == "by its rim"
    assert mesh.outcome.success, mesh.outcome.reason
    assert not hull.outcome.success


def test_cli_grasps_a_bowl_by_its_rim(tmp_path):
    path = tmp_path / "bowl.obj"
    bowl().export(path)
    out = run_cli("grasp", "--object-mesh", str(path), "--json")
    assert out.returncode == 0, out.stderr
    got = json.loads(out.stdout)
    assert got["presented"] == "by its rim"
    fits = got["fitted_primitive"]["fits"]
    assert fits["box"]["graspable"] and not fits["whole_box"]["graspable"]
    assert abs(fits["box"]["box_size_m"][0] - 0.004 * np.cos(np.radians(17))) < 5e-4
    assert got["success"], got["reason"]
