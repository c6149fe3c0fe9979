"""Perception: simulated depth cameras on the object on its support, the
point cloud they see, and one call from an object the system has never
seen to a validated grasp.

The published method set the primitive's size by hand and hard-coded the
approach; here both come from a camera. ``sense_object`` renders the object
on its support with Drake ``RgbdSensor`` depth cameras (RenderEngineVtk,
headless through EGL), adds a depth noise model (``DepthNoise``), turns
each view into a world-frame cloud with Drake's ``DepthImageToPointCloud``
and removes the support: the table and floor geometrically (the largest
horizontal planes, RANSAC), the test stands under a ball or a box (post,
cradle, pedestal: fixtures the scene knows) by their render label.
``grasp_unknown_object`` then fits a primitive to the cloud
(``fitting.fit_primitive``, which does not assume full coverage), chooses
the grasp, plans it on the fitted primitive and validates it with the hand
approaching the *fitted* pose (``ValidationScenario.primitive_pose``) while
the real object stays where it is.

Frames (the package key): W world, D a depth camera, O the real object,
P the fitted primitive.
"""

# No `from __future__ import annotations`: CameraConfig is loaded from YAML
# by yaml_load_typed, which reads its field types.

import ctypes
import dataclasses
import functools
import math
import tempfile
import time
from pathlib import Path

import numpy as np
from pydrake.common.schema import Transform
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
)
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.perception import BaseField, DepthImageToPointCloud
from pydrake.systems.framework import DiagramBuilder, LeafSystem
from pydrake.systems.primitives import ConstantValueSource
from pydrake.systems.sensors import (
    CameraInfo,
    ImageDepth32F,
    ImageLabel16I,
    PixelType,
    RgbdSensor,
)

from drake_vmc.checks import YamlLoadable, check_numeric_fields
from drake_vmc.fitting import (
    FitError,
    PrimitiveFit,
    estimate_normals,
    fit_primitive,
    planning_primitive,
)
from drake_vmc.grasps import GraspParams, GraspType, resolve_grasp_type
from drake_vmc.objects import MeshObject, lowest_point, make_object_model
from drake_vmc.placement import default_X_PH
from drake_vmc.plan import GraspPlan
from drake_vmc.planner import plan_grasp
from drake_vmc.primitives import Cylinder, FlatBox, Primitive, Sphere
from drake_vmc.scenario import (
    ObjectSpec,
    PrimitiveSpec,
    ValidationScenario,
)
from drake_vmc.verdict import GraspOutcome

# Debian packages the headless VTK renderer needs, by the library each gives.
RENDER_LIBRARIES = {
    "libEGL.so.1": "libegl1",
    "libEGL_mesa.so.0": "libegl-mesa0",
    "libOpenGL.so.0": "libopengl0",
    "libGL.so.1": "libgl1-mesa-dri",
}

# Render labels: the object, the fixtures it rests on (masked), the rest
# (table, floor: removed geometrically).
OBJECT_LABEL = 1
FIXTURE_LABEL = 2
SCENE_LABEL = 3


class PerceptionError(ValueError):
    """The cameras saw nothing usable; the message says what was seen."""


def check_rendering() -> None:
    """Raises PerceptionError naming the Debian packages to install when
    the libraries of headless (EGL) rendering are missing."""
    missing = []
    for lib, package in RENDER_LIBRARIES.items():
        try:
            ctypes.CDLL(lib)
        except OSError:
            missing.append(package)
    if missing:
        raise PerceptionError(
            "headless depth rendering (Drake RenderEngineVtk, EGL) needs "
            f"{', '.join(RENDER_LIBRARIES)}; install them with: apt-get install "
            + " ".join(sorted(set(missing)))
        )


