"""Resumable grasp sweeps on local processes or a Dask cluster.

``run_sweep(trials, out)`` plans once per distinct plan (``TrialSpec.plan_key``),
runs every trial on its plan, and appends each finished trial to ``out`` as
one JSON line (flushed and synced): a sweep that is killed and restarted
skips the trials already in the file, so none is lost or run twice (a line
cut short by the kill is dropped and its trial re-run). A trial that raises
is recorded with ``error`` set to its message and the sweep goes on; a plan
that fails (a diverged planner, an infeasible baseline IK) makes each of its
trials a record with reason ``no_plan`` and the message in ``detail`` (a
mesh that no candidate suits: ``no_grasp``).

Workers: local processes (``concurrent.futures`` with the ``spawn`` start
method; Drake and the progress bar's thread are not fork-safe) or, with
``scheduler="tcp://HOST:PORT"``, the workers of a ``dask.distributed``
cluster. The records do not depend on which.
"""

from __future__ import annotations

import concurrent.futures as cf
import dataclasses
import json
import multiprocessing
import os
import time
from collections.abc import Iterable
from pathlib import Path

from drake_vmc.experiments.results_file import ResultsFile, read_results, set_aside
from drake_vmc.experiments.specs import TrialSpec

# Record fields that measure the machine, not the trial.
TIMING_FIELDS = ("wall_s", "plan_wall_s", "validation_wall_s")


def make_plan(trial: TrialSpec):
    """The plan of ``trial`` (VMC or the static-pose baseline), or the
    failure message (str) when planning fails."""
    from drake_vmc.experiments.baseline import BaselineError, plan_static_grasp
    from drake_vmc.objects.fitting import FitError
    from drake_vmc.vmc.planner import PlanningError
    from drake_vmc.vmc.planning import plan_grasp

    make = plan_static_grasp if trial.method == "baseline" else plan_grasp
    try:
        if trial.mesh and trial.method == "vmc" and not trial.param:
            # The choice's own plan of the chosen candidate: one pipeline.
            plan = trial.presented().plan
            if plan is not None:
                return plan
        return make(trial.primitive(), trial.grasp_type or None, trial.params())
    except (PlanningError, BaselineError, FitError, ValueError) as e:
        return f"{type(e).__name__}: {e}"


def run_one(trial: TrialSpec, plan) -> dict:
    """One record: the trial's fields and its outcome
    (``GraspOutcome.to_dict``; ``error`` when it raised)."""
    from drake_vmc.station.scenario import ValidationConfig
    from drake_vmc.station.trial import validate_grasp

    rec = trial.to_dict()
    rec.update(
        success=False,
        reason="",
        slip_m=None,
        tilt_deg=None,
        lift_m=None,
        grip_force_n=None,
        max_finger_torque_nm=None,
        approach_displacement_m=None,
        detail="",
        error="",
        wall_s=0.0,
        plan_wall_s=0.0,
    )
    t0 = time.perf_counter()
    if isinstance(plan, str):
        # No candidate applies, or none stands and is reached: no grasp
        # suits the object (``choice.present_object``); else the planner
        # failed.
        no_grasp = plan.startswith("FitError")
        rec.update(reason="no_grasp" if no_grasp else "no_plan", detail=plan)
        return rec
    rec["plan_wall_s"] = plan.wall_time
    rec["grasp_type"] = plan.grasp_type.value
    if trial.mesh:
        from drake_vmc.vmc.plan import primitive_to_dict

        fit = trial.fit()
        shown = trial.presented()
        rec.update(
            fitted_kind=fit.kind,
            fitted_size_m=fit.chosen.size,
            presented=shown.how,
            presented_primitive=primitive_to_dict(
                dataclasses.replace(shown.primitive, X_WP=shown.X_PO.inverse())
            ),
            choice=shown.choice,
        )
    config = ValidationConfig(
        finger_coupling=trial.finger_coupling,
        touch_hold=trial.touch_hold,
        free_wrist=trial.free_wrist,
    )
    try:
        X_PO, X_WP, support = trial.X_PO(), trial.X_WP(), trial.support()
        if trial.pose_error == "estimate" and not trial.mesh:
            X_WP, support = _estimate(plan, X_PO, support, config)
        out = validate_grasp(
            plan,
            trial.object(),
            X_PO=X_PO,
            X_WP=X_WP,
            support=support,
            hand_reference=trial.hand_reference,
            config=config,
        )
    except Exception as e:  # noqa: BLE001 - a sweep records and goes on
        rec.update(error=f"{type(e).__name__}: {e}", wall_s=time.perf_counter() - t0)
        return rec
    rec.update(out.to_dict(), wall_s=time.perf_counter() - t0)
    return rec


def _estimate(plan, X_PO, support, config):
    """(X_WP, support) of the plan's primitive as an estimate off by X_PO,
    the object on its support (``object_placement.estimate_off_by``)."""
    from drake_vmc.station.object_placement import estimate_off_by
    from drake_vmc.station.trial import grasp_scenario

    scenario = grasp_scenario(plan, support=support, config=config)
    return estimate_off_by(scenario, plan.primitive, plan.grasp_type, plan.X_PH, X_PO)


