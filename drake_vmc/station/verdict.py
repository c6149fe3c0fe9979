"""The verdict of a trial, as a pure function of its recorded signals.

``judge`` decides; ``GraspOutcome`` is the record a trial returns. Frames
(the package key): W world, C the palm, O the real object.

The success criterion is the published one made strict: the object rises
with the hand by at least ``rise_fraction`` of the commanded lift, moves at
most ``slip_bound`` relative to the palm from the end of the closure through
the lift and the hold, and at the end does not touch its support.
"""

from __future__ import annotations

import dataclasses
import enum

import numpy as np

DIGITS = ("ff", "mf", "rf", "lf", "th", "palm")
# m; an object whose centre drops more than this below its start before the
# hand touches it fell: more than it sinks into a compliant support, less
# than the height of the lowest stand.
FALL_DROP = 0.02


class Reason(enum.StrEnum):
    """Why a trial ended as it did (``str`` values: ``Reason.HELD == "held"``)."""

    HELD = "held"
    # Still in the hand and off its support at the end, but it moved more
    # than slip_bound relative to the palm or rose less than rise_fraction of
    # the lift.
    SLIPPED = "slipped"
    # Touched by the hand but not held: at the end on its support (or the
    # floor), or out of the hand.
    DROPPED = "dropped"
    # The hand never touched the object (and it stayed on its support).
    MISSED = "missed"
    # The object left its support before the hand touched it (it fell
    # more than fall_drop): the presentation did not stand.
    FELL = "fell"
    # Not held, and the approach had already moved it by more than
    # push_tolerance: lost before the fingers closed.
    PUSHED_AWAY = "pushed_away"
    # The arm cannot reach the pre-grasp, the approach path or the lift (an
    # IK failure, or a path that would touch the support); ``detail`` has
    # the solver's message.
    UNREACHABLE = "unreachable"
    # The physics (or the online planner) failed; ``detail`` says how.
    DIVERGED = "diverged"
    # No grasp suits the object (no graspable primitive fits it, and it has
    # no part to take): no trial ran; ``detail`` has each fit's reason.
    NO_GRASP = "no_grasp"


@dataclasses.dataclass(kw_only=True)
class TrialSignals:
    """What a trial recorded, everything ``judge`` needs: samples over the
    whole trial and the times its phases start."""

    # Sample times (s), increasing, (n,).
    times: np.ndarray
    # The object's position in world, p_WO (m, (n, 3)).
    p_WO: np.ndarray
    # The object's position relative to the palm, p_CO (m, (n, 3)).
    p_CO: np.ndarray
    # Magnitude of the summed hand-on-object contact force (N, (n,)).
    hand_force: np.ndarray
    # Whether the object touches its support or the floor ((n,), bool).
    support_contact: np.ndarray
    # The fingers start closing at t_close (the end of the approach) and
    # the arm starts lifting at t_lift (the end of the closure) (s).
    t_close: float
    t_lift: float


@dataclasses.dataclass(kw_only=True)
class Criterion:
    """The success criterion's thresholds."""

    # The lift the arm commands (m), > 0.
    lift_height: float
    # The object must rise by at least this fraction of lift_height, (0, 1].
    rise_fraction: float = 0.9
    # Largest motion relative to the palm from the end of the closure on
    # that still counts as held (m).
    slip_bound: float = 0.01
    # A failed trial whose object the approach moved by more than this (m)
    # is "pushed_away".
    push_tolerance: float = 0.01
    # A hand-object force above this (N) counts as a touch.
    touch_force: float = 1e-3
    # An object whose centre drops more than this (m) below its start
    # before the hand first touches it "fell" (FALL_DROP).
    fall_drop: float = FALL_DROP


def _index_at(signals: TrialSignals, t: float) -> int:
    """The last sample at or before t (the first sample if none)."""
    k = int(np.searchsorted(signals.times, t + 1e-9, side="right")) - 1
    return max(k, 0)


def slip_history(signals: TrialSignals) -> np.ndarray:
    """p_CO minus its value at the end of the closure, from there on (m, (m, 3))."""
    k = _index_at(signals, signals.t_lift)
    p = np.asarray(signals.p_CO, dtype=float).reshape(-1, 3)
    return p[k:] - p[k]


def slip_of(signals: TrialSignals) -> float:
    """Largest motion relative to the palm from the end of the closure (m)."""
    h = slip_history(signals)
    return float(np.linalg.norm(h, axis=1).max()) if h.size else 0.0


def rise_of(signals: TrialSignals) -> float:
    """How far the object rose from the start of the lift to the end (m)."""
    p = np.asarray(signals.p_WO, dtype=float).reshape(-1, 3)
    return float(p[-1, 2] - p[_index_at(signals, signals.t_lift), 2])


def approach_displacement(signals: TrialSignals) -> float:
    """How far the object moved from its start by the end of the approach (m)."""
    p = np.asarray(signals.p_WO, dtype=float).reshape(-1, 3)
    return float(np.linalg.norm(p[_index_at(signals, signals.t_close)] - p[0]))


