"""The verdict of a trial, as a pure function of its recorded signals.

``judge`` decides; ``GraspOutcome`` is the record a trial returns. Frames
(the package key): C the palm, O the real object.
"""

from __future__ import annotations

import dataclasses
import enum

import numpy as np

DIGITS = ("ff", "mf", "rf", "lf", "th", "palm")


class Reason(enum.StrEnum):
    """Why a trial ended as it did (``str`` values: ``Reason.HELD == "held"``)."""

    HELD = "held"
    # Lifted by less than half the lift, no hand contact at the end.
    DROPPED = "dropped"
    # Lifted by less than half the lift, still touched by the hand.
    NOT_LIFTED = "not_lifted"
    # Lifted, but at the end touching its support or closer than clearance.
    TOUCHING_SUPPORT = "touching_support"
    # Lifted and clear, but moved slip_bound or more relative to the palm.
    SLIPPED = "slipped"
    # The hand at its approach pose already overlaps the object.
    APPROACH_COLLISION = "approach_collision"
    # The physics (or the online planner) failed; ``detail`` says how.
    DIVERGED = "diverged"


@dataclasses.dataclass(kw_only=True)
class TrialSignals:
    """What a trial recorded, everything ``judge`` needs."""

    # Sample times of the hold (s), and the object's position relative to
    # the palm at those times minus its value at the first (m, (n, 3)).
    hold_times: np.ndarray
    slip_history: np.ndarray
    # Height the object rose from its start (m).
    lift: float
    # Gap between the object's lowest point and its support's top (m).
    height_above_support: float
    # Whether the object touches its support (or the floor) at the end.
    touching_support: bool
    # Hand-object contacts at the end (surfaces and point pairs).
    hand_contacts: int


@dataclasses.dataclass(kw_only=True)
class Criterion:
    """The success criterion's thresholds."""

    # The lift the arm commands (m), > 0.
    lift_height: float
    # Largest slip relative to the palm that still counts as held (m).
    slip_bound: float
    # Least gap above the support at the end (m).
    clearance: float


def slip_of(signals: TrialSignals) -> float:
    """Largest displacement relative to the palm over the hold (m)."""
    h = np.asarray(signals.slip_history, dtype=float).reshape(-1, 3)
    return float(np.linalg.norm(h, axis=1).max()) if h.size else 0.0


def judge(signals: TrialSignals, criterion: Criterion) -> Reason:
    """The verdict: held when lifted by at least half the lift, clear of the
    support by ``clearance`` and not touching it, and slipping less than
    ``slip_bound`` relative to the palm over the hold."""
    if signals.lift < 0.5 * criterion.lift_height:
        return Reason.DROPPED if signals.hand_contacts == 0 else Reason.NOT_LIFTED
    if signals.touching_support or signals.height_above_support < criterion.clearance:
        return Reason.TOUCHING_SUPPORT
    if slip_of(signals) >= criterion.slip_bound:
        return Reason.SLIPPED
    return Reason.HELD


@dataclasses.dataclass
class GraspOutcome:
    """The record of one trial."""

    success: bool
    reason: Reason
    # Largest displacement of the object relative to the palm during the
    # hold (m); NaN when the simulation diverged.
    slip: float
    # Final rotation of the object relative to its planned orientation (deg):
    # the axis tilt for a cylinder, the full rotation angle otherwise.
    tilt_deg: float
    # Height the object rose from its start (m).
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
    # Deepest overlap of hand and object at the approach pose (m).
    approach_overlap: float = 0.0
    # Object position relative to the palm over the hold (samples, m).
    slip_history: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(0))
    # For "diverged": the simulator's message and the time it failed at.
    detail: str = ""

    def to_dict(self) -> dict:
        return dict(
            success=self.success,
            reason=Reason(self.reason).value,
            # NaN (no slip measured: the simulation diverged) -> null.
            slip_m=self.slip if np.isfinite(self.slip) else None,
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
            detail=self.detail,
        )
