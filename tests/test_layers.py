"""The layer table of architecture.md holds: imports follow the data flow.

Walks every module of the package with ``ast`` (module-level and function-level
imports alike) and asserts that

* every import of a ``trispec`` module goes to a layer the importing layer may use
  (no upward import, whether at module level or inside a function);
* the import graph of the package has no cycle;
* ``model/`` and ``ingest/`` import none of the libraries outside their remit.

The deprecated re-export modules kept for one release (``DEPRECATED_SHIMS``) are the
only exceptions, and they may do nothing but re-export.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

#: layer -> the layers it may import (itself always allowed).
ALLOWED = {
    "base": set(),                    # trispec/__init__.py (version), trispec/atomic.py
    "ingest": {"base"},
    "model": set(),
    "pipeline": {"base", "ingest", "model"},
    "reports": {"base", "ingest", "model", "pipeline"},
    "top": {"base", "ingest", "model", "pipeline", "reports"},   # process, manifest
    "cli": {"base", "ingest", "model", "pipeline", "reports", "top", "simulator"},
    "simulator": {"base", "model"},
}

#: Modules kept for one release at their old path; they only re-export.
DEPRECATED_SHIMS = {"trispec.pipeline.runner", "trispec.pipeline.batch",
                    "trispec.reports.atomic", "trispec.pipeline.cli",
                    "trispec.pipeline.cli_invert", "trispec.pipeline.cli_model"}

#: Third-party libraries a layer must not import.
FORBIDDEN_LIBS = {
    "model": {"pandas", "matplotlib", "cv2", "pyarrow", "click", "simplekml", "mcap",
              "sklearn", "dask"},
    "ingest": {"scipy", "matplotlib", "click", "simplekml", "mcap", "sklearn", "dask"},
}


def _module_name(path: Path) -> str:
    rel = path.relative_to(ROOT).with_suffix("")
    parts = ["trispec", *rel.parts]
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def _layer(module: str) -> str:
    parts = module.split(".")
    if len(parts) == 1 or parts[1] == "atomic":
        return "base"
    if parts[1] in ("process", "manifest"):
        return "top"
    return parts[1]


def _modules():
    skip = {"tests", "benchmarks", "docs", "sample_data", ".venv", "build"}
    for path in sorted(ROOT.rglob("*.py")):
        rel = path.relative_to(ROOT)
        if rel.parts[0] in skip or any(p.endswith(".egg-info") for p in rel.parts):
            continue
        yield _module_name(path), path


def _imports(module: str, path: Path):
    """(target module, line, at module level) of every trispec import of ``module``."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    is_pkg = path.name == "__init__.py"
    base = module.split(".") if is_pkg else module.split(".")[:-1]
    top_level = {id(n) for n in tree.body}
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                pkg = base[: len(base) - node.level + 1]
                target = ".".join(pkg + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            names = [f"{target}.{a.name}" for a in node.names]
            yield target, names, node.lineno, id(node) in top_level
        elif isinstance(node, ast.Import):
            for a in node.names:
                yield a.name, [a.name], node.lineno, id(node) in top_level


def _resolve(target: str, names: list, known: set) -> set:
    """The package modules an import statement loads."""
    out = set()
    if target in known:
        out.add(target)
    for n in names:
        if n in known:
            out.add(n)
    return out


def _graph():
    mods = dict(_modules())
    known = set(mods)
    edges, libs = {}, {}
    for mod, path in mods.items():
        edges[mod] = []
        libs[mod] = set()
        for target, names, line, _ in _imports(mod, path):
            if target.split(".")[0] == "trispec":
                for t in _resolve(target, names, known):
                    if t != mod:
                        edges[mod].append((t, line))
            else:
                libs[mod].add(target.split(".")[0])
    return mods, edges, libs


MODS, EDGES, LIBS = _graph()


def test_the_walk_sees_the_package():
    assert {"trispec.pipeline.sync", "trispec.model.thermal", "trispec.process",
            "trispec.manifest", "trispec.reports.writer"} <= set(MODS)


@pytest.mark.parametrize("module", sorted(set(MODS) - DEPRECATED_SHIMS))
def test_imports_follow_the_data_flow(module):
    layer = _layer(module)
    assert layer in ALLOWED, f"{module}: no layer in the table"
    bad = [f"{MODS[module].relative_to(ROOT)}:{line} imports {t} ({_layer(t)})"
           for t, line in EDGES[module]
           if _layer(t) != layer and _layer(t) not in ALLOWED[layer]
           and t not in DEPRECATED_SHIMS]
    assert not bad, "\n".join(bad)
    shims = [f"{MODS[module].relative_to(ROOT)}:{line} imports the deprecated {t}"
             for t, line in EDGES[module] if t in DEPRECATED_SHIMS]
    assert not shims, "\n".join(shims)
    forbidden = LIBS[module] & FORBIDDEN_LIBS.get(layer, set())
    assert not forbidden, f"{module} ({layer}) imports {sorted(forbidden)}"


@pytest.mark.parametrize("module", sorted(DEPRECATED_SHIMS & set(MODS)))
def test_deprecated_shims_only_re_export(module):
    tree = ast.parse(MODS[module].read_text(encoding="utf-8"))
    kinds = {type(n).__name__ for n in tree.body}
    assert kinds <= {"Expr", "ImportFrom", "Import", "Assign"}, (module, kinds)


def test_no_import_cycle():
    graph = {m: {t for t, _ in EDGES[m] if t not in DEPRECATED_SHIMS} for m in MODS
             if m not in DEPRECATED_SHIMS}
    # a package's __init__ importing its own submodules is not a cycle of the design
    state, stack, cycles = {}, [], []

    def visit(m):
        state[m] = 1
        stack.append(m)
        for t in sorted(graph.get(m, ())):
            if t.startswith(m + "."):
                continue
            if state.get(t) == 1:
                cycles.append(stack[stack.index(t):] + [t])
            elif t not in state:
                visit(t)
        stack.pop()
        state[m] = 2

    for m in sorted(graph):
        if m not in state:
            visit(m)
    assert not cycles, "\n".join(" -> ".join(c) for c in cycles)


def test_the_command_line_starts_without_the_heavy_libraries():
    """``trispec-process --help`` imports none of scipy, pandas, matplotlib, cv2."""
    import subprocess
    import sys

    code = ("import sys, trispec.cli\n"
            "from click.testing import CliRunner\n"
            "r = CliRunner().invoke(trispec.cli.cli, ['--help'])\n"
            "assert r.exit_code == 0 and 'invert' in r.output, r.output\n"
            "print(','.join(m for m in ('scipy', 'pandas', 'matplotlib', 'cv2', 'pyarrow')"
            " if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.strip() == "", out.stdout
