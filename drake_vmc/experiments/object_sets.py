"""The development sets' fixed parts: which half of its set an object is
in (``split_of``) and the masses a catalog gives (``read_mass_catalog``)."""

from __future__ import annotations

import hashlib
from pathlib import Path


def split_of(object_id: str) -> str:
    """The half of its set an object is in, by a fixed rule on its id alone:
    "tune" when the first byte of the SHA-256 of the id is even, else
    "test". Constants are chosen on the tune half; the test half only
    measures them."""
    return "tune" if hashlib.sha256(object_id.encode()).digest()[0] % 2 == 0 else "test"


def read_mass_catalog(path: str | Path) -> dict[str, float]:
    """{id: mass (kg)} from a CSV file with ``id`` and ``mass_guess_kg``
    columns (rows without a positive mass are left out)."""
    import csv

    path = Path(path)
    if not path.is_file():
        raise ValueError(f"ExperimentSpec.mass_catalog {str(path)!r} does not exist")
    with path.open(newline="", encoding="utf-8") as f:
        rows = list(csv.DictReader(f))
    if rows and not {"id", "mass_guess_kg"} <= set(rows[0]):
        raise ValueError(
            f"ExperimentSpec.mass_catalog {str(path)!r} needs columns id and "
            "mass_guess_kg"
        )
    out = {}
    for r in rows:
        try:
            m = float(r["mass_guess_kg"])
        except (TypeError, ValueError):
            continue
        if m > 0:
            out[r["id"]] = m
    return out
