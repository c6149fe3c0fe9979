"""``drake-vmc sweep`` and ``drake-vmc report``: experiments at scale."""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from pathlib import Path

from drake_vmc.cli.args import output_file, output_folder
from drake_vmc.experiments.specs import POSE_ERRORS
from drake_vmc.vmc.closure_replay import FREE_WRIST_MODES


def _cmd_sweep(args: argparse.Namespace) -> int:
    from drake_vmc.experiments.specs import ExperimentSpec, resolve_spec, trials
    from drake_vmc.experiments.sweep import run_sweep

    if args.workers is not None and args.workers < 1:
        raise ValueError(f"--workers must be >= 1, got {args.workers}")
    if args.workers is not None and args.scheduler:
        raise ValueError("give --workers or --scheduler, not both")
    spec = ExperimentSpec.load(resolve_spec(args.spec, quick=args.quick))
    # The hand's options override the spec's (its records say so).
    for name in (
        "hand_reference",
        "finger_coupling",
        "touch_hold",
        "free_wrist",
        "pose_error",
    ):
        value = getattr(args, name)
        if value is not None:
            spec = dataclasses.replace(spec, **{name: value})
    todo = trials(spec)
    summary = run_sweep(
        todo,
        args.out,
        workers=args.workers,
        scheduler=args.scheduler,
        progress=not args.no_progress,
        desc=spec.name,
    )
    print(
        json.dumps(
            dict(
                spec=spec.name,
                results=str(args.out),
                trials=summary.total,
                already_done=summary.already_done,
                ran=summary.ran,
                errors=summary.errors,
                wall_s=round(summary.wall_s, 1),
                trials_per_minute=round(summary.trials_per_minute, 1),
                set_aside=summary.set_aside,
            )
        )
    )
    return 0


def _cmd_report(args: argparse.Namespace) -> int:
    from drake_vmc.experiments.report import write_report
    from drake_vmc.experiments.results_file import read_results

    records, skipped = [], []
    for f in args.results:
        if not Path(f).is_file():
            raise ValueError(f"results file {f} does not exist")
        got = read_results(f)
        bad = got.bad + ([got.torn] if got.torn else [])
        foreign = not got.records and all(
            b.why.startswith("a JSON object") for b in bad
        )
        if got.records and not all("grasp_type" in r for r in got.records):
            foreign = True
        if foreign and bad + got.records:
            # Another tool's JSON lines (tools/bench_perception.py writes
            # results/perception.jsonl beside the sweeps' files).
            print(f"skipped {f}: not records of drake-vmc sweep", file=sys.stderr)
            continue
        if not got.records:
            raise ValueError(f"results file {f} holds no records")
        skipped += [b.describe(f) for b in bad]
        records += got.records
    if skipped and args.strict:
        print(
            f"drake-vmc report: error: {len(skipped)} lines are not records, the "
            f"first {skipped[0]} (--strict)",
            file=sys.stderr,
        )
        return 2
    for line in skipped:
        print(f"skipped {line}", file=sys.stderr)
    if not records:
        raise ValueError("no results file holds records of drake-vmc sweep")
    write_report(records, args.out)
    note = f" ({len(skipped)} lines skipped)" if skipped else ""
    print(f"wrote {Path(args.out) / 'summary.md'} and its figures{note}")
    return 0


def add_subcommands(sub) -> None:
    p = sub.add_parser(
        "sweep",
        help="run an experiment spec's trials (resumable), appending JSON lines",
    )
    p.add_argument(
        "spec",
        help="an ExperimentSpec YAML file, or a shipped one: e1_size, e2_pose, "
        "e3_params, e4_baseline",
    )
    p.add_argument(
        "--out",
        required=True,
        type=output_file("--out"),
        help="results file (JSON lines)",
    )
    p.add_argument("--workers", type=int, help="local processes (default: CPUs)")
    p.add_argument("--scheduler", help="a Dask scheduler, tcp://HOST:PORT")
    p.add_argument("--quick", action="store_true", help="the spec's quick variant")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument(
        "--hand-reference",
        choices=("plan", "online", "online_tactile"),
        help="the hand's references, overriding the spec's",
    )
    p.add_argument(
        "--finger-coupling",
        choices=("rigid", "tendon"),
        help="the fingers' J1/J2 coupling, overriding the spec's",
    )
    p.add_argument(
        "--touch-hold",
        action="store_const",
        const=True,
        default=None,
        help="a digit that touches first waits for the others (ValidationConfig)",
    )
    p.add_argument(
        "--free-wrist",
        choices=FREE_WRIST_MODES,
        help="how a replayed plan's free wrist moves (ValidationConfig), "
        "overriding the spec's",
    )
    p.add_argument(
        "--pose-error",
        choices=POSE_ERRORS,
        help="what a pose error moves: the object, or the plan's estimate of "
        "it with the object on its support (ExperimentSpec), overriding the "
        "spec's",
    )
    p.set_defaults(func=_cmd_sweep)
    p = sub.add_parser("report", help="figures and tables of sweep results")
    p.add_argument("results", nargs="+", help="results files of drake-vmc sweep")
    p.add_argument(
        "--out",
        required=True,
        type=output_folder("--out"),
        help="folder for the figures and summary",
    )
    p.add_argument(
        "--strict",
        action="store_true",
        help="exit 2 when a results file has lines that are not records",
    )
    p.set_defaults(func=_cmd_report)
