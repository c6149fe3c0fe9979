"""judge(): the strict verdict as a pure function of recorded signals, at
its thresholds, and the classification of failures."""

import numpy as np
import pytest

from drake_vmc.station.verdict import (
    Criterion,
    Reason,
    TrialSignals,
    approach_displacement,
    judge,
    rise_of,
    slip_of,
)

CRIT = Criterion(lift_height=0.10)
DT = 0.05
T_CLOSE, T_LIFT, T_HOLD = 1.2, 3.2, 4.2
TIMES = np.arange(0, 185) * DT  # to 9.2 s


def _held() -> dict:
    """A clean hold: the object rests until the lift, rises 10 cm with the
    palm and stays put relative to it; touched from the closure on."""
    n = TIMES.size
    z = np.clip((TIMES - T_LIFT) / (T_HOLD - T_LIFT), 0, 1) * 0.10
    p_WO = np.column_stack([np.full(n, 0.75), np.zeros(n), 0.25 + z])
    return dict(
        times=TIMES,
        p_WO=p_WO,
        p_CO=np.tile([0.0, -0.05, 0.08], (n, 1)),
        hand_force=np.where(TIMES >= T_CLOSE, 20.0, 0.0),
        support_contact=TIMES < T_LIFT + 0.1,
        t_close=T_CLOSE,
        t_lift=T_LIFT,
    )


def _signals(**changes) -> TrialSignals:
    base = _held()
    base.update(changes)
    return TrialSignals(**base)


def _slipping(peak: float, start: float = T_LIFT) -> np.ndarray:
    """p_CO that moves by ``peak`` (m) at one sample after ``start``."""
    p = _held()["p_CO"].copy()
    k = int(np.searchsorted(TIMES, start + 1.0))
    p[k] += [0.6 * peak, 0.0, 0.8 * peak]
    return p


def test_a_clean_hold_is_held():
    s = _signals()
    assert judge(s, CRIT) is Reason.HELD
    assert rise_of(s) == pytest.approx(0.10)
    assert slip_of(s) == 0.0


@pytest.mark.parametrize(
    "rise, expected", [(0.0899, Reason.SLIPPED), (0.0901, Reason.HELD)]
)
def test_rise_threshold_is_ninety_percent_of_the_lift(rise, expected):
    """The object must rise at least 90 % of the lift with the hand (here
    still in the hand, off the support: short of it is a slip)."""
    p = _held()["p_WO"].copy()
    p[:, 2] = 0.25 + np.clip((TIMES - T_LIFT) / 1.0, 0, 1) * rise
    assert judge(_signals(p_WO=p), CRIT) is expected


@pytest.mark.parametrize(
    "peak, expected",
    [(0.0099, Reason.HELD), (0.0101, Reason.SLIPPED)],
)
def test_slip_bound_is_one_centimetre_relative_to_the_palm(peak, expected):
    s = _signals(p_CO=_slipping(peak))
    assert slip_of(s) == pytest.approx(peak)
    assert judge(s, CRIT) is expected


def test_slip_counts_from_the_end_of_the_closure():
    """Motion of the object in the palm before the lift (the fingers pulling
    it in while they close) is not slip; from the end of the closure on,
    through lift and hold, it is."""
    p = _held()["p_CO"].copy()
    p[TIMES < T_LIFT] += [0.03, 0.0, 0.0]  # moved 3 cm during the closure
    s = _signals(p_CO=p)
    assert slip_of(s) == 0.0 and judge(s, CRIT) is Reason.HELD
    s = _signals(p_CO=_slipping(0.02, start=T_HOLD))  # during the hold
    assert judge(s, CRIT) is Reason.SLIPPED


def test_touching_the_support_at_the_end_is_not_held():
    contact = _held()["support_contact"].copy()
    contact[-1] = True
    assert judge(_signals(support_contact=contact), CRIT) is Reason.DROPPED


def test_never_touched_is_missed():
    n = TIMES.size
    s = _signals(
        hand_force=np.zeros(n),
        p_WO=np.tile([0.75, 0.0, 0.25], (n, 1)),
        support_contact=np.ones(n, bool),
    )
    assert judge(s, CRIT) is Reason.MISSED
    # A touch below the threshold force is not a touch.
    s = _signals(
        hand_force=np.full(n, 0.5 * CRIT.touch_force),
        p_WO=np.tile([0.75, 0.0, 0.25], (n, 1)),
        support_contact=np.ones(n, bool),
    )
    assert judge(s, CRIT) is Reason.MISSED


@pytest.mark.parametrize(
    "drop, touched, expected",
    [
        (0.0199, False, Reason.MISSED),
        (0.0201, False, Reason.FELL),
        # Fell off its stand, then brushed by the closing hand on the floor.
        (0.0201, True, Reason.FELL),
    ],
)
def test_leaving_the_support_before_the_hand_touches_is_fell(drop, touched, expected):
    """The object drops more than fall_drop (2 cm) before the first touch:
    the presentation did not stand, which is no miss of the hand's."""
    n = TIMES.size
    p = np.tile([0.75, 0.0, 0.25], (n, 1))
    p[TIMES >= 0.6, 2] -= drop
    force = np.where(touched & (TIMES > T_CLOSE), 3.0, 0.0)
    s = _signals(hand_force=force, p_WO=p, support_contact=np.ones(n, bool))
    assert judge(s, CRIT) is expected


def test_a_touch_before_the_fall_is_not_fell():
    """Knocked off by the hand: touched first, so the hand's doing."""
    n = TIMES.size
    p = np.tile([0.75, 0.0, 0.25], (n, 1))
    p[TIMES >= T_CLOSE + 0.2, 2] -= 0.2
    force = np.where((TIMES > T_CLOSE) & (TIMES < T_CLOSE + 0.3), 3.0, 0.0)
    s = _signals(hand_force=force, p_WO=p, support_contact=np.ones(n, bool))
    assert judge(s, CRIT) is Reason.DROPPED


def _on_the_floor(moved_before_closure: float) -> dict:
    """Touched, then on the floor at the end; the approach had moved it by
    ``moved_before_closure`` (m)."""
    n = TIMES.size
    p = np.tile([0.75, 0.0, 0.25], (n, 1))
    p[TIMES >= T_CLOSE - 0.3, 0] += moved_before_closure
    p[TIMES >= T_LIFT, 2] = 0.02
    force = np.where((TIMES > 0.8) & (TIMES < T_LIFT), 5.0, 0.0)
    return dict(p_WO=p, hand_force=force, support_contact=np.ones(n, bool))


@pytest.mark.parametrize(
    "moved, expected",
    [(0.0099, Reason.DROPPED), (0.0101, Reason.PUSHED_AWAY)],
)
def test_lost_after_the_approach_moved_it_is_pushed_away(moved, expected):
    s = _signals(**_on_the_floor(moved))
    assert approach_displacement(s) == pytest.approx(moved)
    assert judge(s, CRIT) is expected


def test_in_the_hand_but_short_or_moved_is_slipped_not_dropped():
    """Still touched by the hand and off the support at the end, but it slid
    2 cm down the palm: slipped."""
    assert judge(_signals(p_CO=_slipping(0.02)), CRIT) is Reason.SLIPPED


def test_reason_values_are_their_json_strings():
    assert Reason.HELD == "held" and Reason("pushed_away") is Reason.PUSHED_AWAY
    assert {r.value for r in Reason} == {
        "held",
        "slipped",
        "dropped",
        "missed",
        "fell",
        "pushed_away",
        "unreachable",
        "diverged",
        "no_grasp",
    }
