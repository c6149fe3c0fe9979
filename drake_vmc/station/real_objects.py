"""Real objects: the Drake shapes of primitives and meshes, their volume,
inertia, extents and hydroelastic resolution.

Frames (the package key): W world, O the object (a primitive's centre; a
mesh's file origin).
"""

from __future__ import annotations

import dataclasses
import functools
import tempfile
from pathlib import Path

import numpy as np
from pydrake.geometry import Convex, Mesh
from pydrake.geometry import Cylinder as CylinderShape
from pydrake.geometry import Sphere as SphereShape
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.tree import CalcSpatialInertia, SpatialInertia

from drake_vmc.common.limits import (
    MAX_OBJECT_MASS,
    MESH_MAX_EXTENT,
    MESH_MIN_EXTENT,
    check_range,
)
from drake_vmc.common.primitives import (
    Cylinder,
    FlatBox,
    Primitive,
    Sphere,
    primitive_shape,
)

MESH_SUFFIXES = (".obj", ".stl", ".ply", ".vtk", ".gltf")


class ObjectError(ValueError):
    """A real object that cannot be modelled (missing file, no volume, ...)."""


@dataclasses.dataclass(kw_only=True)
class MeshObject:
    """A real object given as a triangle mesh (OBJ; STL/PLY read by trimesh).

    Its collision geometry is the mesh itself, non-convex (a mug's handle
    and a bowl's hollow stay open): the object is rigid hydroelastic, which
    needs only its closed surface mesh, against the compliant finger pads
    and support. The mesh frame is the object frame O, centred as the file
    is. It rests on the support of the grasp it is validated with.
    """

    # Path to an .obj (or .stl / .ply) file, in metres.
    path: str
    # Mass (kg), > 0; None: the validation's object density x the mesh's
    # volume.
    mass: float | None = None
    # "mesh": the mesh itself (non-convex); "hull": its convex hull (what a
    # compliant .obj gets in Drake; for comparison).
    collision: str = "mesh"

    def __post_init__(self):
        if self.collision not in ("mesh", "hull"):
            raise ObjectError(
                f"MeshObject.collision must be 'mesh' or 'hull', got {self.collision!r}"
            )
        if not Path(self.path).is_file():
            raise ObjectError(f"object mesh file {self.path!r} does not exist")
        if self.mass is not None:
            try:
                check_range(
                    "MeshObject.mass",
                    self.mass,
                    0.0,
                    MAX_OBJECT_MASS,
                    "kg",
                    lo_open=True,
                )
            except ValueError as e:
                raise ObjectError(str(e)) from None
        check_mesh(str(self.path))

    @property
    def warnings(self) -> list[str]:
        """What is doubtful about the mesh (``check_mesh``)."""
        return check_mesh(str(self.path))


RealObject = Primitive | MeshObject


def read_trimesh(path: str, *, process: bool = True):
    """The mesh at ``path`` read by trimesh (``force="mesh"``), whatever
    the text encoding of an OBJ (a comment in Latin-1 is common; its
    geometry is ASCII either way); ``process`` False keeps its vertices as
    the file has them (trimesh otherwise drops those that are not finite).
    Raises ObjectError when it cannot be read or has no faces."""
    import io

    import trimesh

    p = Path(path)
    source, kind = str(p), None
    if p.suffix.lower() == ".obj":
        data = p.read_bytes()
        try:
            data.decode("utf-8")
        except UnicodeDecodeError:
            source, kind = io.BytesIO(data.decode("latin-1").encode("utf-8")), "obj"
    try:
        mesh = trimesh.load(source, file_type=kind, force="mesh", process=process)
    except Exception as e:  # noqa: BLE001 - trimesh raises many types
        raise ObjectError(f"object mesh {path!r} could not be read: {e}") from None
    if mesh.is_empty or len(mesh.faces) == 0:
        raise ObjectError(f"object mesh {path!r} has no faces")
    return mesh


