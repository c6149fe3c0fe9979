"""The synchronised replay of a plan's closure: the same joint paths,
re-timed so that the digits reach the primitive together."""

import dataclasses

import numpy as np
import pytest
from pydrake.math import RigidTransform

from drake_vmc.station.scenario import ValidationConfig
from drake_vmc.station.trial import validate_grasp
from drake_vmc.vmc.closure_replay import (
    closure_samples,
    replay_start,
    replay_trajectory,
)
from drake_vmc.vmc.digit_arrivals import arrivals
from drake_vmc.vmc.hand_dynamics import make_virtual_hand_plant
from drake_vmc.vmc.hand_points import HAND_POINTS, HandPointKinematics
from drake_vmc.vmc.virtual_object import core_vector, rest_lengths


def _arrivals(plan, times, samples) -> dict[str, float]:
    """First time each digit's pad comes within the squeeze depth of its
    rest depth, on the sampled trajectory."""
    kin = HandPointKinematics(make_virtual_hand_plant(plan.primitive, plan.X_PH))
    z_rest = rest_lengths(plan.primitive, HAND_POINTS, plan.squeeze_depth)
    idx = [k for k, p in enumerate(HAND_POINTS) if p.name in plan.terminal_points]
    zero = np.zeros(samples.shape[0])
    out: dict[str, float] = {}
    for t, q in zip(times, samples.T, strict=True):
        if t > plan.closure_duration:
            break
        p = kin.CalcFromState(q, zero).p[idx]
        err = np.linalg.norm(core_vector(plan.primitive, p), axis=1) - z_rest[idx]
        for k, e in zip(idx, err, strict=True):
            d = HAND_POINTS[k].name[:2]
            if e < plan.squeeze_depth and d not in out:
                out[d] = t
    return out


def test_unsynchronised_samples_are_the_plan(middle_plans):
    plan = middle_plans["power_sphere"]
    tau, samples = closure_samples(plan, synchronous=False)
    breaks = np.array(plan.q_trajectory.get_segment_times())
    np.testing.assert_allclose(tau, breaks - breaks[0])
    np.testing.assert_allclose(samples[:, -1], plan.q_final)


@pytest.mark.parametrize("g", ["medium_wrap", "power_sphere"])
def test_digits_reach_the_surface_together(middle_plans, g):
    plan = middle_plans[g]
    before = arrivals(plan)
    tau, samples = closure_samples(plan)
    after = _arrivals(plan, tau, samples)
    spread = max(before.values()) - min(before.values())
    print(f"\n{g}: arrivals {before} -> {after}")
    assert spread > 0.1 * plan.closure_duration  # the plan's digits do differ
    # Every digit now arrives close to when the last one did, up to the
    # wrist, which keeps its timing and moves the digits' bases (measured:
    # spreads 0.80 -> 0.26 s of the wrap's 4.9 s, 1.82 -> 0.20 s of the
    # sphere's 7.6 s).
    after_spread = max(after.values()) - min(after.values())
    assert after_spread < 0.06 * plan.closure_duration
    assert after_spread < 0.4 * spread
    # The ends of the closure and the settled grasp are the plan's.
    np.testing.assert_allclose(samples[:, 0], plan.q_trajectory.value(0).ravel())
    np.testing.assert_allclose(samples[:, -1], plan.q_final, atol=1e-12)


def test_each_digit_keeps_its_path(middle_plans):
    """Re-timed, not re-shaped: every sample of a digit's joints lies on the
    plan's path of that digit (the plan's configuration at some time)."""
    plan = middle_plans["power_sphere"]
    tau, plain = closure_samples(plan, synchronous=False)
    grid, synced = closure_samples(plan)
    lf = [i for i, n in enumerate(plan.joint_names) if n.startswith("rh_LFJ")]
    wr = [i for i, n in enumerate(plan.joint_names) if n.startswith("rh_WRJ")]
    fine = np.linspace(0.0, tau[-1], 20 * tau.size)
    path = np.column_stack([np.interp(fine, tau, plain[i]) for i in lf])
    gap = [np.min(np.linalg.norm(path - q, axis=1)) for q in synced[lf].T]
    assert max(gap) < 1e-3
    # The wrist keeps its own timing.
    for i in wr:
        expected = np.interp(grid, tau, plain[i])
        np.testing.assert_allclose(synced[i], expected, atol=1e-12)


def test_replay_holds_the_preshape_then_scales_the_closure(middle_plans):
    plan = middle_plans["medium_wrap"]
    traj = replay_trajectory(plan, 1.2, 2.0)
    np.testing.assert_allclose(traj.value(0.5).ravel(), traj.value(1.2).ravel())
    assert traj.end_time() == pytest.approx(3.2)
    np.testing.assert_allclose(traj.value(3.2).ravel(), plan.q_final, atol=1e-12)


