"""Runs each hostile input of tests/test_abuse.py through the real command
and prints a table: exit code, wall time, peak memory and the one line it
printed (the closing note's evidence that each answers in < 5 s, < 1 GB).

    python tools/abuse_probe.py
"""

from __future__ import annotations

import subprocess
import sys
import tempfile
import time
from pathlib import Path

import trimesh

CYL = ["grasp", "cylinder", "--radius", "0.025", "--length", "0.12"]


def _files(d: Path) -> dict[str, str]:
    box = d / "box.obj"
    trimesh.creation.box([0.05, 0.05, 0.05]).export(box)
    latin = d / "cafe.obj"
    latin.write_bytes(b"# caf\xe9\n" + box.read_bytes())
    lines = box.read_text().splitlines()
    k = next(i for i, x in enumerate(lines) if x.startswith("v "))
    lines[k] = "v nan 0.025 0.025"
    (d / "nan.obj").write_text("\n".join(lines) + "\n")
    trimesh.creation.box([50.0, 50.0, 50.0]).export(d / "mm.obj")
    (d / "big.yaml").write_text("validation:\n  time_step: " + "1" * 10_000_000 + "\n")
    (d / "cam.yaml").write_text("elevation: -60\ndistance: 0.5\n")
    return dict(
        box=str(box),
        latin=str(latin),
        nan=str(d / "nan.obj"),
        mm=str(d / "mm.obj"),
        big=str(d / "big.yaml"),
        cam=str(d / "cam.yaml"),
        dir=str(d),
    )


CASES = [
    (
        "auto --noise 1",
        ["auto", "--object", "sphere", "--radius", "0.03", "--noise", "1"],
    ),
    ("--offset 1e300", CYL + ["--offset", "1e300", "0", "0"]),
    ("--object-mass 1e6", CYL + ["--object-mass", "1e6"]),
    ("NaN vertex", ["grasp", "--object-mesh", "{nan}"]),
    ("millimetre mesh", CYL + ["--object-mesh", "{mm}"]),
    ("--html DIR", CYL + ["--html", "{dir}"]),
    ("sweep --out DIR", ["sweep", "e1_size", "--quick", "--out", "{dir}"]),
    ("10 MB YAML", ["grasp", "--scenario", "{big}"]),
    (
        "camera under the support",
        ["auto", "--object", "sphere", "--radius", "0.03", "--camera-config", "{cam}"],
    ),
    ("Latin-1 OBJ (runs)", CYL + ["--object-mesh", "{latin}", "--json"]),
]


def main() -> int:
    with tempfile.TemporaryDirectory() as tmp:
        files = _files(Path(tmp))
        print("| case | exit | wall (s) | peak memory (MB) | first line of stderr |")
        print("|---|---|---|---|---|")
        for name, argv in CASES:
            args = [a.format(**files) for a in argv]
            t0 = time.perf_counter()
            r = subprocess.run(
                [
                    "/usr/bin/time",
                    "-f",
                    "maxrss_kb %M",
                    sys.executable,
                    "-m",
                    "drake_vmc.cli.main",
                    *args,
                ],
                capture_output=True,
                text=True,
            )
            wall = time.perf_counter() - t0
            err = r.stderr.strip().splitlines()
            rss = float(err.pop().split()[1]) / 1024 if err else float("nan")
            line = (err or [""])[0][:110]
            print(f"| {name} | {r.returncode} | {wall:.1f} | {rss:.0f} | {line} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