@dataclasses.dataclass(kw_only=True)
class CameraConfig(YamlLoadable):
    """The depth cameras and their noise.

    ``views`` cameras look at the object's centre from ``distance``,
    ``elevation`` degrees above the horizontal, the first from ``azimuth``
    degrees about the vertical (0: from +x of W; the robot stands at the
    origin, the object at +x, so 180 is from the robot), the others spread
    evenly around. The default, one view from 45 degrees beside the robot
    and 35 above, sees the top and two sides of a box standing before it
    (a view straight from the robot sees only one side of a box turned
    square to it, and its thickness is lost). Noise, per pixel: Gaussian
    depth noise of std ``noise`` (m; 2 mm is a structured-light sensor at
    half a metre) and a ``dropout`` fraction of pixels lost, seeded by
    ``seed``.
    """

    views: int = 1
    width: int = 320
    height: int = 240
    # Vertical field of view (rad), in (0, pi).
    fov_y: float = 0.7
    distance: float = 0.45
    elevation: float = 35.0
    azimuth: float = 225.0
    noise: float = 0.002
    dropout: float = 0.02
    seed: int = 0

    def __post_init__(self):
        check_numeric_fields(
            self,
            zero_ok=("noise", "dropout", "seed"),
            negative_ok=("elevation", "azimuth"),
        )
        for name in ("views", "width", "height", "seed"):
            if not isinstance(getattr(self, name), int):
                raise ValueError(
                    f"CameraConfig.{name} must be an integer, got "
                    f"{getattr(self, name)!r}"
                )
        if not self.fov_y < math.pi:
            raise ValueError(
                f"CameraConfig.fov_y must be in (0, pi) rad, got {self.fov_y}"
            )
        if not self.dropout <= 1:
            raise ValueError(
                f"CameraConfig.dropout must be in [0, 1], got {self.dropout}"
            )
        if not -89 <= self.elevation <= 89:
            raise ValueError(
                f"CameraConfig.elevation must be in [-89, 89] degrees, got "
                f"{self.elevation}"
            )


class DepthNoise(LeafSystem):
    """A depth image with sensor noise, and the fixtures masked out.

    .. pydrake_system::

        name: DepthNoise
        input_ports:
        - depth_image
        - label_image
        output_ports:
        - depth_image

    Adds Gaussian noise of std ``sigma`` (m) to every valid pixel, drops a
    ``dropout`` fraction of pixels (as NaN, like a sensor's holes), and
    blanks the pixels whose render label is in ``masked`` (to +inf, as
    beyond range). The noise is a fixed function of ``seed``: the same
    context gives the same image.
    """

    def __init__(self, width: int, height: int, *, sigma, dropout, seed, masked=()):
        super().__init__()
        self._sigma, self._dropout, self._seed = sigma, dropout, seed
        self._masked = np.array(sorted(masked), dtype=np.int16)
        self._depth = self.DeclareAbstractInputPort(
            "depth_image", AbstractValue.Make(ImageDepth32F(width, height))
        )
        self._label = self.DeclareAbstractInputPort(
            "label_image",
            AbstractValue.Make(ImageLabel16I(width, height)),
        )
        self.DeclareAbstractOutputPort(
            "depth_image",
            lambda: AbstractValue.Make(ImageDepth32F(width, height)),
            self._calc,
        )

    def get_depth_image_input_port(self):
        return self._depth

    def get_label_image_input_port(self):
        return self._label

    def _calc(self, context, output):
        depth = np.array(self._depth.Eval(context).data, dtype=np.float32, copy=True)
        label = np.asarray(self._label.Eval(context).data)
        rng = np.random.default_rng(self._seed)
        ok = np.isfinite(depth)
        noise = rng.standard_normal(depth.shape, dtype=np.float32)
        depth[ok] += np.float32(self._sigma) * noise[ok]
        if self._dropout > 0:
            depth[rng.random(depth.shape, dtype=np.float32) < self._dropout] = np.nan
        if self._masked.size:
            depth[np.isin(label, self._masked)] = np.inf
        output.get_mutable_value().mutable_data[:] = depth


def camera_poses(center: np.ndarray, camera: CameraConfig) -> list[RigidTransform]:
    """X_WD of each view, looking at ``center`` (D: +z forward, +x right,
    +y down, Drake's camera convention)."""
    poses = []
    el = math.radians(camera.elevation)
    for k in range(camera.views):
        az = math.radians(camera.azimuth + 360.0 * k / camera.views)
        p = center + camera.distance * np.array(
            [math.cos(el) * math.cos(az), math.cos(el) * math.sin(az), math.sin(el)]
        )
        z = center - p
        z /= np.linalg.norm(z)
        x = np.cross(z, [0.0, 0.0, 1.0])
        x /= np.linalg.norm(x)
        y = np.cross(z, x)
        poses.append(RigidTransform(RotationMatrix(np.column_stack([x, y, z])), p))
    return poses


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


