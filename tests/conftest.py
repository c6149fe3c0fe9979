"""Shared, expensive fixtures: the plans on the nine planning sizes and the
three middle-size trials, computed once per session."""

import subprocess
import sys
from pathlib import Path

import pytest

from drake_vmc.common.primitives import planning_primitives

SHARED_MESHES = Path(__file__).resolve().parents[2] / "shared" / "objects" / "meshes"


def run_cli(*args: str) -> subprocess.CompletedProcess:
    """``drake-vmc ARGS`` in a subprocess, output captured as text."""
    return subprocess.run(
        [sys.executable, "-m", "drake_vmc.cli.main", *args],
        capture_output=True,
        text=True,
    )


# The middle planning size of each grasp type.
MIDDLE_NAMES = {
    "medium_wrap": "cylinder_2.5",
    "power_sphere": "sphere_3.75",
    "lateral_pinch": "box_1.25",
}


@pytest.fixture(scope="session")
def planning_plans():
    """plan_grasp of each of the nine planning sizes, by name."""
    from drake_vmc.vmc.planning import plan_grasp

    return {name: plan_grasp(prim) for name, prim in planning_primitives().items()}


@pytest.fixture(scope="session")
def middle_plans(planning_plans):
    """The middle-size plan of each grasp type, by grasp type value."""
    return {g: planning_plans[name] for g, name in MIDDLE_NAMES.items()}


@pytest.fixture(scope="session")
def middle_outcomes(middle_plans):
    """validate_grasp of each middle-size plan on its own primitive."""
    from drake_vmc.station.trial import validate_grasp

    return {g: validate_grasp(plan) for g, plan in middle_plans.items()}


@pytest.fixture(scope="session")
def planning_outcomes(planning_plans, middle_outcomes):
    """validate_grasp of each planning-size plan on its own primitive."""
    from drake_vmc.station.trial import validate_grasp

    middle = {name: middle_outcomes[g] for g, name in MIDDLE_NAMES.items()}
    return {
        name: middle.get(name) or validate_grasp(plan)
        for name, plan in planning_plans.items()
    }
