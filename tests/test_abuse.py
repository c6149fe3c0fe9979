"""Input a hostile but realistic user gives: each is one clear line naming
the input and exit 2 (or a warning where the run can go on), and a results
file with a corrupt line loses no record and re-runs none."""

import json
import shutil
import tracemalloc
from pathlib import Path

import numpy as np
import pytest
import trimesh
from conftest import run_cli

from drake_vmc.cli.main import main
from drake_vmc.common.checks import MAX_CONFIG_BYTES
from drake_vmc.experiments.results_file import read_results, rejected_path
from drake_vmc.experiments.specs import TrialSpec
from drake_vmc.experiments.sweep import read_records, run_sweep
from drake_vmc.perception.cameras import CameraConfig
from drake_vmc.perception.cloud import largest_cluster_mask
from drake_vmc.station.real_objects import MeshObject, ObjectError, check_mesh
from drake_vmc.station.scenario import (
    ObjectSpec,
    ValidationConfig,
    grip_capacity,
    load_scenario,
    weight_warning,
)

CYL = ["grasp", "cylinder", "--radius", "0.025", "--length", "0.12"]


def _cli_error(capsys, *argv: str) -> str:
    """The one line ``drake-vmc ARGV`` prints on stderr, with exit 2."""
    try:
        code = main(list(argv))
    except SystemExit as e:  # argparse's exit
        code = e.code
    err = capsys.readouterr().err.strip()
    assert code == 2, err
    assert len(err.splitlines()) == 1, err
    return err


@pytest.fixture
def box_obj(tmp_path):
    """A closed 5 cm cube as OBJ text (metres)."""
    path = tmp_path / "box.obj"
    trimesh.creation.box([0.05, 0.05, 0.05]).export(path)
    return path


# -- numbers: bounded by what the physics and the hardware allow ------------


@pytest.mark.parametrize(
    "argv, names",
    [
        (CYL + ["--offset", "1e300", "0", "0"], ["--offset", "[-0.3, 0.3] m"]),
        (CYL + ["--rotate", "0", "0", "1000"], ["--rotate", "[-360, 360] deg"]),
        (CYL + ["--object-mass", "1e6"], ["--object-mass", "(0, 8] kg"]),
        (
            ["auto", "--object", "sphere", "--radius", "0.03", "--noise", "1"],
            ["--noise", "[0, 0.01] m"],
        ),
        (
            ["auto", "--object", "sphere", "--radius", "0.03", "--dropout", "1"],
            ["--dropout", "[0, 0.9]"],
        ),
        (["plan", "sphere", "--radius", "2"], ["Sphere.radius"]),
    ],
)
def test_out_of_range_numbers_name_their_flag_and_range(capsys, argv, names):
    err = _cli_error(capsys, *argv)
    for n in names:
        assert n in err


def test_object_masses_are_bounded_by_the_arms_payload():
    for bad in (1e6, 0.0, -1.0, float("nan")):
        with pytest.raises(ValueError, match=r"ObjectSpec.mass must be in \(0, 8\]"):
            ObjectSpec(mass=bad)
    assert ObjectSpec(mass=0.5).mass == 0.5


def test_a_heavy_object_is_flagged_before_the_trial():
    """Above the grip's friction capacity (five digits at their torque limit
    over the finger's length, friction 0.75): a warning, not a refusal."""
    config = ValidationConfig()
    cap = grip_capacity(config)
    assert cap == pytest.approx(0.75 * 5 * 0.9 / 0.096)
    assert weight_warning(0.9 * cap / 9.81, config) is None
    w = weight_warning(1.1 * cap / 9.81, config)
    assert w is not None and "expect it to slip or drop" in w


def test_the_camera_noise_is_bounded_and_cluster_cost_is_too():
    with pytest.raises(ValueError, match=r"CameraConfig.noise must be in \[0, 0.01\]"):
        CameraConfig(noise=1.0)
    # The cloud is bounded by the pixels: the image and the views are.
    with pytest.raises(ValueError, match=r"CameraConfig.width must be in \[1, 2048\]"):
        CameraConfig(width=100_000)
    with pytest.raises(ValueError, match=r"CameraConfig.views must be in \[1, 8\]"):
        CameraConfig(views=100)
    # Whatever the radius, the cluster search links each point to a bounded
    # number of neighbours: 20,000 points within a 1 m radius (every pair:
    # 200 million, 3 GB) take a few megabytes.
    rng = np.random.default_rng(0)
    a = rng.normal(size=(15000, 3)) * 0.01
    b = rng.normal(size=(5000, 3)) * 0.01 + [5.0, 0, 0]
    tracemalloc.start()
    keep = largest_cluster_mask(np.vstack([a, b]), radius=1.0)
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    assert keep[:15000].all() and not keep[15000:].any()
    assert peak < 100e6


def test_a_camera_under_the_support_is_refused(capsys, tmp_path):
    cfg = tmp_path / "camera.yaml"
    cfg.write_text("elevation: -60\ndistance: 0.5\n")
    err = _cli_error(
        capsys,
        "auto",
        "--object",
        "sphere",
        "--radius",
        "0.03",
        "--camera-config",
        str(cfg),
    )
    assert "camera 1 of 1" in err and "under the support's top" in err


# -- meshes: validated on load ----------------------------------------------


def test_a_latin1_obj_is_read(box_obj, tmp_path):
    latin = tmp_path / "cafe.obj"
    latin.write_bytes(b"# caf\xe9 du coin\n" + box_obj.read_bytes())
    assert check_mesh(str(latin)) == []
    obj = MeshObject(path=str(latin))
    assert obj.warnings == []


