"""Writes the README's results section from the report's metrics.

    python tools/readme_results.py [--summary results/report/summary.json]
        [--readme README.md] [--check]

The block between ``<!-- results:begin -->`` and ``<!-- results:end -->`` is
replaced by a table of our E1-E5 figures (from ``drake-vmc report``'s
``summary.json``) beside the published ones. ``--check`` exits 1 when the
README is not what the metrics give.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

BEGIN, END = "<!-- results:begin -->", "<!-- results:end -->"

# The published figures each experiment is read against.
PUBLISHED = {
    "e1": "about ±1 cm around each planning size; the three cover the set",
    "e2": "several cm and tens of degrees",
    "e3": "no failure from damping, one from stiffness",
    "e4": "the static pose holds the large cylinder, leaves small objects tilted",
    "e5": "77 % of 35 YCB objects, 82.5 % of 80 objects (robot)",
    "e5_procedural": "(not in the published evaluation)",
}


def _cm(v: float) -> str:
    return f"{v * 100:+g}"


def _e1(m: dict) -> str:
    parts = [
        f"{name} -{p['below_m'] * 100:g}/+{p['above_m'] * 100:g}"
        for name, p in m["plans"].items()
    ]
    covered = all(not c["uncovered"] for c in m["coverage"].values())
    return "; ".join(parts) + (
        " cm; every object held by some plan" if covered else " cm"
    )


def _e2(m: dict) -> str:
    rows = []
    for g, axes in m.items():
        cells = []
        for axis, plans in axes.items():
            lo, hi = plans["shared"]["range"]
            scale, unit = (1, "°") if axis.startswith("r") else (100, " cm")
            cells.append(f"{axis} {lo * scale:+g}..{hi * scale:+g}{unit}")
        rows.append(f"{g}: " + ", ".join(cells))
    return "shared by all three sizes: " + "; ".join(rows)


def _e3(m: dict) -> str:
    tried = sum(r["tried"] for r in m["rows"].values())
    return f"{m['failures']} failures in {tried} trials"


def _e4(m: dict) -> str:
    t = m["total"]
    return (
        f"on {t['trials']} cases VMC holds {t['vmc_success']}, the baseline "
        f"{t['baseline_success']}"
    )


def _share(g: dict) -> str:
    return f"{g['held']} of {g['tried']} ({100 * g['held'] / max(g['tried'], 1):.0f} %)"


def _halves(m: dict, group: str) -> str:
    """ "; tune ..., test ..." of a group's halves, when recorded."""
    parts = [
        f"{half} {_share(m[f'{group} {half}'])}"
        for half in ("tune", "test")
        if f"{group} {half}" in m and m[f"{group} {half}"]["tried"]
    ]
    return f" ({', '.join(parts)})" if parts else ""


def _e5(m: dict) -> str:
    held = sum(m[g]["held"] for g in ("everyday", "abstract") if g in m)
    tried = sum(m[g]["tried"] for g in ("everyday", "abstract") if g in m)
    e = m.get("everyday", {"held": 0, "tried": 0})
    whole = dict(held=held, tried=tried)
    return (
        f"{_share(whole)} of the meshes at their catalog masses; everyday "
        f"{_share(e)}{_halves(m, 'everyday')}; the grasp chosen by us among "
        "scored candidates"
    )


def _procedural(m: dict) -> str:
    a = m.get("abstract", {"held": 0, "tried": 0})
    return f"{_share(a)}{_halves(m, 'abstract')} at their catalog masses"


def block(metrics: dict) -> str:
    rows = [
        ("E1 size", "e1", _e1),
        ("E2 pose", "e2", _e2),
        ("E3 ±25 % on Table I", "e3", _e3),
        ("E4 against a static-pose baseline", "e4", _e4),
        ("E5 everyday meshes", "e5", _e5),
        ("E5 procedural shapes", "e5_procedural", _procedural),
    ]
    out = [
        BEGIN,
        "| experiment | published | ours |",
        "|---|---|---|",
    ]
    for name, key, fn in rows:
        if key in metrics:
            out.append(f"| {name} | {PUBLISHED[key]} | {fn(metrics[key])} |")
    out.append(END)
    return "\n".join(out)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--summary", type=Path, default=Path("results/report/summary.json"))
    ap.add_argument("--readme", type=Path, default=Path("README.md"))
    ap.add_argument("--check", action="store_true")
    args = ap.parse_args(argv)
    text = args.readme.read_text()
    if BEGIN not in text or END not in text:
        print(f"{args.readme}: no {BEGIN} ... {END} block", file=sys.stderr)
        return 2
    a, b = text.index(BEGIN), text.index(END) + len(END)
    new = text[:a] + block(json.loads(args.summary.read_text())) + text[b:]
    if args.check:
        return 0 if new == text else 1
    args.readme.write_text(new)
    return 0


if __name__ == "__main__":
    sys.exit(main())
