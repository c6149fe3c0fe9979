"""The README's results are the committed records' (generated, not typed)."""

import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tools"))

import readme_results  # noqa: E402


def test_readme_results_are_generated_from_the_report():
    metrics = json.loads((ROOT / "results/report/summary.json").read_text())
    text = (ROOT / "README.md").read_text()
    block = readme_results.block(metrics)
    assert block in text
    # The block says what the records say: E5's held count, for one.
    e5 = metrics["e5"]
    held = sum(e5[g]["held"] for g in ("everyday", "abstract") if g in e5)
    assert "| E5 everyday meshes |" in block and f"{held} of " in block


def test_readme_stays_short():
    assert len((ROOT / "README.md").read_text().splitlines()) <= 350
