"""Every candidate of every mesh of a folder, measured and tried: the table
on which the choice's weights are chosen (tune half) and judged (test half).

For each mesh (catalog masses), each candidate of ``objects.candidates``:
its terms (``objects.scoring``), its check (stands, reached) and, when it
passes (``--try-all``: whatever the check), the trial on the mesh. One JSON
line per candidate; a mesh already in the output file is not run again.

    python tools/candidate_table.py ../shared/objects/meshes \
        --catalog ../shared/objects/catalog.csv --out results/candidates_everyday.jsonl
    python tools/candidate_table.py ../shared/procedural_objects/meshes \
        --catalog ../shared/procedural_objects/catalog.csv --split tune \
        --out results/candidates_procedural.jsonl

``--disposition table`` measures the table's candidates instead, each mesh
found in the resting pose ``--seed`` draws.
"""

from __future__ import annotations

import argparse
import json
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path


def _one_mesh(
    path: str,
    mass: float | None,
    split: str,
    try_all: bool,
    sources=(),
    disposition: str = "stand",
    seed: int = 0,
) -> list[dict]:
    from drake_vmc.objects.candidates import fit_all, mesh_candidates
    from drake_vmc.objects.choice import check, measure
    from drake_vmc.objects.presentation import presented_scenario
    from drake_vmc.station.trial import run_trial

    rows = []
    t0 = time.perf_counter()
    try:
        fits = fit_all(path)
        fitted = fits.whole.kind if fits.whole is not None else None
        cands = mesh_candidates(path, fits, disposition=disposition, seed=seed)
    except Exception as e:  # noqa: BLE001 - recorded, the table goes on
        return [dict(id=Path(path).stem, split=split, error=f"{type(e).__name__}: {e}")]
    if not cands:
        return [dict(id=Path(path).stem, split=split, mass=mass, index=-1, label="")]
    for i, c in enumerate(cands):
        if sources and c.source not in sources:
            continue
        row = dict(
            id=Path(path).stem,
            split=split,
            mass=mass,
            index=i,
            label=c.label,
            grasp_type=c.grasp_type.value,
            presented=c.presentation.how,
        )
        if disposition != "stand":
            row.update(disposition=disposition, seed=seed)
        try:
            r = measure(path, c, mass=mass, fitted_kind=fitted)
            row["terms"] = r.terms.to_dict() if r.terms is not None else None
            if r.terms is None:
                row["check"] = r.check
                rows.append(row)
                continue
            t1 = time.perf_counter()
            row["check"] = check(path, r, mass=mass)
            row["check_wall_s"] = time.perf_counter() - t1
            if row["check"] != "ok" and not try_all:
                rows.append(row)
                continue
            shown = c.presentation
            scenario = presented_scenario(path, shown, mass=mass)
            t2 = time.perf_counter()
            out = run_trial(scenario, plan=r.plan)
            row.update(
                success=out.success,
                reason=out.reason,
                slip_m=out.slip,
                trial_wall_s=time.perf_counter() - t2,
            )
        except Exception as e:  # noqa: BLE001 - recorded, the table goes on
            row["error"] = f"{type(e).__name__}: {e}"
        rows.append(row)
    for row in rows:
        row["mesh_wall_s"] = time.perf_counter() - t0
    return rows


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("folder")
    ap.add_argument("--catalog", default="")
    ap.add_argument("--split", choices=("tune", "test", "all"), default="all")
    ap.add_argument("--out", required=True)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--limit", type=int, default=0)
    ap.add_argument(
        "--sources",
        nargs="*",
        default=(),
        help="run only these presentations' candidates (of meshes already in "
        "the output file too: rows of other presentations are kept)",
    )
    ap.add_argument(
        "--disposition",
        choices=("stand", "table"),
        default="stand",
        help="the candidates of the stands, or of the table (each mesh in the "
        "resting pose --seed draws)",
    )
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument(
        "--try-all",
        action="store_true",
        help="run the trial of a candidate that fails its check too",
    )
    args = ap.parse_args(argv)

    from drake_vmc.experiments.specs import read_mass_catalog, split_of

    masses = read_mass_catalog(args.catalog) if args.catalog else {}
    meshes = sorted(Path(args.folder).glob("*.obj"))
    todo = [m for m in meshes if args.split == "all" or split_of(m.stem) == args.split]
    out = Path(args.out)
    done = set()
    if out.exists():
        rows = [json.loads(line) for line in out.read_text().splitlines() if line]
        done = {
            r["id"]
            for r in rows
            if not args.sources
            or any(r.get("label", "").startswith(s) for s in args.sources)
        }
    todo = [m for m in todo if m.stem not in done]
    if args.limit:
        todo = todo[: args.limit]
    print(f"{len(todo)} meshes to run ({len(done)} already in {out})", flush=True)
    t0 = time.perf_counter()
    with ProcessPoolExecutor(args.workers) as pool, out.open("a") as f:
        futures = {
            pool.submit(
                _one_mesh,
                str(m),
                masses.get(m.stem),
                split_of(m.stem),
                args.try_all,
                tuple(args.sources),
                args.disposition,
                args.seed,
            ): m
            for m in todo
        }
        for n, fut in enumerate(as_completed(futures), 1):
            rows = fut.result()
            for row in rows:
                f.write(json.dumps(row) + "\n")
            f.flush()
            held = sum(bool(r.get("success")) for r in rows)
            print(
                f"[{n}/{len(todo)} {time.perf_counter() - t0:.0f}s] "
                f"{futures[fut].stem}: {held}/{len(rows)} held",
                flush=True,
            )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
