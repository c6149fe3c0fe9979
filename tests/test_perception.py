"""The camera pipeline: rendered depth clouds, fits from partial views, the
fitted pose approached, an unknown object grasped, and bad input."""

import json

import numpy as np
import pytest
from conftest import SHARED_MESHES, run_cli
from pydrake.common.schema import Transform
from pydrake.math import RigidTransform, RollPitchYaw

import drake_vmc.perception.cameras as cameras
import drake_vmc.perception.cloud as cloud
from drake_vmc.common.primitives import FlatBox, planning_primitives
from drake_vmc.objects.fitting import fit_primitive
from drake_vmc.perception.cameras import CameraConfig, PerceptionError
from drake_vmc.perception.unknown_object import (
    fit_error,
    grasp_unknown_object,
    rest_on_support,
    true_placement,
)
from drake_vmc.station.scenario import (
    ObjectSpec,
    PrimitiveSpec,
    SupportSpec,
    ValidationScenario,
)

PLANNING = planning_primitives()

# Rendering needs EGL: these tests skip, naming the packages, where it is
# missing (tests/test_perception_config.py checks that message).
try:
    cameras.check_rendering()
    RENDER_MISSING = ""
except PerceptionError as e:
    RENDER_MISSING = str(e)
pytestmark = pytest.mark.skipif(bool(RENDER_MISSING), reason=RENDER_MISSING)
MIDDLE = ["cylinder_2.5", "sphere_3.75", "box_1.25"]


def _scenario(prim, **kw) -> ValidationScenario:
    return ValidationScenario(primitive=PrimitiveSpec.of(prim), **kw)


def _sensed_fit(prim, camera=None):
    truth = true_placement(_scenario(prim))
    cloud = truth.sense(
        camera or CameraConfig(),
    )
    fit = fit_primitive(cloud.points, normals=cloud.normals)
    return truth, cloud, fit


@pytest.mark.parametrize("name", list(PLANNING))
def test_fit_from_one_rendered_view_with_2mm_noise(name):
    """Three sizes of each kind, one camera, 2 mm depth noise: the kind is
    right, size and centre within 5 mm, axis within 10 degrees."""
    truth, cloud, fit = _sensed_fit(PLANNING[name], CameraConfig(noise=0.002))
    prim = rest_on_support(fit.primitive, cloud.support_plane_z)
    err = fit_error(prim, truth)
    print(
        f"\n{name}: {cloud.num_points} points -> {fit.kind}; size "
        f"{err['size_m'] * 1e3:.2f} mm, centre {err['centre_m'] * 1e3:.2f} mm, "
        f"axis {np.degrees(err['axis_rad']):.2f} deg"
    )
    assert err["kind_right"], fit.reason
    assert err["size_m"] < 0.005 and err["centre_m"] < 0.005
    if PLANNING[name].kind != "sphere":
        assert np.degrees(err["axis_rad"]) < 10.0


def test_a_partial_view_sees_one_side_only():
    """The cloud is a single view's: the far side of the ball is hidden."""
    truth, cloud, fit = _sensed_fit(PLANNING["sphere_3.75"])
    c = truth.X_WO.translation()
    toward_camera = cloud.X_WD[0].translation() - c
    side = (cloud.points - c) @ (toward_camera / np.linalg.norm(toward_camera))
    assert np.all(side > -0.01)
    assert fit.kind == "sphere"


def test_more_views_see_more():
    prim = PLANNING["cylinder_2.5"]
    _, one, _ = _sensed_fit(prim, CameraConfig(views=1))
    _, three, fit = _sensed_fit(prim, CameraConfig(views=3))
    assert three.num_points > 2 * one.num_points
    assert fit.kind == "cylinder"


def test_noise_is_seeded():
    prim = PLANNING["box_1.25"]
    _, a, _ = _sensed_fit(prim, CameraConfig(seed=4))
    _, b, _ = _sensed_fit(prim, CameraConfig(seed=4))
    _, c, _ = _sensed_fit(prim, CameraConfig(seed=5))
    assert np.array_equal(a.points, b.points)
    assert not np.array_equal(a.points, c.points)


