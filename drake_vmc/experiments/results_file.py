"""Results files: one JSON object per line, appended as trials finish.

A line is a record when it is UTF-8 JSON of an object with a string
``id``. Anything else is never deleted: a sweep that resumes on a file
with a bad line moves that line aside, with its line number, into
``<file>.rejected`` and keeps every valid record around it (none re-run);
a last line cut short by a kill (no newline, not parseable) is its trial
unfinished, kept aside the same way and run again.
"""

from __future__ import annotations

import dataclasses
import json
import os
from pathlib import Path


@dataclasses.dataclass
class BadLine:
    """A line of a results file that is not a record."""

    # 1-based line number in the file as it was read.
    number: int
    # Why it is not a record.
    why: str
    text: str

    def describe(self, path: Path | str) -> str:
        return f"{path}:{self.number}: {self.why}"


@dataclasses.dataclass
class ResultsFile:
    """What a results file holds: its records in order and the lines that
    are not records (``torn``: the last one, cut short by a kill)."""

    path: Path
    records: list[dict]
    bad: list[BadLine]
    torn: BadLine | None = None
    # The records' lines as they are in the file (each ends in a newline).
    record_lines: list[bytes] = dataclasses.field(default_factory=list)


def _parse(raw: bytes) -> tuple[dict | None, str]:
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as e:
        return None, f"not UTF-8 ({e.reason} at byte {e.start})"
    try:
        value = json.loads(text)
    except json.JSONDecodeError as e:
        return None, f"not JSON ({e.msg}, column {e.colno})"
    if not isinstance(value, dict):
        return None, f"JSON {type(value).__name__}, not an object"
    if not isinstance(value.get("id"), str):
        return None, "a JSON object without a string 'id'"
    return value, ""


def read_results(path: str | Path) -> ResultsFile:
    """The records of ``path`` and its lines that are not records (an
    absent file holds none)."""
    path = Path(path)
    if not path.exists():
        return ResultsFile(path, [], [])
    if path.is_dir():
        raise ValueError(f"results file {path} is a folder")
    records, raws, bad, torn = [], [], [], None
    lines = path.read_bytes().splitlines(keepends=True)
    for k, raw in enumerate(lines, start=1):
        body = raw.rstrip(b"\r\n")
        if not body.strip():
            continue
        rec, why = _parse(body)
        if rec is not None:
            records.append(rec)
            raws.append(body + b"\n")
            continue
        line = BadLine(k, why, body.decode("utf-8", errors="replace"))
        if k == len(lines) and not raw.endswith(b"\n"):
            torn = dataclasses.replace(line, why=f"cut short ({why})")
        else:
            bad.append(line)
    return ResultsFile(path, records, bad, torn, raws)


def rejected_path(path: str | Path) -> Path:
    """Where the lines of ``path`` that are not records are kept."""
    path = Path(path)
    return path.with_name(path.name + ".rejected")


def set_aside(results: ResultsFile) -> Path | None:
    """Moves the bad and torn lines of ``results`` into its ``.rejected``
    file (appended, each with its line number and reason) and rewrites the
    results file with its records alone, in order (through a temporary file
    and a rename: a kill leaves the old file or the new one, whole).
    Returns the rejected file's path, or None when there was nothing to
    set aside."""
    gone = results.bad + ([results.torn] if results.torn else [])
    if not gone:
        return None
    side = rejected_path(results.path)
    with side.open("a", encoding="utf-8") as f:
        for line in gone:
            entry = {"line": line.number, "why": line.why, "text": line.text}
            f.write(json.dumps(entry) + "\n")
    tmp = results.path.with_name(results.path.name + ".tmp")
    with tmp.open("wb") as f:
        f.writelines(results.record_lines)
        f.flush()
        os.fsync(f.fileno())
    tmp.replace(results.path)
    return side
