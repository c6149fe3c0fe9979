"""Default hand placement relative to the primitive, per grasp type.

Frames (the package key): P the primitive, H the hand base (``rh_forearm``;
the palm faces H's −y, the fingers point along H's +z, the thumb is on H's
+x side). The rules
follow the reference implementation (VMRobotControl.jl), computed from the
primitive's size rather than hard-coded:

- medium wrap: the cylinder axis along H's x; its centre, in H's y–z plane,
  on the circle of radius ``r + clearance`` tangent to the index finger's
  axis line and to the thumb's axis line at the preshape (the cylinder sits
  in the V between index and opposed thumb, ``clearance`` off both axes),
  but no lower than ``KNUCKLE_DROP`` below the index knuckle;
- power sphere: centre at (0, −R − SPHERE_PALM_OFFSET, 0.33) in H, i.e. on
  the palm face below the knuckles;
- lateral pinch: thin axis along H's x, the inner face on the index
  finger's radial side (at the preshape the index capsules touch it, signed
  distance 0: the index starts on its face): centre (0.042 + t, −0.03, z) with
  z = max(0.37, 0.335 + half-height) so that the box clears the palm.
"""

from __future__ import annotations

import functools

import numpy as np
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.plant import MultibodyPlant

from drake_vmc.common.grasps import GraspParams, GraspType
from drake_vmc.common.primitives import Cylinder, FlatBox, Primitive, Sphere
from drake_vmc.common.robots import HAND_JOINT_NAMES, AddShadowHand
from drake_vmc.vmc.hand_points import HAND_POINTS, HandPointKinematics

# m; the reference used r + 0.01. With our pad geometry the middle phalanges
# of a small cylinder's wrap end 8 mm proud of the surface at 0.01, and
# within 5 mm at 0.015 (r = 1.5 cm); from r = 2.5 cm on, every middle
# phalanx ends within 2 mm of its rest depth with either value
# (tests/test_planner.py::test_clearance_choice).
CYLINDER_CLEARANCE = 0.015
# m; the cylinder centre is kept no lower (along H's z) than this below the
# index knuckle, so that small cylinders lie under the proximal phalanges
# instead of deep in the V between thumb and palm.
KNUCKLE_DROP = 0.01
# m; the reference put the sphere's centre R + 0.021 off the hand's y = 0
# plane. Our palm box's front face is at y = −0.022 and its top edge just
# below the sphere's centre height, so that rule started every power-sphere
# trial with the ball 0.5–0.8 mm inside the palm edge (an approach that
# would strike the ball); 0.023 leaves ~1 mm.
SPHERE_PALM_OFFSET = 0.023


def preshape_vector(params: GraspParams) -> np.ndarray:
    """The preshape as a 24-vector in Shadow order (unnamed joints at 0)."""
    q = np.zeros(len(HAND_JOINT_NAMES))
    for name, value in params.preshape.items():
        q[HAND_JOINT_NAMES.index(name)] = value
    return q


@functools.cache
def _kinematic_hand() -> MultibodyPlant:
    """The 24-joint hand welded at H = W, for kinematics only (built once)."""
    plant = MultibodyPlant(0.0)
    AddShadowHand(plant, coupled=False, X_WH=RigidTransform(), hydroelastic=False)
    plant.Finalize()
    return plant


def _hand_points_at(q: np.ndarray, frames: list[str]) -> dict[str, np.ndarray]:
    """p_HQ of the named frames' origins at joint positions q."""
    plant = _kinematic_hand()
    ctx = plant.CreateDefaultContext()
    plant.SetPositions(ctx, q)
    return {
        f: plant.GetFrameByName(f).CalcPoseInWorld(ctx).translation() for f in frames
    }


@functools.cache
def _hand_point_kinematics() -> HandPointKinematics:
    return HandPointKinematics(_kinematic_hand())


def hand_extent_below(q: np.ndarray, R_WH: RotationMatrix) -> float:
    """How far (m) the hand at joint positions q reaches below its base
    frame's origin along world −z, when oriented R_WH: the lowest of its
    points (link centres of mass and fingertips) less their pad radii."""
    q = np.asarray(q, dtype=float)
    p_HQ = _hand_point_kinematics().CalcFromState(q, np.zeros_like(q)).p
    rho = np.array([p.rho for p in HAND_POINTS])
    z = p_HQ @ R_WH.matrix()[2, :]
    return float(-(z - rho).min())


def default_X_PH(
    primitive: Primitive, grasp_type: GraspType, params: GraspParams
) -> RigidTransform:
    """The hand base pose in the primitive frame for ``grasp_type``."""
    if grasp_type is GraspType.MEDIUM_WRAP:
        if not isinstance(primitive, Cylinder):
            raise ValueError("medium_wrap placement needs a Cylinder primitive")
        p = _hand_points_at(
            preshape_vector(params),
            ["rh_ffknuckle", "rh_fftip", "rh_thproximal", "rh_thtip"],
        )
        rho = primitive.radius + CYLINDER_CLEARANCE
        yz = lambda v: np.array([v[1], v[2]])  # noqa: E731
        k, tip = yz(p["rh_ffknuckle"]), yz(p["rh_fftip"])
        b = yz(p["rh_thproximal"])
        d = yz(p["rh_thtip"]) - b
        d /= np.linalg.norm(d)
        cross = lambda a, c: a[0] * c[1] - a[1] * c[0]  # noqa: E731
        side = np.sign(cross(d, tip - b))
        c_y = k[0] - rho  # palm side (−y) of the index axis
        if abs(d[0]) < 1e-6:
            raise ValueError("thumb line parallel to the index line; change preshape")
        c_z = b[1] + (side * rho + d[1] * (c_y - b[0])) / d[0]
        c_z = max(c_z, k[1] - KNUCKLE_DROP)
        p_HP = np.array([0.0, c_y, c_z])
        R_HP = RotationMatrix(np.array([[0, 0, 1], [1, 0, 0], [0, 1, 0]], float))
        return RigidTransform(R_HP, p_HP).inverse()
    if grasp_type is GraspType.POWER_SPHERE:
        if not isinstance(primitive, Sphere):
            raise ValueError("power_sphere placement needs a Sphere primitive")
        return RigidTransform([0.0, primitive.radius + SPHERE_PALM_OFFSET, -0.33])
    if not isinstance(primitive, FlatBox):
        raise ValueError("lateral_pinch placement needs a FlatBox primitive")
    k = primitive.thin_axis
    R = np.zeros((3, 3))
    R[0, k] = R[1, (k + 1) % 3] = R[2, (k + 2) % 3] = 1.0
    h = primitive.half_extents()
    t = primitive.half_thickness
    p_HP = np.array([0.042 + t, -0.03, max(0.37, 0.335 + h[(k + 2) % 3])])
    return RigidTransform(RotationMatrix(R), p_HP).inverse()