@functools.lru_cache(maxsize=64)
def _checked(path: str, mtime_ns: int) -> tuple[str, ...]:
    V = np.asarray(read_trimesh(path, process=False).vertices)
    bad = ~np.all(np.isfinite(V), axis=1)
    if bad.any():
        k = int(np.argmax(bad))
        raise ObjectError(
            f"object mesh {path!r}: {int(bad.sum())} of {len(V)} vertices are "
            f"not finite (the first, vertex {k + 1}: {V[k].tolist()})"
        )
    extent = float(np.ptp(V, axis=0).max())
    if extent > MESH_MAX_EXTENT:
        hint = (
            f"; in millimetres? it would be {extent:.0f} mm across: scale it by 0.001"
            if MESH_MIN_EXTENT <= extent / 1000 <= MESH_MAX_EXTENT
            else ""
        )
        raise ObjectError(
            f"object mesh {path!r} is {extent:.3g} m across; meshes are read in "
            f"metres and a graspable object is at most {MESH_MAX_EXTENT:g} m{hint}"
        )
    if extent < MESH_MIN_EXTENT:
        raise ObjectError(
            f"object mesh {path!r} is {extent * 1e3:.2g} mm across; a graspable "
            f"object is at least {MESH_MIN_EXTENT * 1e3:g} mm (in metres?)"
        )
    mesh = read_trimesh(path)
    if not mesh.is_watertight:
        return (
            f"object mesh {path!r} is not closed ({len(mesh.faces)} faces, "
            "some edges on one face only): its volume, and the mass from "
            "density, are those of its surface as given; give its mass",
        )
    return ()


def check_mesh(path: str) -> list[str]:
    """Raises ObjectError when the mesh at ``path`` cannot be an object: it
    cannot be read, has a vertex that is not finite, or is larger than
    MESH_MAX_EXTENT (with a hint when it looks like millimetres) or smaller
    than MESH_MIN_EXTENT. Returns warnings: a mesh that is not closed
    (its volume, and so a mass from density, is unreliable)."""
    if not Path(path).is_file():
        raise ObjectError(f"object mesh file {str(path)!r} does not exist")
    return list(_checked(str(path), Path(path).stat().st_mtime_ns))


@functools.lru_cache(maxsize=32)
def _read_mesh(path: str, hull: bool = False) -> tuple[Mesh | Convex, SpatialInertia]:
    p = Path(path)
    suffix = p.suffix.lower()
    if suffix not in MESH_SUFFIXES:
        raise ObjectError(
            f"object mesh {path!r}: unsupported format {suffix!r} (use .obj or .stl)"
        )
    if suffix in (".stl", ".ply"):
        mesh = read_trimesh(path)
        out = Path(tempfile.mkdtemp()) / (p.stem + ".obj")
        mesh.export(out)
        p = out
    try:
        shape = Convex(str(p)) if hull else Mesh(str(p))
        M = CalcSpatialInertia(shape, 1.0)
    except Exception as e:  # noqa: BLE001 - Drake raises RuntimeError variants
        raise ObjectError(f"object mesh {path!r} could not be read: {e}") from None
    volume = float(M.get_mass())
    if not np.isfinite(volume) or volume <= 0:
        raise ObjectError(f"object mesh {path!r} has no volume (is it closed?)")
    return shape, M


@dataclasses.dataclass
class ObjectModel:
    """What the station needs to add a real object to its plant."""

    shape: object
    mass: float
    inertia: SpatialInertia
    # Resolution hint of its compliant hydroelastic mesh (m).
    resolution: float
    is_mesh: bool


