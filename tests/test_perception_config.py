"""Perception without rendering: the camera config, the frame a fit is
presented in, resting a fit on its support, and the check of the render
libraries."""

import dataclasses

import numpy as np
import pytest
from pydrake.math import RigidTransform, RollPitchYaw, RotationMatrix

import drake_vmc.perception.cameras as cameras
from drake_vmc.common.grasps import GraspParams, GraspType
from drake_vmc.common.primitives import Cylinder, FlatBox
from drake_vmc.perception.cameras import CameraConfig, PerceptionError
from drake_vmc.perception.unknown_object import present_for_grasp, rest_on_support
from drake_vmc.station.object_placement import hand_orientation
from drake_vmc.vmc.placement import default_X_PH


def _hand_angle(prim, g) -> float:
    at = dataclasses.replace(prim, X_WP=RigidTransform())
    R = (prim.X_WP @ default_X_PH(at, g, GraspParams.default(g))).rotation()
    return float(
        np.degrees(R.inverse().multiply(hand_orientation(g)).ToAngleAxis().angle())
    )


def test_present_for_grasp_picks_the_canonical_frame_of_a_fit():
    """A fit's frame is arbitrary up to the shape's symmetries: a cylinder
    fitted with its axis flipped and turned about it, and a box with its
    axes permuted, are re-expressed so that the hand's grasp orientation
    is the grasp's canonical one."""
    g = GraspType.MEDIUM_WRAP
    R_WP = (
        hand_orientation(g)
        @ default_X_PH(Cylinder(radius=0.025, length=0.12), g, GraspParams.default(g))
        .rotation()
        .inverse()
    )
    flipped = R_WP @ RotationMatrix(RollPitchYaw(np.pi, 0, 0.7))
    cyl = Cylinder(
        radius=0.025, length=0.12, X_WP=RigidTransform(flipped, [0.7, 0, 0.3])
    )
    out = present_for_grasp(cyl, g, GraspParams.default(g))
    assert _hand_angle(out, g) < 1.0
    g = GraspType.LATERAL_PINCH
    box = FlatBox(size=(0.075, 0.025, 0.06))  # thin axis y, not x
    X = RigidTransform(RotationMatrix(RollPitchYaw(0.3, 1.2, -0.4)), [0.7, 0, 0.3])
    box = dataclasses.replace(box, X_WP=X)
    out = present_for_grasp(box, g, GraspParams.default(g))
    assert sorted(out.size) == sorted(box.size)
    assert out.half_thickness == pytest.approx(box.half_thickness)
    # The same box in world: its corners coincide.
    corners = lambda p: sorted(  # noqa: E731
        tuple(np.round(p.X_WP.multiply(np.array(s) * p.half_extents()), 6))
        for s in np.ndindex(2, 2, 2)
        for s in [np.array(s) * 2 - 1]
    )
    assert corners(out) == corners(box)


def test_missing_render_libraries_are_named(monkeypatch):
    monkeypatch.setattr(
        cameras, "RENDER_LIBRARIES", {"libdoes_not_exist.so.9": "libfake0"}
    )
    with pytest.raises(PerceptionError, match="apt-get install libfake0"):
        cameras.check_rendering()


def test_camera_config_rejects_bad_values():
    with pytest.raises(ValueError, match="CameraConfig.views"):
        CameraConfig(views=0)
    with pytest.raises(ValueError, match="CameraConfig.dropout"):
        CameraConfig(dropout=1.5)
    with pytest.raises(ValueError, match="CameraConfig.noise"):
        CameraConfig(noise=float("nan"))


def test_rest_on_support_stands_a_cylinder_square_and_on_the_plane():
    """A fitted cylinder tilted 2 degrees, its bottom 6 mm above the plane
    (the points there went with the support), stands square on it; one
    tilted 15 degrees is a tilted object and keeps its axis."""
    R = RotationMatrix(RollPitchYaw(np.radians(2.0), 0, 0))
    c = Cylinder(radius=0.025, length=0.108, X_WP=RigidTransform(R, [0.7, 0, 0.26]))
    out = rest_on_support(c, 0.2)
    axis = out.X_WP.rotation().matrix()[:, 2]
    assert abs(axis[2]) == pytest.approx(1.0, abs=1e-12)
    bottom = out.X_WP.translation()[2] - 0.5 * out.length
    assert bottom == pytest.approx(0.2, abs=1e-9)
    R = RotationMatrix(RollPitchYaw(np.radians(15.0), 0, 0))
    tilted = Cylinder(radius=0.025, length=0.12, X_WP=RigidTransform(R, [0.7, 0, 0.3]))
    out = rest_on_support(tilted, 0.2)
    assert np.allclose(out.X_WP.rotation().matrix(), R.matrix())


