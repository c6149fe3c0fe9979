"""Argument types of the ``drake-vmc`` command: numbers within what the
physics and the hardware allow (``common.limits``), and output paths
checked before any work starts."""

from __future__ import annotations

import argparse
import math
import os
from collections.abc import Callable
from pathlib import Path


def number(
    name: str,
    *,
    positive: bool = True,
    lo: float | None = None,
    hi: float | None = None,
    unit: str = "",
) -> Callable[[str], float]:
    """An argparse type: a finite float, > 0 when ``positive``, and within
    [lo, hi] when given (the range in the message)."""

    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"{name} must be a number, got {text!r}"
            ) from None
        u = f" {unit}" if unit else ""
        if lo is not None or hi is not None:
            a = -math.inf if lo is None else lo
            b = math.inf if hi is None else hi
            ok = math.isfinite(value) and (value > a if positive else value >= a)
            if not ok or value > b:
                left = "(" if positive else "["
                raise argparse.ArgumentTypeError(
                    f"{name} must be in {left}{a:g}, {b:g}]{u}, got {text}"
                )
            return value
        if not math.isfinite(value):
            raise argparse.ArgumentTypeError(
                f"{name} must be {'> 0' if positive else 'finite'}, got {text}"
            )
        if positive and value <= 0:
            raise argparse.ArgumentTypeError(f"{name} must be > 0, got {text}")
        return value

    return parse


def integer(name: str, lo: int, hi: int) -> Callable[[str], int]:
    """An argparse type: a whole number within [lo, hi]."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"{name} must be a whole number, got {text!r}"
            ) from None
        if not lo <= value <= hi:
            raise argparse.ArgumentTypeError(
                f"{name} must be in [{lo}, {hi}], got {value}"
            )
        return value

    return parse


def _writable_folder(folder: Path) -> bool:
    """Whether ``folder`` exists and is writable, or could be made."""
    while not folder.exists():
        if folder.parent == folder:
            return False
        folder = folder.parent
    return folder.is_dir() and os.access(folder, os.W_OK | os.X_OK)


def output_file(flag: str) -> Callable[[str], str]:
    """An argparse type: a path a file can be written to (not a folder, in
    a folder that exists and is writable or can be made), checked before
    any work starts."""

    def parse(text: str) -> str:
        path = Path(text)
        if not text or path.is_dir() or text.endswith(os.sep):
            raise argparse.ArgumentTypeError(f"{flag} {text!r} is a folder, not a file")
        if path.exists() and not os.access(path, os.W_OK):
            raise argparse.ArgumentTypeError(f"{flag} {text!r} is not writable")
        if not _writable_folder(path.parent if str(path.parent) else Path(".")):
            raise argparse.ArgumentTypeError(
                f"{flag} {text!r}: its folder cannot be written"
            )
        return text

    return parse


def output_folder(flag: str) -> Callable[[str], str]:
    """An argparse type: a folder that exists and is writable, or can be
    made."""

    def parse(text: str) -> str:
        path = Path(text)
        if path.exists() and not path.is_dir():
            raise argparse.ArgumentTypeError(f"{flag} {text!r} is a file, not a folder")
        if not _writable_folder(path):
            raise argparse.ArgumentTypeError(f"{flag} {text!r} cannot be written")
        return text

    return parse


def write_output(flag: str, path: str, write: Callable[[], object]) -> bool:
    """Runs ``write`` (which writes ``path``); on failure prints one line
    naming ``flag`` and the reason and returns False (the work it would have
    kept is already printed)."""
    import sys

    try:
        write()
    except OSError as e:
        print(
            f"drake-vmc: error: could not write {flag} {path}: {e.strerror or e}",
            file=sys.stderr,
        )
        return False
    return True


def add_view_args(p: argparse.ArgumentParser) -> None:
    """--meshcat (show it live) or --html FILE (a Meshcat replay)."""
    vis = p.add_mutually_exclusive_group()
    vis.add_argument("--meshcat", action="store_true", help="show it in Meshcat")
    add_html_arg(vis)


def add_html_arg(p) -> None:
    """--html FILE: a Meshcat HTML replay, its path checked first."""
    p.add_argument(
        "--html",
        type=output_file("--html"),
        help="write a Meshcat HTML replay to this file",
    )


def add_mass_arg(p) -> None:
    """--object-mass KG, within common.limits.MAX_OBJECT_MASS."""
    from drake_vmc.common.limits import MAX_OBJECT_MASS

    p.add_argument(
        "--object-mass",
        type=number("--object-mass", lo=0.0, hi=MAX_OBJECT_MASS, unit="kg"),
        help="kg",
    )


def add_choice_arg(p) -> None:
    """--choice scored|rules: how a mesh's presentation is chosen
    (``objects.choice.STRATEGIES``, default ``DEFAULT_STRATEGY``; spelt
    here so that parsing the command line does not load Drake)."""
    p.add_argument(
        "--choice",
        choices=("scored", "rules"),
        default="scored",
        help="with --object-mesh: choose among the presentation registry's "
        "candidates by their score (default), or present the mesh by the "
        "fixed rules",
    )