def make_object_model(
    obj: RealObject, *, density: float, mass: float | None = None
) -> ObjectModel:
    """Shape, mass and inertia of a real object. A primitive weighs ``mass``
    when given, else ``density`` x volume; a mesh weighs its own ``mass``.

    Hydroelastic resolution: half the smallest dimension; a cylinder a
    third of its diameter (at half, the end of a 12 cm, r = 2.5 cm cylinder
    was a polygon whose inscribed circle was too small for it to stand
    tilted by 15 degrees, below its tipping tilt of 22; a quarter cost the
    wrap's trial 0.25 s more for the same verdicts at ±15); a ball half
    its radius (meshed coarser, a ball is a polyhedron that rolls off its
    cradle: seen at R = 3 cm with 2.5 cm); a mesh's hull 1 cm.
    """
    if isinstance(obj, MeshObject):
        shape, unit = _read_mesh(str(obj.path), obj.collision == "hull")
        m = obj.mass or mass or density * float(unit.get_mass())
        inertia = SpatialInertia(m, unit.get_com(), unit.get_unit_inertia())
        return ObjectModel(shape, m, inertia, 0.01, True)
    if not isinstance(obj, (Cylinder, Sphere, FlatBox)):
        raise ObjectError(
            f"obj must be a Cylinder, Sphere, FlatBox or MeshObject, got "
            f"{type(obj).__name__}"
        )
    shape = primitive_shape(obj)
    m = mass or density * shape_volume(shape)
    if isinstance(shape, SphereShape):
        inertia = SpatialInertia.SolidSphereWithMass(m, shape.radius())
        res = 0.5 * shape.radius()
    elif isinstance(shape, CylinderShape):
        inertia = SpatialInertia.SolidCylinderWithMass(
            m, shape.radius(), shape.length(), [0, 0, 1]
        )
        res = min(2 * shape.radius(), shape.length()) / 3.0
    else:
        inertia = SpatialInertia.SolidBoxWithMass(
            m, shape.width(), shape.depth(), shape.height()
        )
        res = 0.5 * min(shape.width(), shape.depth(), shape.height())
    return ObjectModel(shape, m, inertia, res, False)


def shape_volume(shape) -> float:
    """Volume of a Drake sphere, cylinder or box (m³)."""
    if isinstance(shape, SphereShape):
        return 4.0 / 3.0 * np.pi * shape.radius() ** 3
    if isinstance(shape, CylinderShape):
        return np.pi * shape.radius() ** 2 * shape.length()
    return shape.width() * shape.depth() * shape.height()


def _hull_vertices(shape: Convex | Mesh) -> np.ndarray:
    hull = shape.GetConvexHull()
    return np.array([hull.vertex(i) for i in range(hull.num_vertices())])


def half_extents_W(shape, R_WO: RotationMatrix) -> np.ndarray:
    """Half extents of the shape's bounding box along the world axes."""
    R = R_WO.matrix()
    if isinstance(shape, (Convex, Mesh)):
        V = _hull_vertices(shape) @ R.T
        return 0.5 * (V.max(axis=0) - V.min(axis=0))
    if isinstance(shape, SphereShape):
        return np.full(3, shape.radius())
    if isinstance(shape, CylinderShape):
        a = np.abs(R[:, 2])
        r, L = shape.radius(), 0.5 * shape.length()
        return a * L + r * np.sqrt(np.maximum(0.0, 1.0 - a * a))
    return np.abs(R) @ (0.5 * np.array([shape.width(), shape.depth(), shape.height()]))


def hull_vertices_W(shape: Convex | Mesh, X_WO: RigidTransform) -> np.ndarray:
    """The vertices (n, 3) of the shape's convex hull at X_WO, in W."""
    return _hull_vertices(shape) @ X_WO.rotation().matrix().T + X_WO.translation()


def hull_underside(shape: Convex | Mesh, X_WO: RigidTransform):
    """The height (m) at which a vertical line at (x, y) enters the shape's
    convex hull from below, as a function of the point (x, y) in W."""
    from scipy.spatial import ConvexHull

    eq = ConvexHull(
        hull_vertices_W(shape, X_WO)
    ).equations  # n·p + offset <= 0 inside, n outward
    down = eq[eq[:, 2] < -1e-9]

    def z_at(xy) -> float:
        x, y = float(xy[0]), float(xy[1])
        return float(
            np.max(-(down[:, 0] * x + down[:, 1] * y + down[:, 3]) / down[:, 2])
        )

    return z_at


def lowest_point(shape, R_WO: RotationMatrix) -> float:
    """Distance from O's origin down (along W's −z) to the shape's lowest
    point."""
    if isinstance(shape, (Convex, Mesh)):
        return float(-(_hull_vertices(shape) @ R_WO.matrix().T)[:, 2].min())
    # The primitives are centred on O: half their world-aligned extent.
    return float(half_extents_W(shape, R_WO)[2])
