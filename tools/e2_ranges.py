"""E2 side by side: the pose range each set of records holds, against the
published ranges tried.

    .venv/bin/python tools/e2_ranges.py results/e2_pose.jsonl \\
        results/tactile/e2_pose_tactile.jsonl [--names plan tactile]

For each grasp and axis: the range held by all three plans (from 0
outward, ``report.pose_ranges``), the best single plan's range, the trials
held, and the failures by reason; one column per records file. The
published ranges tried (Fig. 6) are printed beside them.
"""

from __future__ import annotations

import argparse
import sys
from collections import Counter
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from drake_vmc.experiments.report import pose_ranges  # noqa: E402
from drake_vmc.experiments.report_figures import is_held  # noqa: E402
from drake_vmc.experiments.sweep import read_records  # noqa: E402

# The published E2's perturbations tried, per grasp and our axis (cm or
# deg, from 0 outward): the cylinder 6 cm along two horizontal axes and
# +35 / -80 deg; the sphere x -9..+2 cm, y to -5 cm, z to +3.5 cm; the box
# +45 / -30 deg and +-20 deg, z +-4 cm.
PUBLISHED = {
    ("medium_wrap", "x"): (-6, 6),
    ("medium_wrap", "y"): (-6, 6),
    ("medium_wrap", "rx"): (-80, 35),
    ("power_sphere", "x"): (-9, 2),
    ("power_sphere", "y"): (-5, 0),
    ("power_sphere", "z"): (0, 3.5),
    ("lateral_pinch", "rx"): (-30, 45),
    ("lateral_pinch", "ry"): (-20, 20),
    ("lateral_pinch", "z"): (-4, 4),
}


def _fmt(r, scale) -> str:
    return f"{r[0] * scale:+g}..{r[1] * scale:+g}"


def rows(records: list[dict]) -> dict:
    """(grasp, axis) -> (shared range, best plan's range, held/tried,
    failures by reason)."""
    m = pose_ranges(records)
    out = {}
    for g, axes in m.items():
        for axis, plans in axes.items():
            scale = 1 if axis.startswith("r") else 100
            named = {n: p for n, p in plans.items() if n != "shared"}
            best = max(named.values(), key=lambda p: p["range"][1] - p["range"][0])
            sel = [r for r in records if r["grasp_type"] == g and r["axis"] == axis]
            fails = Counter(r["reason"] for r in sel if not is_held(r))
            out[(g, axis)] = (
                _fmt(plans["shared"]["range"], scale),
                _fmt(best["range"], scale),
                f"{sum(is_held(r) for r in sel)}/{len(sel)}",
                " ".join(f"{k} {v}" for k, v in fails.most_common()),
            )
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("files", nargs="+", type=Path)
    ap.add_argument("--names", nargs="*", default=None)
    args = ap.parse_args(argv)
    names = args.names or [f.stem for f in args.files]
    if len(names) != len(args.files):
        ap.error("--names needs one name per file")
    tables = [rows(read_records(f)) for f in args.files]
    keys = sorted({k for t in tables for k in t})
    head = "| grasp | axis | published |" + "".join(
        f" {n}: shared | best | held |" for n in names
    )
    print(head)
    print("|---|---|---|" + "---|---|---|" * len(names))
    for k in keys:
        pub = PUBLISHED.get(k)
        cells = [f"{pub[0]:+g}..{pub[1]:+g}" if pub else "-"]
        for t in tables:
            shared, best, held, _ = t.get(k, ("-", "-", "-", ""))
            cells += [shared, best, held]
        print(f"| {k[0]} | {k[1]} | " + " | ".join(cells) + " |")
    print()
    for n, t in zip(names, tables, strict=True):
        print(f"{n}: failures by reason")
        for k in keys:
            if k in t and t[k][3]:
                print(f"  {k[0]} {k[1]}: {t[k][3]}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
