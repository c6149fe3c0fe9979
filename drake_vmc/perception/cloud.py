"""The point cloud the cameras see of the object: each view's depth image
turned into a world-frame cloud (Drake's ``DepthImageToPointCloud``), the
table and floor removed as the largest horizontal planes (RANSAC), the
fixtures under the object by their render label (``sense_object``).

Frames (the package key): W world, D a depth camera, O the real object.
"""

# No `from __future__ import annotations`: CameraConfig is loaded from YAML
# by yaml_load_typed, which reads its field types.

import dataclasses
import functools
import math
import tempfile
import time
from pathlib import Path

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.geometry import (
    Box,
    ClippingRange,
    Convex,
    DepthRange,
    DepthRenderCamera,
    GeometryInstance,
    MakeRenderEngineVtk,
    Mesh,
    PerceptionProperties,
    RenderCameraCore,
    RenderEngineVtkParams,
    RenderLabel,
    Rgba,
    SceneGraph,
    Sphere,
)
from pydrake.math import RigidTransform
from pydrake.perception import BaseField, DepthImageToPointCloud
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantValueSource
from pydrake.systems.sensors import (
    CameraInfo,
    PixelType,
    RgbdSensor,
)

from drake_vmc.objects.fitting import (
    estimate_normals,
)
from drake_vmc.perception.cameras import (
    FIXTURE_LABEL,
    OBJECT_LABEL,
    SCENE_LABEL,
    CameraConfig,
    DepthNoise,
    PerceptionError,
    camera_poses,
    check_rendering,
)
from drake_vmc.station.real_objects import read_trimesh


@dataclasses.dataclass
class SensedCloud:
    """What the cameras saw: the object's points in W (N, 3), the normals
    estimated from them (turned towards the camera that saw each point),
    the camera poses, and the counts at each stage."""

    points: np.ndarray
    normals: np.ndarray
    X_WD: list
    # Valid depth pixels, points after the support removal.
    num_pixels: int
    num_points: int
    # Height of the support plane removed (m; nan: none found).
    support_plane_z: float
    render_wall_time: float


# The support plane: at least this wide (m) across its inliers (a box's top
# face or a can's lid is a horizontal plane too, but not this wide).
PLANE_MIN_SPAN = 0.2
# A horizontal plane this wide (m) is a surface (a table, the floor) even
# with nothing on it.
SURFACE_SPAN = 0.5
# Points the plane RANSAC samples from.
RANSAC_SAMPLE = 3000


def support_plane_mask(
    points: np.ndarray, sigma: float, seed: int = 0
) -> tuple[np.ndarray, float]:
    """Which points lie above the support: the largest horizontal planes
    (normal within 10 degrees of vertical, spanning PLANE_MIN_SPAN, with
    points above them) are found by RANSAC, and every point less than 3
    sigma + 3 mm above the highest is dropped. Returns the mask and that
    plane's height (nan when there is none)."""
    rng = np.random.default_rng(seed)
    tol = 3 * sigma + 1e-3
    z_top = math.nan
    keep = np.ones(len(points), dtype=bool)
    for _ in range(3):
        rest = points[keep]
        if len(rest) < 50:
            break
        # RANSAC on a sample; the plane found is then applied to all.
        if len(rest) > RANSAC_SAMPLE:
            rest = rest[rng.choice(len(rest), RANSAC_SAMPLE, replace=False)]
        best, best_n = None, 0
        for _ in range(100):
            a, b, c = rest[rng.choice(len(rest), 3, replace=False)]
            n = np.cross(b - a, c - a)
            if np.linalg.norm(n) < 1e-9:
                continue
            n /= np.linalg.norm(n)
            if abs(n[2]) < math.cos(math.radians(10.0)):
                continue
            inl = np.abs((rest - a) @ n) < tol
            if inl.sum() > best_n:
                best, best_n = inl, int(inl.sum())
        if best is None or best_n < 0.05 * len(rest):
            break
        span = np.ptp(rest[best][:, :2], axis=0).max()
        if span < PLANE_MIN_SPAN:
            break
        z = float(np.median(rest[best][:, 2]))
        above = points[:, 2] > z + 3 * sigma + 3e-3
        # Something rests on a support, nothing on an object's top face;
        # a plane wider than SURFACE_SPAN is a surface either way.
        if (keep & above).sum() < 30 and span < SURFACE_SPAN:
            break
        z_top = z if math.isnan(z_top) else max(z_top, z)
        keep &= above
    return keep, z_top


def _top_of(shape, X_WS: RigidTransform) -> float:
    """The highest point (z in W, m) of a support piece."""
    R = np.abs(X_WS.rotation().matrix())
    z = X_WS.translation()[2]
    if isinstance(shape, Box):
        return float(z + 0.5 * R[2] @ [shape.width(), shape.depth(), shape.height()])
    if isinstance(shape, Sphere):
        return float(z + shape.radius())
    c = min(R[2, 2], 1.0)
    return float(z + 0.5 * shape.length() * c + shape.radius() * np.sqrt(1 - c * c))