@pytest.mark.parametrize("name", MIDDLE)
def test_pipeline_lifts_and_holds_each_middle_object(name):
    got = grasp_unknown_object(_scenario(PLANNING[name]))
    o = got.outcome
    print(
        f"\n{name}: fitted {got.fit.kind}, error {got.error}; {o.reason}, slip "
        f"{o.slip * 1e3:.1f} mm, clearance {o.approach_clearance * 1e3:.1f} mm; "
        f"sense {got.sense_wall_time:.3f} s, fit {got.fit_wall_time:.3f} s"
    )
    assert o.success, (o.reason, o.detail)
    # The approach to the fitted pose never touches the support.
    assert o.approach_clearance > 0
    d = got.to_dict()
    assert d["success"] and d["fitted_primitive"]["kind"] == PLANNING[name].kind


def test_pipeline_approaches_the_fitted_pose_of_a_displaced_object():
    """The object 3 cm and 2 cm off where a grasp would place it and turned
    25 degrees about its axis: the hand goes where the camera saw it."""
    prim = PLANNING["cylinder_2.5"]
    X = RigidTransform(RollPitchYaw(0, 0, np.radians(25)), [0.03, -0.02, 0.0])
    scenario = _scenario(prim, object=ObjectSpec(X_PO=Transform(X)))
    got = grasp_unknown_object(scenario)
    assert got.outcome.success, (got.outcome.reason, got.outcome.detail)
    assert got.error["centre_m"] < 0.005
    p_fit = got.primitive.X_WP.translation()
    assert np.linalg.norm(p_fit - got.truth.X_WO.translation()) < 0.005


# Everyday meshes of each kind (the shared object set), each on the support
# of its grasp, the puck stood on its rim.
EVERYDAY = [
    ("rs_bottle", "table", (0, 0, 0), "cylinder"),
    ("pb_ball_6cm", "post", (0, 0, 0), "sphere"),
    ("mw_puck", "pedestal", (90, 0, 0), "box"),
]


@pytest.mark.skipif(not SHARED_MESHES.is_dir(), reason="shared meshes absent")
@pytest.mark.parametrize("name, support, rpy, kind", EVERYDAY)
def test_pipeline_holds_an_everyday_mesh_of_each_kind(name, support, rpy, kind):
    X = RigidTransform(RollPitchYaw(np.radians(rpy)), [0, 0, 0])
    scenario = ValidationScenario(
        object=ObjectSpec(
            kind="mesh", mesh=str(SHARED_MESHES / f"{name}.obj"), X_PO=Transform(X)
        ),
        support=SupportSpec(kind=support),
    )
    # The fit's own grasp (the rules' camera choice): the scored choice's
    # camera, on the stands the mesh's choice puts the meshes on, is
    # measured by tools/bench_perception.py.
    got = grasp_unknown_object(scenario, strategy="rules")
    print(f"\n{name}: {got.fit.reason}; {got.outcome.reason}, error {got.error}")
    assert got.fit.kind == kind
    assert got.outcome.success, (got.outcome.reason, got.outcome.detail)
    assert got.outcome.approach_clearance > 0


def test_a_camera_that_sees_nothing_is_a_perception_error():
    truth = true_placement(_scenario(PLANNING["sphere_3.75"]))
    with pytest.raises(PerceptionError, match="saw nothing"):
        truth.sense(
            CameraConfig(dropout=0.999999),
        )


def test_an_object_out_of_view_is_a_perception_error():
    """The cameras look 1 m from the object (a wrong prior): they see the
    floor, which is removed, and nothing is left."""
    truth = true_placement(_scenario(PLANNING["sphere_3.75"]))
    with pytest.raises(PerceptionError, match="0 above the support"):
        truth.sense(
            CameraConfig(),
            look_at=truth.X_WO.translation() + [0.0, 1.0, -0.2],
        )


