"""Benchmark of grasp validation: wall time of full trials, per grasp.

    .venv/bin/python tools/bench_validation.py [--repeats 3] [--all-sizes]

Per grasp type at its middle planning size (object = primitive): wall time of
the plan, of the validation trial (settle 0.1 s on the support, approach
1 s, close 2 s, settle the grip 0.25 s, lift 10 cm in 0.8 s, hold 5 s)
and the real-time factor,
median of --repeats (target: plan + trial <= 1.5 s), with the trial's wall
time split into station build and phases; then the same trial at a 4x finer
time step, to show the verdict is the same. ``--all-sizes`` runs that
comparison on all nine planning sizes (~2 min). ``--time-step`` overrides
the default step. ``--options`` instead times, side by side, the trial with
each of the hand's options (the tendon-coupled fingers, the touch reflex,
the online planner and the grasp that feels, and both) against the trial without it, as
ratios measured in the same run (target: each option <= 1.3x).

This machine's speed varies by up to ~1.7x from one hour to the next (a
shared virtual machine; no steal time shows): a fixed reference workload
(``machine_probe``: a box resting on a compliant slab, hydroelastic and
SAP as in a trial, 400 steps) is timed before and after the trials, so
that a slow run can be told from a slow machine.
"""

import argparse
import dataclasses
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from drake_vmc.common.primitives import (  # noqa: E402
    Cylinder,
    FlatBox,
    Sphere,
    planning_primitives,
)
from drake_vmc.station.scenario import (  # noqa: E402
    PrimitiveSpec,
    ValidationConfig,
    ValidationScenario,
)
from drake_vmc.station.station import build_station  # noqa: E402
from drake_vmc.station.trial import validate_grasp  # noqa: E402
from drake_vmc.vmc.planning import plan_grasp  # noqa: E402

CASES = {
    "medium_wrap": Cylinder(radius=0.025, length=0.12),
    "power_sphere": Sphere(radius=0.0375),
    "lateral_pinch": FlatBox(size=(0.025, 0.075, 0.075)),
}


def machine_probe(repeats: int = 3) -> float:
    """Wall time (s, the best of ``repeats``) of a fixed reference
    simulation: a rigid 5 cm box on a compliant slab, hydroelastic contact,
    SAP at 8.5 ms steps, 400 steps. Its settings are its own, not read
    from ValidationConfig, so that its time stays comparable across
    changes to the trial."""
    from pydrake.geometry import (
        AddCompliantHydroelasticProperties,
        AddContactMaterial,
        AddRigidHydroelasticProperties,
        Box,
        ProximityProperties,
    )
    from pydrake.math import RigidTransform
    from pydrake.multibody.plant import (
        AddMultibodyPlant,
        CoulombFriction,
        MultibodyPlantConfig,
    )
    from pydrake.multibody.tree import SpatialInertia
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import DiagramBuilder

    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlant(
        MultibodyPlantConfig(
            time_step=0.0085,
            discrete_contact_approximation="sap",
            contact_model="hydroelastic_with_fallback",
        ),
        builder,
    )
    slab = ProximityProperties()
    AddCompliantHydroelasticProperties(0.02, 3e6, slab)
    AddContactMaterial(5.0, None, CoulombFriction(0.5, 0.5), slab)
    plant.RegisterCollisionGeometry(
        plant.world_body(),
        RigidTransform([0, 0, -0.05]),
        Box(0.4, 0.4, 0.1),
        "slab",
        slab,
    )
    body = plant.AddRigidBody(
        "box", SpatialInertia.SolidBoxWithMass(0.1, 0.05, 0.05, 0.05)
    )
    rigid = ProximityProperties()
    AddRigidHydroelasticProperties(0.01, rigid)
    AddContactMaterial(5.0, None, CoulombFriction(0.6, 0.6), rigid)
    plant.RegisterCollisionGeometry(
        body, RigidTransform(), Box(0.05, 0.05, 0.05), "box", rigid
    )
    plant.Finalize()
    diagram = builder.Build()
    best = float("inf")
    for _ in range(repeats):
        sim = Simulator(diagram)
        plant.SetFreeBodyPose(
            plant.GetMyMutableContextFromRoot(sim.get_mutable_context()),
            body,
            # 0.5 mm into the slab: a rigid face exactly on a compliant
            # surface at t = 0 aborts Drake's mesh intersection.
            RigidTransform([0, 0, 0.0245]),
        )
        sim.Initialize()
        t0 = time.perf_counter()
        sim.AdvanceTo(400 * 0.0085)
        best = min(best, time.perf_counter() - t0)
    return best


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument(
        "--all-sizes",
        action="store_true",
        help="compare with the 4x finer step on all nine planning sizes",
    )
    ap.add_argument("--time-step", type=float, default=None)
    ap.add_argument(
        "--options",
        action="store_true",
        help="time the trial with each hand option beside the trial without it",
    )
    args = ap.parse_args(argv)
    if args.options:
        return compare_options(args.repeats)
    cfg = ValidationConfig()
    if args.time_step:
        cfg = dataclasses.replace(cfg, time_step=args.time_step)
    fine = dataclasses.replace(cfg, time_step=cfg.time_step / 4)
    probe_before = machine_probe()
    rows = []
    cases = planning_primitives() if args.all_sizes else CASES
    for g, prim in cases.items():
        plan = plan_grasp(prim)
        outs = [validate_grasp(plan, config=cfg) for _ in range(args.repeats)]
        ref = validate_grasp(plan, config=fine)
        wall = statistics.median(o.wall_time for o in outs)
        o = outs[0]
        rows.append(
            (g, plan.wall_time, wall, o.sim_time / wall, o, ref, _phases(plan, cfg))
        )
    print(
        f"\nvalidation trial, median of {args.repeats}, time step "
        f"{cfg.time_step * 1e3:.1f} ms (target: plan + trial <= 1.5 s wall)"
    )
    print(
        f"{'case':<18} {'plan wall':>9} {'trial wall':>10} {'x real':>7} "
        f"{'plan+trial':>10} | {'build':>6} {'approach':>8} {'close':>6} "
        f"{'lift':>6} {'hold':>6}"
    )
    for g, pw, w, rt, _, _, ph in rows:
        split = " ".join(
            f"{v:{n}.2f}" for v, n in zip(ph, (6, 8, 6, 6, 6), strict=True)
        )
        print(f"{g:<18} {pw:8.2f}s {w:9.2f}s {rt:6.1f}x {pw + w:9.2f}s | {split}")
    print(f"\nsame outcome at a 4x finer step ({fine.time_step * 1e3:.1f} ms)?")
    print(
        f"{'case':<18} {'reason':>16} {'fine':>16} {'slip mm':>8} {'fine':>6} "
        f"{'|Δslip| mm':>10} {'|Δtilt|°':>8} {'fine wall':>9}"
    )
    for g, _, _, _, o, ref, _ in rows:
        dslip = abs(o.slip - ref.slip) * 1e3 if o.success else float("nan")
        print(
            f"{g:<18} {o.reason:>16} {ref.reason:>16} "
            f"{o.slip * 1e3:8.2f} {ref.slip * 1e3:6.2f} {dslip:10.2f} "
            f"{abs(o.tilt_deg - ref.tilt_deg):8.1f} {ref.wall_time:8.2f}s"
        )
    probe_after = machine_probe()
    print(
        f"\nmachine probe (machine_probe, reference simulation): "
        f"{probe_before * 1e3:.1f} ms before the trials, "
        f"{probe_after * 1e3:.1f} ms after"
    )
    return 0


