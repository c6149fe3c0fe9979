"""Benchmark of the VMC planner: virtual seconds per wall second, per grasp.

    .venv/bin/python tools/bench_planner.py [--repeats 5]

Prints, per grasp type at its middle planning size (median of --repeats
runs, one core): the closure phase (dynamic, PlannerConfig.time_step) as
virtual s per wall s, the settling phase solved as an energy minimum (the
default; Newton steps) and integrated at 1 s steps (``settle_method=
"integrate"``, the way it was done before), the whole plan's wall time each
way (target: <= 0.1 s), and the per-step cost of each system of the diagram.
"""

import argparse
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import numpy as np  # noqa: E402
from pydrake.systems.analysis import Simulator  # noqa: E402

from drake_vmc.common.primitives import Cylinder, FlatBox, Sphere  # noqa: E402
from drake_vmc.vmc.planner import MakeGraspPlanner  # noqa: E402
from drake_vmc.vmc.planner_config import PlannerConfig  # noqa: E402
from drake_vmc.vmc.planning import plan_grasp  # noqa: E402

CASES = {
    "medium_wrap": Cylinder(radius=0.025, length=0.12),
    "power_sphere": Sphere(radius=0.0375),
    "lateral_pinch": FlatBox(size=(0.025, 0.075, 0.075)),
}


def _per_call(fn, n=300) -> float:
    fn()
    t = time.perf_counter()
    for _ in range(n):
        fn()
    return (time.perf_counter() - t) / n * 1e6


def breakdown(prim) -> dict[str, float]:
    """µs per call of each system's work at a mid-closure state."""
    d = MakeGraspPlanner(prim)
    sim = Simulator(d)
    sim.Initialize()
    sim.AdvanceTo(2.0)
    root = sim.get_context()
    hd = d.GetSubsystemByName("hand_dynamics")
    vo = d.GetSubsystemByName("virtual_object")
    vi = d.GetSubsystemByName("virtual_interface")
    hctx, octx, ictx = (s.GetMyContextFromRoot(root) for s in (hd, vo, vi))
    x = hctx.get_discrete_state(0).get_value().copy()
    n = len(x) // 2
    out = {}
    out["kinematics (48 points)"] = _per_call(
        lambda: hd.CalcPointKinematics(x[:n], x[n:])
    )
    fo = vo.get_generalized_force_output_port().Allocate()
    out["virtual object force"] = _per_call(lambda: vo._calc_force(octx, fo))
    fi = vi.get_generalized_force_output_port().Allocate()
    out["virtual interface force"] = _per_call(lambda: vi._calc_force(ictx, fi))
    st = vi.AllocateDiscreteVariables()
    out["interface terminal step"] = _per_call(lambda: vi._update(ictx, st))
    sh = hd.AllocateDiscreteVariables()
    out["hand dynamics step (M, solve)"] = _per_call(lambda: hd._update(hctx, sh))
    # One whole step of the diagram through the Simulator.
    t0 = sim.get_context().get_time()
    t = time.perf_counter()
    sim.AdvanceTo(t0 + 1.0)
    steps = round(1.0 / PlannerConfig().time_step)
    out["whole diagram step"] = (time.perf_counter() - t) / steps * 1e6
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args(argv)
    rows = []
    integrate = PlannerConfig(settle_method="integrate")
    for g, prim in CASES.items():
        plans = [plan_grasp(prim) for _ in range(args.repeats)]
        ref = [plan_grasp(prim, config=integrate) for _ in range(args.repeats)]
        rows.append(
            dict(
                grasp=g,
                closure_s=plans[0].closure_duration,
                closure_wall=statistics.median(p.closure_wall_time for p in plans),
                rt=statistics.median(
                    p.closure_duration / p.closure_wall_time for p in plans
                ),
                newton=plans[0].settle_iterations,
                settle_wall=statistics.median(
                    p.wall_time - p.closure_wall_time for p in plans
                ),
                total_wall=statistics.median(p.wall_time for p in plans),
                ref_settle_s=ref[0].settle_duration,
                ref_total_wall=statistics.median(p.wall_time for p in ref),
                converged=all(p.converged for p in plans),
                identical=all(
                    np.array_equal(p.q_final, plans[0].q_final) for p in plans
                ),
            )
        )
    print(
        f"\nVMC planner, median of {args.repeats} (targets: closure >= 50x real "
        "time, plan <= 0.1 s)"
    )
    print(
        f"{'grasp':<14} {'closure':>8} {'wall':>7} {'x real':>7} | {'Newton':>6} "
        f"{'wall':>6} {'plan wall':>9} | {'integrated':>10} {'plan wall':>9} "
        "| converged  bit-identical"
    )
    for r in rows:
        print(
            f"{r['grasp']:<14} {r['closure_s']:7.2f}s {r['closure_wall']:6.3f}s "
            f"{r['rt']:6.1f}x | {r['newton']:6d} {r['settle_wall']:5.3f}s "
            f"{r['total_wall']:8.3f}s | {r['ref_settle_s']:9.0f}s "
            f"{r['ref_total_wall']:8.3f}s | {str(r['converged']):<9}  "
            f"{r['identical']}"
        )
    print(
        f"\nper-step cost (µs, {PlannerConfig().time_step * 1e3:g} ms step), "
        "medium wrap at t = 2 s of its closure"
    )
    for name, us in breakdown(CASES["medium_wrap"]).items():
        print(f"  {name:<32} {us:7.1f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
