"""Compares two sets of experiment records field by field, ignoring wall
times: whether a change of code left every outcome as it was.

    python tools/compare_records.py results/ out/rerun/ [--tolerance 0]

Each argument is a results file (JSON lines) or a folder of them (matched by
file name). Records are matched by ``id``; a record is the same when every
field but the wall times (``*wall_s``) is equal (numbers within
``--tolerance``, relative), and its verdict the same when ``success``,
``reason`` and ``error`` are. Prints one row per file, each changed verdict
and the first differences, and exits 1 when any record differs (any verdict
with ``--verdicts``) or is missing on one side.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

IGNORED_SUFFIXES = ("wall_s",)
# The fields that make a record's verdict.
VERDICT = ("success", "reason", "error")


def _records(path: Path) -> dict[str, dict]:
    out = {}
    for line in path.read_text(encoding="utf-8", errors="replace").splitlines():
        line = line.strip()
        if not line:
            continue
        try:
            r = json.loads(line)
        except json.JSONDecodeError:
            continue
        if isinstance(r, dict) and "id" in r:
            out[r["id"]] = r
    return out


def _ignored(key: str) -> bool:
    return key.endswith(IGNORED_SUFFIXES)


def differences(a, b, tolerance: float, where: str = "") -> list[str]:
    """Where ``a`` and ``b`` differ (wall-time fields ignored)."""
    if isinstance(a, dict) and isinstance(b, dict):
        out = []
        for k in sorted(set(a) | set(b)):
            if _ignored(k):
                continue
            if k not in a or k not in b:
                out.append(f"{where}.{k}: only on one side")
                continue
            out += differences(a[k], b[k], tolerance, f"{where}.{k}")
        return out
    if isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            return [f"{where}: {len(a)} items against {len(b)}"]
        return [
            d
            for i, (x, y) in enumerate(zip(a, b, strict=True))
            for d in differences(x, y, tolerance, f"{where}[{i}]")
        ]
    if isinstance(a, (int, float)) and isinstance(b, (int, float)):
        if isinstance(a, bool) or isinstance(b, bool):
            return [] if a == b else [f"{where}: {a} against {b}"]
        if a == b or (math.isnan(a) and math.isnan(b)):
            return []
        if tolerance > 0 and math.isclose(a, b, rel_tol=tolerance, abs_tol=0.0):
            return []
        return [f"{where}: {a!r} against {b!r}"]
    return [] if a == b else [f"{where}: {a!r} against {b!r}"]


def _pairs(a: Path, b: Path) -> list[tuple[str, Path, Path | None]]:
    if a.is_dir():
        return [
            (f.name, f, b / f.name if (b / f.name).exists() else None)
            for f in sorted(a.glob("*.jsonl"))
        ]
    return [(a.name, a, b if b.exists() else None)]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("before", type=Path)
    ap.add_argument("after", type=Path)
    ap.add_argument("--tolerance", type=float, default=0.0)
    ap.add_argument("--show", type=int, default=5, help="differences shown per file")
    ap.add_argument(
        "--verdicts", action="store_true", help="fail only on changed verdicts"
    )
    args = ap.parse_args(argv)
    bad = 0
    print(
        "| file | records | same | differ | verdict differs | only before "
        "| only after |"
    )
    print("|---|---|---|---|---|---|---|")
    notes = []
    for name, fa, fb in _pairs(args.before, args.after):
        ra = _records(fa)
        rb = _records(fb) if fb else {}
        common = sorted(set(ra) & set(rb))
        differ = {}
        for i in common:
            d = differences(ra[i], rb[i], args.tolerance)
            if d:
                differ[i] = d
        verdict = [
            i for i in differ if any(ra[i].get(k) != rb[i].get(k) for k in VERDICT)
        ]
        only_a, only_b = set(ra) - set(rb), set(rb) - set(ra)
        print(
            f"| {name} | {len(ra)} | {len(common) - len(differ)} | {len(differ)} "
            f"| {len(verdict)} | {len(only_a)} | {len(only_b)} |"
        )
        notes += [
            f"{name} {i}: verdict {ra[i].get('reason')} against {rb[i].get('reason')}"
            for i in verdict
        ]
        for i, d in list(differ.items())[: args.show]:
            notes.append(f"{name} {i}: " + "; ".join(d[:4]))
        bad += (len(verdict) if args.verdicts else len(differ)) + len(only_a)
        bad += len(only_b)
    for n in notes:
        print(n)
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
