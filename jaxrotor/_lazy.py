"""A package's submodules on first use (PEP 562): ``jaxrotor.model.machine`` works after
``import jaxrotor`` alone, and importing a package imports none of its modules (nor JAX)."""

from __future__ import annotations

import ast
import importlib
from collections.abc import Callable
from pathlib import Path
from types import ModuleType


def submodules(package: str) -> Callable[[str], ModuleType]:
    """The module ``__getattr__`` of ``package``: ``name`` is imported as ``package.name``."""

    def __getattr__(name: str) -> ModuleType:
        try:
            return importlib.import_module(f"{package}.{name}")
        except ModuleNotFoundError as err:
            if err.name != f"{package}.{name}":
                raise
            raise AttributeError(f"module {package!r} has no attribute {name!r}") from None

    return __getattr__


def exports(init_file: str) -> dict[str, str]:
    """The names a package exports, read from the relative imports of the ``if TYPE_CHECKING:``
    block of its ``__init__.py`` (as lazy_loader's stubs are): ``{name: module}``, with module
    relative to the package, and ``""`` where the name is a submodule itself."""
    tree = ast.parse(Path(init_file).read_text(encoding="utf-8"))
    out: dict[str, str] = {}
    for node in tree.body:
        if isinstance(node, ast.If) and ast.unparse(node.test) == "TYPE_CHECKING":
            for stmt in node.body:
                if not (isinstance(stmt, ast.ImportFrom) and stmt.level == 1):
                    raise ImportError(f"{init_file}: only relative imports belong in the block")
                out |= {a.name: stmt.module or "" for a in stmt.names}
    return out
