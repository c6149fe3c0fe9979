"""How far the camera's centre of mass is from the mesh's.

    .venv/bin/python tools/bench_com.py MESH_DIR --catalog CATALOG
        [--support table|stand] [--seeds 0 1 2] [--workers 2] [--out F]

For each mesh (and each seed of its resting pose, on the table), the
cameras' cloud as ``drake-vmc auto`` sees it, the fit the pipeline makes
of it, and three estimates of the centre of mass against the mesh's own
(``meshes.mesh_com``, uniform density): the pipeline's
(``cloud_choice.cloud_com``), the best fit's centre (a cylinder's on its
axis, level with the points' centroid: the estimate before it), and the
points' centroid. Prints the median, mean and 90th percentile of each
error (mm) by split, and writes one JSON line per case with ``--out``.
"""

from __future__ import annotations

import argparse
import json
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))


def fit_centre(fit, points):
    """The best fit's centre, a cylinder's on its axis level with the
    points' centroid (None when nothing fits)."""
    import numpy as np

    from drake_vmc.common.primitives import Cylinder

    f = fit.fits.get(fit.kind) if fit.kind else None
    if f is None or f.primitive is None:
        return None
    c = np.asarray(f.primitive.X_WP.translation(), dtype=float)
    if isinstance(f.primitive, Cylinder):
        a = f.primitive.X_WP.rotation().col(2)
        c = c + a * float(a @ (points.mean(axis=0) - c))
    return c


def one_case(job: tuple) -> dict:
    """The errors (m) of each estimate for one mesh and seed."""
    path, mass, split, support, seed = job
    import numpy as np

    from drake_vmc.objects.meshes import mesh_com
    from drake_vmc.perception.cameras import CameraConfig
    from drake_vmc.perception.cloud_choice import cloud_com
    from drake_vmc.perception.unknown_object import (
        fit_cloud,
        mesh_scenario,
        table_scenario,
        true_placement,
        workspace_point,
    )

    row = dict(object=Path(path).stem, split=split, support=support, seed=seed)
    camera = CameraConfig()
    try:
        on_table = support == "table"
        if on_table:
            scenario, _ = table_scenario(path, mass=mass, seed=seed)
            truth = true_placement(scenario)
            cloud = truth.sense(camera, look_at=workspace_point(scenario.support))
        else:
            scenario = mesh_scenario(path, mass=mass)
            truth = true_placement(scenario, mesh_as_planned=True)
            cloud = truth.sense(camera)
        fit = fit_cloud(cloud, camera, on_table)
        p, n = cloud.points, cloud.normals
        com = truth.X_WO.multiply(mesh_com(path))
        table_z = cloud.support_plane_z if on_table else None
        estimates = dict(
            pipeline=cloud_com(fit, p, n, table_z),
            fit_centre=fit_centre(fit, p),
            centroid=p.mean(axis=0),
        )
        row["kind"] = fit.kind
        row["error_m"] = {
            k: None if v is None else float(np.linalg.norm(v - com))
            for k, v in estimates.items()
        }
    except Exception as e:  # noqa: BLE001 - recorded, the benchmark goes on
        row["error"] = f"{type(e).__name__}: {e}"
    return row


def summary(rows: list[dict]) -> str:
    """A markdown table of each estimate's error by split (mm)."""
    import numpy as np

    lines = [
        "| split | estimate | cases | median (mm) | mean (mm) | 90 % (mm) |",
        "|---|---|---|---|---|---|",
    ]
    for split in ("tune", "test"):
        ok = [
            r
            for r in rows
            if r["split"] == split
            and "error_m" in r
            and r["error_m"]["fit_centre"] is not None
        ]
        for k in ("pipeline", "fit_centre", "centroid"):
            e = np.array([r["error_m"][k] for r in ok]) * 1e3
            if e.size:
                lines.append(
                    f"| {split} | {k} | {e.size} | {np.median(e):.1f} | "
                    f"{e.mean():.1f} | {np.percentile(e, 90):.1f} |"
                )
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("folder")
    ap.add_argument("--catalog", default="")
    ap.add_argument("--support", choices=("table", "stand"), default="table")
    ap.add_argument("--seeds", type=int, nargs="+", default=[0])
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", default="")
    args = ap.parse_args(argv)

    from drake_vmc.experiments.object_sets import read_mass_catalog, split_of

    masses = read_mass_catalog(args.catalog) if args.catalog else {}
    meshes = sorted(Path(args.folder).glob("*.obj"))
    if not meshes:
        print(f"bench_com: no .obj meshes in {args.folder}", file=sys.stderr)
        return 2
    seeds = args.seeds if args.support == "table" else [0]
    jobs = [
        (str(p), masses.get(p.stem), split_of(p.stem), args.support, s)
        for p in meshes
        for s in seeds
    ]
    rows = []
    out = open(args.out, "w") if args.out else None
    try:
        with ProcessPoolExecutor(max(1, args.workers)) as pool:
            for row in pool.map(one_case, jobs):
                rows.append(row)
                if out is not None:
                    out.write(json.dumps(row) + "\n")
                    out.flush()
    finally:
        if out is not None:
            out.close()
    failed = sum("error" in r for r in rows)
    print(summary(rows))
    print(f"\n{len(rows)} cases, {failed} without a fit or a cloud")
    return 0


if __name__ == "__main__":
    sys.exit(main())