def largest_cluster_mask(points: np.ndarray, radius: float) -> np.ndarray:
    """Which points belong to the largest cluster (neighbours within
    ``radius``): the object, without stray fragments of its surroundings."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components
    from scipy.spatial import cKDTree

    n = len(points)
    if n < 2:
        return np.ones(n, dtype=bool)
    pairs = cKDTree(points).query_pairs(radius, output_type="ndarray")
    graph = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(n, n))
    _, labels = connected_components(graph, directed=False)
    return labels == np.bincount(labels).argmax()


@functools.lru_cache(maxsize=64)
def _renderable_obj(path: str) -> str:
    """An OBJ copy of the mesh at ``path`` with vertex normals, which the
    VTK renderer needs (many OBJ files have none), in a per-process
    temporary folder."""
    import trimesh

    mesh = trimesh.load(path, force="mesh")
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
SNAP_TILT = 5.0


def _rotation_between(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The smallest rotation taking unit vector a onto unit vector b."""
    v = np.cross(a, b)
    s, c = np.linalg.norm(v), float(a @ b)
    if s < 1e-12:
        return np.eye(3)
    K = np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]]) / s
    return np.eye(3) + s * K + (1 - c) * K @ K


def rest_on_support(prim: Primitive, z_support: float, max_gap: float = 0.02):
    """``prim`` (in W) standing on the support plane at ``z_support``: a
    cylinder's axis, when within SNAP_TILT of vertical, turned vertical,
    and the primitive extended down to the plane along it (within 10 degrees of
    vertical) when its lowest face ends less than ``max_gap`` above it: the
    points nearest the support were removed with it, and an object rests
    on its support."""
    if math.isnan(z_support) or isinstance(prim, Sphere):
        return prim
    R = prim.X_WP.rotation().matrix()
    c = prim.X_WP.translation()
    if isinstance(prim, Cylinder):
        k, half = 2, 0.5 * prim.length
    else:
        k = int(np.argmax(np.abs(R[2, :])))
        half = prim.half_extents()[k]
    a = R[:, k]
    if abs(a[2]) < math.cos(math.radians(10.0)):
        return prim
    # A cylinder standing on a flat support stands square to it: its axis
    # within SNAP_TILT of the plane's normal is turned onto it (a 0.4 degree
    # tilt of a noisy axis tilts the wrap's hand with it and dips its little
    # finger a millimetre towards the table; a box's faces are fitted from
    # the normals of its visible faces, and left as fitted).
    if isinstance(prim, Cylinder) and abs(a[2]) > math.cos(math.radians(SNAP_TILT)):
        up = np.array([0.0, 0.0, math.copysign(1.0, a[2])])
        R = _rotation_between(a, up) @ R
        a = R[:, k]
    down = -np.sign(a[2]) * a
    gap = (c + half * down)[2] - z_support
    R_WP = RotationMatrix(R)
    if not 0 < gap < max_gap:
        return dataclasses.replace(prim, X_WP=RigidTransform(R_WP, c))
    extra = gap / abs(down[2])
    X = RigidTransform(R_WP, c + 0.5 * extra * down)
    if isinstance(prim, Cylinder):
        return dataclasses.replace(prim, length=prim.length + extra, X_WP=X)
    size = list(prim.size)
    size[k] += extra
    return dataclasses.replace(prim, size=tuple(size), X_WP=X)


def _angle(R1: np.ndarray, R2: np.ndarray) -> float:
    c = (np.trace(R1.T @ R2) - 1.0) / 2.0
    return float(np.arccos(np.clip(c, -1.0, 1.0)))


def _signed_permutations():
    import itertools

    for perm in itertools.permutations(range(3)):
        for signs in itertools.product((1.0, -1.0), repeat=3):
            Q = np.zeros((3, 3))
            for i, (j, s) in enumerate(zip(perm, signs, strict=True)):
                Q[j, i] = s
            if np.linalg.det(Q) > 0:
                yield Q, perm


