"""A reflex of a hand that feels: a digit that touches first waits.

A position-controlled digit that meets the object before the others goes
on towards its reference, the plan's squeeze and the object's pose error
deep, and pushes a light object off its stand before the opposing digits
arrive (E2's balls and boxes). A person's finger that touches first stops
and waits for the thumb. ``TouchHold`` holds each digit that touches the
object at the position where it touched until the object is caught (the
thumb and a finger, or the palm, both touch it), then lets every digit
go on to its reference: the grip squeezes once the object is between
opposing digits. Off by default (``ValidationConfig.touch_hold``): the
grip it forms late lets a ball sink in it as the arm lifts, a slip that
the hand without it does not make (``results/tactile/``).
"""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import BasicVector, Context, LeafSystem

from drake_vmc.common.robots import HAND_JOINT_NAMES, digit_joint_indices
from drake_vmc.station.verdict import DIGITS

# N: a digit touches when it presses on the object with at least this.
TOUCH_FORCE = 0.1
# s: once the object is caught, the held digits go on to their references
# over this long.
RELEASE_TIME = 0.3

_FINGERS = ("ff", "mf", "rf", "lf")


class TouchHold(LeafSystem):
    """Holds each digit that touches the object until the object is caught.

    .. pydrake_system::

        name: TouchHold
        input_ports:
        - hand_position_reference
        - digit_forces
        - hand_state
        output_ports:
        - held_hand_position_reference

    ``hand_position_reference`` (24, Shadow order) passes through, except
    that a digit whose ``digit_forces`` entry (``DIGITS``) reaches
    ``TOUCH_FORCE`` while the object is not caught keeps the positions its
    joints had then (``hand_state``: 24 positions, then velocities). The
    object is caught when the thumb and a finger touch it (or the palm and
    a finger, a wrap's palm opposing its fingers); from then on the held
    digits go on to their references over ``RELEASE_TIME`` (a jump would
    shove the object in the new grip), and from ``end_time`` (the lift)
    every reference passes through. Updated every ``period``.
    """

    def __init__(
        self, period: float, start_time: float = 0.0, end_time: float = np.inf
    ):
        super().__init__()
        n = len(HAND_JOINT_NAMES)
        self._joints = {
            d: digit_joint_indices(HAND_JOINT_NAMES, d) for d in _FINGERS + ("th",)
        }
        self._end_time = float(end_time)
        self._ref = self.DeclareVectorInputPort("hand_position_reference", n)
        self._forces = self.DeclareVectorInputPort("digit_forces", len(DIGITS))
        self._q = self.DeclareVectorInputPort("hand_state", 2 * n)
        # State: held flag per digit (5), held positions (24), caught (1),
        # the time it was caught (1).
        self._state = self.DeclareDiscreteState(5 + n + 2)
        self.DeclarePeriodicDiscreteUpdateEvent(period, start_time, self._update)
        self.DeclareVectorOutputPort(
            "held_hand_position_reference",
            n,
            self._calc,
            prerequisites_of_calc={
                self.time_ticket(),
                self.xd_ticket(),
                self.input_port_ticket(self._ref.get_index()),
            },
        )

    def get_hand_position_reference_input_port(self):
        return self._ref

    def get_digit_forces_input_port(self):
        return self._forces

    def get_hand_state_input_port(self):
        return self._q

    def _update(self, context: Context, state) -> None:
        x = context.get_discrete_state(0).get_value().copy()
        t = context.get_time()
        caught = x[-2] != 0.0
        if not caught and t >= self._end_time:
            x[-2], x[-1] = 1.0, t - RELEASE_TIME
        elif not caught:
            f = self._forces.Eval(context)
            touch = {d: f[DIGITS.index(d)] >= TOUCH_FORCE for d in DIGITS}
            finger = any(touch[d] for d in _FINGERS)
            if finger and (touch["th"] or touch["palm"]):
                x[-2], x[-1] = 1.0, t
            else:
                q = self._q.Eval(context)[: len(HAND_JOINT_NAMES)]
                for k, d in enumerate(_FINGERS + ("th",)):
                    if touch[d] and x[k] == 0.0:
                        x[k] = 1.0
                        x[5 + self._joints[d]] = q[self._joints[d]]
        state.get_mutable_vector(0).SetFromVector(x)

    def _calc(self, context: Context, output: BasicVector) -> None:
        r = self._ref.Eval(context).copy()
        x = context.get_discrete_state(0).get_value()
        # The held digits' share of their hold: 1 until caught, then down
        # to 0 over RELEASE_TIME.
        w = 1.0
        if x[-2] != 0.0:
            w = max(0.0, 1.0 - (context.get_time() - x[-1]) / RELEASE_TIME)
        if w > 0.0:
            for k, d in enumerate(_FINGERS + ("th",)):
                if x[k] != 0.0:
                    j = self._joints[d]
                    r[j] = w * x[5 + j] + (1.0 - w) * r[j]
        output.SetFromVector(r)
