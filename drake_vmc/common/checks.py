"""Validation of configuration: numeric fields and YAML files, with errors
that name the field."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path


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


def revalidate(obj):
    """``obj`` rebuilt through its constructor, nested dataclasses first, so
    that every ``__post_init__`` check runs. Drake's ``yaml_load_typed``
    fills fields into a copy of its defaults without calling them."""
    if not dataclasses.is_dataclass(obj) or isinstance(obj, type):
        return obj
    changes = {}
    for f in dataclasses.fields(obj):
        if not f.init:
            continue
        v = getattr(obj, f.name)
        if dataclasses.is_dataclass(v) and not isinstance(v, type):
            changes[f.name] = revalidate(v)
    return dataclasses.replace(obj, **changes)


def load_yaml_config(
    schema: type,
    path: str | Path | None = None,
    *,
    data: str | None = None,
    child_name: str | None = None,
    defaults=None,
):
    """``yaml_load_typed`` of ``schema`` from a file (or ``data``), then
    every field check. Unknown fields, wrong types, NaN and out-of-range
    values all raise ValueError naming the file and the field."""
    from pydrake.common.yaml import yaml_load_typed

    where = f"{path}" if path is not None else "YAML data"
    if path is not None and not Path(path).is_file():
        raise ValueError(f"config file {path} does not exist")
    # A map given in YAML (e.g. GraspParams.preshape) replaces the default
    # map instead of merging into it.
    kwargs = dict(schema=schema, child_name=child_name, retain_map_defaults=False)
    if defaults is not None:
        kwargs["defaults"] = defaults
    if path is not None:
        kwargs["filename"] = str(path)
    else:
        kwargs["data"] = data
    try:
        loaded = yaml_load_typed(**kwargs)
    except (RuntimeError, ValueError, TypeError, KeyError) as e:
        text = Path(path).read_text() if path is not None else data
        field = _find_bad_field(schema, text, child_name, defaults)
        what = f"{schema.__name__}.{field}" if field else schema.__name__
        raise ValueError(f"{where}: {what}: {e}") from None
    try:
        return revalidate(loaded)
    except (ValueError, TypeError) as e:
        raise ValueError(f"{where}: {e}") from None


def _find_bad_field(schema, text: str, child_name, defaults) -> str | None:
    """The dotted name of the first field whose value alone fails to load
    (yaml_load_typed's type errors do not name it), or None."""
    import yaml
    from pydrake.common.yaml import yaml_load_typed

    try:
        doc = yaml.safe_load(text)
    except yaml.YAMLError:
        return None
    if child_name is not None:
        doc = (doc or {}).get(child_name)
    if not isinstance(doc, dict):
        return None
    types = {f.name: f.type for f in dataclasses.fields(schema)}
    for key, value in doc.items():
        if key not in types:
            continue  # an unknown field: yaml_load_typed names it
        try:
            kw = dict(
                schema=schema,
                data=yaml.safe_dump({key: value}),
                retain_map_defaults=False,
            )
            if defaults is not None:
                kw["defaults"] = defaults
            yaml_load_typed(**kw)
        except (RuntimeError, ValueError, TypeError, KeyError):
            sub = types[key]
            if dataclasses.is_dataclass(sub) and isinstance(value, dict):
                inner = _find_bad_field(
                    sub, yaml.safe_dump(value), None, getattr(defaults, key, None)
                )
                if inner:
                    return f"{key}.{inner}"
            return key
    return None


class YamlLoadable:
    """Mixin for the config dataclasses: ``Config.load(path)``."""

    @classmethod
    def load(cls, path: str | Path, *, child_name: str | None = None, defaults=None):
        """Loads from YAML; fields not given keep ``defaults`` (this class's
        own when None). Raises ValueError naming the file and the field on
        any problem (unknown field, wrong type, NaN, out of range)."""
        return load_yaml_config(
            cls, path, child_name=child_name, defaults=defaults or cls()
        )
