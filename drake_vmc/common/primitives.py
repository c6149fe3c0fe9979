"""Shape primitives: the minimal object information a grasp is planned from.

Frames (the package key): W world, P the primitive (its centre; a cylinder's
axis is P's z axis; a flat box's edges are along P's x, y, z with ``size`` in
that order). ``kind`` names the primitive in YAML, the CLI and the grasp
pairing table (``drake_vmc.common.grasps.GRASP_FOR_PRIMITIVE``).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from pydrake.math import RigidTransform, RotationMatrix

# Plausible sizes for a human-sized hand (m).
MIN_SIZE = 0.005
# m; the thinnest box edge (a card's thickness).
MIN_THICKNESS = 0.002
MAX_SIZE = 0.15
MAX_LENGTH = 0.40


def _check_length(owner: str, name: str, value, lo: float, hi: float) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{owner}.{name} must be a number, got {value!r}") from None
    if not math.isfinite(v) or v <= 0:
        raise ValueError(f"{owner}.{name} must be positive and finite, got {value!r}")
    if not lo <= v <= hi:
        raise ValueError(
            f"{owner}.{name} = {v:g} m is outside the range a human-sized hand "
            f"grasps, [{lo:g}, {hi:g}] m"
        )
    return v


def as_rigid_transform(value, field: str = "X_WP") -> RigidTransform:
    """A RigidTransform from a RigidTransform or a 4x4 homogeneous matrix.

    Raises ValueError naming ``field`` when the rotation is not orthonormal
    with determinant +1 or an entry is not finite.
    """
    if isinstance(value, RigidTransform):
        M = value.GetAsMatrix4()
    else:
        try:
            M = np.asarray(value, dtype=float)
        except (TypeError, ValueError):
            raise ValueError(
                f"{field} must be a RigidTransform or 4x4 matrix"
            ) from None
        if M.shape != (4, 4):
            raise ValueError(f"{field} must be a 4x4 matrix, got shape {M.shape}")
    if not np.all(np.isfinite(M)):
        raise ValueError(f"{field} has non-finite entries")
    R = M[:3, :3]
    err = np.abs(R.T @ R - np.eye(3)).max()
    if err > 1e-6 or np.linalg.det(R) < 0:
        raise ValueError(
            f"{field} rotation is not orthonormal with det +1 "
            f"(|RᵀR - I| = {err:.2g}, det = {np.linalg.det(R):.3g})"
        )
    if not np.allclose(M[3], [0, 0, 0, 1]):
        raise ValueError(f"{field} last row must be [0, 0, 0, 1]")
    return RigidTransform(RotationMatrix(R), M[:3, 3])


@dataclasses.dataclass(kw_only=True)
class Cylinder:
    """A cylinder of ``radius`` and ``length`` (m) about P's z axis."""

    # Radius (m), in [0.005, 0.15].
    radius: float
    # Length along the axis (m), in [0.005, 0.40].
    length: float
    # Pose of the primitive in the world.
    X_WP: RigidTransform = dataclasses.field(default_factory=RigidTransform)

    def __post_init__(self):
        self.radius = _check_length(
            "Cylinder", "radius", self.radius, MIN_SIZE, MAX_SIZE
        )
        self.length = _check_length(
            "Cylinder", "length", self.length, MIN_SIZE, MAX_LENGTH
        )
        self.X_WP = as_rigid_transform(self.X_WP, "Cylinder.X_WP")

    @property
    def kind(self) -> str:
        return "cylinder"

    def half_extents(self) -> np.ndarray:
        return np.array([self.radius, self.radius, 0.5 * self.length])


@dataclasses.dataclass(kw_only=True)
class Sphere:
    """A sphere of ``radius`` (m) centred at P."""

    # Radius (m), in [0.005, 0.15].
    radius: float
    # Pose of the primitive in the world.
    X_WP: RigidTransform = dataclasses.field(default_factory=RigidTransform)

    def __post_init__(self):
        self.radius = _check_length("Sphere", "radius", self.radius, MIN_SIZE, MAX_SIZE)
        self.X_WP = as_rigid_transform(self.X_WP, "Sphere.X_WP")

    @property
    def kind(self) -> str:
        return "sphere"

    def half_extents(self) -> np.ndarray:
        return np.full(3, self.radius)