def test_synchronised_closure_holds_the_ball_the_little_finger_would_push_off(
    middle_plans,
):
    """The 3.75 cm ball 2.2 cm towards the little finger: replayed as
    recorded, the little finger meets it first and rolls it off its cradle;
    re-timed, the hand closes on it from all sides and holds it (measured
    with the wrist turning as planned: dropped / held at 2.1-2.3 cm, both
    held at 2.0 cm, both dropped at 2.4 cm). With the palm oriented first
    (``free_wrist`` "settled_first") both hold it, up to 2.8 cm."""
    plan = middle_plans["power_sphere"]
    X_PO = RigidTransform([-0.022, 0.0, 0.0])
    cfg = ValidationConfig()
    plain = validate_grasp(
        plan, X_PO=X_PO, config=dataclasses.replace(cfg, synchronous_closure=False)
    )
    synced = validate_grasp(plan, X_PO=X_PO, config=cfg)
    print(f"\nas recorded: {plain.reason}; synchronised: {synced.reason}")
    assert plain.reason == "dropped" and synced.success
    for sync in (False, True):
        cfg = ValidationConfig(synchronous_closure=sync, free_wrist="settled_first")
        assert validate_grasp(plan, X_PO=X_PO, config=cfg).success


def test_a_free_wrist_is_replayed_held_or_settled_first(middle_plans):
    """The power sphere's free wrist turns in its plan; held, it stays at
    its preshape angle, settled first, at its settled angle, the digits'
    paths unchanged either way; a sprung wrist (the wrap's) keeps its
    timing in every mode; an unknown mode is a clear error."""
    plan = middle_plans["power_sphere"]
    grid, synced = closure_samples(plan)
    wr = [i for i, n in enumerate(plan.joint_names) if n.startswith("rh_WRJ")]
    others = [i for i in range(len(plan.joint_names)) if i not in wr]
    assert np.ptp(synced[wr], axis=1).max() > 0.01
    for mode, k in (("settled_first", -1), ("held", 0)):
        grid2, out = closure_samples(plan, free_wrist=mode)
        np.testing.assert_array_equal(grid, grid2)
        np.testing.assert_array_equal(out[others], synced[others])
        for i in wr:
            np.testing.assert_allclose(out[i], synced[i, k], atol=1e-12)
    np.testing.assert_allclose(synced[wr, -1], plan.q_final[wr], atol=1e-12)
    wrap = middle_plans["medium_wrap"]
    for mode in ("settled_first", "held"):
        np.testing.assert_array_equal(
            closure_samples(wrap, free_wrist=mode)[1], closure_samples(wrap)[1]
        )
    with pytest.raises(ValueError, match="free_wrist must be one of"):
        closure_samples(plan, free_wrist="first")
    with pytest.raises(ValueError, match="ValidationConfig.free_wrist"):
        ValidationConfig(free_wrist=True)


def test_the_replay_starts_at_its_first_sample_without_the_arrivals(middle_plans):
    """``replay_start``: the replayed trajectory's first value, re-timed or
    not and for each free-wrist mode, from the plan alone."""
    for g, plan in middle_plans.items():
        for mode in ("replayed", "settled_first", "held", "latched"):
            start = replay_start(plan, mode)
            for synchronous in (True, False):
                replay = replay_trajectory(plan, 0.5, 1.0, synchronous, mode)
                np.testing.assert_array_equal(
                    start, replay.value(0.0).ravel(), err_msg=f"{g} {mode}"
                )


def test_the_wrist_settled_first_lets_the_ball_move_less_in_the_hand():
    """The 4.5 cm ball on its cradle: its plan's wrist turns 0.065 rad while
    the fingers close. Turning during the closure, the palm pushes the ball
    into the cradle and swings it when the lift frees it; oriented first,
    the ball moves about half as far in the hand (measured: slip 4.8 -> 2.4
    mm; 2.6 -> 1.1 mm on the 3.75 cm ball)."""
    from drake_vmc.common.primitives import Sphere
    from drake_vmc.vmc.planning import plan_grasp

    plan = plan_grasp(Sphere(radius=0.045))
    turned = validate_grasp(plan, config=ValidationConfig())
    first = validate_grasp(plan, config=ValidationConfig(free_wrist="settled_first"))
    print(
        f"\nslip as planned {turned.slip * 1e3:.1f} mm, first {first.slip * 1e3:.1f} mm"
    )
    assert turned.success and first.success
    assert first.slip < 0.7 * turned.slip
    assert first.lift >= turned.lift
