"""Benchmark of primitive fitting and of a mesh's contact geometry.

    .venv/bin/python tools/bench_fitting.py [--points 5000] [--repeats 3]
        [--mesh-dir DIR]

Per object: the wall time of ``fitting.fit_primitive`` on ``--points``
surface points with their normals (median of ``--repeats``; target < 50
ms for 5,000 points), the kind it chooses, and the time to register the
mesh as the trial's rigid hydroelastic collision geometry (Drake builds
the mesh's contact representation then; the mesh itself, non-convex, is
the geometry: no decomposition, so there is nothing to cache). On E5's
meshes when ``--mesh-dir`` holds them (default ../shared/objects/meshes
beside the repository), else on synthetic spheres, cylinders and boxes.
"""

import argparse
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

DEFAULT_MESHES = Path(__file__).resolve().parents[2] / "shared" / "objects" / "meshes"


def _synthetic():
    import trimesh

    # (name, mesh, file): no file, so no contact-geometry timing.
    yield "sphere R 3.75 cm", trimesh.creation.icosphere(4, 0.0375), None
    yield "cylinder r 2.5 x 12 cm", trimesh.creation.cylinder(0.025, 0.12, 48), None
    yield "box 2.5 x 7.5 x 7.5 cm", trimesh.creation.box([0.025, 0.075, 0.075]), None


def _meshes(mesh_dir: Path | None):
    import trimesh

    if mesh_dir is None or not mesh_dir.is_dir():
        yield from _synthetic()
        return
    for f in sorted(mesh_dir.glob("*.obj")):
        yield f.stem, trimesh.load(str(f), force="mesh"), str(f)


def _registration_time(path: str) -> float:
    """Seconds to register the mesh at ``path`` as a rigid hydroelastic
    collision geometry in a fresh plant (as the trial's station does)."""
    from pydrake.geometry import (
        AddRigidHydroelasticProperties,
        Mesh,
        ProximityProperties,
    )
    from pydrake.math import RigidTransform
    from pydrake.multibody.plant import AddMultibodyPlantSceneGraph
    from pydrake.multibody.tree import SpatialInertia
    from pydrake.systems.framework import DiagramBuilder

    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlantSceneGraph(builder, 0.0085)
    body = plant.AddRigidBody("object", SpatialInertia.SolidSphereWithMass(0.1, 0.03))
    props = ProximityProperties()
    AddRigidHydroelasticProperties(0.01, props)
    t0 = time.perf_counter()
    plant.RegisterCollisionGeometry(body, RigidTransform(), Mesh(path), "object", props)
    return time.perf_counter() - t0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, default=5000)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--mesh-dir", type=Path, default=DEFAULT_MESHES)
    args = ap.parse_args(argv)

    from drake_vmc.objects.fitting import FitError, fit_primitive
    from drake_vmc.objects.meshes import sample_surface

    rows = []
    for name, mesh, path in _meshes(args.mesh_dir):
        points, normals = sample_surface(mesh, args.points, seed=0)
        times, kind = [], ""
        for _ in range(args.repeats):
            t0 = time.perf_counter()
            try:
                kind = fit_primitive(points, normals=normals, seed=0).kind
            except FitError:
                kind = "none graspable"
            times.append(time.perf_counter() - t0)
        reg = _registration_time(path) if path else float("nan")
        rows.append((name, kind, statistics.median(times), reg))
    print(
        f"\nfit_primitive on {args.points} points with normals, median of "
        f"{args.repeats} (target < 50 ms for 5,000 points)"
    )
    print(f"{'object':<26} {'kind':<15} {'fit ms':>7} {'contact geometry ms':>20}")
    for name, kind, t, reg in rows:
        print(f"{name:<26} {kind:<15} {t * 1e3:7.1f} {reg * 1e3:20.1f}")
    fits = [r[2] for r in rows]
    regs = [r[3] for r in rows if r[3] == r[3]]
    print(
        f"\n{len(rows)} objects: fit median {statistics.median(fits) * 1e3:.1f} ms, "
        f"max {max(fits) * 1e3:.1f} ms; under 50 ms: "
        f"{sum(t < 0.05 for t in fits)} of {len(fits)}"
    )
    if regs:
        print(
            f"contact geometry (the mesh itself, rigid hydroelastic): median "
            f"{statistics.median(regs) * 1e3:.1f} ms, max {max(regs) * 1e3:.1f} ms"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
