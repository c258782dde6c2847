"""The package's import graph, read from the source (imports inside functions included).

No cycle, lazy ones included: a lazy import that closes a cycle works only as long as nobody
moves it to the top of the file. The core modules (the geometry: camera, frame, segment,
direction, noise, targets, temporal, calibration) import nothing from ``io``, ``perception``,
``pipeline`` or ``cli``, not even through another module. Imports under ``if TYPE_CHECKING:``
never run and are left out.
"""

from __future__ import annotations

import ast
from pathlib import Path

import deixis

ROOT = Path(deixis.__file__).resolve().parent
CORE = ("camera", "frame", "segment", "direction", "noise", "targets", "temporal", "calibration")
OUTSIDE_CORE = ("io", "perception", "pipeline", "cli")


def _module_name(path: Path) -> str:
    parts = ("deixis", *path.relative_to(ROOT).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _is_type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING")


def _imports(path: Path, name: str, modules: set[str]) -> set[str]:
    """The deixis modules ``path`` imports anywhere in its body (not under TYPE_CHECKING)."""
    is_package = path.name == "__init__.py"
    found: set[str] = set()

    def visit(node: ast.AST) -> None:
        if isinstance(node, ast.If) and _is_type_checking(node.test):
            for child in node.orelse:
                visit(child)
            return
        if isinstance(node, ast.Import):
            found.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:  # relative: from the module's package, ``level`` steps up
                base = name.split(".") if is_package else name.split(".")[:-1]
                base = base[: len(base) - node.level + 1]
                target = ".".join([*base, node.module] if node.module else base)
            else:
                target = node.module or ""
            found.add(target)
            found.update(f"{target}.{a.name}" for a in node.names)  # ``from pkg import module``
        for child in ast.iter_child_nodes(node):
            visit(child)

    visit(ast.parse(path.read_text(encoding="utf-8"), str(path)))
    return {m for m in found if m in modules and m != name}


def import_graph() -> dict[str, set[str]]:
    files = {_module_name(p): p for p in sorted(ROOT.rglob("*.py"))}
    modules = set(files)
    return {name: _imports(path, name, modules) for name, path in files.items()}


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan, iterative)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    out: list[list[str]] = []
    for root in sorted(graph):
        if root in index:
            continue
        work = [(root, iter(sorted(graph[root])))]
        index[root] = low[root] = len(index)
        stack.append(root)
        on_stack.add(root)
        while work:
            node, children = work[-1]
            child = next(children, None)
            if child is not None:
                if child not in index:
                    index[child] = low[child] = len(index)
                    stack.append(child)
                    on_stack.add(child)
                    work.append((child, iter(sorted(graph[child]))))
                elif child in on_stack:
                    low[node] = min(low[node], index[child])
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[node])
            if low[node] == index[node]:
                comp = []
                while True:
                    m = stack.pop()
                    on_stack.discard(m)
                    comp.append(m)
                    if m == node:
                        break
                if len(comp) > 1:
                    out.append(sorted(comp))
    return out


def _reachable(graph: dict[str, set[str]], start: str) -> set[str]:
    seen, todo = set(), [start]
    while todo:
        for m in graph[todo.pop()]:
            if m not in seen:
                seen.add(m)
                todo.append(m)
    return seen


def _in(module: str, package: str) -> bool:
    return module == f"deixis.{package}" or module.startswith(f"deixis.{package}.")


def test_the_graph_is_read():
    graph = import_graph()
    assert len(graph) > 100
    # a lazy import inside a function counts: the RealSense source is opened inside one
    assert "deixis.sources.realsense" in graph["deixis.batch.recordings"]
    # imports that only type checkers see do not
    assert "deixis.synth.sampling" not in graph["deixis.synth.truth"]


def test_cycle_finder_finds_a_lazy_cycle():
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert _cycles({"a": {"b"}, "b": set()}) == []


def test_no_import_cycle():
    assert _cycles(import_graph()) == []


def test_core_imports_nothing_from_io_perception_pipeline_or_cli():
    graph = import_graph()
    core = [m for m in graph if any(_in(m, c) for c in CORE)]
    assert "deixis.direction.keypoints" in core and "deixis.camera" in core
    bad = {m: sorted(x for x in _reachable(graph, m) if any(_in(x, o) for o in OUTSIDE_CORE))
           for m in core}
    assert {m: v for m, v in bad.items() if v} == {}


def test_no_module_is_over_400_lines():
    """One concept a module: a module that grows past 400 lines is split by concept."""
    sizes = {str(p.relative_to(ROOT)): len(p.read_text().splitlines()) for p in ROOT.rglob("*.py")}
    assert len(sizes) > 100
    assert {name: n for name, n in sizes.items() if n > 400} == {}
