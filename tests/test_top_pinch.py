"""The lateral pinch of a large box at its top edge, from above
(``SupportSpec(kind="pedestal_top")``), and the presentation of large
everyday boxes so."""

from pathlib import Path

import numpy as np
import pytest
from conftest import run_cli
from pydrake.geometry import Box

from drake_vmc.common.grasps import GraspParams, GraspType
from drake_vmc.common.primitives import FlatBox
from drake_vmc.objects.mesh_grasp import grasp_mesh
from drake_vmc.objects.meshes import fit_mesh, mesh_com
from drake_vmc.objects.presentation import present_mesh
from drake_vmc.station.object_placement import hand_orientation, place_object
from drake_vmc.station.scenario import PrimitiveSpec, SupportSpec, ValidationScenario
from drake_vmc.station.trial import validate_grasp
from drake_vmc.vmc.placement import default_X_PH
from drake_vmc.vmc.planning import plan_grasp

SHARED = Path(__file__).resolve().parents[2] / "shared" / "objects" / "meshes"


def test_from_the_top_the_fingers_point_down_and_only_the_pinch_goes():
    R = hand_orientation(GraspType.LATERAL_PINCH, top=True).matrix()
    np.testing.assert_allclose(R[:, 2], [0, 0, -1])  # fingers down
    np.testing.assert_allclose(R[:, 0], [1, 0, 0])  # thumb side away
    assert np.linalg.det(R) == pytest.approx(1.0)
    with pytest.raises(ValueError, match="only the lateral pinch"):
        hand_orientation(GraspType.POWER_SPHERE, top=True)


def test_the_box_stands_on_edge_on_a_pedestal_narrower_than_it():
    """Its y horizontal, its -z edge (where the plan puts the hand) up, on
    a pedestal that leaves room beside it for the thumb and index."""
    box = FlatBox(size=(0.03, 0.15, 0.10))
    g = GraspType.LATERAL_PINCH
    X_PH = default_X_PH(box, g, GraspParams.default(g))
    scenario = ValidationScenario(
        primitive=PrimitiveSpec.of(box),
        grasp_type=g.value,
        support=SupportSpec(kind="pedestal_top"),
    )
    shape = Box(*box.size)
    placed = place_object(scenario, box, g, X_PH, shape)
    R = placed.X_WP.rotation().matrix()
    np.testing.assert_allclose(abs(R[2, 2]), 1.0, atol=1e-12)  # z vertical
    assert R[2, 2] < 0  # the -z edge up
    assert abs(R[2, 1]) < 1e-12  # y horizontal
    ((ped, X_WS),) = placed.support_pieces
    assert isinstance(ped, Box)
    thin = abs(R[:, 0]) @ [ped.width(), ped.depth(), 0.0]
    assert thin < 0.03  # narrower than the box is thick
    # The hand is above the box.
    X_WH = placed.X_WP @ X_PH
    assert X_WH.translation()[2] > placed.X_WO.translation()[2] + 0.05


def test_a_sphere_from_the_top_is_a_clear_error():
    out = run_cli("grasp", "sphere", "--radius", "0.0375", "--support", "pedestal_top")
    assert out.returncode == 2
    assert "pedestal_top" in out.stderr and "lateral pinch" in out.stderr


@pytest.mark.parametrize("size", [(0.03, 0.15, 0.10), (0.02, 0.20, 0.15)])
def test_a_large_box_is_held_from_the_top_and_not_from_the_side(size):
    """A 15 x 10 cm box 3 cm thick (0.18 kg) and a 20 x 15 cm one 2 cm
    thick (0.24 kg): the side pinch leaves their centre of mass half their
    length beyond the grip and they turn out of it (slip 11 and 50 mm,
    measured); from the top they hang under it and are held."""
    plan = plan_grasp(FlatBox(size=size))
    top = validate_grasp(plan, support=SupportSpec(kind="pedestal_top"))
    side = validate_grasp(plan)
    print(
        f"\nbox {size}: top {top.reason} slip {top.slip * 1e3:.1f} mm, "
        f"side {side.reason} slip {side.slip * 1e3:.1f} mm"
    )
    assert top.success, top.reason
    assert top.slip < 0.005
    assert not side.success


@pytest.mark.skipif(not SHARED.is_dir(), reason="../shared/objects absent")
@pytest.mark.parametrize("name", ["rs_cereal", "gs_chopping_board"])
def test_large_everyday_boxes_are_pinched_from_the_top_and_held(name):
    """A cereal box (15 x 10 cm, 0.18 kg) slipped 18 mm in the side pinch
    and a chopping board (34 x 24 cm, 0.56 kg) fell out of it. Presented on
    edge, their longer side horizontal, and slid along it so that their
    centre of mass hangs under the thumb's pad, they are held from the
    top."""
    path = str(SHARED / f"{name}.obj")
    fit = fit_mesh(path)
    shown = present_mesh(path, fit)
    assert shown.how == "from the top"
    assert shown.support.kind == "pedestal_top"
    size = shown.primitive.size
    assert size[1] >= size[2] >= 0.10
    plan = plan_grasp(shown.primitive)
    th = plan.terminal_positions[plan.terminal_points.index("th_distal")]
    com_P = shown.X_PO @ mesh_com(path)
    assert com_P[1] == pytest.approx(th[1], abs=1e-9)
    out = grasp_mesh(path, strategy="rules").outcome
    print(f"\n{name}: {out.reason}, slip {out.slip * 1e3:.1f} mm")
    assert out.success, out.reason


def test_the_camera_pipeline_pinches_a_large_box_from_the_top():
    """Seen by the camera (one view, 2 mm noise), the 15 x 10 cm box on
    its pedestal is fitted 9.8 cm tall, taken from the top with the
    thumb's pad over the fitted centre, and held."""
    from drake_vmc.perception.unknown_object import grasp_unknown_object

    box = FlatBox(size=(0.03, 0.15, 0.10))
    scenario = ValidationScenario(
        primitive=PrimitiveSpec.of(box), support=SupportSpec(kind="pedestal_top")
    )
    got = grasp_unknown_object(scenario)
    R_WH = (got.primitive.X_WP @ got.plan.X_PH).rotation().matrix()
    print(f"\ncamera: {got.outcome.reason}, slip {got.outcome.slip * 1e3:.1f} mm")
    assert R_WH[2, 2] < -0.95  # fingers down
    assert got.outcome.success, got.outcome.reason
