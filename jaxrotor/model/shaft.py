"""Timoshenko shaft elements and rigid disks: the linear matrices of a finite-element rotor.

Coordinates, 4 per node (the ROSS / Friswell et al. layout): ``(x, y, theta_x, theta_y)``, with
the shaft along z, x horizontal, y up and the shaft spinning at +Omega about z (x towards y, the
sense of the unbalance of Eq. 18). The tilts are small rotations about x and y:
the slope of the deflected shaft is dx/dz = theta_y in the x–z plane and dy/dz = -theta_x in the
y–z plane (a positive rotation about x turns z towards -y).

Each piece returns its matrices of

    M q'' + (C + Omega G) q' + K q = f                                                  (1)

``M`` [kg, kg m, kg m^2], ``G`` the gyroscopic matrix (skew-symmetric; multiplied by the spin speed
Omega [rad/s]) and ``K`` [N/m, N, N m/rad]. The element (Friswell, Penny, Garvey and Lees,
*Dynamics of Rotating Machines*, CUP 2010, §5.4; Nelson, *J. Mech. Design* 102, 1980) is the
two-node Timoshenko beam with cubic interpolation: bending in two planes, shear deformation
through Phi = 12 E I / (kappa G A L^2), rotary inertia and the gyroscopic matrix. The shear
coefficient kappa of a hollow circular section is Cowper's (1966).

Everything is written with ``jnp`` on float leaves, so a shaft diameter or a disk mass is a leaf
that ``jax.grad`` and ``jax.jacfwd`` reach. docs/machine.md states the conventions in full.
"""

from __future__ import annotations

import dataclasses

import jax.numpy as jnp
import numpy as np

from jaxrotor.model.params import _leaf, _pytree, _static

DOF_PER_NODE = 4  # x, y, theta_x, theta_y
NODE_DOF_NAMES = ("x", "y", "theta_x", "theta_y")


# ----------------------------------------------------------------------------- section properties


def section_area(outer_diameter, inner_diameter):
    """A = pi (d_o^2 - d_i^2) / 4 [m^2] of a hollow circular section."""
    return jnp.pi * (outer_diameter**2 - inner_diameter**2) / 4.0


def section_inertia(outer_diameter, inner_diameter):
    """Diametral second moment of area I = pi (d_o^4 - d_i^4) / 64 [m^4] (the polar one is 2I)."""
    return jnp.pi * (outer_diameter**4 - inner_diameter**4) / 64.0


def shear_coefficient(outer_diameter, inner_diameter, poisson_ratio):
    """Cowper's (1966) shear coefficient kappa [-] of a hollow circular section:

    kappa = 6 (1 + nu)(1 + m^2)^2 / ((7 + 6 nu)(1 + m^2)^2 + (20 + 12 nu) m^2),  m = d_i / d_o,

    6 (1 + nu)/(7 + 6 nu) for a solid shaft (0.886 for nu = 0.3)."""
    m2 = (inner_diameter / outer_diameter) ** 2
    a = (1.0 + m2) ** 2
    return (
        6.0
        * (1.0 + poisson_ratio)
        * a
        / ((7.0 + 6.0 * poisson_ratio) * a + (20.0 + 12.0 * poisson_ratio) * m2)
    )


# ----------------------------------------------------------------------------- the planar element