def present_for_grasp(prim: Primitive, grasp_type: GraspType, params: GraspParams):
    """The fitted primitive ``prim`` (sizes and pose in W) re-expressed in the
    frame of its symmetries (a cylinder turned about or flipped along its
    axis, a box's axes permuted and signed, any frame for a sphere) in which
    the hand's grasp orientation, ``X_WP · X_PH``, is nearest to the grasp's
    canonical one (``station.hand_orientation``, of a lying cylinder for a
    cylinder that lies: the one the arm is known to reach): a fit's frame is
    arbitrary up to those symmetries. A box large enough for it
    (``station.takes_top_pinch``) is taken at its top edge from above, as
    the mesh pipeline takes it."""
    from drake_vmc.station import hand_orientation, is_lying, takes_top_pinch

    top = isinstance(prim, FlatBox) and takes_top_pinch(prim.size)
    R_WH0 = hand_orientation(grasp_type, is_lying(prim, prim.X_WP), top).matrix()
    R_fit = prim.X_WP.rotation().matrix()
    c = prim.X_WP.translation()
    at_origin = dataclasses.replace(prim, X_WP=RigidTransform())
    if isinstance(prim, Sphere):
        R_PH = default_X_PH(at_origin, grasp_type, params).rotation().matrix()
        return dataclasses.replace(
            prim, X_WP=RigidTransform(RotationMatrix(R_WH0 @ R_PH.T), c)
        )
    best = None
    if isinstance(prim, Cylinder):
        R_PH = default_X_PH(at_origin, grasp_type, params).rotation().matrix()
        flip = np.diag([1.0, -1.0, -1.0])
        for F in (np.eye(3), flip):
            for th in np.radians(np.arange(0.0, 360.0, 2.0)):
                cz, sz = math.cos(th), math.sin(th)
                Rz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1.0]])
                R = R_fit @ F @ Rz
                cost = _angle(R @ R_PH, R_WH0)
                if best is None or cost < best[0]:
                    best = (cost, R, prim)
    else:
        cache = {}
        for Q, perm in _signed_permutations():
            size = tuple(prim.size[j] for j in perm)
            if size not in cache:
                cand = FlatBox(size=size)
                cache[size] = (
                    cand,
                    default_X_PH(cand, grasp_type, params).rotation().matrix(),
                )
            cand, R_PH = cache[size]
            R = R_fit @ Q
            cost = _angle(R @ R_PH, R_WH0)
            if best is None or cost < best[0]:
                best = (cost, R, cand)
    _, R, shaped = best
    return dataclasses.replace(shaped, X_WP=RigidTransform(RotationMatrix(R), c))


@dataclasses.dataclass
class TruePlacement:
    """Where the unknown object really is (the simulation's truth)."""

    shape: object
    X_WO: RigidTransform
    support_kind: str
    support_pieces: list
    # The object's spec for the trial (its pose is set there).
    object: ObjectSpec
    # The object itself when it is a primitive (None for a mesh).
    primitive: Primitive | None

    def sense(
        self, camera: CameraConfig, *, look_at: np.ndarray | None = None
    ) -> SensedCloud:
        """``sense_object`` of this object on its support."""
        return sense_object(
            self.shape,
            self.X_WO,
            self.support_pieces,
            self.support_kind,
            camera,
            look_at=look_at,
        )


