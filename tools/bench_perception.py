"""Benchmark of the camera pipeline against the ground-truth primitive.

    .venv/bin/python tools/bench_perception.py [--workers 2] [--mesh-dir DIR]
        [--out results/perception.jsonl]

On the 27-object set of the published experiments (9 sizes per kind, each
where its grasp places it) and, when ``--mesh-dir`` holds meshes (default:
../shared/objects/meshes beside the repository, skipped when absent), on
E5's everyday objects presented as E5 presents them (``choice.present_object``:
the candidate chosen for the whole mesh, on its fixture):

- ground truth: the grasp planned on the true primitive (for a mesh: the
  primitive fitted to its whole surface) and validated;
- camera: ``perception.grasp_unknown_object`` (one view, 2 mm noise):
  the same object sensed, fitted, planned on the fit and validated.

Prints the success rates side by side (target: within 5 percentage
points), the fit errors, and the render + fit wall time per object
(target < 150 ms; the renderer's one-time EGL start-up excluded).

``--support table``: E5's meshes found on a plain table instead (each in
the resting pose ``--seed``, default 0, draws; each row keeps its half,
``split``): ground truth is the whole mesh's choice
among the table's candidates (``grasp_mesh(disposition="table")``), the
camera ``grasp_unknown_mesh(disposition="table")`` with its camera fixed
on the workspace (``drake-vmc auto --object-mesh``'s default).
"""

import argparse
import contextlib
import json
import multiprocessing as mp
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

DEFAULT_MESHES = Path(__file__).resolve().parents[2] / "shared" / "objects" / "meshes"


def _cases(mesh_dir: Path | None) -> list[tuple]:
    from drake_vmc.experiments.specs import OBJECT_SET

    cases = [
        ("set", kind, size) for kind, sizes in OBJECT_SET.items() for size in sizes
    ]
    if mesh_dir is not None and mesh_dir.is_dir():
        from drake_vmc.experiments.specs import read_mass_catalog

        # Each object at its catalog mass, as E5 runs it.
        catalog = mesh_dir.parent / "catalog.csv"
        masses = read_mass_catalog(catalog) if catalog.is_file() else {}
        cases += [
            ("e5", str(f), masses.get(f.stem, 0.0))
            for f in sorted(mesh_dir.glob("*.obj"))
        ]
    return cases


def _run_recorded(case) -> dict:
    """``_run``, a failure it does not expect recorded in the case's row
    (``error``: its type and message; neither side held) instead of ending
    the benchmark: one object's fault costs its row, not the others'."""
    try:
        return _run(case)
    except Exception as e:  # noqa: BLE001 - recorded, the benchmark goes on
        row = _row_of(case)
        row.update(
            truth="error",
            truth_success=False,
            camera="error",
            camera_success=False,
            error=f"{type(e).__name__}: {e}"[:300],
        )
        return row


def _row_of(case) -> dict:
    """A case's row before it is run: which object, its size or mass, and
    from the table its half and seed."""
    where, kind, size, _, support, seed = case
    row = dict(set=where, object=Path(kind).stem if where == "e5" else kind)
    row["mass_kg" if where == "e5" else "size"] = size
    if support == "table":
        from drake_vmc.experiments.object_sets import split_of

        row.update(split=split_of(row["object"]), seed=seed)
    return row