def fell_before_touch(signals: TrialSignals, criterion: Criterion) -> bool:
    """Whether the object's centre dropped more than ``fall_drop`` below its
    start before the hand first touched it (or by the end, untouched)."""
    force = np.asarray(signals.hand_force, dtype=float)
    z = np.asarray(signals.p_WO, dtype=float).reshape(-1, 3)[:, 2]
    touched = np.flatnonzero(force > criterion.touch_force)
    k = int(touched[0]) if touched.size else len(z)
    return bool(k > 0 and np.min(z[:k]) < z[0] - criterion.fall_drop)


def judge(signals: TrialSignals, criterion: Criterion) -> Reason:
    """The verdict (see the module docstring for the criterion). A failure
    is classified by the state at the end: still in the hand and off the
    support, "slipped"; otherwise "fell" if it left its support before the
    hand touched it, "missed" if the hand never touched it, "pushed_away"
    if the approach had moved it, else "dropped"."""
    force = np.asarray(signals.hand_force, dtype=float)
    on_support = bool(np.asarray(signals.support_contact)[-1])
    rise_ok = rise_of(signals) >= criterion.rise_fraction * criterion.lift_height
    if rise_ok and not on_support and slip_of(signals) <= criterion.slip_bound:
        return Reason.HELD
    if fell_before_touch(signals, criterion):
        return Reason.FELL
    if not np.any(force > criterion.touch_force):
        return Reason.MISSED
    if force[-1] > criterion.touch_force and not on_support:
        return Reason.SLIPPED
    if approach_displacement(signals) > criterion.push_tolerance:
        return Reason.PUSHED_AWAY
    return Reason.DROPPED


@dataclasses.dataclass
class GraspOutcome:
    """The record of one trial."""

    success: bool
    reason: Reason
    # Largest motion of the object relative to the palm from the end of
    # the closure to the end of the hold (m); NaN when the trial did not run.
    slip: float
    # Final rotation of the object relative to its start (deg): the axis
    # tilt for a cylinder, the full rotation angle otherwise.
    tilt_deg: float
    # Height the object rose from the start of the lift to the end (m).
    lift: float
    # Hydroelastic contact surfaces with the object at the end, per digit
    # (ff, mf, rf, lf, th) and the palm.
    contacts: dict[str, int]
    # Magnitude of the summed contact forces of all hand contacts on the
    # object at the end (N).
    grip_force: float
    # Hand-object contacts at the end: hydroelastic surfaces and point pairs
    # (point contact is only the fallback where a pair cannot be
    # hydroelastic).
    hydroelastic_contacts: int
    point_contacts: int
    object_mass: float
    sim_time: float
    wall_time: float
    plan_wall_time: float = 0.0
    # Diagnostic: deepest overlap of the hand at its grasp pose with the
    # object at its start (m); > 0 means the approach will touch it.
    approach_overlap: float = 0.0
    # How far the approach moved the object (m).
    approach_displacement: float = 0.0
    # Least signed distance between the robot and the support along the
    # approach path (m).
    approach_clearance: float = float("nan")
    # Largest finger or thumb joint torque commanded over the closure and
    # the hold (N·m), and the limit it is clipped to.
    max_finger_torque: float = 0.0
    finger_torque_limit: float = 0.0
    # Sample times (s) and histories over the whole trial: rise of the
    # object above its start (m), its rotation from its start (deg), the
    # hand-on-object force (N).
    times: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(0))
    lift_history: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(0))
    tilt_history: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(0))
    grip_history: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(0))
    # Object position relative to the palm from the end of the closure,
    # minus its value there (samples, m).
    slip_history: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(0))
    # Hand force on the object by digit (DIGITS), at ``times`` (N, (n, 6)).
    digit_force_history: np.ndarray = dataclasses.field(
        default_factory=lambda: np.zeros((0, len(DIGITS)))
    )
    # For "unreachable" and "diverged": the solver's or simulator's message.
    detail: str = ""
    # What was doubtful before the trial ran (an open mesh, an object
    # heavier than the grip's estimated capacity).
    warnings: list[str] = dataclasses.field(default_factory=list)

    def to_dict(self) -> dict:
        d = self._to_dict()
        if self.warnings:
            d["warnings"] = list(self.warnings)
        return d

    def _to_dict(self) -> dict:
        finite = lambda v: v if np.isfinite(v) else None  # noqa: E731
        return dict(
            success=self.success,
            reason=Reason(self.reason).value,
            # NaN (no slip measured: the trial did not run) -> null.
            slip_m=finite(self.slip),
            tilt_deg=self.tilt_deg,
            lift_m=self.lift,
            contacts=self.contacts,
            grip_force_n=self.grip_force,
            hydroelastic_contacts=self.hydroelastic_contacts,
            point_contacts=self.point_contacts,
            object_mass_kg=self.object_mass,
            validation_sim_s=self.sim_time,
            validation_wall_s=self.wall_time,
            approach_overlap_m=self.approach_overlap,
            approach_displacement_m=self.approach_displacement,
            approach_clearance_m=finite(self.approach_clearance),
            max_finger_torque_nm=self.max_finger_torque,
            finger_torque_limit_nm=self.finger_torque_limit,
            detail=self.detail,
        )