def test_a_mesh_with_a_nan_vertex_is_refused(capsys, box_obj, tmp_path):
    lines = box_obj.read_text().splitlines()
    k = next(i for i, line in enumerate(lines) if line.startswith("v "))
    lines[k] = "v nan 0.025 0.025"
    bad = tmp_path / "nan.obj"
    bad.write_text("\n".join(lines) + "\n")
    with pytest.raises(ObjectError, match="1 of 8 vertices are not finite"):
        check_mesh(str(bad))
    err = _cli_error(capsys, "grasp", "--object-mesh", str(bad))
    assert "nan.obj" in err and "not finite" in err


def test_a_millimetre_mesh_gets_a_hint(capsys, tmp_path):
    mm = tmp_path / "mm.obj"
    trimesh.creation.box([50.0, 50.0, 50.0]).export(mm)
    err = _cli_error(capsys, *CYL, "--object-mesh", str(mm))
    assert "50 m across" in err and "millimetres" in err and "0.001" in err


def test_an_open_mesh_is_a_warning_that_says_the_mass_basis(tmp_path):
    m = trimesh.creation.box([0.05, 0.05, 0.05])
    m.faces = m.faces[:-3]
    path = tmp_path / "open.obj"
    m.export(path)
    (w,) = MeshObject(path=str(path)).warnings
    assert "not closed" in w and "give its mass" in w


# -- YAML: bounded, and the field named -------------------------------------


def test_a_huge_yaml_is_refused_before_it_is_parsed(capsys, tmp_path):
    big = tmp_path / "big.yaml"
    big.write_text("validation:\n  time_step: " + "1" * (MAX_CONFIG_BYTES + 10) + "\n")
    err = _cli_error(capsys, "grasp", "--scenario", str(big))
    assert "big.yaml" in err and "at most 1000 kB" in err and len(err) < 300


def test_a_type_error_beside_an_rpy_tag_names_its_field(tmp_path):
    path = tmp_path / "s.yaml"
    path.write_text(
        "object:\n  kind: primitive\n  X_PO:\n"
        "    rotation: !Rpy { deg: [0, 0, 10] }\n"
        '    translation: [0, "abc", 0]\n'
    )
    with pytest.raises(ValueError, match=r"ValidationScenario.object.X_PO: "):
        load_scenario(path)


# -- output paths: checked first; the verdict printed whatever happens ------


@pytest.mark.parametrize(
    "argv",
    [
        ["plan", "sphere", "--radius", "0.03", "--out", "{dir}"],
        CYL + ["--html", "{dir}"],
        ["sweep", "e1_size", "--quick", "--out", "{dir}"],
    ],
)
def test_an_output_path_that_is_a_folder_is_refused_first(capsys, tmp_path, argv):
    err = _cli_error(capsys, *[a.format(dir=tmp_path) for a in argv])
    assert "is a folder, not a file" in err


@pytest.mark.skipif(not Path("/dev/full").exists(), reason="no /dev/full")
def test_the_plan_is_printed_when_its_file_cannot_be_written():
    """/dev/full passes the check (a writable file) and then fails every
    write: the plan is printed, then one line says what was not written."""
    r = run_cli("plan", "sphere", "--radius", "0.03", "--json", "--out", "/dev/full")
    assert r.returncode == 2, r.stderr
    assert json.loads(r.stdout)["converged"]
    (line,) = r.stderr.strip().splitlines()
    assert "could not write --out /dev/full" in line


# -- results files: nothing lost ---------------------------------------------

TINY = [
    TrialSpec(
        experiment="tiny",
        method="vmc",
        grasp_type="power_sphere",
        plan_size="sphere_3.75",
        object_kind="sphere",
        object_size=s,
    )
    for s in (0.0375, 0.035, 0.04)
]


def test_a_corrupt_middle_line_is_kept_aside_and_nothing_is_rerun(tmp_path):
    out = tmp_path / "r.jsonl"
    first = run_sweep(TINY, out, workers=1, progress=False)
    assert first.ran == 3
    good = out.read_text().splitlines()
    # A corrupt line, a JSON line that is no object and a non-UTF-8 line in
    # the middle; a line torn by a kill at the end.
    broken = [good[0], '{"id": "x", "oops', "[1, 2]", good[1], "\udcff", good[2]]
    data = "\n".join(broken).encode("utf-8", "surrogateescape") + b'\n{"id": "tiny'
    out.write_bytes(data)
    got = read_results(out)
    assert [b.number for b in got.bad] == [2, 3, 5]
    assert got.torn is not None and got.torn.number == 7
    again = run_sweep(TINY, out, workers=1, progress=False)
    assert (again.already_done, again.ran) == (3, 0)
    assert [r["id"] for r in read_records(out)] == [t.id for t in TINY]
    kept = [json.loads(x) for x in rejected_path(out).read_text().splitlines()]
    assert [k["line"] for k in kept] == [2, 3, 5, 7]
    assert "not UTF-8" in kept[2]["why"]


def test_report_names_skipped_lines_and_fails_when_strict(capsys, tmp_path):
    src = tmp_path / "e.jsonl"
    rec = dict(TINY[0].to_dict(), success=True, reason="held", error="", slip_m=0.001)
    src.write_text(json.dumps(rec) + "\nnot json\n")
    shutil.copy(src, tmp_path / "copy.jsonl")
    err = _cli_error(
        capsys, "report", str(src), "--out", str(tmp_path / "rep"), "--strict"
    )
    assert "1 lines are not records, the first" in err and "e.jsonl:2" in err
    assert main(["report", str(src), "--out", str(tmp_path / "rep")]) == 0
    captured = capsys.readouterr()
    assert f"skipped {src}:2: not JSON" in captured.err
    assert "1 lines skipped" in captured.out
