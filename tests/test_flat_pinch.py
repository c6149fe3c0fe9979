"""The lateral pinch of a box lying flat on a pedestal under its far half
(``SupportSpec(kind="pedestal_flat")``), and the registry's flat pinch."""

import numpy as np
import pytest
import trimesh

from drake_vmc.common.grasps import GraspParams, GraspType
from drake_vmc.common.primitives import FlatBox, Sphere
from drake_vmc.objects.candidates import FlatPinch, fit_all
from drake_vmc.objects.choice import check, measure
from drake_vmc.objects.presentation import presented_scenario
from drake_vmc.station.fixtures import EDGE_OVERHANG, EDGE_PEDESTAL_REACH, EdgePedestal
from drake_vmc.station.object_placement import FLAT_PINCH_SUPPORT, hand_orientation
from drake_vmc.station.scenario import SupportSpec
from drake_vmc.station.trial import run_trial, validate_grasp
from drake_vmc.vmc.placement import (
    PINCH_BOX_HALF_WIDTH,
    default_X_PH,
    edge_pinch_X_PH,
)
from drake_vmc.vmc.planning import plan_grasp


def _span_along(piece, u):
    """(min, max) of a box piece's extent along the horizontal unit u."""
    shape, X = piece
    half = 0.5 * np.array([shape.width(), shape.depth(), shape.height()])
    R = X.rotation().matrix()
    c = X.translation() @ u
    r = np.abs(R.T @ u) @ half
    return c - r, c + r


@pytest.mark.parametrize("half_along, near", [(0.045, 0.0125), (0.03, 0.005)])
def test_the_edge_pedestal_leaves_the_near_edge_overhanging(half_along, near):
    """Hand towards -y: the pedestal runs from ``near`` short of the centre
    to the far edge, so that EDGE_OVERHANG of the object's near side (or,
    for a small one, all but EDGE_PEDESTAL_REACH past its centre)
    overhangs."""
    half = np.array([0.05, half_along, 0.01])
    piece = EdgePedestal(half, np.zeros(3), 0.2, np.array([0.0, -1.0, 0.0])).pieces()
    lo, hi = _span_along(piece[0], np.array([0.0, 1.0, 0.0]))
    assert lo == pytest.approx(-near)
    assert hi == pytest.approx(half_along)
    assert near == pytest.approx(max(half_along - EDGE_OVERHANG, EDGE_PEDESTAL_REACH))
    top = piece[0][1].translation()[2] + 0.5 * piece[0][0].height()
    assert top == pytest.approx(0.2)


def test_flat_the_thumb_is_up_and_only_the_pinch_goes():
    R = hand_orientation(GraspType.LATERAL_PINCH, flat=True).matrix()
    np.testing.assert_allclose(R[:, 0], [0, 0, 1])  # thumb side up
    np.testing.assert_allclose(R[:, 2], [1, 0, 0])  # fingers forward
    with pytest.raises(ValueError, match="only the lateral pinch"):
        hand_orientation(GraspType.MEDIUM_WRAP, flat=True)
    with pytest.raises(ValueError, match="pedestal_flat"):
        validate_grasp(
            plan_grasp(Sphere(radius=0.03)),
            support=SupportSpec(kind=FLAT_PINCH_SUPPORT),
        )


@pytest.mark.parametrize("thickness", [0.01, 0.02])
def test_a_published_box_lying_flat_is_held(thickness):
    """The published 7.5 cm boxes, lying flat on their edge pedestal: held,
    moving less than 6 mm in the hand (measured: 5.4 and 1.2 mm; on edge on
    their pedestal 5.7 and 4.1 mm)."""
    plan = plan_grasp(FlatBox(size=(thickness, 0.075, 0.075)))
    out = validate_grasp(plan, support=SupportSpec(kind=FLAT_PINCH_SUPPORT))
    assert out.success, out.reason
    assert out.slip < 0.006


def test_edge_placement_moves_only_a_wide_box():
    narrow = FlatBox(size=(0.02, 0.075, 0.075))
    wide = FlatBox(size=(0.02, 0.15, 0.075))
    g = GraspType.LATERAL_PINCH
    p = GraspParams.default(g)
    assert edge_pinch_X_PH(narrow).IsExactlyEqualTo(default_X_PH(narrow, g, p))
    shift = (
        edge_pinch_X_PH(wide).inverse().translation()
        - default_X_PH(wide, g, p).inverse().translation()
    )
    np.testing.assert_allclose(shift, [0.0, -(0.075 - PINCH_BOX_HALF_WIDTH), 0.0])


def test_the_flat_pinch_presents_a_thin_box_lying_and_it_is_held(tmp_path):
    """A 1.5 x 7.5 x 9 cm box: four candidates lying flat on the edge
    pedestal (two frames, each turned over); the first passes its check
    (it stands and is reached) and is held at 0.1 kg."""
    path = tmp_path / "slab.obj"
    trimesh.creation.box([0.075, 0.09, 0.015]).export(path)
    path = str(path)
    made = FlatPinch().candidates(path, fit_all(path), ())
    assert [c.variant for c in made] == ["", "over", "turned", "turned over"]
    assert all(c.presentation.support.kind == FLAT_PINCH_SUPPORT for c in made)
    ranked = measure(path, made[0], mass=0.1)
    assert check(path, ranked, mass=0.1) == "ok"
    out = run_trial(
        presented_scenario(path, made[0].presentation, mass=0.1), plan=ranked.plan
    )
    assert out.success, out.reason
