"""A candidate's rehearsal: its trial on its own primitive.

The choice ranks candidates on what the planner measures of the object's
points; it cannot tell whether the plan holds even the shape it was made
for. ``rehearse`` runs the candidate's whole trial (approach, close, lift,
hold) with the presented primitive itself as the object, of the mass the
planner was given (None: the primitive's volume at the default density),
where the presentation puts it: on a table, the primitive is raised to
rest on it where the fit reaches below it. It uses nothing of the true
object but what the candidate already assumes, so a robot can run it
before it moves: a plan that drops or lets slip its own primitive has no
reason to hold the object it stands for.

Frames (the package key): W world, P the primitive, O the object.
"""

from __future__ import annotations

import numpy as np
from pydrake.math import RigidTransform

from drake_vmc.common.primitives import primitive_shape
from drake_vmc.objects.presentation import MeshPresentation
from drake_vmc.station.real_objects import lowest_point
from drake_vmc.station.scenario import ValidationConfig, ValidationScenario
from drake_vmc.station.trial import primitive_scenario, run_trial
from drake_vmc.station.verdict import GraspOutcome, Reason
from drake_vmc.vmc.plan import GraspPlan


def rehearsal_scenario(
    shown: MeshPresentation,
    *,
    mass: float | None = None,
    config: ValidationConfig | None = None,
) -> ValidationScenario:
    """The trial of ``shown`` (a presentation with its pose ``X_WP``) with
    its primitive as the object, of ``mass`` kg. On the table the object
    starts on it: raised by as much as the primitive reaches below the
    table's top (a fitted ball rounder than the object it stands for), so
    that the trial does not begin by ejecting it."""
    X_PO = RigidTransform()
    if shown.support.kind == "table" and shown.X_WP is not None:
        X_PO = resting_X_PO(shown.primitive, shown.X_WP, shown.support.height)
    return primitive_scenario(
        shown.primitive,
        None,
        X_PO=X_PO,
        X_WP=shown.X_WP,
        support=shown.support,
        object_mass=mass,
        config=config,
    )


def resting_X_PO(primitive, X_WP: RigidTransform, table_z: float) -> RigidTransform:
    """The pose in P of ``primitive`` (at X_WP) raised straight up by as
    much as it reaches below a table whose top is at ``table_z`` (m, in
    W), so that it rests on it; identity when it is above."""
    R_WP = X_WP.rotation()
    bottom = X_WP.translation()[2] - lowest_point(primitive_shape(primitive), R_WP)
    rise = max(0.0, table_z - bottom)
    return RigidTransform(R_WP.inverse() @ np.array([0.0, 0.0, rise]))


def rehearse(
    shown: MeshPresentation,
    plan: GraspPlan,
    *,
    mass: float | None = None,
    config: ValidationConfig | None = None,
) -> GraspOutcome:
    """The outcome of ``plan``'s trial on the primitive of ``shown``
    (``rehearsal_scenario``)."""
    return run_trial(rehearsal_scenario(shown, mass=mass, config=config), plan=plan)


# The verdicts of a rehearsal that say nothing of the plan's grip: the
# primitive left its support before the hand came (a fitted ball rolls off
# a table the object rests on), or the arm cannot reach it there.
INCONCLUSIVE = (Reason.FELL, Reason.UNREACHABLE)


def counts_against(outcome: GraspOutcome) -> bool:
    """Whether a rehearsal's ``outcome`` tells against its plan: the plan
    did not hold its own primitive, and not for a reason of INCONCLUSIVE."""
    return not outcome.success and outcome.reason not in INCONCLUSIVE
