"""Benchmark of the sweep runner: trials per minute with 1 and 2 local
workers on the same trials (target: at least 1.8x from 1 to 2).

    .venv/bin/python tools/bench_sweep.py [--spec e1_size] [--trials 12]

Runs the first --trials trials of the spec's quick variant (fresh results
files in a temporary folder) once per worker count, in one run.
"""

import argparse
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from drake_vmc.experiments.specs import ExperimentSpec, shipped_spec, trials  # noqa: E402
from drake_vmc.experiments.sweep import run_sweep  # noqa: E402


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--spec", default="e1_size")
    ap.add_argument("--trials", type=int, default=12)
    ap.add_argument("--quick", action=argparse.BooleanOptionalAction, default=False)
    args = ap.parse_args(argv)
    todo = trials(ExperimentSpec.load(shipped_spec(args.spec, quick=args.quick)))
    todo = todo[: args.trials]
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for workers in (1, 2):
            s = run_sweep(
                todo, Path(tmp) / f"w{workers}.jsonl", workers=workers, progress=False
            )
            rows.append((workers, s.ran, s.wall_s, s.trials_per_minute))
    base = rows[0][3]
    print(f"sweep of {len(todo)} trials of {args.spec} (plans included)")
    head = ("workers", "trials", "wall s", "trials/min", "speed-up")
    print("{:>8} {:>7} {:>8} {:>11} {:>9}".format(*head))
    for w, n, wall, tpm in rows:
        print(f"{w:>8} {n:>7} {wall:>8.1f} {tpm:>11.1f} {tpm / base:>8.2f}x")
    return 0


if __name__ == "__main__":
    sys.exit(main())
