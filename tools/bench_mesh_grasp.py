"""Cost of ``drake-vmc grasp --object-mesh`` (the scored choice) per stage,
over a folder of meshes: fit, candidates, score (each candidate's plan and
terms), check (the best candidates' standing and reach, in order, until
one passes), trial.

    python tools/bench_mesh_grasp.py [--mesh-dir ../shared/objects/meshes]
        [--limit N] [--support stand|table]

Prints a table of each stage's median and largest wall time (s), of the
fit and choice together, and of the whole grasp, in one process (the
machine's speed varies from hour to hour: compare stages within a run, not
across runs). The first mesh pays the process's one-off costs (the hand's
shapes, the planner's diagram) and is left out.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

DEFAULT = Path(__file__).resolve().parents[2] / "shared" / "objects" / "meshes"
STAGES = ("fit", "candidates", "score", "check")


def _stages(path: str, mass: float | None, support: str) -> dict[str, float]:
    from drake_vmc.objects.choice import choose
    from drake_vmc.objects.presentation import presented_scenario
    from drake_vmc.station.trial import run_trial

    made = choose(path, mass=mass, disposition=support)
    out = dict(made.stage_times)
    if made.chosen is None:
        return out
    t = time.perf_counter()
    shown = made.presentation
    run_trial(presented_scenario(path, shown, mass=mass), plan=made.chosen.plan)
    out["trial"] = time.perf_counter() - t
    return out


def main(argv: list[str] | None = None) -> int:
    from drake_vmc.experiments.specs import read_mass_catalog

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--mesh-dir", type=Path, default=DEFAULT)
    ap.add_argument("--limit", type=int, default=0)
    ap.add_argument(
        "--support",
        choices=("stand", "table"),
        default="stand",
        help="the stands' candidates, or the table's (each mesh found in the "
        "resting pose seed 0 draws)",
    )
    args = ap.parse_args(argv)
    files = sorted(args.mesh_dir.glob("*.obj"))[: args.limit or None]
    if not files:
        print(f"no meshes in {args.mesh_dir}", file=sys.stderr)
        return 2
    catalog = args.mesh_dir.parent / "catalog.csv"
    masses = read_mass_catalog(catalog) if catalog.is_file() else {}
    rows = [_stages(str(f), masses.get(f.stem), args.support) for f in files][1:]
    print("| stage | meshes | median (s) | max (s) |\n|---|---|---|---|")
    for stage in (*STAGES, "trial"):
        v = [r[stage] for r in rows if stage in r]
        print(f"| {stage} | {len(v)} | {statistics.median(v):.2f} | {max(v):.2f} |")
    for name, keys in (
        ("fit + choice", STAGES),
        ("whole grasp", (*STAGES, "trial")),
    ):
        v = [sum(r[k] for k in keys) for r in rows if all(k in r for k in keys)]
        print(f"| {name} | {len(v)} | {statistics.median(v):.2f} | {max(v):.2f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