# (name, hand_reference, finger_coupling, touch_hold, the option's baseline).
OPTIONS = (
    ("plan", "plan", "rigid", False, "plan"),
    ("tendon", "plan", "tendon", False, "plan"),
    ("touch_hold", "plan", "rigid", True, "plan"),
    ("online", "online", "rigid", False, "online"),
    ("online_tactile", "online_tactile", "rigid", False, "online"),
    ("online + tendon", "online", "tendon", False, "online"),
    ("online_tactile + tendon", "online_tactile", "tendon", False, "online"),
)


def compare_options(repeats: int) -> int:
    """Median trial wall time of each hand option and its ratio to its
    baseline (the same references without the option), per grasp."""
    probe_before = machine_probe()
    walls: dict[tuple[str, str], float] = {}
    verdicts: dict[tuple[str, str], str] = {}
    for g, prim in CASES.items():
        plan = plan_grasp(prim)
        for name, ref, coupling, hold, _ in OPTIONS:
            cfg = ValidationConfig(finger_coupling=coupling, touch_hold=hold)
            outs = [
                validate_grasp(plan, config=cfg, hand_reference=ref)
                for _ in range(repeats)
            ]
            walls[g, name] = statistics.median(o.wall_time for o in outs)
            verdicts[g, name] = outs[0].reason
    print(f"\ntrial wall time by hand option, median of {repeats} (target <= 1.3x)")
    print(f"{'option':<24} {'baseline':<8}" + "".join(f" {g:>22}" for g in CASES))
    for name, _, _, _, base in OPTIONS:
        cells = ""
        for g in CASES:
            w, b = walls[g, name], walls[g, base]
            cells += f" {w:6.2f}s {w / b:5.2f}x {verdicts[g, name]:>8}"
        print(f"{name:<24} {base:<8}{cells}")
    probe_after = machine_probe()
    print(
        f"\nmachine probe: {probe_before * 1e3:.1f} ms before, "
        f"{probe_after * 1e3:.1f} ms after"
    )
    return 0


def _phases(plan, cfg) -> list[float]:
    """Wall time (s) of building the station and of each trial phase."""
    from pydrake.systems.analysis import Simulator

    scenario = ValidationScenario(
        primitive=PrimitiveSpec.of(plan.primitive),
        grasp_type=plan.grasp_type.value,
        params=plan.params,
        validation=cfg,
    )
    t0 = time.perf_counter()
    station = build_station(scenario, plan=plan)
    out = [time.perf_counter() - t0]
    sim = Simulator(station.diagram)
    sim.Initialize()
    ph = station.phases
    for t_end in (ph.close, ph.lift, ph.hold, ph.end):
        t0 = time.perf_counter()
        sim.AdvanceTo(t_end)
        out.append(time.perf_counter() - t0)
    return out


if __name__ == "__main__":
    sys.exit(main())