def _run(case) -> dict:

    from drake_vmc.experiments.specs import make_object
    from drake_vmc.objects.fitting import FitError
    from drake_vmc.perception.cameras import NoGraspError, PerceptionError
    from drake_vmc.perception.unknown_object import (
        grasp_unknown_object,
        mesh_scenario,
    )
    from drake_vmc.station.real_objects import ObjectError
    from drake_vmc.station.scenario import PrimitiveSpec, ValidationScenario
    from drake_vmc.station.trial import run_trial
    from drake_vmc.vmc.planner import PlanningError
    from drake_vmc.vmc.planning import plan_grasp

    where, kind, size, strategy, support, seed = case
    row = _row_of(case)
    if support == "table":
        return _run_table(row, kind, size, seed)
    try:
        if where == "set":
            obj = make_object(kind, size)
            scenario = ValidationScenario(primitive=PrimitiveSpec.of(obj))
            mesh_as_planned = False
        else:
            # As E5 lays a mesh out (perception.mesh_scenario): the one
            # pipeline of ``drake-vmc auto --object-mesh``.
            scenario = mesh_scenario(kind, mass=size or None, strategy=strategy)
            mesh_as_planned = True
    except (FitError, ObjectError, ValueError) as e:
        row.update(truth="no_plan", camera="no_plan", detail=str(e)[:200])
        return row
    t = time.perf_counter()
    try:
        plan = plan_grasp(scenario.make_primitive())
        truth = run_trial(scenario, plan=plan)
        row["truth"] = truth.reason.value
        row["truth_success"] = truth.success
    except (PlanningError, ValueError) as e:
        row.update(truth="no_plan", truth_success=False, detail=str(e)[:200])
    row["truth_wall_s"] = time.perf_counter() - t
    t = time.perf_counter()
    try:
        got = grasp_unknown_object(
            scenario, mesh_as_planned=mesh_as_planned, strategy=strategy
        )
        row.update(_camera_row(got))
    except (PerceptionError, PlanningError, ValueError) as e:
        # Nothing graspable seen, or no candidate that can be tried: the
        # mesh's ``no_grasp``; any other failure of the fit, ``no_fit``.
        what = "no_grasp" if isinstance(e, NoGraspError) else "no_fit"
        row.update(camera=what, camera_success=False, detail=str(e)[:200])
    row["camera_wall_s"] = time.perf_counter() - t
    return row


def _camera_row(got) -> dict:
    """A camera grasp's (``UnknownObjectGrasp``) fields of a row."""
    return dict(
        camera=got.outcome.reason.value,
        camera_success=got.outcome.success,
        fitted=got.fit.kind,
        kind_right=bool(got.error["kind_right"]),
        size_error_m=got.error["size_m"],
        centre_error_m=got.error["centre_m"],
        sense_s=got.sense_wall_time,
        fit_s=got.fit_wall_time,
        choice_s=got.choice_wall_time,
        chosen=got.grasp_type.value,
        # Every candidate with its terms, cost and check, the chosen first
        # reached: the record of the camera's choice, as a mesh's keeps its.
        candidates=[c.to_dict() for c in got.candidates],
    )


def _run_table(row: dict, path: str, mass: float, seed: int) -> dict:
    """The mesh found on the table in the resting pose ``seed`` draws: the
    whole mesh's choice and the camera's, each tried."""
    from drake_vmc.objects.mesh_grasp import grasp_mesh
    from drake_vmc.perception.cameras import PerceptionError
    from drake_vmc.perception.unknown_object import grasp_unknown_mesh

    t = time.perf_counter()
    whole = grasp_mesh(
        path, mass=mass or None, strategy="scored", disposition="table", seed=seed
    )
    row.update(truth=whole.outcome.reason.value, truth_success=whole.outcome.success)
    row["truth_wall_s"] = time.perf_counter() - t
    t = time.perf_counter()
    try:
        got = grasp_unknown_mesh(
            path, mass=mass or None, disposition="table", seed=seed
        )
        row.update(_camera_row(got), rest=got.rest)
    except PerceptionError as e:
        row.update(camera="no_grasp", camera_success=False, detail=str(e)[:200])
    row["camera_wall_s"] = time.perf_counter() - t
    return row


def _warm(_):
    # Start the renderer's EGL context once per worker, off the clock.
    from drake_vmc.experiments.specs import make_object
    from drake_vmc.perception.cameras import CameraConfig
    from drake_vmc.perception.unknown_object import true_placement
    from drake_vmc.station.scenario import PrimitiveSpec, ValidationScenario

    t = true_placement(
        ValidationScenario(primitive=PrimitiveSpec.of(make_object("sphere", 0.03)))
    )
    t.sense(CameraConfig())


