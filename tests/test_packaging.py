"""The wheel stands alone: built, installed in a fresh virtual environment
from the lockfile, and run from outside the checkout, it grasps."""

import json
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _run(*args, cwd=None, timeout=900):
    r = subprocess.run(
        [str(a) for a in args], capture_output=True, text=True, cwd=cwd, timeout=timeout
    )
    assert r.returncode == 0, f"{args}: {r.stdout[-2000:]}\n{r.stderr[-2000:]}"
    return r


@pytest.mark.slow
def test_wheel_installed_elsewhere_grasps(tmp_path):
    dist = tmp_path / "dist"
    _run(sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", dist, ROOT)
    (wheel,) = dist.glob("drake_vmc-*.whl")
    names = set(zipfile.ZipFile(wheel).namelist())
    for f in (
        "drake_vmc/models/package.xml",
        "drake_vmc/models/shadow_hand/shadow_hand_right_coupled.urdf",
        "drake_vmc/models/ur10e/ur10e.urdf",
        "drake_vmc/models/scenes/ur10e_hand.dmd.yaml",
        "drake_vmc/scenarios/default.yaml",
    ):
        assert f in names, f
    venv = tmp_path / "fresh"
    _run(sys.executable, "-m", "venv", venv)
    py = venv / "bin" / "python"
    _run(py, "-m", "pip", "install", "-q", "-c", ROOT / "requirements.lock", wheel)
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    r = _run(
        venv / "bin" / "drake-vmc",
        "grasp",
        "cylinder",
        "--radius",
        "0.025",
        "--length",
        "0.12",
        "--json",
        cwd=elsewhere,
    )
    d = json.loads(r.stdout)
    assert d["success"] is True and d["reason"] == "held", d
    assert d["lift_m"] > 0.09
    # The models came from the installed package, not the checkout.
    r = _run(
        py,
        "-c",
        "from drake_vmc.common.robots import MODELS_DIR; print(MODELS_DIR)",
        cwd=elsewhere,
    )
    assert str(venv) in r.stdout and str(ROOT / "models") not in r.stdout
