"""Cost of ``drake-vmc grasp --object-mesh`` per stage, over a folder of
meshes: fit, presentation (with its standing checks), plan, trial.

    python tools/bench_mesh_grasp.py [--mesh-dir ../shared/objects/meshes]
        [--limit N]

Prints a table of each stage's median and largest wall time (s) and the
whole grasp's, in one process (the machine's speed varies from hour to
hour: compare stages within a run, not across runs).
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

DEFAULT = Path(__file__).resolve().parents[2] / "shared" / "objects" / "meshes"


def _stages(path: str, mass: float | None) -> dict[str, float]:
    from drake_vmc.objects.fitting import FitError
    from drake_vmc.objects.meshes import fit_mesh
    from drake_vmc.objects.presentation import present_mesh, presented_scenario
    from drake_vmc.station.trial import run_trial
    from drake_vmc.vmc.planning import plan_grasp

    out = {}
    t = time.perf_counter()
    try:
        fit = fit_mesh(path)
    except FitError:
        out["fit"] = time.perf_counter() - t
        return out
    out["fit"] = time.perf_counter() - t
    t = time.perf_counter()
    shown = present_mesh(path, fit)
    out["presentation"] = time.perf_counter() - t
    t = time.perf_counter()
    plan = shown.plan or plan_grasp(shown.primitive)
    out["plan"] = time.perf_counter() - t
    t = time.perf_counter()
    run_trial(presented_scenario(path, shown, mass=mass), plan=plan)
    out["trial"] = time.perf_counter() - t
    return out


def main(argv: list[str] | None = None) -> int:
    from drake_vmc.experiments.specs import read_mass_catalog

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--mesh-dir", type=Path, default=DEFAULT)
    ap.add_argument("--limit", type=int, default=0)
    args = ap.parse_args(argv)
    files = sorted(args.mesh_dir.glob("*.obj"))[: args.limit or None]
    if not files:
        print(f"no meshes in {args.mesh_dir}", file=sys.stderr)
        return 2
    catalog = args.mesh_dir.parent / "catalog.csv"
    masses = read_mass_catalog(catalog) if catalog.is_file() else {}
    rows = [_stages(str(f), masses.get(f.stem)) for f in files]
    print("| stage | meshes | median (s) | max (s) |\n|---|---|---|---|")
    for stage in ("fit", "presentation", "plan", "trial"):
        v = [r[stage] for r in rows if stage in r]
        print(f"| {stage} | {len(v)} | {statistics.median(v):.2f} | {max(v):.2f} |")
    for name, keys in (
        ("fit + choice", ("fit", "presentation")),
        ("whole grasp", ("fit", "presentation", "plan", "trial")),
    ):
        v = [sum(r[k] for k in keys) for r in rows if all(k in r for k in keys)]
        print(f"| {name} | {len(v)} | {statistics.median(v):.2f} | {max(v):.2f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
