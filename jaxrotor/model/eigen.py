"""The linear algebra of a linearised system, M q'' + C q' + K q = F: the system itself
(:class:`LinearSystem`), its damped modes (:func:`modes`: eigenvalues, damping ratios, whirl,
the dominant coordinate, shapes), undamped frequencies and the logarithmic decrement. Nothing
here knows a machine: :mod:`jaxrotor.model.machine` linearises one into a :class:`LinearSystem`,
:mod:`jaxrotor.linear.modal` analyses systems with these.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

# |ellipticity| below this: the mode is called "planar" (no whirl direction)
PLANAR_ELLIPTICITY = 0.1


class LinearSystem(NamedTuple):
    """M q'' + (C + omega G) q' + K q = F about the static positions ``q0`` [m] at ``speed``
    [rad/s] (:func:`jaxrotor.model.machine.linearize`, :func:`jaxrotor.linear.modal.linearize`).

    ``mass`` [kg], ``damping`` C [N s/m] alone, ``stiffness`` [N/m] (n, n), ``coordinates``
    the names of q (:func:`jaxrotor.model.machine.coordinate_names`); ``gyroscopic`` G per rad/s of
    spin (None: none), ``basis`` T with a reduction (q = T q_r, the matrices T^T A T), and
    ``stiffness_range`` the element-wise (min, max) of K over the ball positions (the varying
    compliance; None without a ball bearing)."""

    mass: np.ndarray
    damping: np.ndarray
    stiffness: np.ndarray
    q0: np.ndarray
    speed: float
    coordinates: tuple[str, ...]
    gyroscopic: np.ndarray | None = None
    basis: np.ndarray | None = None
    stiffness_range: tuple[np.ndarray, np.ndarray] | None = None

    @property
    def total_damping(self) -> np.ndarray:
        """C + omega G [N s/m]: the damping matrix of the motion at the linearisation speed."""
        if self.gyroscopic is None:
            return self.damping
        return self.damping + self.speed * self.gyroscopic


class Modes(NamedTuple):
    """Oscillatory modes sorted by frequency, and the overdamped (real) eigenvalues.

    ``eigenvalues`` lambda = -zeta omega_n + i omega_d [1/s] (the one with Im > 0 of each pair);
    ``frequency_hz`` the damped natural frequency omega_d / 2 pi; ``natural_frequency_hz``
    |lambda| / 2 pi; ``damping_ratio`` -Re(lambda)/|lambda|; ``whirl`` "forward" (with the
    shaft, counter-clockwise in (x, y)), "backward" or "planar"; ``dominant`` the coordinate with
    the largest share of kinetic energy; ``shapes`` the eigenvectors (n, m), each scaled so that
    its largest entry is 1; ``overdamped`` the real eigenvalues [1/s]."""

    eigenvalues: np.ndarray
    frequency_hz: np.ndarray
    natural_frequency_hz: np.ndarray
    damping_ratio: np.ndarray
    whirl: tuple[str, ...]
    dominant: tuple[str, ...]
    shapes: np.ndarray
    overdamped: np.ndarray


def whirl_direction(ux: complex, uy: complex) -> str:
    """Whirl of the motion Re((ux, uy) e^{i w t}), w > 0: "forward" if counter-clockwise in (x, y)
    (the shaft's sense), "backward" if clockwise, "planar" if nearly a straight line.

    x = cos wt, y = sin wt (forward) is (ux, uy) = (1, -i): ellipticity
    -2 Im(conj(ux) uy) / (|ux|^2 + |uy|^2) = +1."""
    norm = abs(ux) ** 2 + abs(uy) ** 2
    if norm == 0:
        return "planar"
    ellipticity = -2.0 * (np.conj(ux) * uy).imag / norm
    if ellipticity > PLANAR_ELLIPTICITY:
        return "forward"
    if ellipticity < -PLANAR_ELLIPTICITY:
        return "backward"
    return "planar"


def modes(mass, damping, stiffness, coordinates: Sequence[str] | None = None) -> Modes:
    """Damped modes of M q'' + C q' + K q = 0 (any n; C may hold gyroscopic terms).

    Coordinates come in (x, y) pairs of one mass each for the whirl directions; ``coordinates``
    names them (default q0, q1, ...)."""
    m, c, k = (np.asarray(a, dtype=float) for a in (mass, damping, stiffness))
    n = m.shape[0]
    names = tuple(coordinates) if coordinates is not None else tuple(f"q{i}" for i in range(n))
    inv_m = np.linalg.inv(m)
    a = np.block([[np.zeros((n, n)), np.eye(n)], [-inv_m @ k, -inv_m @ c]])
    lam, vec = np.linalg.eig(a)
    lam, vec = np.asarray(lam, complex), np.asarray(vec, complex)
    scale = max(float(np.max(np.abs(lam))), 1.0)
    oscillatory = np.imag(lam) > 1e-9 * scale
    real = np.abs(np.imag(lam)) <= 1e-9 * scale
    order = np.argsort(np.imag(lam)[oscillatory])
    lam_o, vec_o = lam[oscillatory][order], vec[:n, oscillatory][:, order]
    shapes = vec_o / vec_o[np.argmax(np.abs(vec_o), axis=0), np.arange(vec_o.shape[1])]
    energy = np.diag(m)[:, None] * np.abs(shapes) ** 2
    dominant = tuple(names[i] for i in np.argmax(energy, axis=0))
    whirl = []
    for j in range(shapes.shape[1]):
        i = int(np.argmax(energy[:, j])) // 2 * 2  # the (x, y) pair of the dominant mass
        whirl.append(whirl_direction(shapes[i, j], shapes[i + 1, j]) if i + 1 < n else "planar")
    absl = np.abs(lam_o)
    return Modes(
        eigenvalues=lam_o,
        frequency_hz=np.imag(lam_o) / (2 * np.pi),
        natural_frequency_hz=absl / (2 * np.pi),
        damping_ratio=-np.real(lam_o) / absl,
        whirl=tuple(whirl),
        dominant=dominant,
        shapes=shapes,
        overdamped=np.sort(np.real(lam[real])),
    )


def undamped_frequencies(mass, stiffness) -> np.ndarray:
    """Undamped natural frequencies [Hz] of M q'' + K q = 0 (K symmetrised), ascending."""
    m, k = np.asarray(mass, dtype=float), np.asarray(stiffness, dtype=float)
    w2 = np.linalg.eigvals(np.linalg.solve(m, 0.5 * (k + k.T)))
    return np.sort(np.sqrt(np.maximum(w2.real, 0.0))) / (2 * np.pi)


def leading_coordinates(mass, shape, names, share: float = 0.9) -> str:
    """The coordinates that lead a mode: the dominant one, or, where others carry at least
    ``share`` of its kinetic energy, all of them with their relative phase ('station_a_x =
    station_b_x, anti-phase'), so that a tie is not read as one coordinate."""
    energy = np.diag(np.asarray(mass, dtype=float)) * np.abs(shape) ** 2
    top = int(np.argmax(energy))
    near = [i for i in np.argsort(-energy) if energy[i] >= share * energy[top]]
    if len(near) == 1:
        return names[top]
    words = " = ".join(names[i] for i in near)
    if len(near) == 2:
        phase = abs(np.degrees(np.angle(shape[near[1]] / shape[near[0]])))
        words += ", anti-phase" if phase > 135 else ", in phase" if phase < 45 else ""
    return words


def log_decrement(damping_ratio):
    """Logarithmic decrement delta = 2 pi zeta / sqrt(1 - zeta^2) of an underdamped mode."""
    z = np.asarray(damping_ratio, dtype=float)
    return 2 * np.pi * z / np.sqrt(np.maximum(1 - z * z, 1e-300))


__all__ = [
    "PLANAR_ELLIPTICITY",
    "LinearSystem",
    "Modes",
    "leading_coordinates",
    "log_decrement",
    "modes",
    "undamped_frequencies",
    "whirl_direction",
]
