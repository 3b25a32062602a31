"""The package's imports form no circle: each module imports only modules below it, so that the
layers read from the bottom (choices, params, contact, raceways, defects, bearing, ...) to the
top (the study, the command line). Read from the source (every import, those inside functions
too), not from a run."""

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "jaxrotor"


def _module(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _imports(path: Path, modules: set[str]) -> set[str]:
    """The package's modules that ``path`` imports (a name imported from a package counts as
    its submodule where there is one)."""
    name = _module(path)
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                root = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join([*root, *([base] if base else [])])
            targets = [base] + [f"{base}.{a.name}" for a in node.names]
        else:
            continue
        out |= {t for t in targets if t in modules and t != name}
    return out


def _graph() -> dict[str, set[str]]:
    files = sorted(PACKAGE.rglob("*.py"))
    modules = {_module(f) for f in files}
    return {_module(f): _imports(f, modules) for f in files}


def _circles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan)."""
    index, low, stack, on, out = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            group = []
            while True:
                w = stack.pop()
                on.discard(w)
                group.append(w)
                if w == v:
                    break
            if len(group) > 1:
                out.append(sorted(group))

    for v in graph:
        if v not in index:
            visit(v)
    return out


def test_the_package_imports_form_no_circle():
    graph = _graph()
    assert len(graph) > 30 and "jaxrotor.machine" in graph["jaxrotor.modal"]
    # the check can fail: a circle drawn into a copy of the graph is found
    seeded = {k: set(v) for k, v in graph.items()}
    seeded["jaxrotor.params"].add("jaxrotor.bearing")
    assert any("jaxrotor.params" in c for c in _circles(seeded))
    ignore = {"jaxrotor"}  # the package's lazy exports of its public names
    kept = {k: v - ignore for k, v in graph.items() if k not in ignore}
    assert _circles(kept) == []
