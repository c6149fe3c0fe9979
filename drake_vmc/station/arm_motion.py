"""The arm's motion in a trial: wait at the pre-grasp, approach along a
straight Cartesian path with a contact guard, hold while the hand closes,
lift, hold.

Frames (the package key): W world, H the hand base.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from pydrake.systems.framework import BasicVector, Context, LeafSystem
from pydrake.trajectories import PiecewisePolynomial


@dataclasses.dataclass
class TrialPhases:
    """Start times of the trial's phases (s): the arm moves the hand from its
    pre-grasp to its grasp pose from ``approach`` to ``close``, the hand
    closes from ``close``, the arm lifts from ``lift`` to ``hold`` and holds
    until ``end``."""

    approach: float
    close: float
    lift: float
    hold: float
    end: float


def smooth_fraction(tau):
    """The cubic time scaling 3τ² − 2τ³: 0 to 1 with zero speed at both ends
    (τ clipped to [0, 1]; a float or an array)."""
    tau = np.clip(tau, 0.0, 1.0)
    return tau * tau * (3.0 - 2.0 * tau)


def _scaling(tau: float) -> tuple[float, float]:
    """(3τ² − 2τ³, its derivative) for a scalar τ clipped to [0, 1]; plain
    floats, as it runs at every simulation step."""
    if tau <= 0.0:
        return 0.0, 0.0
    if tau >= 1.0:
        return 1.0, 0.0
    return tau * tau * (3.0 - 2.0 * tau), 6.0 * tau * (1.0 - tau)


class GuardedArmTrajectory(LeafSystem):
    """The arm's desired state over a trial, with a guarded approach.

    .. pydrake_system::

        name: GuardedArmTrajectory
        input_ports:
        - object_contact
        output_ports:
        - arm_desired_state

    ``q_path`` are the arm postures along the straight approach path at the
    path fractions ``fractions`` (0: pre-grasp, 1: grasp), ``q_lift`` those
    of the lift's end above the path at ``lift_fractions``. The hand waits
    at the pre-grasp until ``phases.approach``, then moves along the path
    with a cubic time scaling until ``phases.close``. The approach is
    guarded, as a real arm's move to
    contact is: once the hand presses on the object with more than
    ``stop_force`` (``object_contact[0]``, an ``ObjectContactSensor``'s hand
    force, sampled every ``period`` and low-pass filtered with time constant
    ``filter_time``, as a wrist force sensor's reading is), the path
    fraction it had reached is frozen and the hand stays there (the fingers
    close from there; an object larger than the primitive is not shoved
    across its support by a stiff arm). From ``phases.lift`` the arm lifts
    from wherever the approach ended, straight up, and holds from
    ``phases.hold``.
    ``arm_desired_state`` is the six joint positions then velocities. With
    ``stop_force`` = inf the approach is not guarded.

    The filter (20 ms, a choice) is what makes the guard independent of the
    simulation step: a hand pushing a light object along its support meets
    it in a train of impacts; at 7.5 ms steps one of them read 2.55 N for a
    single step and stopped the approach 2 cm short, at 2.5 ms steps the
    same push peaked at 1.7 N and went on (the filtered force is 0.7 N in
    both). A sustained press of twice ``stop_force`` trips it in 14 ms.
    """

    def __init__(
        self,
        q_path: list[np.ndarray],
        fractions: np.ndarray,
        q_lift: list[np.ndarray],
        lift_fractions: np.ndarray,
        phases: TrialPhases,
        *,
        stop_force: float,
        period: float,
        filter_time: float = 0.02,
    ):
        super().__init__()
        self._path = PiecewisePolynomial.CubicShapePreserving(
            np.asarray(fractions, dtype=float), np.column_stack(q_path), True
        )
        # The lift as a joint displacement from the path, interpolated
        # between the lift_fractions: it changes slowly along the path, so
        # interpolating it (not the lifted postures) keeps the lift's end
        # within 0.1 mm of lift_height above any stop (tests/test_station.py).
        lift_s = np.asarray(lift_fractions, dtype=float)
        dq = [
            np.asarray(q, dtype=float) - self._path.value(s_k).ravel()
            for q, s_k in zip(q_lift, lift_s, strict=True)
        ]
        self._lift = PiecewisePolynomial.CubicShapePreserving(
            lift_s, np.column_stack(dq), True
        )
        self._dpath = self._path.derivative()
        self._phases = phases
        self._still = {}
        self._stop_force = float(stop_force)
        self._contact = self.DeclareVectorInputPort("object_contact", 3)
        # The path fraction the approach is frozen at (1: not stopped), and
        # the filtered hand force (N).
        self._s_stop = self.DeclareDiscreteState([1.0])
        self._force = self.DeclareDiscreteState([0.0])
        self._alpha = period / (filter_time + period)
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._guard)
        self.DeclareVectorOutputPort(
            "arm_desired_state",
            12,
            self._calc,
            {self.time_ticket(), self.xd_ticket()},
        )

    def get_object_contact_input_port(self):
        return self._contact

    def get_arm_desired_state_output_port(self):
        return self.get_output_port(0)

    def stop_fraction(self, context: Context) -> float:
        """The path fraction at which the approach stopped (1: it did not)."""
        return float(context.get_discrete_state(self._s_stop).GetAtIndex(0))

    def _fraction(self, t: float) -> tuple[float, float]:
        """(s, ds/dt) of the unguarded approach at time t."""
        p = self._phases
        T = p.close - p.approach
        if T <= 0:
            return 1.0, 0.0
        s, ds = _scaling((t - p.approach) / T)
        return s, ds / T

    def _guard(self, context: Context, state) -> None:
        t = context.get_time()
        p = self._phases
        if not (p.approach <= t < p.close) or self.stop_fraction(context) < 1.0:
            return
        if self._contact.HasValue(context):
            f = context.get_discrete_state(self._force).GetAtIndex(0)
            f += self._alpha * (self._contact.Eval(context)[0] - f)
            state.get_mutable_vector(self._force).SetAtIndex(0, f)
            if f > self._stop_force:
                s, _ = self._fraction(t)
                state.get_mutable_vector(self._s_stop).SetAtIndex(0, s)

    def _state_at(self, t: float, s_stop: float) -> tuple[np.ndarray, np.ndarray]:
        """(q, v) desired at time t when the approach stops at s_stop."""
        p = self._phases
        # While the fingers close and during the hold the arm stands still:
        # those states are made once (the hold is half a trial's steps).
        if p.close <= t < p.lift or t >= p.hold:
            key = (t >= p.hold, s_stop)
            if key not in self._still:
                t_ref = p.hold if key[0] else p.close
                q, _ = self._moving_state_at(t_ref, s_stop)
                self._still[key] = (q, np.zeros_like(q))
            return self._still[key]
        return self._moving_state_at(t, s_stop)

    def _moving_state_at(self, t: float, s_stop: float):
        p = self._phases
        if t < p.lift:
            s, ds = self._fraction(t)
            if s >= s_stop:
                s, ds = s_stop, 0.0
            return self._path.value(s).ravel(), self._dpath.value(s).ravel() * ds
        q0 = self._path.value(s_stop).ravel()
        dq = self._lift.value(s_stop).ravel()
        T = p.hold - p.lift
        f, df = _scaling((t - p.lift) / T) if T > 0 else (1.0, 0.0)
        return q0 + f * dq, dq * (df / T if T > 0 else 0.0)

    def _calc(self, context: Context, output: BasicVector) -> None:
        q, v = self._state_at(context.get_time(), self.stop_fraction(context))
        output.SetFromVector(np.concatenate([q, v]))

    def desired_state_at(
        self, t: float, s_stop: float = 1.0
    ) -> tuple[np.ndarray, np.ndarray]:
        """(q, v) desired at time t when the approach stops at s_stop (1:
        the unguarded path)."""
        q, v = self._state_at(t, s_stop)
        return q.copy(), v.copy()

    def q_at(self, t: float, s_stop: float = 1.0) -> np.ndarray:
        """The desired positions at time t when the approach stops at s_stop
        (for checking the path's clearance before simulating)."""
        return self._state_at(t, s_stop)[0]
