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


# A config file larger than this is refused before it is parsed (a scenario
# is a few kB; parsing megabytes takes Drake's YAML reader tens of seconds).
MAX_CONFIG_BYTES = 1_000_000
# Error messages quote at most this many characters of a value.
MAX_MESSAGE_CHARS = 300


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
    size = Path(path).stat().st_size if path is not None else len(data or "")
    if size > MAX_CONFIG_BYTES:
        raise ValueError(
            f"{where} is {size / 1e6:.1f} MB; a config file is at most "
            f"{MAX_CONFIG_BYTES // 1000} kB"
        )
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
        raise ValueError(f"{where}: {what}: {shorten(str(e))}") from None
    try:
        return revalidate(loaded)
    except (ValueError, TypeError) as e:
        raise ValueError(f"{where}: {shorten(str(e))}") from None


def shorten(text: str, limit: int = MAX_MESSAGE_CHARS) -> str:
    """``text`` cut to ``limit`` characters (an error message that quotes a
    huge value stays one readable line)."""
    text = " ".join(text.split())
    return (
        text if len(text) <= limit else text[: limit - 25] + f" ... ({len(text)} chars)"
    )


def _field_texts(text: str) -> dict[str, tuple[str, object]] | None:
    """Each top-level field of a YAML mapping as (its own YAML text, with
    its tags, such as Drake's ``!Rpy``; its value as plain data), or None
    when the text is not a mapping."""
    import yaml

    class _AnyTag(yaml.SafeLoader):
        pass

    def _untagged(loader, suffix, node):
        if isinstance(node, yaml.MappingNode):
            return loader.construct_mapping(node, deep=True)
        if isinstance(node, yaml.SequenceNode):
            return loader.construct_sequence(node, deep=True)
        return loader.construct_scalar(node)

    _AnyTag.add_multi_constructor("!", _untagged)
    try:
        root = yaml.compose(text, Loader=_AnyTag)
    except yaml.YAMLError:
        return None
    if not isinstance(root, yaml.MappingNode):
        return None
    out = {}
    for k, v in root.value:
        one = yaml.MappingNode("tag:yaml.org,2002:map", [(k, v)])
        value = _AnyTag(yaml.serialize(one)).get_single_data()
        out[str(k.value)] = (yaml.serialize(one), value[k.value])
    return out


def _find_bad_field(schema, text: str, child_name, defaults) -> str | None:
    """The dotted name of the first field whose value alone fails to load
    (yaml_load_typed's type errors do not name it), or None."""
    from pydrake.common.yaml import yaml_load_typed

    fields = _field_texts(text)
    if fields is None:
        return None
    if child_name is not None:
        if child_name not in fields:
            return None
        fields = _field_texts(_child_text(fields[child_name][0], child_name))
        if fields is None:
            return None
    types = {f.name: f.type for f in dataclasses.fields(schema)}
    for key, (one_text, value) in fields.items():
        if key not in types:
            continue  # an unknown field: yaml_load_typed names it
        try:
            kw = dict(schema=schema, data=one_text, retain_map_defaults=False)
            if defaults is not None:
                kw["defaults"] = defaults
            yaml_load_typed(**kw)
        except (RuntimeError, ValueError, TypeError, KeyError):
            sub = types[key]
            if dataclasses.is_dataclass(sub) and isinstance(value, dict):
                inner = _find_bad_field(
                    sub,
                    _child_text(one_text, key),
                    None,
                    getattr(defaults, key, None),
                )
                if inner:
                    return f"{key}.{inner}"
            return key
    return None


def _child_text(one_text: str, key: str) -> str:
    """The YAML text of the mapping under ``key`` of a one-field document."""
    import yaml

    root = yaml.compose(one_text, Loader=yaml.BaseLoader)
    return yaml.serialize(root.value[0][1])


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
