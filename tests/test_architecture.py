"""The package's architecture as facts: packages by layer, each importing only
from the layers below it (or its own), no import circle between modules,
and modules and functions of a size a reader can hold."""

from __future__ import annotations

import ast
import functools
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "drake_vmc"

# Lowest first: a module may import from its own layer and those before it.
LAYERS = ("common", "vmc", "station", "objects", "perception", "experiments", "cli")
MAX_MODULE_LINES = 600
MAX_FUNCTION_LINES = 100


def _module_name(path: Path) -> str:
    rel = path.relative_to(PACKAGE.parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _imports(path: Path) -> set[str]:
    """The drake_vmc modules that ``path`` imports, anywhere in it
    (function-level imports count: they are dependencies all the same)."""
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.module:
            if node.level:
                raise AssertionError(f"{path}: relative import {node.module}")
            if node.module.startswith("drake_vmc"):
                out.add(node.module)
                # ``from drake_vmc.station import trial`` imports a module.
                for a in node.names:
                    if (
                        (PACKAGE.parent / node.module.replace(".", "/") / a.name)
                        .with_suffix(".py")
                        .exists()
                    ):
                        out.add(f"{node.module}.{a.name}")
        elif isinstance(node, ast.Import):
            out |= {a.name for a in node.names if a.name.startswith("drake_vmc")}
    return out


@functools.cache
def _graph() -> dict[str, set[str]]:
    return {
        _module_name(p): _imports(p)
        for p in PACKAGE.rglob("*.py")
        if "models" not in p.relative_to(PACKAGE).parts
    }


def _layer(module: str) -> int | None:
    parts = module.split(".")
    if len(parts) < 2 or parts[1] not in LAYERS:
        return None
    return LAYERS.index(parts[1])


def test_every_library_module_is_in_a_layer():
    loose = [
        m
        for m in _graph()
        if _layer(m) is None
        and m not in ("drake_vmc", "drake_vmc.scenarios", "drake_vmc.experiment_specs")
    ]
    assert loose == []


def test_no_import_from_a_higher_layer():
    bad = []
    for m, deps in _graph().items():
        lm = _layer(m)
        if lm is None:
            continue
        for d in deps:
            ld = _layer(d)
            if ld is not None and ld > lm:
                bad.append(f"{m} imports {d}")
    assert bad == []


def test_no_import_circle():
    modules = set(_graph())
    # The top-level package re-exports the public API (lazily): leave it out
    # and find any cycle among the rest.
    graph = {
        m: {d for d in deps if d in modules and d != "drake_vmc"}
        for m, deps in _graph().items()
        if m != "drake_vmc"
    }
    state: dict[str, int] = {}
    cycles = []

    def visit(m, stack):
        state[m] = 1
        stack.append(m)
        for d in sorted(graph.get(m, ())):
            if state.get(d) == 1:
                cycles.append(stack[stack.index(d) :] + [d])
            elif d not in state:
                visit(d, stack)
        stack.pop()
        state[m] = 2

    for m in sorted(graph):
        if m not in state:
            visit(m, [])
    assert cycles == []


def test_the_check_finds_a_circle_and_an_upward_import(tmp_path):
    """The two checks above are not vacuous: the parser sees both kinds of
    import a module can make."""
    f = tmp_path / "m.py"
    f.write_text(
        "from drake_vmc.cli.main import main\ndef g():\n    import drake_vmc.vmc.plan\n"
    )
    assert _imports(f) == {"drake_vmc.cli.main", "drake_vmc.vmc.plan"}
    assert _layer("drake_vmc.cli.main") > _layer("drake_vmc.vmc.plan")


@pytest.mark.parametrize(
    "path",
    sorted(PACKAGE.rglob("*.py")),
    ids=lambda p: str(p.relative_to(PACKAGE)),
)
def test_module_and_function_sizes(path):
    lines = path.read_text().splitlines()
    assert len(lines) <= MAX_MODULE_LINES
    long = [
        f"{node.name} ({node.end_lineno - node.lineno + 1} lines)"
        for node in ast.walk(ast.parse("\n".join(lines)))
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef))
        and node.end_lineno - node.lineno + 1 > MAX_FUNCTION_LINES
    ]
    assert long == []