def _alone_timing() -> str:
    from drake_vmc.experiments.specs import OBJECT_SET, make_object
    from drake_vmc.objects.fitting import FitError, fit_primitive
    from drake_vmc.perception.cameras import CameraConfig
    from drake_vmc.perception.unknown_object import true_placement
    from drake_vmc.station.scenario import PrimitiveSpec, ValidationScenario

    _warm(None)
    walls = []
    for kind, sizes in OBJECT_SET.items():
        for size in sizes:
            t = true_placement(
                ValidationScenario(primitive=PrimitiveSpec.of(make_object(kind, size)))
            )
            w = time.perf_counter()
            c = t.sense(CameraConfig())
            try:
                fit_primitive(c.points, normals=c.normals)
            except FitError:
                pass
            walls.append(time.perf_counter() - w)
    return (
        f"median {1e3 * statistics.median(walls):.0f} ms, max {1e3 * max(walls):.0f} ms"
    )


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--mesh-dir", type=Path, default=DEFAULT_MESHES)
    ap.add_argument("--out", type=Path, default=None)
    ap.add_argument(
        "--choice",
        choices=("rules", "scored"),
        default="scored",
        help="how E5's meshes are presented and the camera's fit is chosen "
        "(objects.choice.STRATEGIES)",
    )
    ap.add_argument(
        "--support",
        choices=("stand", "table"),
        default="stand",
        help="E5's meshes on the published fixtures, or found on a plain table "
        "(then the meshes alone)",
    )
    ap.add_argument(
        "--seed",
        type=int,
        default=0,
        help="on the table, the seed that draws each mesh's resting pose "
        "(the E5 specs' seed)",
    )
    args = ap.parse_args(argv)
    if args.seed < 0:
        ap.error(f"--seed must be 0 or more, got {args.seed}")
    cases = [
        (*c, args.choice, args.support, args.seed)
        for c in _cases(args.mesh_dir)
        if args.support == "stand" or c[0] == "e5"
    ]
    t0 = time.perf_counter()
    ctx = mp.get_context("spawn")
    rows = []
    if args.out:
        args.out.parent.mkdir(parents=True, exist_ok=True)
    # Each row is written as it comes (in the cases' order): an interrupted
    # run keeps what it measured.
    with (
        ctx.Pool(args.workers, initializer=_warm, initargs=(None,)) as pool,
        open(args.out, "w") if args.out else contextlib.nullcontext() as out,
    ):
        for row in pool.imap(_run_recorded, cases, chunksize=1):
            rows.append(row)
            if out is not None:
                out.write(json.dumps(row) + "\n")
                out.flush()
    wall = time.perf_counter() - t0
    print(f"\ncamera pipeline against the ground-truth primitive ({wall:.0f} s wall)")
    print(
        f"{'set':<6} {'objects':>7} {'truth held':>11} {'camera held':>12} "
        f"{'kind right':>11} {'size err':>9} {'centre err':>11}"
    )
    for where in ("set", "e5"):
        rs = [r for r in rows if r["set"] == where]
        if not rs:
            continue
        n = len(rs)
        th = sum(bool(r.get("truth_success")) for r in rs)
        ch = sum(bool(r.get("camera_success")) for r in rs)
        fitted = [r for r in rs if "kind_right" in r]
        kr = sum(r["kind_right"] for r in fitted)
        se = [
            r["size_error_m"] for r in fitted if r["size_error_m"] == r["size_error_m"]
        ]
        ce = [r["centre_error_m"] for r in fitted]
        print(
            f"{where:<6} {n:7d} {th:5d} ({100 * th / n:3.0f}%) "
            f"{ch:5d} ({100 * ch / n:3.0f}%) "
            f"{kr:5d}/{len(fitted):<5d} "
            f"{1e3 * statistics.median(se) if se else float('nan'):6.1f} mm "
            f"{1e3 * statistics.median(ce) if ce else float('nan'):8.1f} mm"
        )
    times = [r["sense_s"] + r["fit_s"] for r in rows if "sense_s" in r]
    if times:
        print(
            "\nrender + fit per object, in the sweep (2 processes sharing 2 cores): "
            f"median {1e3 * statistics.median(times):.0f} ms, "
            f"max {1e3 * max(times):.0f} ms ({len(times)} objects)"
        )
    print(
        "render + fit per object, alone (27-object set, one process): "
        + _alone_timing()
        + " (target < 150 ms)"
        if args.support == "stand"
        else ""
    )
    errors = [r for r in rows if "error" in r]
    if errors:
        print(f"\n{len(errors)} case(s) failed and are recorded as errors:")
        for r in errors:
            print(f"  {r['set']:<4} {r['object']:<22} {r['error'][:100]}")
    print("\ndisagreements (truth / camera):")
    for r in rows:
        if bool(r.get("truth_success")) != bool(r.get("camera_success")):
            print(
                f"  {r['set']:<4} {r['object']:<22} {r.get('size', ''):<7} "
                f"{r.get('truth')} / {r.get('camera')} {r.get('detail', '')[:80]}"
            )
    return 0


if __name__ == "__main__":
    sys.exit(main())