def planar_matrices(length, EI, kappa_GA, rho_A, rho_I):
    """The 4x4 matrices of one bending plane, DOFs (w1, s1, w2, s2) with s = dw/dz.

    Returns ``(m_t, m_r, k)``: the translational and rotary consistent mass [kg, kg m, kg m^2]
    and the stiffness, of the Timoshenko element with Phi = 12 EI / (kappa G A L^2)
    (Friswell et al. 2010, Eqs. 5.112–5.116; Przemieniecki 1968). Phi = 0 is the Euler–Bernoulli
    element (with rotary inertia); ``rho_I = 0`` drops the rotary inertia."""
    L = length
    phi = 12.0 * EI / (kappa_GA * L**2)
    d = 1.0 + phi
    k = (EI / (L**3 * d)) * jnp.array(
        [
            [12.0, 6.0 * L, -12.0, 6.0 * L],
            [6.0 * L, (4.0 + phi) * L**2, -6.0 * L, (2.0 - phi) * L**2],
            [-12.0, -6.0 * L, 12.0, -6.0 * L],
            [6.0 * L, (2.0 - phi) * L**2, -6.0 * L, (4.0 + phi) * L**2],
        ]
    )
    m1 = 13.0 / 35.0 + 7.0 * phi / 10.0 + phi**2 / 3.0
    m2 = (11.0 / 210.0 + 11.0 * phi / 120.0 + phi**2 / 24.0) * L
    m3 = 9.0 / 70.0 + 3.0 * phi / 10.0 + phi**2 / 6.0
    m4 = -(13.0 / 420.0 + 3.0 * phi / 40.0 + phi**2 / 24.0) * L
    m5 = (1.0 / 105.0 + phi / 60.0 + phi**2 / 120.0) * L**2
    m6 = -(1.0 / 140.0 + phi / 60.0 + phi**2 / 120.0) * L**2
    m_t = (rho_A * L / d**2) * jnp.array(
        [[m1, m2, m3, m4], [m2, m5, -m4, m6], [m3, -m4, m1, -m2], [m4, m6, -m2, m5]]
    )
    r1 = 6.0 / 5.0
    r2 = (1.0 / 10.0 - phi / 2.0) * L
    r3 = (2.0 / 15.0 + phi / 6.0 + phi**2 / 3.0) * L**2
    r4 = (-1.0 / 30.0 - phi / 6.0 + phi**2 / 6.0) * L**2
    m_r = (rho_I / (L * d**2)) * jnp.array(
        [[r1, r2, -r1, r2], [r2, r3, -r2, r4], [-r1, -r2, r1, -r2], [r2, r4, -r2, r3]]
    )
    return m_t, m_r, k


# The node layout (x, y, theta_x, theta_y) of a two-node element, 8 DOFs, and the two planes:
# x-z plane (x, s = theta_y), y-z plane (y, s = -theta_x).
_XZ = np.array([0, 3, 4, 7])  # x1, theta_y1, x2, theta_y2
_YZ = np.array([1, 2, 5, 6])  # y1, theta_x1, y2, theta_x2
_FLIP = np.array([1.0, -1.0, 1.0, -1.0])  # (y, theta_x) -> (w, s = dw/dz) of the y-z plane


def _both_planes(plane):
    """The 8x8 matrix of a 4x4 planar matrix used in both bending planes."""
    out = jnp.zeros((8, 8), dtype=plane.dtype)
    out = out.at[np.ix_(_XZ, _XZ)].set(plane)
    return out.at[np.ix_(_YZ, _YZ)].set(_FLIP[:, None] * plane * _FLIP[None, :])


def _gyroscopic(rotary_plane, polar_over_diametral=2.0):
    """The 8x8 skew gyroscopic matrix G of an element from its planar rotary mass matrix.

    The kinetic energy of the spinning sections holds Omega I_p theta_x' theta_y' per unit length
    (the disk's: :func:`disk_matrices`); with theta_y = N_s q_xz and theta_x = -N_s F q_yz this
    gives G[yz, xz] = A, G[xz, yz] = -A^T with A = -(I_p/I_d) F m_r, m_r the rotary mass of one
    plane (I_p = 2 I_d for a circular section)."""
    a = -polar_over_diametral * _FLIP[:, None] * rotary_plane
    out = jnp.zeros((8, 8), dtype=rotary_plane.dtype)
    out = out.at[np.ix_(_YZ, _XZ)].set(a)
    return out.at[np.ix_(_XZ, _YZ)].set(-a.T)


