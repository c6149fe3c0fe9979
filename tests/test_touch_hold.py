"""The touch reflex (``station.touch_hold.TouchHold``): a digit that
touches the object first holds where it touched until the object is caught
between opposing digits."""

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from drake_vmc.common.robots import HAND_JOINT_NAMES, digit_joint_indices
from drake_vmc.station.scenario import ValidationConfig, ValidationScenario
from drake_vmc.station.station import build_station
from drake_vmc.station.touch_hold import (
    RELEASE_TIME,
    TOUCH_FORCE,
    TouchHold,
)
from drake_vmc.station.verdict import DIGITS

N = len(HAND_JOINT_NAMES)
H = 0.01


def _forces(**touching):
    f = np.zeros(len(DIGITS))
    for d, v in touching.items():
        f[DIGITS.index(d)] = v
    return f


def test_a_first_touch_holds_until_the_thumb_opposes():
    dut = TouchHold(H)
    assert [dut.get_input_port(i).get_name() for i in range(3)] == [
        "hand_position_reference",
        "digit_forces",
        "hand_state",
    ]
    sim = Simulator(dut)
    ctx = sim.get_mutable_context()
    r = np.full(N, 0.8)
    q = np.full(N, 0.3)
    dut.get_hand_position_reference_input_port().FixValue(ctx, r)
    dut.get_hand_state_input_port().FixValue(ctx, np.concatenate([q, np.zeros(N)]))
    forces = dut.get_digit_forces_input_port().FixValue(ctx, _forces())
    sim.AdvanceTo(0.05)
    np.testing.assert_array_equal(dut.get_output_port().Eval(ctx), r)
    # The index touches (at the threshold): it holds where it is, the rest go on.
    forces.GetMutableData().set_value(_forces(ff=TOUCH_FORCE))
    sim.AdvanceTo(0.1)
    out = dut.get_output_port().Eval(ctx)
    ff = digit_joint_indices(HAND_JOINT_NAMES, "ff")
    np.testing.assert_array_equal(out[ff], q[ff])
    rest = np.setdiff1d(np.arange(N), ff)
    np.testing.assert_array_equal(out[rest], r[rest])
    # A second finger on the same side does not catch it; the thumb does,
    # and the held digits go on to their references over RELEASE_TIME.
    forces.GetMutableData().set_value(_forces(ff=1.0, mf=1.0))
    sim.AdvanceTo(0.15)
    np.testing.assert_array_equal(dut.get_output_port().Eval(ctx)[ff], q[ff])
    forces.GetMutableData().set_value(_forces(ff=1.0, th=1.0))
    sim.AdvanceTo(0.16)
    mid = dut.get_output_port().Eval(ctx)[ff]
    assert np.all((mid > q[ff]) & (mid < r[ff]))
    sim.AdvanceTo(0.16 + RELEASE_TIME + 0.02)
    np.testing.assert_array_equal(dut.get_output_port().Eval(ctx), r)


def test_palm_and_finger_catch_a_wrap():
    dut = TouchHold(H)
    sim = Simulator(dut)
    ctx = sim.get_mutable_context()
    dut.get_hand_position_reference_input_port().FixValue(ctx, np.ones(N))
    dut.get_hand_state_input_port().FixValue(ctx, np.zeros(2 * N))
    dut.get_digit_forces_input_port().FixValue(ctx, _forces(palm=2.0, lf=2.0))
    sim.AdvanceTo(0.05 + RELEASE_TIME)
    np.testing.assert_array_equal(dut.get_output_port().Eval(ctx), np.ones(N))


@pytest.mark.slow
def test_touch_hold_station_holds_the_default_cylinder():
    """In the station (between the references and the hand) the default
    grasp still holds its cylinder."""
    from drake_vmc.station.trial import run_trial

    scenario = ValidationScenario(validation=ValidationConfig(touch_hold=True))
    assert build_station(scenario).diagram.HasSubsystemNamed("touch_hold")
    out = run_trial(scenario)
    assert out.success, out.reason
