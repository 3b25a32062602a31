"""Small helpers shared by the test modules (imported as ``_helpers``: pytest puts tests/ on the
path)."""

import dataclasses

import jax.numpy as jnp
from scipy import optimize

from jaxrotor.model import bearing as brg
from jaxrotor.model import damper as sfd_model


def brentq(f, a, b, **kw) -> float:
    """scipy's brentq root of f in [a, b], as a float (an independent reference solver)."""
    return float(optimize.root_scalar(f, bracket=(a, b), method="brentq", **kw).root)


def with_(obj, **kw):
    """A copy of a frozen dataclass with fields replaced."""
    return dataclasses.replace(obj, **kw)


def bearing_pair_forces(b, defects, law, kin, rel_a, rel_b):
    """Forces [N] on the inner races of bearings A and B by one contact solve over all 2N balls,
    as the rotor computes them (its pieces, called here directly)."""
    return brg.pair_forces(b, law, brg.ball_geometry(b, defects, kin), rel_a, rel_b)


def film_force_by_quadrature(sfd, x, y, vx, vy):
    """The viscous film force (F_x, F_y) [N] by quadrature of -mu R l^3 ∫ (v.n) n / h^3 dtheta
    over the pressurised arc of the damper's quadrature: an independent evaluation of
    :func:`jaxrotor.model.damper.squeeze_film_force` (open ends) through the fixed-frame film."""
    cos_t, sin_t, w = sfd_model._arc(sfd, vx, vy)
    h = sfd.radial_clearance - x * cos_t - y * sin_t
    vn = vx * cos_t + vy * sin_t
    g = -sfd.viscosity * sfd.radius * sfd.length**3 * w * vn / h**3
    return jnp.sum(g * cos_t), jnp.sum(g * sin_t)
