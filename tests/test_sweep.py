"""Sweeps: the same records on local processes and on a Dask cluster, a
killed sweep resumed without a trial lost or repeated, a failing trial
recorded, and the report's figures from a results file."""

import dataclasses
import json
import shutil
from pathlib import Path

import pytest
from conftest import run_cli

from drake_vmc.experiments.report import write_report
from drake_vmc.experiments.specs import (
    SHIPPED,
    ExperimentSpec,
    TrialSpec,
    perturbation,
    shipped_spec,
    trials,
)
from drake_vmc.experiments.sweep import TIMING_FIELDS, read_records, run_sweep

# Two trials on one plan, and one whose object cannot be built (a negative
# radius): it raises inside the worker.
TINY = [
    TrialSpec(
        experiment="tiny",
        method="vmc",
        grasp_type="medium_wrap",
        plan_size="cylinder_2.5",
        object_kind="cylinder",
        object_size=s,
    )
    for s in (0.025, 0.03, -0.01)
]


def _comparable(records):
    return sorted(
        ({k: v for k, v in r.items() if k not in TIMING_FIELDS} for r in records),
        key=lambda r: r["id"],
    )


@pytest.fixture(scope="module")
def local_results(tmp_path_factory):
    out = tmp_path_factory.mktemp("sweep") / "local.jsonl"
    summary = run_sweep(TINY, out, workers=2, progress=False)
    return out, summary


def test_a_failing_trial_is_recorded_and_the_sweep_finishes(local_results):
    out, summary = local_results
    recs = {r["id"]: r for r in read_records(out)}
    assert summary.ran == 3 and summary.errors == 1 and len(recs) == 3
    bad = recs[TINY[2].id]
    assert not bad["success"] and "radius" in bad["error"]
    good = recs[TINY[0].id]
    assert good["success"] and good["reason"] == "held" and good["error"] == ""
    assert 0 <= good["slip_m"] <= 0.01 and good["lift_m"] > 0.09


def test_dask_cluster_gives_the_same_records(local_results):
    from distributed import LocalCluster

    out, _ = local_results
    dask_out = out.with_name("dask.jsonl")
    with LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    ) as cluster:
        summary = run_sweep(
            TINY, dask_out, scheduler=cluster.scheduler_address, progress=False
        )
    assert summary.ran == 3
    assert _comparable(read_records(dask_out)) == _comparable(read_records(out))