def true_placement(
    scenario: ValidationScenario, *, mesh_as_planned: bool = False
) -> TruePlacement:
    """The real object of ``scenario`` on its support, as the station puts
    it. A primitive object (``object.kind`` "primitive": the scenario's
    primitive, or a primitive kind with its sizes) stands where a grasp of
    its kind places it, at ``object.X_PO``; a mesh stands in its file's
    frame turned by ``object.X_PO``'s rotation at ``support.primitive_position``
    (shifted by its translation) on a table (unless the support kind is
    given), its lowest point on the support; with ``mesh_as_planned`` it
    stands where the station puts it for the scenario's primitive (at
    primitive · X_PO, on that grasp's support: how experiment E5 presents a
    mesh with its fitted primitive)."""
    from drake_vmc.objects import half_extents_W
    from drake_vmc.station import place_object, support_pieces

    config = scenario.validation
    spec = scenario.object
    if spec.kind == "mesh" and not mesh_as_planned:
        obj = MeshObject(path=spec.mesh, mass=spec.mass, collision=spec.mesh_collision)
        model = make_object_model(obj, density=config.object_density)
        kind = scenario.support.kind if scenario.support.kind != "auto" else "table"
        X = spec.get_X_PO()
        xy = np.asarray(scenario.support.primitive_position) + X.translation()[:2]
        R = X.rotation()
        top = scenario.support.height + X.translation()[2]
        p = np.array([xy[0], xy[1], top + lowest_point(model.shape, R) - 2e-5])
        X_WO = RigidTransform(R, p)
        pieces = support_pieces(half_extents_W(model.shape, R), p, top, kind)
        return TruePlacement(model.shape, X_WO, kind, pieces, spec, None)
    primitive = scenario.make_primitive()
    obj = spec.make(primitive)
    if isinstance(obj, MeshObject):
        g = scenario.make_grasp_type()
        model = make_object_model(obj, density=config.object_density)
        at = dataclasses.replace(primitive, X_WP=RigidTransform())
        placed = place_object(
            scenario, at, g, default_X_PH(at, g, GraspParams.default(g)), model.shape
        )
        return TruePlacement(
            model.shape,
            placed.X_WO,
            placed.support_kind,
            placed.support_pieces,
            dataclasses.replace(spec, X_PO=Transform()),
            None,
        )
    g = resolve_grasp_type(obj, None)
    params = GraspParams.default(g)
    model = make_object_model(obj, density=config.object_density, mass=spec.mass)
    at = dataclasses.replace(obj, X_WP=RigidTransform())
    placed = place_object(
        dataclasses.replace(scenario, primitive=PrimitiveSpec.of(at), grasp_type=""),
        at,
        g,
        default_X_PH(at, g, params),
        model.shape,
    )
    ps = PrimitiveSpec.of(at)
    truth_spec = ObjectSpec(
        kind=ps.kind, radius=ps.radius, length=ps.length, size=ps.size, mass=spec.mass
    )
    return TruePlacement(
        model.shape,
        placed.X_WO,
        placed.support_kind,
        placed.support_pieces,
        truth_spec,
        dataclasses.replace(at, X_WP=placed.X_WO),
    )


@dataclasses.dataclass
class UnknownObjectGrasp:
    """Each stage of ``grasp_unknown_object``, inspectable."""

    cloud: SensedCloud
    fit: PrimitiveFit
    # The fitted primitive in W, as the grasp is planned and approached (a
    # box from the top: the hand then slid along its edge, thumb_pad_y).
    primitive: Primitive
    grasp_type: GraspType
    plan: GraspPlan
    outcome: GraspOutcome
    truth: TruePlacement
    # The fit against the truth: kind right, size (m), centre (m) and axis
    # (rad) errors (NaN where the truth has none: a mesh's axis).
    error: dict
    # Wall time of sensing (render + cloud) and of the fit (s).
    sense_wall_time: float
    fit_wall_time: float

    def to_dict(self) -> dict:
        return dict(
            success=self.outcome.success,
            reason=self.outcome.reason,
            grasp_type=self.grasp_type.value,
            fitted_primitive=primitive_summary(self.primitive),
            fit=self.fit.to_dict(),
            error_against_truth={k: _json(v) for k, v in self.error.items()},
            cloud_points=self.cloud.num_points,
            views=len(self.cloud.X_WD),
            sense_wall_s=self.sense_wall_time,
            fit_wall_s=self.fit_wall_time,
            outcome=self.outcome.to_dict(),
        )


def _json(v):
    if isinstance(v, (bool, np.bool_)):
        return bool(v)
    if isinstance(v, str):
        return v
    v = float(v)
    return v if math.isfinite(v) else None


def primitive_summary(prim: Primitive) -> dict:
    """Kind, sizes (m) and pose (translation, rotation matrix) of ``prim``."""
    d = dict(kind=prim.kind)
    if isinstance(prim, Cylinder):
        d.update(radius=prim.radius, length=prim.length)
    elif isinstance(prim, Sphere):
        d.update(radius=prim.radius)
    else:
        d.update(size=list(prim.size), half_thickness=prim.half_thickness)
    d["X_WP"] = dict(
        translation=prim.X_WP.translation().tolist(),
        rotation=prim.X_WP.rotation().matrix().tolist(),
    )
    return d


