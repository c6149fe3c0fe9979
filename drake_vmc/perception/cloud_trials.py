"""The camera's candidates tried in turn: each cloud candidate's trial on
the real object, its rehearsal on its own primitive, and the first the arm
reaches whose rehearsal holds (``first_reached``, the rule of
``objects.choice.choose``).

Frames (the package key): W world, P the fitted primitive, O the object.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from pydrake.common.schema import Transform
from pydrake.math import RigidTransform

from drake_vmc.objects.rehearsal import counts_against, resting_X_PO
from drake_vmc.perception.cameras import NoGraspError
from drake_vmc.station.arm_ik import UnreachableError
from drake_vmc.station.scenario import ObjectSpec, PrimitiveSpec, ValidationScenario
from drake_vmc.station.setup import resolve_station
from drake_vmc.station.trial import no_trial, run_trial
from drake_vmc.station.verdict import Reason


def trial_of(scenario: ValidationScenario, truth, c) -> ValidationScenario:
    """The trial of cloud candidate ``c`` (``cloud_choice.CloudCandidate``)
    of the object ``truth`` (``unknown_object.TruePlacement``): its plan's
    primitive approached at its fitted pose, the real object where it is
    (X_PO = X_WP⁻¹·X_WO) on its support."""
    X_PO = c.X_WP.inverse() @ truth.X_WO
    return dataclasses.replace(
        scenario,
        primitive=PrimitiveSpec.of(c.planned),
        grasp_type=c.grasp_type.value,
        params=c.params,
        primitive_pose=Transform(c.X_WP),
        object=dataclasses.replace(truth.object, X_PO=Transform(X_PO)),
        support=dataclasses.replace(scenario.support, kind=truth.support_kind),
        hand_reference="plan",
    )


def rehearsal_of(trial: ValidationScenario, c, support_z: float) -> ValidationScenario:
    """The rehearsal of cloud candidate ``c``'s ``trial``: the same trial
    with the planned primitive itself as the object, at its fitted pose,
    resting on the table at ``support_z`` (the height the cloud puts it
    at; ``rehearsal.resting_X_PO``)."""
    X_PO = RigidTransform()
    if trial.support.kind == "table" and np.isfinite(support_z):
        X_PO = resting_X_PO(c.planned, c.X_WP, support_z)
    return dataclasses.replace(
        trial,
        object=ObjectSpec(
            kind="primitive", mass=trial.object.mass, X_PO=Transform(X_PO)
        ),
    )


def first_reached(
    scenario, truth, ranked, meshcat=None, support_z=np.nan, rehearsals=0
):
    """(the chosen candidate, its trial's outcome): the cheapest the arm
    reaches, passed over for the next of its grasp while its rehearsal on
    its own primitive fails to hold it (at most ``rehearsals`` of them,
    ``rehearsal_of``, ``choice.choose``'s rule), else the cheapest
    reached (the cheapest not rehearsed when no candidate of its grasp
    follows it); each tried on the world's fixture
    (``truth.fixture``, not one the station would build round the fit: a
    lying object's cradles at the fitted cylinder's ends). A candidate the
    arm cannot reach (the station's IK and its approach's clearance from
    the support, as the mesh's choice checks its candidates,
    ``choice.check``) is passed over (one with no pad under it is not
    tried: ``CloudCandidate.unsupported``); each one's ``check`` says
    which, its ``rehearsal`` how its rehearsal ended. None reached: the
    cheapest tried, ``unreachable``; none tried, NoGraspError."""
    first = None
    passed_over = None
    tried = 0
    for i, c in enumerate(ranked):
        if passed_over is not None:
            if tried >= rehearsals:
                break
            if c.grasp_type is not passed_over[0].grasp_type:
                continue
        c.check = c.unsupported(truth.support_kind)
        if c.check:
            continue
        trial = trial_of(scenario, truth, c)
        try:
            setup = resolve_station(trial, c.plan)
        except UnreachableError as e:
            outcome = no_trial(Reason.UNREACHABLE, str(e), scenario.validation)
            c.check = f"unreachable: {outcome.detail}"
            first = first or (c, outcome)
            continue
        setup = dataclasses.replace(
            setup,
            placement=dataclasses.replace(setup.placement, fixture=truth.fixture),
        )
        c.check = "ok"
        # The cheapest is not rehearsed when no candidate of its grasp
        # follows it: it would be tried whatever its rehearsal said.
        follows = passed_over is not None or any(
            o.grasp_type is c.grasp_type for o in ranked[i + 1 :]
        )
        if tried < rehearsals and follows:
            tried += 1
            got = run_trial(rehearsal_of(trial, c, support_z), plan=c.plan)
            c.rehearsal = got.reason.value
            if counts_against(got):
                passed_over = passed_over or (c, setup)
                continue
        outcome = run_trial(setup, plan=c.plan, meshcat=meshcat)
        if outcome.reason is not Reason.UNREACHABLE:
            return c, outcome
        c.check = f"unreachable: {outcome.detail}"
        first = first or (c, outcome)
    if passed_over is not None:
        c, setup = passed_over
        return c, run_trial(setup, plan=c.plan, meshcat=meshcat)
    if first is None:
        raise NoGraspError(
            "no candidate of the cloud can be tried: "
            + "; ".join(f"{c.kind} {c.grasp_type.value}: {c.check}" for c in ranked)
        )
    return first
