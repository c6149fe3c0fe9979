"""The published robustness under the strict verdict (held: rises >= 90 %
of the lift, slips <= 1 cm relative to the palm from the end of the closure,
off its support at the end): every planning size at exact match, each
middle-size plan on the published object sizes within 1 cm (box 0.5 cm) of
its primitive, and on its primitive displaced and turned.
"""

import dataclasses

import numpy as np
import pytest
from pydrake.math import RigidTransform, RollPitchYaw

from drake_vmc.common.primitives import Cylinder, FlatBox, Sphere, planning_primitives
from drake_vmc.station.scenario import SupportSpec, ValidationConfig
from drake_vmc.station.trial import validate_grasp

PLANNING = list(planning_primitives())


@pytest.mark.parametrize("name", PLANNING)
def test_every_planning_size_is_held_at_exact_match(planning_outcomes, name):
    out = planning_outcomes[name]
    print(
        f"\n{name}: {out.reason} slip {out.slip * 1e3:.1f} mm, rise "
        f"{out.lift * 100:.1f} cm, tilt {out.tilt_deg:.0f} deg"
    )
    assert out.success, (out.reason, out.slip, out.lift)
    assert out.slip <= 0.01 and out.lift >= 0.09


def _object(kind: str, size: float):
    """An object of the published set (m): cylinder radius (12 cm long),
    sphere radius, 7.5 cm square flat box of half-thickness ``size``."""
    if kind == "cylinder":
        return Cylinder(radius=size, length=0.12)
    if kind == "sphere":
        return Sphere(radius=size)
    return FlatBox(size=(2 * size, 0.075, 0.075))


# The object-set sizes (DESIGN: 9 per type) within 1 cm (box: 0.5 cm) of
# each middle planning size, the middle size itself aside.
SIZE_CASES = (
    [("medium_wrap", "cylinder", r) for r in (0.015, 0.02, 0.0225, 0.0275, 0.03, 0.035)]
    + [
        ("power_sphere", "sphere", r)
        for r in (0.03, 0.0325, 0.035, 0.04, 0.0425, 0.045)
    ]
    + [("lateral_pinch", "box", h) for h in (0.0075, 0.01, 0.015, 0.0175)]
)


@pytest.mark.parametrize("g, kind, size", SIZE_CASES)
def test_middle_plan_holds_smaller_and_larger_objects(middle_plans, g, kind, size):
    out = validate_grasp(middle_plans[g], _object(kind, size))
    print(
        f"\n{g} on {kind} {size * 100:.2f} cm: {out.reason} slip "
        f"{out.slip * 1e3:.1f} mm, rise {out.lift * 100:.1f} cm, "
        f"grip {out.grip_force:.0f} N, peak torque {out.max_finger_torque:.2f}"
    )
    assert out.success, (out.reason, out.slip, out.lift)


def _pose(dx=0.0, dy=0.0, dz=0.0, rx=0.0, ry=0.0, rz=0.0) -> RigidTransform:
    return RigidTransform(RollPitchYaw(np.radians([rx, ry, rz])), [dx, dy, dz])


# X_PO of the pose-error experiment. The wrap's primitive frame has its
# axis (z) vertical, x and y horizontal; the sphere's and the box's have y
# vertical, the box's x its thin axis and z its horizontal face axis.
POSE_CASES = [
    # 2 cm towards the palm: the palm meets the cylinder on the approach and
    # pushes it along its table to where the plan expects it (the guard's
    # filtered force stays under its 2 N), and the fingers close on it.
    pytest.param("medium_wrap", _pose(dx=0.02), id="wrap_x+2cm"),
    pytest.param("medium_wrap", _pose(dx=-0.02), id="wrap_x-2cm"),
    pytest.param("medium_wrap", _pose(dy=0.02), id="wrap_y+2cm"),
    pytest.param("medium_wrap", _pose(dy=-0.02), id="wrap_y-2cm"),
    pytest.param("medium_wrap", _pose(rz=20.0), id="wrap_turned_20deg"),
    # 3 cm on the sides where the fingers draw the cylinder in: it slides on
    # the 3 MPa mat (on 10 MPa it could tip on its rim and turn in the hand
    # at the lift: 5 of 16 trials at 1.6-2.6 cm slipped 11-22 mm).
    pytest.param("medium_wrap", _pose(dx=0.03), id="wrap_x+3cm"),
    pytest.param("medium_wrap", _pose(dy=0.03), id="wrap_y+3cm"),
    pytest.param("power_sphere", _pose(dx=0.02), id="sphere_x+2cm"),
    # 2 cm towards the little finger: the digits reach the ball together
    # (closure_replay; at 2.1-2.3 cm, replayed as recorded, the little
    # finger rolls it off its cradle before the thumb arrives).
    pytest.param("power_sphere", _pose(dx=-0.02), id="sphere_x-2cm"),
    pytest.param("power_sphere", _pose(dz=0.02), id="sphere_z+2cm"),
    pytest.param("power_sphere", _pose(dz=-0.02), id="sphere_z-2cm"),
    pytest.param("lateral_pinch", _pose(dz=0.01), id="box_face+1cm"),
    pytest.param("lateral_pinch", _pose(dz=-0.01), id="box_face-1cm"),
    pytest.param("lateral_pinch", _pose(rx=15.0), id="box_turned+15deg"),
    pytest.param("lateral_pinch", _pose(rx=-15.0), id="box_turned-15deg"),
]