def fit_error(prim: Primitive, truth: TruePlacement) -> dict:
    """The fitted primitive against the truth: for a primitive object its
    kind, size (radius or half-thickness), centre and axis (cylinder axis,
    box thin axis; sign-free); for a mesh the centre against the object
    frame's origin is not meaningful, so the primitive fitted to the whole
    mesh surface (``mesh_grasp.fit_mesh``) is the truth."""
    t = truth.primitive
    if t is None:
        from drake_vmc.mesh_grasp import fit_mesh

        full = fit_mesh(truth.object.mesh).primitive
        t = dataclasses.replace(full, X_WP=truth.X_WO @ full.X_WP)
    out = dict(kind_right=t.kind == prim.kind, truth_kind=t.kind)
    size = lambda p: p.half_thickness if isinstance(p, FlatBox) else p.radius  # noqa: E731
    out["size_m"] = abs(size(prim) - size(t)) if t.kind == prim.kind else math.nan
    out["centre_m"] = float(
        np.linalg.norm(prim.X_WP.translation() - t.X_WP.translation())
    )

    def axis(p):
        R = p.X_WP.rotation().matrix()
        if isinstance(p, Cylinder):
            return R[:, 2]
        if isinstance(p, FlatBox):
            return R[:, p.thin_axis]
        return None

    a, b = axis(prim), axis(t)
    out["axis_rad"] = (
        float(np.arccos(np.clip(abs(a @ b), 0.0, 1.0)))
        if a is not None and b is not None and t.kind == prim.kind
        else math.nan
    )
    return out


def grasp_unknown_object(
    scenario: ValidationScenario,
    camera: CameraConfig | None = None,
    *,
    meshcat=None,
    mesh_as_planned: bool = False,
) -> UnknownObjectGrasp:
    """Sense → fit → choose the grasp → plan (VMC) → approach → close →
    lift → hold, for the real object of ``scenario`` (``true_placement``);
    nothing of the object but the cameras' cloud reaches the planner.

    The fitted primitive is rested on the support plane (``rest_on_support``)
    and re-expressed in the frame of its symmetries nearest the grasp's
    canonical hand orientation (``present_for_grasp``); the grasp is planned
    on it, and the trial's hand approaches the fitted pose while the object
    stays where it is (``ValidationScenario.primitive_pose``, the object at
    X_PO = X_WP⁻¹·X_WO); an arm that cannot reach the fitted pose is an
    ``unreachable`` outcome. Raises PerceptionError when the cameras see
    nothing of it or nothing graspable fits what they saw.
    ``mesh_as_planned``: see ``true_placement``.
    """
    from drake_vmc.station import takes_top_pinch, thumb_pad_y
    from drake_vmc.trial import run_trial

    camera = camera or CameraConfig()
    truth = true_placement(scenario, mesh_as_planned=mesh_as_planned)
    t0 = time.perf_counter()
    cloud = truth.sense(camera)
    t1 = time.perf_counter()
    try:
        fit = fit_primitive(cloud.points, normals=cloud.normals, seed=camera.seed)
    except FitError as e:
        lo, hi = cloud.points.min(axis=0), cloud.points.max(axis=0)
        raise PerceptionError(
            f"the cameras saw {cloud.num_points} points of the object, spanning "
            f"{np.round((hi - lo) * 100, 1).tolist()} cm: {e}"
        ) from None
    t2 = time.perf_counter()
    g = resolve_grasp_type(fit.primitive, None)
    params = scenario.params or GraspParams.default(g)
    prim = present_for_grasp(
        rest_on_support(fit.primitive, cloud.support_plane_z), g, params
    )
    X_WP = prim.X_WP
    planned = planning_primitive(dataclasses.replace(prim, X_WP=RigidTransform()))
    plan = plan_grasp(planned, g, params, config=scenario.planner)
    if isinstance(planned, FlatBox) and takes_top_pinch(planned.size):
        # From the top, the thumb's pad over the fitted centre (the object's
        # centre of mass as far as the cameras can tell).
        X_WP = X_WP @ RigidTransform([0.0, -thumb_pad_y(plan), 0.0])
    X_PO = X_WP.inverse() @ truth.X_WO
    trial = dataclasses.replace(
        scenario,
        primitive=PrimitiveSpec.of(planned),
        grasp_type=g.value,
        params=params,
        primitive_pose=Transform(X_WP),
        object=dataclasses.replace(truth.object, X_PO=Transform(X_PO)),
        support=dataclasses.replace(scenario.support, kind=truth.support_kind),
        hand_reference="plan",
    )
    outcome = run_trial(trial, plan=plan, meshcat=meshcat)
    return UnknownObjectGrasp(
        cloud=cloud,
        fit=fit,
        primitive=prim,
        grasp_type=g,
        plan=plan,
        outcome=outcome,
        truth=truth,
        error=fit_error(prim, truth),
        sense_wall_time=t1 - t0,
        fit_wall_time=t2 - t1,
    )
