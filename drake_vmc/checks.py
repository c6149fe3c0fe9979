"""Validation of numeric configuration fields, with errors naming the field."""

import dataclasses
import math


def check_numeric_fields(obj, *, zero_ok=(), negative_ok=(), skip=()) -> None:
    """Every numeric field of the dataclass ``obj`` must be finite and > 0,
    except that fields in ``zero_ok`` may be 0 and those in ``negative_ok``
    any finite value. Raises ValueError naming ``Class.field``."""
    owner = type(obj).__name__
    for f in dataclasses.fields(obj):
        if f.name in skip:
            continue
        v = getattr(obj, f.name)
        if (
            isinstance(v, bool)
            or not isinstance(v, (int, float))
            or not math.isfinite(v)
        ):
            raise ValueError(f"{owner}.{f.name} must be a finite number, got {v!r}")
        if f.name in negative_ok:
            continue
        if v < 0 or (v == 0 and f.name not in zero_ok):
            bound = ">= 0" if f.name in zero_ok else "> 0"
            raise ValueError(f"{owner}.{f.name} must be {bound}, got {v!r}")