@pytest.mark.parametrize("g, X_PO", POSE_CASES)
def test_middle_plan_holds_displaced_and_turned_objects(middle_plans, g, X_PO):
    out = validate_grasp(middle_plans[g], X_PO=X_PO)
    print(
        f"\n{g} at {X_PO.translation()}: {out.reason} slip "
        f"{out.slip * 1e3:.1f} mm, pushed {out.approach_displacement * 1e3:.1f} mm"
    )
    assert out.success, (out.reason, out.slip, out.lift)


def _reason_trial(middle_plans, case: str):
    wrap = middle_plans["medium_wrap"]
    if case == "slipped":
        # The pinch's box weighing 0.9 kg (as a steel part would, against
        # its 56 g in PLA): lifted 8 cm, but it slides 17 mm down the
        # pinch (0.8 kg: 11 mm; 1.2 kg: dropped).
        return validate_grasp(middle_plans["lateral_pinch"], object_mass=0.9)
    if case == "dropped":
        # 4 cm away from the palm: only the fingertips reach it, and it
        # falls over as they close.
        return validate_grasp(wrap, X_PO=_pose(dx=-0.04))
    if case == "pushed_away":
        # 8 cm towards the palm: the hand sweeps it 8.7 cm along the table
        # (at 6 cm it is swept 7 cm and still held).
        return validate_grasp(wrap, X_PO=_pose(dx=0.08))
    if case == "missed":
        # 30 cm off, on its own table: the hand closes on air.
        return validate_grasp(wrap, X_PO=_pose(dx=0.3))
    # unreachable: the primitive 2.5 m from the robot.
    return validate_grasp(wrap, support=SupportSpec(primitive_position=[2.5, 0.0]))


@pytest.mark.parametrize(
    "case", ["slipped", "dropped", "pushed_away", "missed", "unreachable"]
)
def test_each_failure_reason_from_a_scenario_built_for_it(middle_plans, case):
    out = _reason_trial(middle_plans, case)
    print(f"\n{case}: {out.to_dict()}")
    assert (out.success, out.reason) == (False, case)
    if case == "slipped":
        assert out.slip > 0.01 and out.lift > 0.05 and out.grip_force > 1.0
    if case == "pushed_away":
        assert out.approach_displacement > 0.01
    if case == "missed":
        assert np.all(out.grip_history <= 1e-3)
    if case == "unreachable":
        assert "unreachable" in out.detail and "IK" in out.detail
        assert np.isnan(out.slip) and out.sim_time == 0.0


@pytest.mark.slow
@pytest.mark.parametrize("name", PLANNING)
def test_planning_verdicts_equal_at_four_times_finer_step(
    planning_plans, planning_outcomes, name
):
    """The default step is not what decides a verdict: at a 4x finer step
    every planning size ends the same way (slips differ by up to 7 mm on
    the 1 cm box, 1.5 mm on the others; both within the bound)."""
    cfg = ValidationConfig()
    fine = validate_grasp(
        planning_plans[name],
        config=dataclasses.replace(cfg, time_step=cfg.time_step / 4),
    )
    out = planning_outcomes[name]
    print(f"\n{name}: slip {out.slip * 1e3:.2f} / {fine.slip * 1e3:.2f} mm")
    assert (out.reason, out.success) == (fine.reason, fine.success)