def test_a_cloud_that_fits_nothing_graspable_is_a_perception_error():
    """A 12 cm thick box: every fit is too large for the hand."""
    big = FlatBox(size=(0.12, 0.2, 0.2))
    with pytest.raises(PerceptionError, match="no graspable primitive"):
        grasp_unknown_object(_scenario(big))


BALL = ("auto", "--object", "sphere", "--radius", "0.04")


def test_cli_auto_json_and_bad_input():
    r = run_cli(
        "auto", "--object", "sphere", "--radius", "0.0375", "--noise", "0.002", "--json"
    )
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert d["success"] and d["fitted_primitive"]["kind"] == "sphere"
    assert abs(d["fitted_primitive"]["radius"] - 0.0375) < 0.005
    assert d["error_against_truth"]["centre_m"] < 0.005
    for args, msg in [
        (("auto",), "give the object"),
        (("auto", "--object", "cylinder", "--radius", "0.02"), "--length"),
        (
            ("auto", "--object", "sphere", "--radius", "0.04", "--dropout", "1"),
            "--dropout must be in [0, 0.9]",
        ),
        (("auto", "--object", "sphere", "--radius", "0.04", "--views", "0"), "--views"),
        (BALL + ("--camera-config", "x.y"), "does not exist"),
    ]:
        r = run_cli(*args)
        assert r.returncode == 2, (args, r.stdout, r.stderr)
        assert msg in r.stderr, (args, r.stderr)


def test_depth_cameras_in_the_validation_station():
    """AddDepthCameras through the station's ``extend`` hook: the station's
    own plant is rendered (its visual geometry has the perception role), and
    the camera sees the object on its support before the trial starts."""
    from drake_vmc.station.station import build_station

    prim = PLANNING["sphere_3.75"]
    truth = true_placement(_scenario(prim))
    poses = cameras.camera_poses(truth.X_WO.translation(), CameraConfig())
    added = {}

    def extend(builder, plant, scene_graph):
        added["clouds"] = cloud.AddDepthCameras(
            builder, scene_graph, poses, CameraConfig(noise=0.0, dropout=0.0)
        )

    station = build_station(_scenario(prim), extend=extend)
    ctx = station.diagram.CreateDefaultContext()
    cloud_sys = station.diagram.GetSubsystemByName("to_point_cloud_0")
    xyz = (
        cloud_sys.point_cloud_output_port()
        .Eval(cloud_sys.GetMyContextFromRoot(ctx))
        .xyzs()
        .T
    )
    xyz = xyz[np.all(np.isfinite(xyz), axis=1)]
    r = np.linalg.norm(xyz - station.X_WO0.translation(), axis=1)
    on_ball = np.abs(r - prim.radius) < 1e-3
    print(f"\n{len(xyz)} points, {on_ball.sum()} on the ball")
    assert on_ball.sum() > 500


def test_a_camera_fit_of_a_mesh_nothing_graspable_fits_has_no_truth(tmp_path):
    """The fit error compares with the primitive fitted to the whole mesh;
    where nothing graspable fits it (a 16 cm slab, wider than the hand
    opens), there is nothing to compare with: the kind is wrong and the
    errors NaN, not a FitError out of the camera's grasp."""
    import dataclasses

    import trimesh

    from drake_vmc.objects.meshes import fit_mesh
    from drake_vmc.objects.shape_fits import FitError

    path = tmp_path / "slab.obj"
    trimesh.creation.box([0.16, 0.16, 0.06]).export(path)
    with pytest.raises(FitError):
        fit_mesh(str(path))
    scenario = ValidationScenario(object=ObjectSpec(kind="mesh", mesh=str(path)))
    truth = dataclasses.replace(true_placement(scenario), primitive=None)
    err = fit_error(FlatBox(size=(0.06, 0.16, 0.16)), truth)
    assert err["kind_right"] is False and err["truth_kind"] == ""
    assert all(np.isnan(err[k]) for k in ("size_m", "centre_m", "axis_rad"))