def _check_cameras_above(poses, support_pieces) -> None:
    """PerceptionError when a camera is under the top of the support: it
    would see the object through it (and fit a phantom)."""
    top = max((_top_of(s, X) for s, X in support_pieces), default=0.0)
    low = [k for k, X in enumerate(poses) if X.translation()[2] <= top]
    if low:
        z = poses[low[0]].translation()[2]
        raise PerceptionError(
            f"camera {low[0] + 1} of {len(poses)} is at z = {z:.2f} m, under the "
            f"support's top ({top:.2f} m): it would look at the object through "
            "it; raise CameraConfig.elevation or distance"
        )


# The cluster search links each point to at most this many of its nearest
# neighbours within the radius: its cost grows with the points, whatever
# the radius (linking every pair within it grew with its square).
CLUSTER_NEIGHBOURS = 32


def largest_cluster_mask(points: np.ndarray, radius: float) -> np.ndarray:
    """Which points belong to the largest cluster (each point linked to its
    CLUSTER_NEIGHBOURS nearest neighbours within ``radius``): the object,
    without stray fragments of its surroundings."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components
    from scipy.spatial import cKDTree

    n = len(points)
    if n < 2:
        return np.ones(n, dtype=bool)
    k = min(CLUSTER_NEIGHBOURS + 1, n)
    d, idx = cKDTree(points).query(points, k=k, distance_upper_bound=radius)
    near = np.isfinite(d[:, 1:])
    rows = np.repeat(np.arange(n), k - 1).reshape(n, k - 1)[near]
    cols = idx[:, 1:][near]
    graph = coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(n, n))
    _, labels = connected_components(graph, directed=False)
    return labels == np.bincount(labels).argmax()


@functools.lru_cache(maxsize=64)
def _renderable_obj(path: str) -> str:
    """An OBJ copy of the mesh at ``path`` with vertex normals, which the
    VTK renderer needs (many OBJ files have none), in a per-process
    temporary folder."""
    import trimesh

    mesh = read_trimesh(path)
    out = Path(tempfile.mkdtemp(prefix="drake_vmc_render_")) / (
        Path(path).stem + ".obj"
    )
    out.write_text(trimesh.exchange.obj.export_obj(mesh, include_normals=True))
    return str(out)


def _render_shape(shape):
    if isinstance(shape, (Mesh, Convex)):
        return Mesh(_renderable_obj(str(shape.source().path())), shape.scale3())
    return shape


RENDERER = "vtk"


def AddDepthCameras(
    builder: DiagramBuilder,
    scene_graph: SceneGraph,
    X_WD: list[RigidTransform],
    camera: CameraConfig,
    *,
    masked_labels=(),
) -> list:
    """Adds a depth camera at each pose ``X_WD`` to ``builder``: an
    ``RgbdSensor`` on ``scene_graph`` (a headless VTK renderer named
    RENDERER is added to it when it has none), a ``DepthNoise`` (``camera``'s
    noise, dropout and seed + k; pixels labelled ``masked_labels`` blanked)
    and a ``DepthImageToPointCloud`` fed the camera's pose, named
    ``camera_k``, ``depth_noise_k``, ``to_point_cloud_k``. Returns the
    point-cloud systems (their ``point_cloud_output_port()`` is in W). Works
    in any diagram, the validation station's included (its ``extend`` hook):
    a MultibodyPlant's visual geometry has the perception role."""
    check_rendering()
    if not scene_graph.HasRenderer(RENDERER):
        params = RenderEngineVtkParams()
        params.backend = "EGL"
        scene_graph.AddRenderer(RENDERER, MakeRenderEngineVtk(params))
    info = CameraInfo(camera.width, camera.height, camera.fov_y)
    core = RenderCameraCore(RENDERER, info, ClippingRange(0.05, 3.0), RigidTransform())
    depth_camera = DepthRenderCamera(core, DepthRange(0.1, 2.5))
    world_id = scene_graph.world_frame_id()
    clouds = []
    for k, X in enumerate(X_WD):
        sensor = builder.AddNamedSystem(
            f"camera_{k}", RgbdSensor(world_id, X, depth_camera, False)
        )
        builder.Connect(
            scene_graph.get_query_output_port(), sensor.query_object_input_port()
        )
        noise = builder.AddNamedSystem(
            f"depth_noise_{k}",
            DepthNoise(
                camera.width,
                camera.height,
                sigma=camera.noise,
                dropout=camera.dropout,
                seed=camera.seed + k,
                masked=masked_labels,
            ),
        )
        builder.Connect(
            sensor.depth_image_32F_output_port(), noise.get_depth_image_input_port()
        )
        builder.Connect(
            sensor.label_image_output_port(), noise.get_label_image_input_port()
        )
        to_cloud = builder.AddNamedSystem(
            f"to_point_cloud_{k}",
            DepthImageToPointCloud(info, PixelType.kDepth32F, 1.0, BaseField.kXYZs),
        )
        builder.Connect(
            noise.GetOutputPort("depth_image"), to_cloud.depth_image_input_port()
        )
        pose = builder.AddNamedSystem(
            f"camera_pose_{k}", ConstantValueSource(AbstractValue.Make(X))
        )
        builder.Connect(pose.get_output_port(), to_cloud.camera_pose_input_port())
        clouds.append(to_cloud)
    return clouds


