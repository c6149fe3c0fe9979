"""A pose error in the estimate rather than in the object: the real object
stands on its support as placed, the primitive the plan is made on is off
by the inverse (``object_placement.estimate_off_by``), and the relative
pose is the one the object-moved error gives."""

import dataclasses

import numpy as np
import pytest
from pydrake.math import RigidTransform, RollPitchYaw

from drake_vmc.experiments.specs import ExperimentSpec, TrialSpec, perturbation
from drake_vmc.station.object_placement import (
    canonical_primitive_pose,
    estimate_off_by,
)
from drake_vmc.station.scenario import SupportSpec
from drake_vmc.station.trial import grasp_scenario, validate_grasp
from drake_vmc.station.verdict import Reason


@pytest.mark.parametrize(
    "g, X_PO",
    [
        ("medium_wrap", perturbation("rx", 30.0)),
        ("power_sphere", perturbation("x", -0.03)),
        ("lateral_pinch", RigidTransform(RollPitchYaw(0.2, -0.3, 0.1), [0, 0.01, 0])),
    ],
)
def test_the_object_stays_where_the_placement_puts_it(middle_plans, g, X_PO):
    plan = middle_plans[g]
    scenario = grasp_scenario(plan)
    X_WP, support = estimate_off_by(
        scenario, plan.primitive, plan.grasp_type, plan.X_PH, X_PO
    )
    nominal = canonical_primitive_pose(
        scenario, plan.primitive, plan.grasp_type, plan.X_PH
    )
    # The object (at X_WP · X_PO) is where the error-free placement puts
    # the primitive; the plan's primitive is off by the inverse.
    assert np.allclose((X_WP @ X_PO).GetAsMatrix4(), nominal.GetAsMatrix4(), atol=1e-12)
    assert np.allclose(
        (nominal.inverse() @ X_WP).GetAsMatrix4(),
        X_PO.inverse().GetAsMatrix4(),
        atol=1e-12,
    )
    assert (
        support.kind
        == {
            "medium_wrap": "pedestal",
            "power_sphere": "post",
            "lateral_pinch": "pedestal",
        }[g]
    )


def test_an_estimate_that_lies_does_not_lay_the_object_down(middle_plans):
    plan = middle_plans["medium_wrap"]
    # Turned 80 degrees, the estimated cylinder lies; the object stands.
    X_PO = perturbation("rx", 80.0)
    _, support = estimate_off_by(
        grasp_scenario(plan), plan.primitive, plan.grasp_type, plan.X_PH, X_PO
    )
    assert support.kind == "pedestal"
    # A support given explicitly is kept.
    given = grasp_scenario(plan, support=SupportSpec(kind="table", height=0.25))
    _, support = estimate_off_by(
        given, plan.primitive, plan.grasp_type, plan.X_PH, X_PO
    )
    assert (support.kind, support.height) == ("table", 0.25)


def test_a_turned_estimate_leaves_the_object_on_its_support(middle_plans):
    """The wrap's cylinder turned 20 degrees on a post tilted with it falls
    before the hand comes; the same relative pose as an estimate's error
    leaves it standing, and the turned hand holds it."""
    plan = middle_plans["medium_wrap"]
    X_PO = perturbation("rx", 20.0)
    moved = validate_grasp(plan, X_PO=X_PO)
    assert moved.reason == Reason.FELL
    X_WP, support = estimate_off_by(
        grasp_scenario(plan), plan.primitive, plan.grasp_type, plan.X_PH, X_PO
    )
    out = validate_grasp(plan, X_PO=X_PO, X_WP=X_WP, support=support)
    print(f"\nestimate off by 20 deg: {out.reason}, slip {out.slip * 1e3:.1f} mm")
    assert out.success, (out.reason, out.slip, out.lift)


def test_the_pose_error_is_checked_and_recorded():
    with pytest.raises(ValueError, match="pose_error must be one of object, estimate"):
        ExperimentSpec(kind="pose", axes={"medium_wrap": ["x"]}, pose_error="hand")
    trial = TrialSpec(
        experiment="e",
        method="vmc",
        grasp_type="medium_wrap",
        plan_size="cylinder_2.5",
        object_kind="cylinder",
        object_size=0.025,
        axis="rx",
        magnitude=20.0,
    )
    assert "pose_error" not in trial.to_dict()
    shifted = dataclasses.replace(trial, pose_error="estimate")
    assert shifted.to_dict()["pose_error"] == "estimate"
