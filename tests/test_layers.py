"""The import contract: the folders show the architecture, so the imports must keep to it.

Layers, bottom up: the maths (``common.envs``, ``common.trajopt``, ``common.embedding``,
``common.costs``, ``common.trajectory``) and the bus (``common.bus``) beside it; the run layer
(``common.run``) on the maths; the evaluation (``common.evaluation``) on the run layer; the
services (``services``) and ``run_local.py`` on top. Every import counts, those inside
functions too (an import moved into a function is how a circle is usually held open).
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
MATHS = ("common.envs", "common.trajopt", "common.embedding", "common.costs", "common.trajectory")
# modules below every layer (exact names)
BASE = ("common", "common.names", "common.lazy", "common.files")
RUN, BUS, EVALUATION, SERVICES = "common.run", "common.bus", "common.evaluation", "services"
MAX_LINES = 450


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _sources() -> dict[str, Path]:
    files = [*ROOT.glob("common/**/*.py"), *ROOT.glob("services/**/*.py"), ROOT / "run_local.py"]
    return {_module_name(p): p for p in files}


MODULES = _sources()


def _imports(path: Path) -> set[str]:
    """The project's modules that ``path`` imports anywhere in its body (``from pkg import
    sub`` counts as ``pkg.sub`` when that is a module, else as ``pkg``)."""
    found: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            found.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            for alias in node.names:
                sub = f"{node.module}.{alias.name}"
                found.add(sub if sub in MODULES else node.module)
    return {m for m in found if m in MODULES}


GRAPH = {name: _imports(path) for name, path in MODULES.items()}


def _within(module: str, packages: tuple[str, ...] | str) -> bool:
    """``module`` is one of ``packages`` or inside one (``BASE`` names modules, not packages)."""
    if packages == BASE:
        return module in BASE
    packages = (packages,) if isinstance(packages, str) else packages
    return any(module == p or module.startswith(p + ".") for p in packages)


def _violations(layer: tuple[str, ...] | str, forbidden: tuple[str, ...]) -> list[str]:
    return sorted(f"{m} imports {d}" for m, deps in GRAPH.items() if _within(m, layer)
                  for d in deps if _within(d, forbidden))


@pytest.mark.parametrize(("layer", "forbidden"), [
    (MATHS, (RUN, BUS, EVALUATION, SERVICES, "run_local")),
    (BUS, (*MATHS, RUN, EVALUATION, SERVICES, "run_local")),
    (RUN, (BUS, EVALUATION, SERVICES, "run_local")),
    (EVALUATION, (BUS, SERVICES, "run_local")),
    (BASE, (*MATHS, RUN, BUS, EVALUATION, SERVICES, "run_local")),
], ids=["maths", "bus", "run", "evaluation", "base"])
def test_layer_imports_nothing_above_it(layer, forbidden) -> None:
    assert _violations(layer, forbidden) == []


def _cycles() -> list[list[str]]:
    """Strongly connected components of more than one module (Tarjan's algorithm)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    out: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in GRAPH[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                out.append(sorted(component))

    for v in sorted(GRAPH):
        if v not in index:
            visit(v)
    return out


def test_no_import_circle() -> None:
    assert _cycles() == []


def test_the_checks_see_a_violation(tmp_path) -> None:
    """The contract's machinery finds what it looks for (so a green run means something)."""
    GRAPH["common.envs.env"].add("common.run.skills")
    GRAPH["common.run.skills"].add("common.envs.env")
    try:
        assert "common.envs.env imports common.run.skills" in _violations(MATHS, (RUN,))
        assert any("common.envs.env" in c and "common.run.skills" in c for c in _cycles())
    finally:
        GRAPH["common.envs.env"].discard("common.run.skills")
        GRAPH["common.run.skills"].discard("common.envs.env")


def test_modules_short_enough_to_read() -> None:
    long = {name: n for name, path in MODULES.items()
            if (n := len(path.read_text(encoding="utf-8").splitlines())) > MAX_LINES}
    assert long == {}