def sense_object(
    shape,
    X_WO: RigidTransform,
    support_pieces,
    support_kind: str,
    camera: CameraConfig,
    *,
    look_at: np.ndarray | None = None,
) -> SensedCloud:
    """Renders the object (Drake ``shape`` at ``X_WO``) on its support
    (``[(shape, X_WS)]``; a "table" is scene, a post or pedestal a masked
    fixture), with the floor, from ``camera`` aimed at ``look_at`` (the
    prior of where the object is; default its centre), and returns the
    object's points in W. Raises PerceptionError when the cameras see nothing of it.
    """
    check_rendering()
    wall0 = time.perf_counter()
    builder = DiagramBuilder()
    scene_graph = builder.AddNamedSystem("scene_graph", SceneGraph())
    source = scene_graph.RegisterSource("sensed_scene")

    def add(shape_, X, name, label, rgba):
        gid = scene_graph.RegisterAnchoredGeometry(
            source, GeometryInstance(X, shape_, name)
        )
        props = PerceptionProperties()
        props.AddProperty("label", "id", RenderLabel(label))
        props.AddProperty("phong", "diffuse", Rgba(*rgba))
        scene_graph.AssignRole(source, gid, props)

    add(_render_shape(shape), X_WO, "object", OBJECT_LABEL, (0.9, 0.55, 0.1, 1.0))
    fixture = support_kind != "table"
    for k, (s, X_WS) in enumerate(support_pieces):
        label = FIXTURE_LABEL if fixture else SCENE_LABEL
        add(s, X_WS, f"support_{k}", label, (0.55, 0.45, 0.35, 1.0))
    add(
        Box(6.0, 6.0, 1.0),
        RigidTransform([0, 0, -0.5]),
        "floor",
        SCENE_LABEL,
        (0.8, 0.8, 0.8, 1.0),
    )
    center = X_WO.translation() if look_at is None else np.asarray(look_at, float)
    poses = camera_poses(center, camera)
    _check_cameras_above(poses, support_pieces)
    clouds = AddDepthCameras(
        builder, scene_graph, poses, camera, masked_labels=(FIXTURE_LABEL,)
    )
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    pts, cams = [], []
    for k, to_cloud in enumerate(clouds):
        xyz = (
            to_cloud.point_cloud_output_port()
            .Eval(to_cloud.GetMyContextFromRoot(context))
            .xyzs()
            .T
        )
        xyz = xyz[np.all(np.isfinite(xyz), axis=1)]
        pts.append(xyz)
        cams.append(np.repeat(poses[k].translation()[None, :], len(xyz), axis=0))
    points = np.concatenate(pts) if pts else np.zeros((0, 3))
    cam = np.concatenate(cams) if cams else np.zeros((0, 3))
    num_pixels = len(points)
    if num_pixels == 0:
        raise PerceptionError(
            f"the {camera.views} camera(s) saw nothing: no valid depth pixel "
            f"(dropout {camera.dropout:g}; is the object in view?)"
        )
    keep, z_plane = support_plane_mask(points, camera.noise, camera.seed)
    points, cam = points[keep], cam[keep]
    keep = largest_cluster_mask(points, max(0.01, 4 * camera.noise))
    points, cam = points[keep], cam[keep]
    if len(points) < 30:
        raise PerceptionError(
            f"the cameras saw {num_pixels} depth points, of which {len(points)} "
            "above the support: too few for a fit (is the object in view?)"
        )
    # Normals of every point of the cloud (a few thousand): at most 32
    # neighbours, which keeps render + fit near 115 ms (at 64, 152 ms); the
    # fit uses 1,500 of them.
    normals = estimate_normals(points, max_k=32)
    flip = np.einsum("ij,ij->i", normals, cam - points) < 0
    normals[flip] *= -1
    return SensedCloud(
        points=points,
        normals=normals,
        X_WD=poses,
        num_pixels=num_pixels,
        num_points=len(points),
        support_plane_z=z_plane,
        render_wall_time=time.perf_counter() - wall0,
    )


# Degrees: a fitted axis this close to the support's normal is taken as
# standing on it.