def read_records(path: str | Path) -> list[dict]:
    """The records of a results file (``results_file.read_results``: lines
    that are not records are left out)."""
    return read_results(path).records


def _prepare(path: Path) -> tuple[set[str], ResultsFile]:
    """Ids already in ``path``, with the lines of it that are not records
    set aside into its ``.rejected`` file (``results_file.set_aside``)."""
    if not path.exists():
        path.parent.mkdir(parents=True, exist_ok=True)
        path.touch()
        return set(), ResultsFile(path, [], [])
    got = read_results(path)
    set_aside(got)
    return {r["id"] for r in got.records}, got


class _LocalPool:
    def __init__(self, workers: int):
        self.pool = cf.ProcessPoolExecutor(
            max_workers=workers, mp_context=multiprocessing.get_context("spawn")
        )

    def submit(self, fn, *args):
        return self.pool.submit(fn, *args)

    def share(self, obj):
        return obj

    def wait_first(self, futures):
        done, _ = cf.wait(futures, return_when=cf.FIRST_COMPLETED)
        return done

    def close(self, finished: bool = True):
        # A finished sweep waits for its idle workers to exit: left running,
        # the executor's exit handler wrote to their closed pipe and Python
        # printed an OSError traceback after the summary (seen once in an
        # E5 sweep). One cut short (an interrupt) cancels and does not wait.
        self.pool.shutdown(wait=finished, cancel_futures=not finished)


class _DaskPool:
    def __init__(self, scheduler: str):
        from distributed import Client

        self.client = Client(scheduler)

    def submit(self, fn, *args):
        return self.client.submit(fn, *args, pure=False)

    def share(self, obj):
        return self.client.scatter(obj)

    def wait_first(self, futures):
        from distributed import wait

        return wait(list(futures), return_when="FIRST_COMPLETED").done

    def close(self, finished: bool = True):
        self.client.close()


@dataclasses.dataclass
class SweepSummary:
    total: int
    already_done: int
    ran: int
    errors: int
    wall_s: float
    # Lines of the results file that were not records, moved to its
    # ``.rejected`` file ("path:line: why"), and the torn last line.
    set_aside: list[str] = dataclasses.field(default_factory=list)

    @property
    def trials_per_minute(self) -> float:
        return 60.0 * self.ran / self.wall_s if self.wall_s > 0 else 0.0


def run_sweep(
    trials: Iterable[TrialSpec],
    out: str | Path,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    progress: bool = True,
    max_trials: int | None = None,
    desc: str = "sweep",
) -> SweepSummary:
    """Runs the trials not yet recorded in ``out`` (JSON lines), appending
    each as it finishes. ``workers`` local processes (default: the CPU
    count) or the Dask cluster at ``scheduler``. ``max_trials`` stops after
    that many new records (what a kill does, used by the tests)."""
    from tqdm import tqdm

    trials = list(trials)
    ids = [t.id for t in trials]
    if len(set(ids)) != len(ids):
        raise ValueError("run_sweep: trial ids must be unique")
    path = Path(out)
    done_ids, got = _prepare(path)
    todo = [t for t in trials if t.id not in done_ids]
    already = len(trials) - len(todo)
    if max_trials is not None:
        todo = todo[:max_trials]
    by_plan: dict[str, list[TrialSpec]] = {}
    for t in todo:
        by_plan.setdefault(t.plan_key, []).append(t)
    wall0 = time.perf_counter()
    if scheduler:
        pool = _DaskPool(scheduler)
    else:
        workers = workers or os.cpu_count() or 1
        if workers < 1:
            raise ValueError(f"workers must be >= 1, got {workers}")
        pool = _LocalPool(workers)
    bar = tqdm(
        total=len(trials),
        initial=already,
        desc=desc,
        unit="trial",
        disable=not progress,
        smoothing=0.1,
    )
    errors = ran = 0
    pending = {}
    try:
        for key, group in by_plan.items():
            pending[pool.submit(make_plan, group[0])] = ("plan", key)
        with path.open("a") as f:
            while pending:
                for fut in pool.wait_first(pending):
                    what, key = pending.pop(fut)
                    if what == "plan":
                        try:
                            plan = fut.result()
                        except Exception as e:  # noqa: BLE001 - a worker died
                            plan = f"{type(e).__name__}: {e}"
                        shared = plan if isinstance(plan, str) else pool.share(plan)
                        for t in by_plan[key]:
                            pending[pool.submit(run_one, t, shared)] = ("trial", t)
                        continue
                    try:
                        rec = fut.result()
                    except Exception as e:  # noqa: BLE001 - a worker died
                        rec = key.to_dict()
                        rec.update(
                            success=False, reason="", error=f"{type(e).__name__}: {e}"
                        )
                    f.write(json.dumps(rec) + "\n")
                    f.flush()
                    os.fsync(f.fileno())
                    ran += 1
                    errors += bool(rec.get("error"))
                    bar.update(1)
    finally:
        bar.close()
        pool.close(finished=not pending)
    return SweepSummary(
        total=len(trials),
        already_done=already,
        ran=ran,
        errors=errors,
        wall_s=time.perf_counter() - wall0,
        set_aside=[
            b.describe(path) for b in got.bad + ([got.torn] if got.torn else [])
        ],
    )
