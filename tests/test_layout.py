"""The package's layout: its imports form no circle, and each module imports only from its own
floor or those below it (:data:`FLOORS`: the model at the bottom, then line estimation, runs,
linear analysis, the plots, gradients, measurements, the study and the command line at the top).
Read from the source (every import, those inside functions too), not from a run. The public names
are listed once, in the package's ``__init__``, and each is where it says."""

import ast
import importlib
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
    assert len(graph) > 30 and "jaxrotor.model.machine" in graph["jaxrotor.linear.modal"]
    # the check can fail: a circle drawn into a copy of the graph is found
    seeded = {k: set(v) for k, v in graph.items()}
    seeded["jaxrotor.model.params"].add("jaxrotor.model.bearing")
    assert any("jaxrotor.model.params" in c for c in _circles(seeded))
    ignore = {"jaxrotor"}  # the package's lazy exports of its public names
    kept = {k: v - ignore for k, v in graph.items() if k not in ignore}
    assert _circles(kept) == []


# the floors, from the bottom: a module imports only from its own floor or those below it
FLOORS = (
    ("jaxrotor._lazy", "jaxrotor.errors", "jaxrotor.files", "jaxrotor.runtime", "jaxrotor.paper"),
    ("jaxrotor.model",),
    ("jaxrotor.lines",),
    ("jaxrotor.runs",),
    ("jaxrotor.linear",),
    ("jaxrotor.plots", "jaxrotor.explorer"),
    ("jaxrotor.gradients",),
    ("jaxrotor.measurement",),
    ("jaxrotor.study",),
    ("jaxrotor.cli",),
)


def _floor(module: str) -> int:
    for i, rooms in enumerate(FLOORS):
        if any(module == r or module.startswith(r + ".") for r in rooms):
            return i
    raise AssertionError(f"{module} is on no floor of tests/test_layout.py's FLOORS")


def _back_arrows(graph: dict[str, set[str]]) -> list[str]:
    return sorted(
        f"{a} -> {b}"
        for a, targets in graph.items()
        if a != "jaxrotor"
        for b in targets
        if b != "jaxrotor" and _floor(b) > _floor(a)
    )


def test_the_packages_import_only_downward():
    graph = _graph()
    assert not [m for m in graph if m.count(".") == 1 and m.split(".")[1] not in _TOP_LEVEL]
    seeded = {k: set(v) for k, v in graph.items()}
    seeded["jaxrotor.model.machine"].add("jaxrotor.runs.simulate")
    assert _back_arrows(seeded) == ["jaxrotor.model.machine -> jaxrotor.runs.simulate"]
    assert _back_arrows(graph) == []


# the modules that stand at the top of the package beside its packages
_TOP_LEVEL = {"_lazy", "errors", "files", "runtime", "paper", "plots", "explorer"} | {
    r.split(".")[1] for rooms in FLOORS for r in rooms
}


def test_the_public_names_are_listed_once_and_each_resolves():
    import jaxrotor

    names = jaxrotor._EXPORTS
    assert {"simulate", "Machine", "model", "cli"} <= set(names) and jaxrotor.__all__ == sorted(
        names
    )
    for name, module in names.items():
        value = getattr(jaxrotor, name)
        if module:  # a name, from the module that defines it
            assert getattr(importlib.import_module(f"jaxrotor.{module}"), name) is value
        else:  # a package or module
            assert value.__name__ == f"jaxrotor.{name}"
