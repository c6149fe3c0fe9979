"""Primitives and grasp parameters: validation and Table I."""

import math

import numpy as np
import pytest
from pydrake.math import RigidTransform, RollPitchYaw

from drake_vmc.grasps import GraspParams, GraspType
from drake_vmc.primitives import Cylinder, FlatBox, Sphere, make_primitive


@pytest.mark.parametrize(
    "factory, field",
    [
        (lambda v: Cylinder(radius=v, length=0.1), "Cylinder.radius"),
        (lambda v: Cylinder(radius=0.02, length=v), "Cylinder.length"),
        (lambda v: Sphere(radius=v), "Sphere.radius"),
        (lambda v: FlatBox(size=(v, 0.07, 0.07)), "FlatBox.size[0]"),
    ],
)
@pytest.mark.parametrize("bad", [0.0, -0.01, math.nan, math.inf, "abc", 2.0])
def test_bad_sizes_name_the_field(factory, field, bad):
    with pytest.raises(ValueError, match=field.replace("[", r"\[").replace("]", r"\]")):
        factory(bad)


def test_pose_must_be_a_rotation():
    M = np.eye(4)
    M[0, 0] = 1.2  # not orthonormal
    with pytest.raises(ValueError, match="Sphere.X_WP.*orthonormal"):
        Sphere(radius=0.03, X_WP=M)
    M = np.diag([1.0, 1.0, -1.0, 1.0])  # a reflection
    with pytest.raises(ValueError, match="Cylinder.X_WP"):
        Cylinder(radius=0.03, length=0.1, X_WP=M)
    X = RigidTransform(RollPitchYaw(0.1, 0.2, 0.3), [0.1, 0, 0])
    s = Sphere(radius=0.03, X_WP=X.GetAsMatrix4())
    assert s.X_WP.IsNearlyEqualTo(X, 1e-12)


def test_box_thin_axis_and_defaults():
    b = FlatBox(size=(0.075, 0.01, 0.075))
    assert b.thin_axis == 1 and b.half_thickness == pytest.approx(0.005)
    assert b.default_grasp_type is GraspType.LATERAL_PINCH
    assert Cylinder(radius=0.02, length=0.1).default_grasp_type is GraspType.MEDIUM_WRAP
    assert Sphere(radius=0.02).default_grasp_type is GraspType.POWER_SPHERE
    with pytest.raises(ValueError, match="primitive kind 'cone'"):
        make_primitive("cone", radius=0.02)


def test_grasp_type_parse():
    assert GraspType.parse("medium-wrap") is GraspType.MEDIUM_WRAP
    assert GraspType.parse("POWER_SPHERE") is GraspType.POWER_SPHERE
    with pytest.raises(ValueError, match="grasp_type 'pinch' is not one of"):
        GraspType.parse("pinch")


TABLE_I = {
    GraspType.MEDIUM_WRAP: (5.0, 5.0, 0.05, 1.5, 0.5, 0.05, 0.1, 0.01),
    GraspType.POWER_SPHERE: (5.0, 5.0, 0.05, 1.0, 0.1, 0.15, 0.2, 0.01),
    GraspType.LATERAL_PINCH: (5.0, 5.0, 0.1, 1.0, 1.0, 0.05, 0.1, 0.005),
}


@pytest.mark.parametrize("g", list(GraspType))
def test_defaults_are_table_one(g):
    p = GraspParams.default(g)
    got = (p.k_s, p.c_max, p.k0, p.alpha, p.beta, p.c0, p.c1, p.d)
    assert got == TABLE_I[g]
    assert p.gamma == 1.05


def test_params_validation_and_yaml(tmp_path):
    with pytest.raises(ValueError, match="GraspParams.k0 must be > 0"):
        GraspParams(k0=0.0)
    with pytest.raises(ValueError, match="GraspParams.c1 must be >= 0"):
        GraspParams(c1=-1.0)
    with pytest.raises(ValueError, match="GraspParams.gamma must be >= 1"):
        GraspParams(gamma=0.9)
    with pytest.raises(ValueError, match="unknown joint 'rh_XXJ9'"):
        GraspParams(preshape={"rh_XXJ9": 0.1})
    path = tmp_path / "params.yaml"
    path.write_text("k0: 0.07\nalpha: 1.2\npreshape:\n  rh_THJ4: 1.0\n")
    p = GraspParams.load(path)
    assert (p.k0, p.alpha, p.preshape) == (0.07, 1.2, {"rh_THJ4": 1.0})
    assert p.k_s == 5.0  # untouched fields keep the defaults
    assert GraspParams(d=0.01).tau == pytest.approx(-0.01 / math.log(0.2))


def test_config_validation_names_the_field():
    from drake_vmc.planner import PlannerConfig
    from drake_vmc.validation import ValidationConfig

    with pytest.raises(ValueError, match="PlannerConfig.log_period must be > 0"):
        PlannerConfig(log_period=-1.0)
    with pytest.raises(ValueError, match="PlannerConfig.max_settle_time must be a"):
        PlannerConfig(max_settle_time=math.nan)
    with pytest.raises(ValueError, match="ValidationConfig.hold_time must be > 0"):
        ValidationConfig(hold_time=0.0)
    with pytest.raises(ValueError, match="ValidationConfig.primitive_position"):
        ValidationConfig(primitive_position=(math.nan, 0.0))
    assert ValidationConfig(support_height=-0.1).support_height == -0.1
