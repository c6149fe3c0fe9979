"""Contact-solver work per trial phase: SAP Newton iterations per step.

    sudo .venv/bin/python tools/sap_iterations.py [--lift-time 0.8 1.6]

Runs the validation trial of each grasp type at its middle planning size
and counts, per phase (approach, close, lift, hold), the plant's steps and
the Newton iterations of Drake's SAP contact solver, with Linux uprobes on
``SapSolver<double>::SolveWithGuessImpl`` (one per step) and
``SapSolver<double>::CalcSearchDirectionData`` (one per Newton iteration)
in the installed ``libdrake.so``, recorded by ``perf``; it prints them
with the wall time per step. This is how the lift's cost was explained: a
step of the lift costs about twice one of the hold because the solver
takes ~7 Newton iterations per step there against ~2 in the hold (each
~0.18 ms; the contact polygons are as many), and a slower lift takes
fewer per step (``--lift-time``).

Needs ``perf`` and the right to add uprobes (root); it says so and exits 2
otherwise. Probes it adds are removed on exit.
"""

import argparse
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

SYMBOLS = {
    "sapsolve": "SapSolver<double>::SolveWithGuessImpl(",
    "sapiter": "SapSolver<double>::CalcSearchDirectionData(",
}
GROUP = "drake_vmc_sap"


def _libdrake() -> Path:
    import pydrake

    return Path(pydrake.__file__).parent / "lib" / "libdrake.so"


def _file_offsets(lib: Path) -> dict[str, int]:
    """File offset of each probed function (its virtual address mapped
    through the executable LOAD segment)."""
    nm = subprocess.run(
        ["nm", "-DC", str(lib)], capture_output=True, text=True, check=True
    ).stdout
    vaddr = {}
    for line in nm.splitlines():
        for name, sym in SYMBOLS.items():
            if sym in line and name not in vaddr:
                vaddr[name] = int(line.split()[0], 16)
    missing = set(SYMBOLS) - set(vaddr)
    if missing:
        raise RuntimeError(f"{lib} has no symbol for {sorted(missing)}")
    segs = subprocess.run(
        ["readelf", "-lW", str(lib)], capture_output=True, text=True, check=True
    ).stdout
    out = {}
    for line in segs.splitlines():
        f = line.split()
        if f[:1] == ["LOAD"] and "E" in f[6:-1]:
            off, va, size = int(f[1], 16), int(f[2], 16), int(f[5], 16)
            for name, a in vaddr.items():
                if va <= a < va + size:
                    out[name] = a - va + off
    return out


def _child(grasp: str, lift_time: float, marks: str) -> None:
    from pydrake.systems.analysis import Simulator

    from drake_vmc.station.scenario import (
        PrimitiveSpec,
        ValidationConfig,
        ValidationScenario,
    )
    from drake_vmc.station.station import build_station
    from drake_vmc.vmc.planning import plan_grasp
    from tools.bench_validation import CASES

    plan = plan_grasp(CASES[grasp])
    scenario = ValidationScenario(
        primitive=PrimitiveSpec.of(plan.primitive),
        grasp_type=plan.grasp_type.value,
        params=plan.params,
        validation=ValidationConfig(lift_time=lift_time),
    )
    station = build_station(scenario, plan=plan)
    sim = Simulator(station.diagram)
    sim.Initialize()
    ph = station.phases
    rows = []
    for name, t_end in (
        ("approach", ph.close),
        ("close", ph.lift),
        ("lift", ph.hold),
        ("hold", ph.end),
    ):
        rows.append((name, time.clock_gettime(time.CLOCK_MONOTONIC)))
        sim.AdvanceTo(t_end)
    rows.append(("end", time.clock_gettime(time.CLOCK_MONOTONIC)))
    Path(marks).write_text("".join(f"{n} {t!r}\n" for n, t in rows))


def _count(script: str, marks: str) -> list[tuple[str, int, int, float]]:
    bounds = [(n, float(t)) for n, t in (ln.split() for ln in open(marks))]
    events = []
    for line in script.splitlines():
        m = re.match(r"\s*([\d.]+):\s+\S+:(\w+)", line)
        if m:
            events.append((float(m.group(1)), m.group(2)))
    out = []
    for (name, a), (_, b) in zip(bounds[:-1], bounds[1:], strict=True):
        inside = [e for t, e in events if a <= t < b]
        steps = inside.count("sapsolve")
        out.append((name, steps, inside.count("sapiter"), b - a))
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--lift-time", type=float, nargs="+", default=[0.8])
    ap.add_argument("--grasp", nargs="+", default=None)
    ap.add_argument("--child", nargs=3, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.child:
        _child(args.child[0], float(args.child[1]), args.child[2])
        return 0
    from tools.bench_validation import CASES

    grasps = args.grasp or list(CASES)
    unknown = set(grasps) - set(CASES)
    if unknown:
        ap.error(f"--grasp: unknown {sorted(unknown)}; allowed: {sorted(CASES)}")
    perf = shutil.which("perf")
    if perf is None or os.geteuid() != 0:
        print(
            "sap_iterations needs `perf` and root (it adds uprobes): "
            + ("perf is not installed" if perf is None else "run it as root"),
            file=sys.stderr,
        )
        return 2
    lib = _libdrake()
    offsets = _file_offsets(lib)
    events = [f"{GROUP}:{n}" for n in SYMBOLS]
    subprocess.run([perf, "probe", "-q", "-d", f"{GROUP}:*"], capture_output=True)
    try:
        for name, off in offsets.items():
            subprocess.run(
                [perf, "probe", "-q", "-x", str(lib), "-a", f"{GROUP}:{name}={off:#x}"],
                check=True,
                capture_output=True,
            )
        print(
            f"\nSAP Newton iterations per plant step, by trial phase "
            f"(uprobes on {lib.name})"
        )
        print(
            f"{'case':<15} {'lift s':>6} | "
            + " | ".join(f"{p:^22}" for p in ("approach", "close", "lift", "hold"))
        )
        sub = f"{'it/step':>7} {'ms/step':>8} {'steps':>5}"
        print(f"{'':<15} {'':>6} | " + " | ".join([sub] * 4))
        with tempfile.TemporaryDirectory() as tmp:
            for g in grasps:
                for lt in args.lift_time:
                    data, marks = f"{tmp}/perf.data", f"{tmp}/marks.txt"
                    subprocess.run(
                        [perf, "record", "-q", "-k", "CLOCK_MONOTONIC", "-o", data]
                        + sum((["-e", e] for e in events), [])
                        + [sys.executable, __file__, "--child", g, str(lt), marks],
                        check=True,
                        capture_output=True,
                    )
                    script = subprocess.run(
                        [perf, "script", "-i", data, "-F", "time,event"],
                        capture_output=True,
                        text=True,
                        check=True,
                    ).stdout
                    cells = [
                        f"{it / max(n, 1):7.2f} {wall / max(n, 1) * 1e3:8.2f} {n:5d}"
                        for _, n, it, wall in _count(script, marks)
                    ]
                    print(f"{g:<15} {lt:6.2f} | " + " | ".join(cells))
    finally:
        subprocess.run([perf, "probe", "-q", "-d", f"{GROUP}:*"], capture_output=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
