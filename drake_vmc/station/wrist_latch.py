"""The free wrist held where the closure left it when the lift starts.

A free wrist (``GraspParams.wrist_stiffness`` 0, the power sphere's) turns
the replica hand round the primitive as its virtual fingers settle.
Replayed on the real hand, that turn comes while the fingers close on an
object its support holds: the supported object stops it, and when the
lift frees the object the wrist completes its turn and swings the object
down in the hand. ``WristLatch`` passes the references through until the
lift, then holds the wrist's references at the angles its joints had when
the lift began (``ValidationConfig.free_wrist`` "latched"): what the
closure reached, which a ball the wrist could turn freely round reaches
as planned.
"""

from __future__ import annotations

from pydrake.systems.framework import BasicVector, Context, LeafSystem

from drake_vmc.common.robots import HAND_JOINT_NAMES, digit_joint_indices


class WristLatch(LeafSystem):
    """Holds the wrist's references from ``lift_time`` on at the angles its
    joints had then.

    .. pydrake_system::

        name: WristLatch
        input_ports:
        - hand_position_reference
        - hand_state
        output_ports:
        - latched_hand_position_reference

    ``hand_position_reference`` (24, Shadow order) passes through until the
    first update at or after ``lift_time``, which samples the wrist's
    measured positions (``hand_state``: 24 positions, then velocities);
    from then on the wrist's entries are those. Updated every ``period``.
    """

    def __init__(self, period: float, lift_time: float):
        super().__init__()
        n = len(HAND_JOINT_NAMES)
        self._wrist = digit_joint_indices(HAND_JOINT_NAMES, "wr")
        self._lift_time = float(lift_time)
        self._ref = self.DeclareVectorInputPort("hand_position_reference", n)
        self._q = self.DeclareVectorInputPort("hand_state", 2 * n)
        # State: latched flag, then the wrist's latched positions.
        self._state = self.DeclareDiscreteState(1 + len(self._wrist))
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._update)
        self.DeclareVectorOutputPort(
            "latched_hand_position_reference",
            n,
            self._calc,
            prerequisites_of_calc={
                self.xd_ticket(),
                self.input_port_ticket(self._ref.get_index()),
            },
        )

    def get_hand_position_reference_input_port(self):
        return self._ref

    def get_hand_state_input_port(self):
        return self._q

    def _update(self, context: Context, state) -> None:
        x = context.get_discrete_state(0).get_value().copy()
        if x[0] == 0.0 and context.get_time() >= self._lift_time:
            q = self._q.Eval(context)
            x[0] = 1.0
            x[1:] = q[self._wrist]
        state.get_mutable_vector(0).SetFromVector(x)

    def _calc(self, context: Context, output: BasicVector) -> None:
        r = self._ref.Eval(context).copy()
        x = context.get_discrete_state(0).get_value()
        if x[0] != 0.0:
            r[self._wrist] = x[1:]
        output.SetFromVector(r)