@_pytree
@dataclasses.dataclass(frozen=True)
class ShaftElement:
    """A Timoshenko shaft element between nodes ``node`` and ``node + 1``, SI units."""

    length: float = _leaf("m", "element length L", "machine")
    outer_diameter: float = _leaf("m", "outer diameter d_o", "machine")
    inner_diameter: float = _leaf("m", "inner diameter d_i (0 = solid)", "machine")
    youngs_modulus: float = _leaf("Pa", "Young's modulus E", "machine")
    shear_modulus: float = _leaf("Pa", "shear modulus G", "machine")
    density: float = _leaf("kg/m^3", "density rho", "machine")
    node: int = _static("left node index", "machine")
    shear: bool = _static(
        "shear deformation (Timoshenko); False = Euler–Bernoulli", "machine", default=True
    )
    rotary_inertia: bool = _static("rotary inertia of the sections", "machine", default=True)
    gyroscopic: bool = _static(
        "gyroscopic coupling of the spinning sections", "machine", default=True
    )

    def mass(self):
        """Mass [kg] of the element."""
        return self.density * section_area(self.outer_diameter, self.inner_diameter) * self.length

    def matrices(self):
        """(M, G, K), each 8x8, over (x, y, theta_x, theta_y) of nodes ``node`` and ``node + 1``."""
        do, di = self.outer_diameter, self.inner_diameter
        area, inertia = section_area(do, di), section_inertia(do, di)
        nu = self.youngs_modulus / (2.0 * self.shear_modulus) - 1.0
        kappa = shear_coefficient(do, di, nu)
        kga = kappa * self.shear_modulus * area if self.shear else jnp.inf
        rho_i = self.density * inertia if self.rotary_inertia else 0.0 * inertia
        m_t, m_r, k = planar_matrices(
            self.length, self.youngs_modulus * inertia, kga, self.density * area, rho_i
        )
        g = _gyroscopic(m_r) if self.gyroscopic else jnp.zeros((8, 8))
        return _both_planes(m_t + m_r), g, _both_planes(k)

    def torsion_matrices(self):
        """(M, K), 2x2 each, of the twist about z at the two nodes [kg m^2, N m/rad]: the
        linear element, M = rho J L / 6 [[2, 1], [1, 2]], K = G J / L [[1, -1], [-1, 1]],
        J = 2 I the polar second moment of area (decoupled from bending in the linear model)."""
        polar = 2.0 * section_inertia(self.outer_diameter, self.inner_diameter)
        m = self.density * polar * self.length / 6.0 * jnp.array([[2.0, 1.0], [1.0, 2.0]])
        k = self.shear_modulus * polar / self.length * jnp.array([[1.0, -1.0], [-1.0, 1.0]])
        return m, k


# ----------------------------------------------------------------------------- the rigid disk


def disk_matrices(mass, diametral_inertia, polar_inertia):
    """(M, G), each 4x4 over (x, y, theta_x, theta_y) of the disk's node.

    M = diag(m, m, I_d, I_d); the spinning disk's angular momentum I_p Omega n + I_d (theta_x',
    theta_y', 0), with n = (theta_y, -theta_x, 1) its tilted axis, gives
    I_d theta_x'' + Omega I_p theta_y' = M_x and I_d theta_y'' - Omega I_p theta_x' = M_y:
    G[theta_x, theta_y] = I_p = -G[theta_y, theta_x]."""
    m = jnp.diag(jnp.stack([mass, mass, diametral_inertia, diametral_inertia]))
    g = jnp.zeros((4, 4), dtype=m.dtype)
    g = g.at[2, 3].set(polar_inertia).at[3, 2].set(-polar_inertia)
    return m, g


def disk_inertia_from_geometry(width, outer_diameter, inner_diameter, density):
    """(m [kg], I_d [kg m^2], I_p [kg m^2]) of a hollow cylindrical disk:
    m = rho pi (D^2 - d^2) w / 4, I_p = m (D^2 + d^2) / 8, I_d = I_p / 2 + m w^2 / 12."""
    mass = density * jnp.pi * (outer_diameter**2 - inner_diameter**2) * width / 4.0
    polar = mass * (outer_diameter**2 + inner_diameter**2) / 8.0
    return mass, polar / 2.0 + mass * width**2 / 12.0, polar


__all__ = [
    "DOF_PER_NODE",
    "NODE_DOF_NAMES",
    "ShaftElement",
    "disk_inertia_from_geometry",
    "disk_matrices",
    "planar_matrices",
    "section_area",
    "section_inertia",
    "shear_coefficient",
]
