"""Grasp any object given as a mesh: fit its primitive, present it, plan on
it, validate on the mesh itself (non-convex, rigid hydroelastic)."""

from __future__ import annotations

import dataclasses

from drake_vmc.objects.choice import DEFAULT_STRATEGY, present_object
from drake_vmc.objects.fitting import FitError, PrimitiveFit
from drake_vmc.objects.presentation import MeshPresentation, PresentationRules
from drake_vmc.station.real_objects import MeshObject
from drake_vmc.station.scenario import ValidationConfig, ValidationScenario
from drake_vmc.station.trial import grasp_scenario, no_trial, run_trial
from drake_vmc.station.verdict import GraspOutcome, Reason
from drake_vmc.vmc.plan import GraspPlan
from drake_vmc.vmc.planning import plan_grasp


@dataclasses.dataclass
class MeshGrasp:
    """A mesh's fit, presentation, plan and outcome (fit, plan and
    presentation None when no grasp suits it: ``Reason.NO_GRASP``)."""

    fit: PrimitiveFit | None
    plan: GraspPlan | None
    outcome: GraspOutcome
    presentation: MeshPresentation | None = None
    # The trial's scenario (to export or rerun it), None with no grasp.
    scenario: ValidationScenario | None = None


def grasp_mesh(
    path: str,
    *,
    mass: float | None = None,
    kind: str | None = None,
    config: ValidationConfig | None = None,
    meshcat=None,
    seed: int = 0,
    collision: str = "mesh",
    rules: PresentationRules | None = None,
    strategy: str = DEFAULT_STRATEGY,
    disposition: str = "stand",
) -> MeshGrasp:
    """Fits, plans and validates a grasp of the mesh at ``path`` (``mass``
    None: the validation's density x its volume; ``kind`` forces the
    primitive; ``collision`` "hull" validates on its convex hull instead of
    the mesh itself). The presentation is chosen by ``strategy``
    (``choice.present_object``: "rules", the fixed rules, ``rules`` their
    options; "scored", the cheapest of the registry's candidates that
    stands and is reached). ``disposition`` "table" finds it on a plain
    table, in the resting pose ``seed`` draws (``choice.present_object``).
    When nothing applies, the outcome is ``no_grasp`` with the reasons,
    and no trial runs."""
    config = config or ValidationConfig()
    try:
        shown = present_object(
            path,
            mass=mass,
            kind=kind,
            seed=seed,
            rules=rules,
            config=config,
            strategy=strategy,
            disposition=disposition,
        )
    except FitError as e:
        return MeshGrasp(None, None, no_trial(Reason.NO_GRASP, str(e), config))
    plan = shown.plan or plan_grasp(shown.primitive)
    scenario = grasp_scenario(
        plan,
        MeshObject(path=str(path), mass=mass, collision=collision),
        X_PO=shown.X_PO,
        X_WP=shown.X_WP,
        config=config,
        support=shown.support,
    )
    outcome = run_trial(scenario, plan=plan, meshcat=meshcat)
    return MeshGrasp(shown.fit, plan, outcome, shown, scenario)
