"""Small helpers shared by the test modules (imported as ``_helpers``: pytest puts tests/ on the
path)."""

import dataclasses

from scipy import optimize


def brentq(f, a, b, **kw) -> float:
    """scipy's brentq root of f in [a, b], as a float (an independent reference solver)."""
    return float(optimize.root_scalar(f, bracket=(a, b), method="brentq", **kw).root)


def with_(obj, **kw):
    """A copy of a frozen dataclass with fields replaced."""
    return dataclasses.replace(obj, **kw)