@dataclasses.dataclass(kw_only=True)
class FlatBox:
    """A box with full edge lengths ``size`` = (x, y, z) (m) along P's axes.

    The smallest edge is the thickness; the two others must each be at least
    as long as it (ties are allowed: a cube is a "flat" box of aspect 1).
    """

    # Full edge lengths (m) along P's x, y, z; thickness in [0.002, 0.15],
    # the two long edges in [0.005, 0.40].
    size: tuple[float, float, float]
    # Pose of the primitive in the world.
    X_WP: RigidTransform = dataclasses.field(default_factory=RigidTransform)

    def __post_init__(self):
        try:
            size = tuple(self.size)
        except TypeError:
            raise ValueError(
                f"FlatBox.size must be three edge lengths, got {self.size!r}"
            ) from None
        if len(size) != 3:
            raise ValueError(f"FlatBox.size must have 3 entries, got {len(size)}")
        vals = [
            _check_length("FlatBox", f"size[{k}]", s, MIN_THICKNESS, MAX_LENGTH)
            for k, s in enumerate(size)
        ]
        if min(vals) > MAX_SIZE:
            raise ValueError(
                f"FlatBox.size thickness {min(vals):g} m exceeds {MAX_SIZE:g} m"
            )
        self.size = tuple(vals)
        self.X_WP = as_rigid_transform(self.X_WP, "FlatBox.X_WP")

    @property
    def kind(self) -> str:
        return "box"

    @property
    def thin_axis(self) -> int:
        return int(np.argmin(self.size))

    @property
    def half_thickness(self) -> float:
        return 0.5 * min(self.size)

    def half_extents(self) -> np.ndarray:
        return 0.5 * np.asarray(self.size)


Primitive = Cylinder | Sphere | FlatBox


def make_primitive(kind: str, **kwargs) -> Primitive:
    """``make_primitive("cylinder", radius=0.025, length=0.12)`` and so on."""
    table = {"cylinder": Cylinder, "sphere": Sphere, "box": FlatBox}
    if kind not in table:
        raise ValueError(
            f"primitive kind {kind!r} is not one of {', '.join(sorted(table))}"
        )
    return table[kind](**kwargs)


def planning_primitives() -> dict[str, Primitive]:
    """The primitive sizes the published experiments planned on (their
    size-robustness experiment), by name: cylinders r = 1.5/2.5/3.5 cm
    (12 cm long), spheres R = 3.0/3.75/4.5 cm, 7.5 cm flat boxes of
    half-thickness 0.5/1.25/2.0 cm."""
    return {
        "cylinder_1.5": Cylinder(radius=0.015, length=0.12),
        "cylinder_2.5": Cylinder(radius=0.025, length=0.12),
        "cylinder_3.5": Cylinder(radius=0.035, length=0.12),
        "sphere_3.0": Sphere(radius=0.03),
        "sphere_3.75": Sphere(radius=0.0375),
        "sphere_4.5": Sphere(radius=0.045),
        "box_0.5": FlatBox(size=(0.01, 0.075, 0.075)),
        "box_1.25": FlatBox(size=(0.025, 0.075, 0.075)),
        "box_2.0": FlatBox(size=(0.04, 0.075, 0.075)),
    }


def primitive_shape(primitive: Primitive):
    """The Drake shape of a primitive (finite cylinder, sphere, box)."""
    from pydrake.geometry import Box
    from pydrake.geometry import Cylinder as CylinderShape
    from pydrake.geometry import Sphere as SphereShape

    if isinstance(primitive, Cylinder):
        return CylinderShape(primitive.radius, primitive.length)
    if isinstance(primitive, Sphere):
        return SphereShape(primitive.radius)
    if isinstance(primitive, FlatBox):
        return Box(*primitive.size)
    raise ValueError(
        f"expected a Cylinder, Sphere or FlatBox, got {type(primitive).__name__}"
    )


def shape_sdf(shape, p_G: np.ndarray) -> np.ndarray:
    """Signed distance (m, negative inside) of points p_G (n, 3; in the
    shape's frame) to a Drake capsule, box, cylinder or sphere: the hand's
    collision shapes and the primitives'."""
    from pydrake.geometry import Box, Capsule
    from pydrake.geometry import Cylinder as CylinderShape
    from pydrake.geometry import Sphere as SphereShape

    p_G = np.atleast_2d(np.asarray(p_G, dtype=float))
    if isinstance(shape, Capsule):
        z = np.clip(p_G[:, 2], -0.5 * shape.length(), 0.5 * shape.length())
        d = p_G - np.column_stack([np.zeros((len(p_G), 2)), z])
        return np.linalg.norm(d, axis=1) - shape.radius()
    if isinstance(shape, Box):
        q = np.abs(p_G) - 0.5 * np.array([shape.width(), shape.depth(), shape.height()])
        outside = np.linalg.norm(np.maximum(q, 0.0), axis=1)
        return outside + np.minimum(q.max(axis=1), 0.0)
    if isinstance(shape, CylinderShape):
        q = np.column_stack(
            [
                np.linalg.norm(p_G[:, :2], axis=1) - shape.radius(),
                np.abs(p_G[:, 2]) - 0.5 * shape.length(),
            ]
        )
        outside = np.linalg.norm(np.maximum(q, 0.0), axis=1)
        return outside + np.minimum(q.max(axis=1), 0.0)
    if isinstance(shape, SphereShape):
        return np.linalg.norm(p_G, axis=1) - shape.radius()
    raise TypeError(f"shape_sdf: no signed distance for {type(shape).__name__}")
