"""Defect kinds as components: one module per kind, each a :class:`DefectKind` that carries its
geometry, kinematics and line family. :func:`kind` looks one up by ``defect.kind``; an unknown
name is an error that lists the registered ones.

Adding a kind: a module here with a ``KIND`` instance, its entry in :data:`KINDS`, its name in
``jaxrotor.choices.DEFECT_KINDS`` (the command line's table, read without JAX) and its tests.
"""

from __future__ import annotations

from ..choices import DEFECT_KINDS
from ..errors import ParameterError
from . import ball, inner, outer
from .base import DefectKind, cap_drop, line_grid

KINDS: dict[str, DefectKind] = {k.name: k for k in (inner.KIND, outer.KIND, ball.KIND)}

if tuple(KINDS) != DEFECT_KINDS:  # the command line offers what the model has, in one order
    raise ImportError(f"defect kinds {tuple(KINDS)} != jaxrotor.choices.DEFECT_KINDS")


def kind(name: str) -> DefectKind:
    """The defect kind ``name`` ('inner', 'outer', 'ball')."""
    try:
        return KINDS[name]
    except (KeyError, TypeError):
        raise ParameterError(f"defect.kind = {name!r}; allowed: {tuple(KINDS)}") from None


__all__ = ["KINDS", "DefectKind", "cap_drop", "kind", "line_grid"]
