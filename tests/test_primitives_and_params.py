"""Primitives and grasp parameters: validation and Table I."""

import math

import numpy as np
import pytest
from conftest import run_cli
from pydrake.math import RigidTransform, RollPitchYaw

from drake_vmc.common.grasps import (
    GRASP_FOR_PRIMITIVE,
    PUBLISHED_GRASPS,
    GraspParams,
    GraspType,
)
from drake_vmc.common.primitives import Cylinder, FlatBox, Sphere, make_primitive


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
    assert GRASP_FOR_PRIMITIVE[b.kind] is GraspType.LATERAL_PINCH
    assert GRASP_FOR_PRIMITIVE["cylinder"] is GraspType.MEDIUM_WRAP
    assert GRASP_FOR_PRIMITIVE[Sphere(radius=0.02).kind] is GraspType.POWER_SPHERE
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


@pytest.mark.parametrize("g", PUBLISHED_GRASPS)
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
    from drake_vmc.station.scenario import SupportSpec, ValidationConfig
    from drake_vmc.vmc.planner_config import PlannerConfig

    with pytest.raises(ValueError, match="PlannerConfig.log_period must be > 0"):
        PlannerConfig(log_period=-1.0)
    with pytest.raises(ValueError, match="PlannerConfig.max_settle_time must be a"):
        PlannerConfig(max_settle_time=math.nan)
    with pytest.raises(ValueError, match="ValidationConfig.hold_time must be > 0"):
        ValidationConfig(hold_time=0.0)
    with pytest.raises(ValueError, match="SupportSpec.primitive_position"):
        SupportSpec(primitive_position=[math.nan, 0.0])
    assert SupportSpec(height=-0.1).height == -0.1


# (file contents, class loaded, text the error must contain)
BAD_YAML = [
    ("k00: 1.0\n", "GraspParams", "['k00'] were unknown"),
    ("k0: -1.0\n", "GraspParams", "GraspParams.k0 must be > 0"),
    ("k0: .nan\n", "GraspParams", "GraspParams.k0 must be a finite number"),
    ("k0: stiff\n", "GraspParams", "GraspParams.k0:"),
    ("c0: -0.1\n", "GraspParams", "GraspParams.c0 must be >= 0"),
    ("terminal_mass: 0\n", "GraspParams", "GraspParams.terminal_mass must be > 0"),
    ("time_step: 0\n", "PlannerConfig", "PlannerConfig.time_step must be > 0"),
    ("time_step: -0.01\n", "ValidationConfig", "ValidationConfig.time_step"),
    ("finger_kd: .nan\n", "ValidationConfig", "ValidationConfig.finger_kd"),
    ("object_density: 0\n", "ValidationConfig", "ValidationConfig.object_density"),
    ("rise_fraction: 1.5\n", "ValidationConfig", "ValidationConfig.rise_fraction"),
    ("approach_distance: 0\n", "ValidationConfig", "approach_distance must be > 0"),
    ("approach_stop_force: -1\n", "ValidationConfig", "approach_stop_force"),
    (
        "approach_direction: [0, 0, 0]\n",
        "ValidationConfig",
        "ValidationConfig.approach_direction must be empty or three",
    ),
    ("approach_direction: [1, 0]\n", "ValidationConfig", "approach_direction"),
]


@pytest.mark.parametrize("text, cls, message", BAD_YAML)
def test_bad_config_files_name_the_field(tmp_path, text, cls, message):
    from drake_vmc.station.scenario import ValidationConfig
    from drake_vmc.vmc.planner_config import PlannerConfig

    schema = {
        "GraspParams": GraspParams,
        "PlannerConfig": PlannerConfig,
        "ValidationConfig": ValidationConfig,
    }[cls]
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(ValueError) as e:
        schema.load(path)
    assert message in str(e.value) and "bad.yaml" in str(e.value)


BAD_SCENARIOS = [
    ("validation:\n  lift_height: -1\n", "ValidationConfig.lift_height"),
    ("validation:\n  time_step: fast\n", "ValidationScenario.validation.time_step"),
    ("planner:\n  max_joint_speed: 0\n", "PlannerConfig.max_joint_speed"),
    ("params:\n  k0: -1\n", "GraspParams.k0 must be > 0"),
    ("object:\n  mass: -2\n", "ObjectSpec.mass must be in (0, 8] kg"),
    ("object:\n  kind: teapot\n", "ObjectSpec.kind must be one of"),
    ("primitive:\n  kind: cone\n", "PrimitiveSpec.kind must be one of"),
    ("primitive:\n  kind: sphere\n  radius: 1.5\n", "Sphere.radius"),
    ("grasp_type: fist\n", "grasp_type 'fist' is not one of"),
    ("hand_reference: telepathy\n", "ValidationScenario.hand_reference"),
    ("support:\n  height: .nan\n", "SupportSpec.height"),
    ("lift: 0.1\n", "['lift'] were unknown"),
]


@pytest.mark.parametrize("text, message", BAD_SCENARIOS)
def test_bad_scenario_files_name_the_field(tmp_path, text, message):
    from drake_vmc.station.scenario import load_scenario

    path = tmp_path / "scenario.yaml"
    path.write_text(text)
    with pytest.raises(ValueError) as e:
        load_scenario(path)
    assert message in str(e.value)


@pytest.mark.parametrize(
    "flag, text, message",
    [
        ("--params", "k00: 1.0\n", "['k00'] were unknown"),
        ("--params", "k0: -1.0\n", "GraspParams.k0 must be > 0"),
        ("--params", "alpha: many\n", "GraspParams.alpha:"),
        ("--planner-config", "time_step: 0\n", "PlannerConfig.time_step"),
        ("--scenario", "validation:\n  hold_time: 0\n", "ValidationConfig.hold_time"),
        ("--validation-config", "arm_kp: -5\n", "ValidationConfig.arm_kp"),
    ],
)
def test_cli_bad_config_exits_2_naming_the_field(tmp_path, flag, text, message):
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    command = "plan" if flag in ("--params", "--planner-config") else "grasp"
    prim = [] if flag == "--scenario" else ["sphere", "--radius", "0.03"]
    r = run_cli(command, *prim, flag, str(path))
    assert r.returncode == 2, r.stderr
    assert message in r.stderr and "Traceback" not in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1


def test_cli_planning_error_is_one_line_exit_1(tmp_path):
    path = tmp_path / "stiff.yaml"
    path.write_text("k0: 1.0e7\n")
    r = run_cli(
        "plan",
        "cylinder",
        "--radius",
        "0.025",
        "--length",
        "0.12",
        "--params",
        str(path),
    )
    assert r.returncode == 1
    assert r.stderr.startswith("drake-vmc plan: planning failed: virtual hand diverged")
    assert "internal error" not in r.stderr and "Traceback" not in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1


def test_yaml_preshape_replaces_the_default(tmp_path):
    path = tmp_path / "p.yaml"
    path.write_text("preshape:\n  rh_THJ2: -0.1\n")
    p = GraspParams.load(path, defaults=GraspParams.default("medium_wrap"))
    assert p.preshape == {"rh_THJ2": -0.1}  # not merged with THJ4/THJ5
