"""The report's figures: E1 as the published Fig. 5, E2 as Fig. 6, E5 as a
picture grid of each mesh with the primitive it was presented with."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from drake_vmc.common.primitives import planning_primitives
from drake_vmc.experiments.plots import primitive_edges
from drake_vmc.station.real_objects import read_trimesh

GRASP_ORDER = ("medium_wrap", "power_sphere", "lateral_pinch")
SHAPE = {"medium_wrap": "cylinder", "power_sphere": "sphere", "lateral_pinch": "box"}
SIZE_LABEL = {"cylinder": "radius", "sphere": "radius", "box": "half-thickness"}


def is_held(r: dict) -> bool:
    return bool(r.get("success")) and not r.get("error")


def plan_size(name: str) -> float:
    p = planning_primitives()[name]
    return p.half_thickness if p.kind == "box" else p.radius


def fig_size(metrics: dict, records: list[dict], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    grasps = [g for g in GRASP_ORDER if any(r["grasp_type"] == g for r in records)]
    fig, axes = plt.subplots(
        len(grasps), 1, figsize=(7, 2.2 * len(grasps)), squeeze=False
    )
    for ax, g in zip(axes[:, 0], grasps, strict=True):
        plans = [(n, p) for n, p in metrics["plans"].items() if p["grasp_type"] == g]
        plans.sort(key=lambda x: x[1]["plan_size_m"])
        for row, (_, p) in enumerate(plans):
            if p["interval_m"]:
                lo, hi = p["interval_m"]
                ax.barh(
                    row, (hi - lo) * 100, left=lo * 100, height=0.5, color="#9ecae1"
                )
            for s, ok in p["results"].items():
                s = float(s)
                ax.plot(
                    s * 100,
                    row,
                    "o" if ok else "x",
                    color="#2ca02c" if ok else "#d62728",
                    ms=6,
                )
            ax.plot(p["plan_size_m"] * 100, row, "*", color="k", ms=12, mfc="none")
        ax.set_yticks(range(len(plans)))
        ax.set_yticklabels([f"plan {p['plan_size_m'] * 100:g} cm" for _, p in plans])
        ax.set_xlabel(f"object {SIZE_LABEL[SHAPE[g]]} (cm)")
        ax.set_title(g.replace("_", " "), fontsize=10)
        ax.set_ylim(-0.6, len(plans) - 0.4)
        ax.grid(axis="x", alpha=0.3)
    fig.suptitle("E1 size robustness: held (o), failed (x), exact match (*)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def fig_pose(records: list[dict], metrics: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    grasps = [g for g in GRASP_ORDER if g in metrics]
    ncol = max(len(metrics[g]) for g in grasps)
    fig, axes = plt.subplots(
        len(grasps), ncol, figsize=(3.2 * ncol, 2.3 * len(grasps)), squeeze=False
    )
    for i, g in enumerate(grasps):
        for j, (axis, plans) in enumerate(sorted(metrics[g].items())):
            ax = axes[i, j]
            names = sorted(
                (n for n in plans if n != "shared"), key=lambda n: plan_size(n)
            )
            for k, name in enumerate(names):
                rs = sorted(
                    (r["magnitude"], is_held(r))
                    for r in records
                    if r["grasp_type"] == g
                    and r["axis"] == axis
                    and r["plan_size"] == name
                )
                x = [m * (1 if axis.startswith("r") else 100) for m, _ in rs]
                y = [k * 0.06 + (1.0 if ok else 0.0) for _, ok in rs]
                ax.plot(x, y, "o-", ms=3, lw=1, label=name)
            lo, hi = plans["shared"]["range"]
            scale = 1 if axis.startswith("r") else 100
            ax.axvspan(lo * scale, hi * scale, color="#c7e9c0", alpha=0.6)
            unit = "deg" if axis.startswith("r") else "cm"
            ax.set_xlabel(f"{axis} ({unit})")
            ax.set_yticks([0, 1])
            ax.set_yticklabels(["fail", "held"])
            ax.set_title(f"{g.replace('_', ' ')}: {axis}", fontsize=9)
            if j == 0:
                ax.legend(fontsize=6, loc="center left")
        for j in range(len(metrics[g]), ncol):
            axes[i, j].axis("off")
    fig.suptitle("E2 pose robustness (shaded: held by all three sizes)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def fig_meshes(records: list[dict], path: Path) -> bool:
    """E5's picture grid: each mesh (grey) with the primitive fitted to it
    (red wireframe), titled with its outcome on the mesh itself. Skipped
    (False) when a mesh file is missing."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    from drake_vmc.objects.fitting import FitError
    from drake_vmc.objects.meshes import fit_mesh
    from drake_vmc.vmc.plan import primitive_from_dict

    rows = sorted(
        (r for r in records if r.get("mesh_collision", "mesh") == "mesh"),
        key=lambda r: Path(r["mesh"]).stem,
    )
    if not rows or not all(Path(r["mesh"]).is_file() for r in rows):
        return False
    ncol = 7
    nrow = int(np.ceil(len(rows) / ncol))
    fig = plt.figure(figsize=(2.1 * ncol, 2.3 * nrow))
    for k, r in enumerate(rows):
        ax = fig.add_subplot(nrow, ncol, k + 1, projection="3d")
        mesh = read_trimesh(r["mesh"])
        faces = mesh.vertices[mesh.faces]
        ax.add_collection3d(
            Poly3DCollection(
                faces, facecolor=(0.7, 0.7, 0.72), edgecolor="none", alpha=0.6
            )
        )
        try:
            # What was presented (in the mesh's frame), else (an older
            # record) the whole mesh's fit.
            shown = r.get("presented_primitive")
            fitted = (
                primitive_from_dict(shown) if shown else fit_mesh(r["mesh"]).primitive
            )
            for line in primitive_edges(fitted):
                ax.plot(*line.T, color="tab:red", lw=0.8)
        except (FitError, ValueError):
            pass  # no graspable primitive: the mesh alone
        lo, hi = mesh.bounds
        c, half = 0.5 * (lo + hi), 0.5 * float(np.max(hi - lo))
        for set_lim, i in ((ax.set_xlim, 0), (ax.set_ylim, 1), (ax.set_zlim, 2)):
            set_lim(c[i] - half, c[i] + half)
        ax.set_box_aspect((1, 1, 1))
        ax.set_axis_off()
        held = is_held(r)
        ax.set_title(
            f"{Path(r['mesh']).stem}\n{r.get('reason') or 'error'}",
            fontsize=7,
            color="tab:green" if held else "tab:red",
        )
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return True
