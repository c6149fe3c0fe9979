"""judge(): the verdict as a pure function of recorded signals, at its
thresholds."""

import numpy as np
import pytest

from drake_vmc.verdict import Criterion, Reason, TrialSignals, judge, slip_of

CRIT = Criterion(lift_height=0.10, slip_bound=0.02, clearance=0.01)


def _signals(**changes) -> TrialSignals:
    base = dict(
        hold_times=np.arange(1, 101) * 0.05,
        slip_history=np.zeros((100, 3)),
        lift=0.10,
        height_above_support=0.10,
        touching_support=False,
        hand_contacts=6,
    )
    base.update(changes)
    return TrialSignals(**base)


def _slip(peak: float) -> np.ndarray:
    h = np.zeros((100, 3))
    h[60] = [0.6 * peak, 0.0, 0.8 * peak]  # |.| = peak at one sample
    return h


def test_held_when_every_condition_holds():
    assert judge(_signals(), CRIT) is Reason.HELD


@pytest.mark.parametrize(
    "lift, contacts, expected",
    [
        (0.0499, 0, Reason.DROPPED),
        (0.0499, 3, Reason.NOT_LIFTED),
        (0.0500, 0, Reason.HELD),
    ],
)
def test_lift_threshold_is_half_the_lift(lift, contacts, expected):
    s = _signals(lift=lift, hand_contacts=contacts)
    assert judge(s, CRIT) is expected


@pytest.mark.parametrize(
    "gap, touching, expected",
    [
        (0.00999, False, Reason.TOUCHING_SUPPORT),
        (0.01, False, Reason.HELD),
        (0.05, True, Reason.TOUCHING_SUPPORT),
    ],
)
def test_support_clearance(gap, touching, expected):
    s = _signals(height_above_support=gap, touching_support=touching)
    assert judge(s, CRIT) is expected


@pytest.mark.parametrize(
    "peak, expected",
    [(0.0199, Reason.HELD), (0.02, Reason.SLIPPED), (0.05, Reason.SLIPPED)],
)
def test_slip_threshold(peak, expected):
    s = _signals(slip_history=_slip(peak))
    assert slip_of(s) == pytest.approx(peak)
    assert judge(s, CRIT) is expected


def test_dropped_takes_precedence_over_slip_and_support():
    s = _signals(
        lift=0.0, hand_contacts=0, touching_support=True, slip_history=_slip(0.1)
    )
    assert judge(s, CRIT) is Reason.DROPPED


def test_reason_values_are_their_json_strings():
    assert Reason.HELD == "held" and Reason("slipped") is Reason.SLIPPED
