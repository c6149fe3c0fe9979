"""Notebooks run end to end in their short mode (DRAKE_VMC_SHORT=1), with
Drake deprecation warnings raised as errors, and are committed clean."""

import os
from pathlib import Path

import nbformat
import pytest
from nbclient import NotebookClient

NOTEBOOK_DIR = Path(__file__).resolve().parent.parent / "notebooks"
# What each notebook must print in its short mode.
EXPECTED = {
    "01_quickstart.ipynb": ["converged=True", "held", "r 3 cm, 1 cm off"],
    "02_virtual_mechanism.ipynb": ["alpha 1.0: converged=True", "alpha 1.5: th_distal"],
    "03_interactive.ipynb": ["plan r 2.75 cm", "converged=True"],
    "04_compose_your_diagram.ipynb": ["peak joint speed", "gripped with", "Graphviz"],
    "05_experiments.ipynb": ["ran 2 trials", "Sweep report"],
    "06_unknown_object.ipynb": [
        "on the object",
        "fitted cylinder",
        "held",
        "noise 2 mm",
    ],
    "07_from_the_table.ipynb": [
        "virtual_plane",
        "with the plane: least pad height",
        "probability",
        "ball: found in rest",
        "block: found in rest",
        "fitted a sphere",
    ],
}
# Notebooks with a depth camera (EGL rendering).
NEEDS_RENDERING = {"06_unknown_object.ipynb", "07_from_the_table.ipynb"}
STRICT = (
    "import warnings\n"
    "from pydrake.common.deprecation import DrakeDeprecationWarning\n"
    "warnings.simplefilter('error', DrakeDeprecationWarning)"
)


def test_every_notebook_has_expectations():
    assert sorted(p.name for p in NOTEBOOK_DIR.glob("*.ipynb")) == sorted(EXPECTED)


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_notebook_runs_and_is_committed_clean(name, monkeypatch):
    if name in NEEDS_RENDERING:
        from drake_vmc.perception.cameras import PerceptionError, check_rendering

        try:
            check_rendering()
        except PerceptionError as e:
            pytest.skip(str(e))
    path = NOTEBOOK_DIR / name
    nb = nbformat.read(path, as_version=4)
    for cell in nb.cells:
        if cell.cell_type == "code":
            assert not cell.outputs, f"{name}: commit notebooks without outputs"
            assert cell.execution_count is None, f"{name}: clear execution counts"
    monkeypatch.setenv("DRAKE_VMC_SHORT", "1")
    nb.cells.insert(0, nbformat.v4.new_code_cell(STRICT))
    client = NotebookClient(
        nb,
        timeout=300,
        kernel_name="python3",
        resources={"metadata": {"path": str(path.parent)}},
    )
    client.execute()
    text = "".join(
        o.get("text", "") + str(o.get("data", {}).get("text/markdown", ""))
        for c in nb.cells
        if c.cell_type == "code"
        for o in c.outputs
    )
    for expected in EXPECTED[name]:
        assert expected in text, (name, expected, text[-2000:])
    assert os.environ["DRAKE_VMC_SHORT"] == "1"
