"""Simulated depth cameras: Drake ``RgbdSensor`` views of the object on its
support (RenderEngineVtk, headless through EGL), a depth noise model
(``DepthNoise``), and the camera's configuration.

Frames (the package key): W world, D a depth camera (+z forward, +x
right, +y down).
"""

# No `from __future__ import annotations`: CameraConfig is loaded from YAML
# by yaml_load_typed, which reads its field types.

# No `from __future__ import annotations`: CameraConfig is loaded from YAML
# by yaml_load_typed, which reads its field types.

import ctypes
import dataclasses
import math

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.systems.framework import LeafSystem
from pydrake.systems.sensors import (
    ImageDepth32F,
    ImageLabel16I,
)

from drake_vmc.common.checks import YamlLoadable, check_numeric_fields
from drake_vmc.common.limits import (
    MAX_DEPTH_NOISE,
    MAX_IMAGE_SIDE,
    MAX_VIEWS,
    check_range,
)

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


class NoGraspError(PerceptionError):
    """The cameras saw the object, and no graspable primitive fits what they
    saw: no grasp suits it (an outcome, ``Reason.NO_GRASP``, not a fault)."""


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
        if not self.dropout < 1:
            raise ValueError(
                f"CameraConfig.dropout must be in [0, 1), got {self.dropout}"
            )
        check_range("CameraConfig.noise", self.noise, 0.0, MAX_DEPTH_NOISE, "m")
        # The cloud's size, and so the perception's memory and time, is
        # bounded by the pixels: a depth sensor's resolution, and a few views.
        check_range("CameraConfig.width", self.width, 1, MAX_IMAGE_SIDE, "pixels")
        check_range("CameraConfig.height", self.height, 1, MAX_IMAGE_SIDE, "pixels")
        check_range("CameraConfig.views", self.views, 1, MAX_VIEWS)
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
