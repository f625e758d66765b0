"""No import loop in the package: the graph of every import (also inside functions and
under ``TYPE_CHECKING``) among multiped_lite's modules, read with `ast`, has no cycle."""

from __future__ import annotations

import ast
from pathlib import Path

PACKAGE = "multiped_lite"
ROOT = Path(__file__).resolve().parents[1] / PACKAGE


def module_name(path: Path) -> str:
    """The dotted name of a module file of the package."""
    parts = list(path.relative_to(ROOT.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def modules() -> dict[str, Path]:
    """Every module of the package, by name."""
    return {module_name(p): p for p in sorted(ROOT.rglob("*.py"))}


def imports_of(name: str, path: Path, known: set[str]) -> set[str]:
    """The package modules that module `name` imports anywhere in its code."""
    tree = ast.parse(path.read_text(encoding="utf-8"), str(path))
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    out: set[str] = set()

    def add(target: str) -> None:
        # the module itself if it is one, else the closest package above it
        while target and target not in known:
            target = target.rpartition(".")[0]
        if target and target != name:
            out.add(target)

    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                add(alias.name)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - node.level + 1]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            if not mod.startswith(PACKAGE):
                continue
            for alias in node.names:  # `from pkg import module` imports pkg.module
                sub = f"{mod}.{alias.name}"
                add(sub if sub in known else mod)
    return out


def import_graph() -> dict[str, set[str]]:
    """Module -> the package modules it imports."""
    mods = modules()
    return {n: imports_of(n, p, set(mods)) for n, p in mods.items()}


def components(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components with more than one module (Tarjan), sorted."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    comps: list[list[str]] = []

    def visit(v: str) -> None:  # (recursive: the package is far smaller than the limit)
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            comps.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return sorted(c for c in comps if len(c) > 1)


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """One cycle ``[a, b, ..., a]`` per component with a loop: the shortest through each of
    its modules, without repeats (so every module in a loop shows in one)."""
    out: list[list[str]] = []
    for comp in components(graph):
        seen: set[tuple[str, ...]] = set()
        for start in comp:
            c = _shortest_cycle(graph, start, set(comp))
            i = c.index(min(c[:-1]))
            key = tuple(c[i:-1] + c[:i])
            if key not in seen:
                seen.add(key)
                out.append([*key, key[0]])
    return sorted(out)


def _shortest_cycle(graph, start: str, comp: set[str]) -> list[str]:
    """The shortest path start -> ... -> start inside `comp` (breadth first)."""
    prev = {start: None}
    queue = [start]
    while queue:
        v = queue.pop(0)
        for w in sorted(graph[v] & comp):
            if w == start:
                path = [v]
                while prev[path[-1]] is not None:
                    path.append(prev[path[-1]])
                return [start, *reversed(path[:-1]), start] if len(path) > 1 else [start, start]
            if w not in prev:
                prev[w] = v
                queue.append(w)
    raise AssertionError(f"{start} is in no cycle")  # pragma: no cover


def test_the_graph_is_read():
    graph = import_graph()
    assert "multiped_lite.train" in graph["multiped_lite.checkpoint"]
    assert "multiped_lite.sim.lite" in graph["multiped_lite.env"]  # (inside a function)
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c", "a"]]


def test_no_import_cycle():
    found = cycles(import_graph())
    for c in found:
        print("import cycle:", " -> ".join(c))
    assert not found, "import cycles: " + "; ".join(" -> ".join(c) for c in found)
