"""The static-pose baseline: its anchored pads on the nominal primitive,
its squeeze, and a trial of it in the same station as VMC."""

import numpy as np
import pytest

from drake_vmc.common.primitives import Cylinder, planning_primitives
from drake_vmc.experiments.baseline import (
    BaselineError,
    anchor_distances,
    plan_static_grasp,
)
from drake_vmc.station.trial import validate_grasp
from drake_vmc.vmc.placement import preshape_vector


@pytest.fixture(scope="module")
def baseline_plans():
    out = {}
    for name, prim in planning_primitives().items():
        try:
            out[name] = plan_static_grasp(prim)
        except BaselineError as e:
            out[name] = e
    return out


@pytest.mark.parametrize("name", ["cylinder_1.5", "cylinder_2.5", "sphere_3.75"])
def test_anchored_pads_lie_on_the_primitive_surface(baseline_plans, name):
    plan = baseline_plans[name]
    d = anchor_distances(plan)
    print(f"\n{name}: { ({k: round(v * 1e3, 2) for k, v in d.items()}) } mm")
    assert len(d) == 5 and max(abs(v) for v in d.values()) <= 1e-3
    # Squeezed through by the grasp's squeeze depth at the end.
    sq = anchor_distances(plan, plan.q_final)
    depth = plan.params.squeeze_depth
    assert all(abs(v + depth) <= 1e-3 for v in sq.values()), sq
    # Executed from the preshape, no adaptation: a straight joint path.
    q0 = plan.q_trajectory.value(0.0).ravel()
    assert np.allclose(q0, preshape_vector(plan.params))
    assert np.allclose(
        plan.q_trajectory.value(plan.virtual_duration).ravel(), plan.q_final
    )


def test_most_planning_sizes_have_a_baseline_plan(baseline_plans):
    """The IK finds the static pose on the cylinders and spheres; a failure
    names the solver and the grasp (it is recorded as "no_plan" in
    sweeps)."""
    for name, p in baseline_plans.items():
        if isinstance(p, BaselineError):
            assert "static-pose IK" in str(p) and "lateral_pinch" in str(p), name
        elif name.startswith(("cylinder", "sphere")):
            assert p.end_reason == "static_ik"
    ok = [n for n, p in baseline_plans.items() if not isinstance(p, BaselineError)]
    assert {"cylinder_1.5", "cylinder_2.5", "sphere_3.0", "sphere_3.75"} <= set(ok)


def test_baseline_runs_in_the_same_station(baseline_plans):
    """The middle cylinder, held by the static pose as by VMC."""
    out = validate_grasp(baseline_plans["cylinder_2.5"])
    print(f"\n{out.reason} slip {out.slip * 1e3:.1f} mm tilt {out.tilt_deg:.0f}")
    assert out.success and out.slip <= 0.01


def test_baseline_rejects_a_primitive_of_the_wrong_grasp():
    with pytest.raises(ValueError, match="grasp_type"):
        plan_static_grasp(Cylinder(radius=0.02, length=0.1), "power_sphere")