def test_camera_config_loads_from_yaml(tmp_path):
    path = tmp_path / "camera.yaml"
    path.write_text("views: 3\nnoise: 0.004\nelevation: 50.0\n")
    camera = CameraConfig.load(path)
    assert (camera.views, camera.noise, camera.elevation) == (3, 0.004, 50.0)
    assert camera.width == CameraConfig().width
    path.write_text("dropout: 2.0\n")
    with pytest.raises(ValueError, match="dropout"):
        CameraConfig.load(path)
    path.write_text("lens: wide\n")
    with pytest.raises(ValueError, match="lens"):
        CameraConfig.load(path)


def test_a_lying_fit_is_presented_for_the_wrap_from_the_top():
    """A cylinder fitted lying (its axis 5 degrees off horizontal, in any
    turn about it) is re-expressed for the lying wrap's hand orientation
    (palm down), as the station takes a lying cylinder."""
    g = GraspType.MEDIUM_WRAP
    params = GraspParams.default(g)
    R = RotationMatrix(RollPitchYaw(np.radians([85.0, 0.0, 30.0]))) @ RotationMatrix(
        RollPitchYaw(0.0, 0.0, 1.1)
    )
    cyl = Cylinder(radius=0.02, length=0.15, X_WP=RigidTransform(R, [0.7, 0, 0.3]))
    out = present_for_grasp(cyl, g, params)
    at = dataclasses.replace(out, X_WP=RigidTransform())
    R_WH = (out.X_WP @ default_X_PH(at, g, params)).rotation()
    lying = hand_orientation(g, lying=True)
    angle = np.degrees(R_WH.inverse().multiply(lying).ToAngleAxis().angle())
    # Only the axis's 5 degree tilt and 30 degree turn remain.
    assert angle < 32.0
    assert R_WH.matrix()[2, 1] > 0.99  # palm down: H's y up


def test_a_box_is_pinched_from_where_its_fixture_leaves_room():
    """A box tall and deep enough for the top pinch is pinched from the top
    on the top pinch's pedestal, from the side on the side pinch's, and as
    its size says elsewhere; the hand then takes the orientation of that
    pinch (a box on edge across the hand's x from the top, along it from
    the side)."""
    from drake_vmc.perception.cloud_choice import pinched_from_top
    from drake_vmc.station.object_placement import TOP_PINCH_SUPPORT

    g = GraspType.LATERAL_PINCH
    box = FlatBox(size=(0.02, 0.2, 0.2))
    assert pinched_from_top(box, TOP_PINCH_SUPPORT)
    assert not pinched_from_top(box, "pedestal")
    assert pinched_from_top(box, "table")
    assert not pinched_from_top(Cylinder(radius=0.03, length=0.1), TOP_PINCH_SUPPORT)
    for size, kind, top in (
        ((0.02, 0.2, 0.15), TOP_PINCH_SUPPORT, True),
        ((0.2, 0.02, 0.15), "pedestal", False),
    ):
        box = FlatBox(size=size, X_WP=RigidTransform([0.7, 0, 0.3]))
        out = present_for_grasp(box, g, GraspParams.default(g), kind)
        at = dataclasses.replace(out, X_WP=RigidTransform())
        R = (out.X_WP @ default_X_PH(at, g, GraspParams.default(g))).rotation()
        R0 = hand_orientation(g, False, top)
        assert np.degrees(R.inverse().multiply(R0).ToAngleAxis().angle()) < 1.0


def test_a_quarter_turned_box_is_the_same_box_pinched_at_its_other_edge():
    """The side pinch's second frame: the same box in W (its corners
    coincide), its thin axis and thickness kept, its two other sizes
    swapped, so the pinch meets the other edge."""
    from drake_vmc.perception.cloud_choice import quarter_turned

    X = RigidTransform(RotationMatrix(RollPitchYaw(0.3, -0.5, 1.1)), [0.7, 0.1, 0.3])
    box = FlatBox(size=(0.02, 0.09, 0.06), X_WP=X)
    out = quarter_turned(box)
    assert out.thin_axis == box.thin_axis
    assert out.size == (0.02, 0.06, 0.09)
    corners = lambda p: sorted(  # noqa: E731
        tuple(np.round(p.X_WP.multiply((np.array(s) * 2 - 1) * p.half_extents()), 9))
        for s in np.ndindex(2, 2, 2)
    )
    assert corners(out) == corners(box)
    long_axis = lambda p: p.X_WP.rotation().col(int(np.argmax(p.size)))  # noqa: E731
    assert abs(float(long_axis(out) @ long_axis(box))) == pytest.approx(1.0)
    assert out.X_WP.rotation().col(1) @ box.X_WP.rotation().col(1) == pytest.approx(0)