def test_a_killed_sweep_resumes_without_losing_or_repeating(local_results):
    out, _ = local_results
    full = read_records(out)
    killed = out.with_name("killed.jsonl")
    shutil.copy(out, killed)
    # Killed after the first record, in the middle of writing the second.
    lines = killed.read_text().splitlines(keepends=True)
    killed.write_text(lines[0] + lines[1][: len(lines[1]) // 2])
    assert len(read_records(killed)) == 1
    summary = run_sweep(TINY, killed, workers=1, progress=False)
    assert (summary.already_done, summary.ran) == (1, 2)
    again = run_sweep(TINY, killed, workers=1, progress=False)
    assert again.ran == 0
    recs = read_records(killed)
    assert sorted(r["id"] for r in recs) == sorted(t.id for t in TINY)
    assert _comparable(recs) == _comparable(full)


def test_max_trials_stops_a_sweep_and_the_rest_runs_on_restart(tmp_path):
    out = tmp_path / "partial.jsonl"
    first = run_sweep(TINY[:2], out, workers=1, progress=False, max_trials=1)
    assert first.ran == 1 and len(read_records(out)) == 1
    rest = run_sweep(TINY[:2], out, workers=1, progress=False)
    assert (rest.already_done, rest.ran) == (1, 1)
    assert len({r["id"] for r in read_records(out)}) == 2


@pytest.mark.parametrize("name", SHIPPED)
def test_shipped_specs_expand_to_unique_trials(name):
    spec = ExperimentSpec.load(shipped_spec(name))
    if spec.kind == "meshes" and not Path(spec.mesh_dir).is_dir():
        pytest.skip(f"{spec.mesh_dir} absent")
    full = trials(spec)
    quick = trials(ExperimentSpec.load(shipped_spec(name, quick=True)))
    assert 0 < len(quick) < len(full)
    for ts in (full, quick):
        assert len({t.id for t in ts}) == len(ts)
    # Plans are shared: fewer plans than trials except in E3 and E5.
    if name not in ("e3_params",) and not name.startswith("e5_"):
        assert len({t.plan_key for t in full}) < len(full)


def test_published_grids():
    e1 = trials(ExperimentSpec.load(shipped_spec("e1_size")))
    assert len(e1) == 81 and len({t.plan_size for t in e1}) == 9
    e2 = trials(ExperimentSpec.load(shipped_spec("e2_pose")))
    mags = {t.magnitude for t in e2 if t.axis == "x"}
    assert max(mags) == pytest.approx(0.06) and min(mags) == pytest.approx(-0.06)
    e3 = trials(ExperimentSpec.load(shipped_spec("e3_params")))
    assert len(e3) == 7 * 4 * 9


def test_perturbation_moves_and_turns_in_the_primitive_frame():
    import numpy as np

    X = perturbation("y", -0.02)
    assert np.allclose(X.translation(), [0, -0.02, 0])
    R = perturbation("rz", 90.0).rotation().matrix()
    assert np.allclose(R @ [1, 0, 0], [0, 1, 0], atol=1e-12)


@pytest.mark.parametrize(
    "text, field",
    [
        ("kind: sizes", "kind"),
        ("methods: [vmc, magic]", "methods"),
        ("plan_sizes: [cylinder_9]", "plan_sizes"),
        ("kind: pose", "axes"),
        ("kind: params\nparams: [gamma]\nfactors: [1.1]", "params"),
        ("translations: [-0.01]", "translations"),
        ("free_wrist: loose", "free_wrist"),
    ],
)
def test_bad_spec_names_the_field(tmp_path, text, field):
    f = tmp_path / "bad.yaml"
    f.write_text(text + "\n")
    with pytest.raises(ValueError, match=field):
        ExperimentSpec.load(f)


def test_a_spec_passes_the_free_wrists_mode_to_its_trials():
    """Every trial of a spec with ``free_wrist`` carries it into its record
    (the default, "replayed", is left out: older records stay comparable)."""
    spec = ExperimentSpec.load(shipped_spec("e1_size", quick=True))
    assert all("free_wrist" not in t.to_dict() for t in trials(spec))
    latched = dataclasses.replace(spec, free_wrist="latched")
    assert {t.to_dict()["free_wrist"] for t in trials(latched)} == {"latched"}


def _synthetic_records():
    """Records of all four experiment kinds, judged by a made-up rule."""
    recs = []
    for name, size in (("cylinder_1.5", 0.015), ("cylinder_2.5", 0.025)):
        for s in (0.01, 0.015, 0.02, 0.025, 0.03, 0.035):
            ok = abs(s - size) <= 0.0075
            recs.append(
                dict(
                    id=f"e1/{name}/{s}",
                    method="vmc",
                    grasp_type="medium_wrap",
                    plan_size=name,
                    object_kind="cylinder",
                    object_size=s,
                    axis="",
                    magnitude=0.0,
                    param="",
                    factor=1.0,
                    success=ok,
                    slip_m=0.002,
                    tilt_deg=5.0,
                    error="",
                )
            )
            for m in (0.01, 0.02, 0.03):
                for sign in (1, -1):
                    recs.append(
                        dict(
                            recs[-1],
                            id=f"e2/{name}/{s}/{sign * m}",
                            object_size=size,
                            axis="x",
                            magnitude=sign * m,
                            success=m <= 0.02,
                        )
                    )
    recs = [r for r in recs if not (r["axis"] and r["object_size"] != 0.025)]
    recs.append(
        dict(recs[0], id="e3/a", param="alpha", factor=0.75, success=False, slip_m=None)
    )
    recs.append(dict(recs[0], id="e4/b", method="baseline", success=False))
    return recs


def test_report_renders_every_figure_and_table(tmp_path):
    recs = _synthetic_records()
    f = tmp_path / "results.jsonl"
    f.write_text("".join(json.dumps(r) + "\n" for r in recs))
    proc = run_cli("report", str(f), "--out", str(tmp_path / "rep"))
    assert proc.returncode == 0, proc.stderr
    rep = tmp_path / "rep"
    for png in ("e1_size.png", "e2_pose.png"):
        assert (rep / png).stat().st_size > 5000
    metrics = json.loads((rep / "summary.json").read_text())
    plan = metrics["e1"]["plans"]["cylinder_2.5"]
    assert plan["interval_m"] == [0.02, 0.03]
    assert metrics["e1"]["plans"]["cylinder_1.5"]["interval_m"] == [0.01, 0.02]
    assert metrics["e2"]["medium_wrap"]["x"]["shared"]["range"] == [-0.02, 0.02]
    assert metrics["e3"]["failures"] == 1
    assert metrics["e4"]["total"] == dict(trials=1, vmc_success=1, baseline_success=0)
    text = (rep / "summary.md").read_text()
    for heading in ("## E1", "## E2", "## E3", "## E4"):
        assert heading in text


def test_report_skips_other_tools_json_lines(tmp_path):
    """``drake-vmc report results/*.jsonl``: the camera benchmark's lines
    beside the sweeps' are left out, with a note; only those is an error."""
    f = tmp_path / "results.jsonl"
    f.write_text("".join(json.dumps(r) + "\n" for r in _synthetic_records()))
    other = tmp_path / "perception.jsonl"
    other.write_text(json.dumps(dict(set="set", object="sphere", truth="held")) + "\n")
    proc = run_cli("report", str(f), str(other), "--out", str(tmp_path / "rep"))
    assert proc.returncode == 0, proc.stderr
    assert "skipped" in proc.stderr and "perception.jsonl" in proc.stderr
    assert (tmp_path / "rep" / "summary.md").is_file()
    proc = run_cli("report", str(other), "--out", str(tmp_path / "rep2"))
    assert proc.returncode == 2 and "drake-vmc sweep" in proc.stderr


def test_cli_rejects_bad_sweep_input(tmp_path):
    proc = run_cli("sweep", "e9_nothing", "--out", str(tmp_path / "r.jsonl"))
    assert proc.returncode == 2 and "e1_size" in proc.stderr
    proc = run_cli("report", str(tmp_path / "missing.jsonl"), "--out", str(tmp_path))
    assert proc.returncode == 2 and "does not exist" in proc.stderr
    proc = run_cli(
        "sweep", "e1_size", "--out", str(tmp_path / "r.jsonl"), "--workers", "0"
    )
    assert proc.returncode == 2 and "--workers" in proc.stderr


def test_meshes_experiment_fits_plans_and_grasps_each_mesh(tmp_path):
    """E5 machinery on two meshes of our own: each gets its fitted
    primitive's grasp, is validated as a mesh, and is reported."""
    import trimesh

    meshes = tmp_path / "meshes"
    meshes.mkdir()
    can = trimesh.creation.cylinder(radius=0.025, height=0.1, sections=48)
    can.export(meshes / "can.obj")
    trimesh.creation.icosphere(4, radius=0.035).export(meshes / "ball.obj")
    spec = tmp_path / "e5.yaml"
    spec.write_text(
        f"name: e5_test\nkind: meshes\nmesh_dir: {meshes}\nmesh_collision: both\n"
    )
    out = tmp_path / "e5.jsonl"
    proc = run_cli("sweep", str(spec), "--out", str(out), "--workers", "2")
    assert proc.returncode == 0, proc.stderr
    every = read_records(out)
    assert sorted(r["mesh_collision"] for r in every) == ["hull"] * 2 + ["mesh"] * 2
    recs = {Path(r["mesh"]).stem: r for r in every if r["mesh_collision"] == "mesh"}
    assert recs["can"]["fitted_kind"] == "cylinder"
    assert recs["can"]["grasp_type"] == "medium_wrap"
    assert abs(recs["can"]["fitted_size_m"] - 0.025) < 0.002
    assert recs["ball"]["fitted_kind"] == "sphere"
    assert recs["can"]["success"], recs["can"]
    metrics = write_report(every, tmp_path / "rep")
    assert metrics["e5"]["everyday"]["tried"] == 2
    assert metrics["e5"]["everyday (hull)"]["tried"] == 2
    assert "## E5" in (tmp_path / "rep" / "summary.md").read_text()


def test_e5_picture_grid_draws_each_mesh_with_its_fit(tmp_path):
    """The E5 grid: one panel per mesh, its fitted primitive over it; no
    figure (False) when a mesh file is gone."""
    import trimesh

    from drake_vmc.experiments.report import fig_meshes

    records = []
    for name, mesh in (
        ("can", trimesh.creation.cylinder(radius=0.03, height=0.12)),
        ("ball", trimesh.creation.icosphere(3, radius=0.035)),
    ):
        path = tmp_path / f"{name}.obj"
        mesh.export(path)
        records.append(
            dict(mesh=str(path), mesh_collision="mesh", success=True, reason="held")
        )
    out = tmp_path / "grid.png"
    assert fig_meshes(records, out)
    assert out.stat().st_size > 10_000
    records.append(dict(records[0], mesh=str(tmp_path / "gone.obj")))
    assert not fig_meshes(records, tmp_path / "none.png")


def test_split_is_a_fixed_rule_on_the_id_and_halves_a_set():
    from drake_vmc.experiments.specs import split_of

    ids = [f"pr_{k}" for k in range(100, 400)]
    halves = [split_of(i) for i in ids]
    assert set(halves) == {"tune", "test"}
    assert 0.4 < halves.count("tune") / len(ids) < 0.6
    # The rule depends on the id alone: the same every run, any order.
    assert [split_of(i) for i in reversed(ids)] == halves[::-1]


def test_a_mass_catalog_gives_each_mesh_its_mass(tmp_path):
    import trimesh

    meshes = tmp_path / "m"
    meshes.mkdir()
    for name in ("a", "b"):
        trimesh.creation.box([0.03, 0.05, 0.05]).export(meshes / f"{name}.obj")
    cat = tmp_path / "catalog.csv"
    cat.write_text("id,mass_guess_kg\na,0.25\n")
    spec = ExperimentSpec(
        name="m", kind="meshes", mesh_dir=str(meshes), mass_catalog=str(cat)
    )
    got = {Path(t.mesh).stem: t for t in trials(spec)}
    assert got["a"].mass == 0.25 and got["a"].object().mass == 0.25
    assert got["b"].mass == 0.0 and got["b"].object().mass is None
    assert got["a"].to_dict()["mass"] == 0.25 and "mass" not in got["b"].to_dict()
    tune = ExperimentSpec(name="m", kind="meshes", mesh_dir=str(meshes), split="tune")
    assert all(t.split == "tune" for t in trials(tune))


def test_the_camera_benchmark_records_a_case_that_fails(monkeypatch):
    """tools/bench_perception.py: a case whose run raises what the pipeline
    does not expect is a row of its own (``error``, neither side held, its
    split and seed kept), so that the benchmark goes on and loses none of
    the other rows (a plate with no fit of the whole mesh once ended a
    run)."""
    import importlib.util

    path = Path(__file__).resolve().parents[1] / "tools" / "bench_perception.py"
    spec = importlib.util.spec_from_file_location("bench_perception", path)
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)

    def fails(case):
        raise RuntimeError("a fault of this object's")

    monkeypatch.setattr(bench, "_run", fails)
    row = bench._run_recorded(
        ("e5", "/meshes/pb_lego.obj", 0.0064, "scored", "table", 1)
    )
    assert row["object"] == "pb_lego" and row["seed"] == 1
    assert row["split"] in ("tune", "test")
    assert row["camera"] == row["truth"] == "error"
    assert not row["camera_success"] and not row["truth_success"]
    assert row["error"] == "RuntimeError: a fault of this object's"
