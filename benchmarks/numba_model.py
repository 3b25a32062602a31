"""The jaxrotor model as a numba-compiled scalar loop: the "compiled C" baseline on this CPU.

The same right-hand side as ``jaxrotor.model.machine.vector_field`` on ``machines.paper`` (Eq. 18,
both bearings with the same contact law solver — the dry Newton iteration, or the EHL law's per-run
table read by the same quintic Hermite interpolant —, the defect window as a dot product, the
pi-film closed forms), the same classic RK4 and time from the step index. The per-run constants
(Hertz constants, films, masses, defect geometry) come from ``jaxrotor.build_model``, so both
codes integrate one model. Benchmarks only (the ``bench`` extra): the library never imports it.
"""

from __future__ import annotations

import math

import numba as nb  # pyright: ignore[reportMissingImports]  (the bench extra)
import numpy as np

from jaxrotor.model.contact import EHL_TABLES, GUESS_XI

P = 0.067


def constants(p, speed: float) -> np.ndarray:
    """Flatten the paper's parameters ``p`` at ``speed`` [rad/s] into the float vector this
    module reads: the contact law and the defect's constants as jaxrotor builds them
    (jaxrotor.model.bearing.contact_law, jaxrotor.model.defects.defect_geometry), the masses and
    gravity of Eq. 18."""
    from jaxrotor.model import bearing as brg
    from jaxrotor.model import defects

    b, d, r, s = p.bearing, p.defect, p.rotor, p.damper
    if p.extra_defects or d.kind != "inner" or d.bearing != "B":
        raise ValueError("the numba loop models one inner-race defect on bearing B")
    law, geom = brg.contact_law(b, speed), defects.defect_geometry(b, d)
    loc = {"none": 0, "A": 1, "B": 2}[s.location]
    n = b.n_balls
    phase = 2 * np.pi * np.arange(n) / n
    masses = [r.disk_mass, r.station_mass_a, r.station_mass_b]
    masses += [s.journal_mass] if loc else []
    inv_m = np.zeros(8)
    load = np.zeros(8)
    inv_m[: 2 * len(masses)] = np.repeat(1.0 / np.asarray(masses, float), 2)
    load[1 : 2 * len(masses) : 2] = -np.asarray(masses, float) * float(r.gravity)
    mass_eccentricity = float(r.disk_mass * r.unbalance_eccentricity)
    from jaxrotor.model.damper import force_coefficient
    from jaxrotor.model.raceways import cage_speed_ratio

    head = [
        float(speed),
        float(cage_speed_ratio(b)),
        float(b.initial_cage_angle),
        math.cos(float(d.initial_angle)),
        math.sin(float(d.initial_angle)),
        float(b.radial_clearance),
        float(law.inner_compliance),
        float(law.outer_compliance),
        float(law.centrifugal),
        float(law.seated_offset),
        float(law.inner_film),
        float(law.outer_film),
        1.0 if b.contact_law == "ehl" else 0.0,
        float(EHL_TABLES[b.ehl_table].halley_steps) if b.contact_law == "ehl" else 4.0,
        float(np.asarray(geom.half_width)),
        0.5 * float(b.ball_diameter),
        float(np.asarray(geom.window_radius)),
        float(np.asarray(geom.drop_inner)),
        float(min(float(np.asarray(geom.depth_cap)), 1e300)),
        1.0 if d.profile == "smooth" else 0.0,
        float(r.shaft_stiffness),
        float(r.disk_damping),
        float(r.station_damping),
        mass_eccentricity * float(speed) ** 2,
        float(force_coefficient(s) / s.radial_clearance),
        float(s.radial_clearance),
        float(s.retainer_stiffness),
        float(loc),
        float(n),
    ]
    table = np.asarray(law.guess_table)
    nodes = table.shape[0]
    return np.concatenate(
        [
            head,
            np.cos(phase),
            np.sin(phase),
            inv_m,
            load,
            [nodes, (GUESS_XI[1] - GUESS_XI[0]) / (nodes - 1)],
            table.ravel(),
        ]
    )


XI0 = GUESS_XI[0]


@nb.njit(cache=True, fastmath=False)
def _ball_load(approach, c):
    a_i, a_o, fc, seated, c_i, c_o, ehl, iters = (
        c[6],
        c[7],
        c[8],
        c[9],
        c[10],
        c[11],
        c[12],
        int(c[13]),
    )
    if ehl == 0.0:
        if approach <= 0.0:
            return 0.0
        y_max = approach / a_i
        rhs = approach + seated
        y = approach / (a_i + a_o)
        for _ in range(iters):
            z = (rhs - a_i * y) / a_o
            ry, rz = math.sqrt(y), math.sqrt(z)
            g = y * ry + fc - z * rz
            dg = max(1.5 * (ry + rz * a_i / a_o), 1e-300)
            y = min(max(y - g / dg, 0.0), y_max)
        return y * math.sqrt(y)
    # the tabulated inverse law (jaxrotor.model.bearing._film_guess): quintic Hermite in
    # asinh(delta/s)
    x = approach / max(c_i + c_o, 1e-300)
    xi = math.copysign(math.log(abs(x) + math.sqrt(x * x + 1.0)), x) if x != 0.0 else 0.0
    top = 45 + 2 * int(c[28])  # the table: node count, node step, then (ln Q, slope, curvature)
    u_node = (xi - XI0) / c[top + 1]
    kf = min(max(math.floor(u_node), 0.0), c[top] - 2.0)
    t = u_node - kf
    base = top + 2 + 3 * int(kf)
    w0, m0, k0, w1, m1, k1 = (
        c[base],
        c[base + 1],
        c[base + 2],
        c[base + 3],
        c[base + 4],
        c[base + 5],
    )
    u = min(max(t, 0.0), 1.0)
    u2 = u * u
    u3 = u2 * u
    v = 1.0 - u
    w = v * v * v * (
        (1.0 + 3.0 * u + 6.0 * u2) * w0 + u * (1.0 + 3.0 * u) * m0 + 0.5 * u2 * k0
    ) + u3 * ((10.0 - 15.0 * u + 6.0 * u2) * w1 + v * (-4.0 + 3.0 * u) * m1 + 0.5 * v * v * k1)
    if t < 0.0:
        w += m0 * t
    elif t > 1.0:
        w += m1 * (t - 1.0)
    for _ in range(iters):  # Halley steps in w = ln Q
        q = math.exp(w)
        s = q + fc
        log_s = math.log(s)
        r = q / s
        yi, yo = a_i * math.exp(w * (2.0 / 3.0)), a_o * math.exp(log_s * (2.0 / 3.0))
        hi, ho = c_i * math.exp(-P * w), c_o * math.exp(-P * log_s)
        g = yi + yo - seated - hi - ho - approach
        outer_1 = (2.0 / 3.0) * yo + P * ho
        dg = (2.0 / 3.0) * yi + P * hi + r * outer_1
        d2g = (
            (4.0 / 9.0) * yi
            - P * P * hi
            + r * (1.0 - r) * outer_1
            + r * r * ((4.0 / 9.0) * yo - P * P * ho)
        )
        step = 2.0 * g * dg / (2.0 * dg * dg - g * d2g)
        w = w - min(max(step, -4.0), 4.0)
    return math.exp(w)


@nb.njit(cache=True)
def _bearing(dx, dy, cc, sc, dcos, dsin, with_defect, c):
    n = int(c[28])
    base = 29
    fx = 0.0
    fy = 0.0
    for j in range(n):
        cp, sp = c[base + j], c[base + n + j]
        cj = cc * cp - sc * sp
        sj = sc * cp + cc * sp
        approach = dx * cj + dy * sj - c[5]
        if with_defect:
            cos_rel = cj * dcos + sj * dsin
            sin_rel = sj * dcos - cj * dsin
            chord = c[16] * abs(sin_rel)
            if cos_rel > 0.0 and chord < c[14]:
                if c[19] == 0.0:
                    approach -= c[17]
                else:
                    edge = c[14] - chord
                    rb = c[15]
                    approach -= min(rb - math.sqrt(rb * rb - edge * edge), c[18])
        q = _ball_load(approach, c)
        fx -= q * cj
        fy -= q * sj
    return fx, fy


@nb.njit(cache=True)
def _sfd(x, y, vx, vy, c):
    r2 = x * x + y * y
    if r2 == 0.0:
        nx, ny, e = 1.0, 0.0, 0.0
    else:
        e = math.sqrt(r2)
        nx, ny = x / e, y / e
    v_r = nx * vx + ny * vy
    v_t = nx * vy - ny * vx
    w2 = v_r * v_r + v_t * v_t
    if w2 == 0.0:
        s1, c1 = 0.0, -1.0
    else:
        sp = math.sqrt(w2)
        s1, c1 = v_r / sp, -v_t / sp
    eps = e / c[25]
    if eps >= 1.0:
        return math.nan, math.nan
    q2 = 1.0 - eps * eps
    q = math.sqrt(q2)
    d = 1.0 - (eps * c1) ** 2
    phi = math.pi + 2.0 * math.atan(eps * s1 / q)
    es = eps * s1 / (q2 * q2 * d * d)
    i1 = (1.0 + 2.0 * eps * eps) * phi / (2.0 * q2 * q2 * q) + es * (5.0 * d - 2.0 * s1 * s1)
    i2 = -2.0 * eps * c1**3 / (d * d)
    i3 = phi / (2.0 * q2 * q) + es * ((eps * eps - 3.0) * d + 2.0 * q2 + 2.0 * s1 * s1)
    f_r = -c[24] * (i1 * v_r + i2 * v_t)
    f_t = -c[24] * (i2 * v_r + i3 * v_t)
    return f_r * nx - f_t * ny, f_r * ny + f_t * nx


@nb.njit(cache=True)
def rhs(t, y, c, out):
    n = out.shape[0] // 2
    loc = int(c[27])
    nball = int(c[28])
    inv_m = c[29 + 2 * nball : 37 + 2 * nball]
    load = c[37 + 2 * nball : 45 + 2 * nball]
    cage = c[2] + c[1] * (c[0] * t)  # theta_0 + (omega_c/omega) * shaft angle
    shaft = c[0] * t
    cc, sc = math.cos(cage), math.sin(cage)
    ch, sh = math.cos(shaft), math.sin(shaft)
    dcos, dsin = ch * c[3] - sh * c[4], sh * c[3] + ch * c[4]
    jx = y[6] if loc != 0 else 0.0
    jy = y[7] if loc != 0 else 0.0
    ax, ay = y[2] - (jx if loc == 1 else 0.0), y[3] - (jy if loc == 1 else 0.0)
    bx, by = y[4] - (jx if loc == 2 else 0.0), y[5] - (jy if loc == 2 else 0.0)
    fax, fay = _bearing(ax, ay, cc, sc, dcos, dsin, False, c)
    fbx, fby = _bearing(bx, by, cc, sc, dcos, dsin, True, c)
    k, cd, co = c[20], c[21], c[22]
    v = y[n:]
    f = np.empty(n)
    f[0] = -cd * v[0] - k * (2 * y[0] - y[2] - y[4]) + c[23] * ch
    f[1] = -cd * v[1] - k * (2 * y[1] - y[3] - y[5]) + c[23] * sh
    f[2] = -co * v[2] - k * (y[2] - y[0]) + fax
    f[3] = -co * v[3] - k * (y[3] - y[1]) + fay
    f[4] = -co * v[4] - k * (y[4] - y[0]) + fbx
    f[5] = -co * v[5] - k * (y[5] - y[1]) + fby
    if loc != 0:
        sx, sy = _sfd(y[6], y[7], v[6], v[7], c)
        rx, ry = (fax, fay) if loc == 1 else (fbx, fby)
        f[6] = -c[26] * y[6] + sx - rx
        f[7] = -c[26] * y[7] + sy - ry
    for i in range(n):
        out[i] = v[i]
        out[n + i] = (f[i] + load[i]) * inv_m[i]


@nb.njit(cache=True)
def integrate(y0, c, first_step, n_steps, dt):
    """Classic RK4 from step index first_step; returns the final state."""
    m = y0.shape[0]
    y = y0.copy()
    k1, k2, k3, k4, tmp = np.empty(m), np.empty(m), np.empty(m), np.empty(m), np.empty(m)
    for i in range(n_steps):
        t = (first_step + i) * dt
        rhs(t, y, c, k1)
        for j in range(m):
            tmp[j] = y[j] + (dt * 0.5) * k1[j]
        rhs(t + 0.5 * dt, tmp, c, k2)
        for j in range(m):
            tmp[j] = y[j] + (dt * 0.5) * k2[j]
        rhs(t + 0.5 * dt, tmp, c, k3)
        for j in range(m):
            tmp[j] = y[j] + dt * k3[j]
        rhs(t + dt, tmp, c, k4)
        for j in range(m):
            y[j] = y[j] + dt * (k1[j] / 6.0 + k2[j] / 3.0 + k3[j] / 3.0 + k4[j] / 6.0)
    return y


@nb.njit(cache=True, parallel=True)
def integrate_batch(y0s, cs, n_steps, dt):
    """One trajectory per row, spread over the cores with prange."""
    out = np.empty_like(y0s)
    for b in nb.prange(y0s.shape[0]):
        out[b] = integrate(y0s[b], cs[b], 0, n_steps, dt)
    return out


def _ball_loads_numpy(approach, c):
    a_i, a_o, fc, seated, c_i, c_o, ehl, iters = (
        c[6],
        c[7],
        c[8],
        c[9],
        c[10],
        c[11],
        c[12],
        int(c[13]),
    )
    if ehl == 0.0:
        d = np.maximum(approach, 0.0)
        y = d / (a_i + a_o)
        for _ in range(iters):
            z = (d + seated - a_i * y) / a_o
            ry, rz = np.sqrt(y), np.sqrt(z)
            y = np.clip(
                y - (y * ry + fc - z * rz) / np.maximum(1.5 * (ry + rz * a_i / a_o), 1e-300),
                0.0,
                d / a_i,
            )
        return np.where(approach > 0.0, y * np.sqrt(y), 0.0)
    x = approach / max(c_i + c_o, 1e-300)
    xi = np.sign(x) * np.log(np.abs(x) + np.sqrt(x * x + 1.0))
    top = 45 + 2 * int(c[28])
    nodes = int(c[top])
    u_node = (xi - XI0) / c[top + 1]
    k = np.clip(np.floor(u_node), 0, nodes - 2)
    t = u_node - k
    table = c[top + 2 :].reshape(nodes, 3)
    lo, hi = table[k.astype(int)], table[k.astype(int) + 1]
    u = np.clip(t, 0.0, 1.0)
    v = 1.0 - u
    w = v**3 * (
        (1 + 3 * u + 6 * u**2) * lo[:, 0] + u * (1 + 3 * u) * lo[:, 1] + 0.5 * u**2 * lo[:, 2]
    ) + u**3 * (
        (10 - 15 * u + 6 * u**2) * hi[:, 0] + v * (-4 + 3 * u) * hi[:, 1] + 0.5 * v * v * hi[:, 2]
    )
    w = w + np.where(t < 0.0, lo[:, 1] * t, 0.0) + np.where(t > 1.0, hi[:, 1] * (t - 1.0), 0.0)
    for _ in range(iters):  # Halley steps in w = ln Q
        q = np.exp(w)
        s = q + fc
        log_s = np.log(s)
        r = q / s
        yi, yo = a_i * np.exp(w * (2.0 / 3.0)), a_o * np.exp(log_s * (2.0 / 3.0))
        hi, ho = c_i * np.exp(-P * w), c_o * np.exp(-P * log_s)
        g = yi + yo - seated - hi - ho - approach
        outer_1 = (2.0 / 3.0) * yo + P * ho
        dg = (2.0 / 3.0) * yi + P * hi + r * outer_1
        d2g = (
            (4.0 / 9.0) * yi
            - P * P * hi
            + r * (1.0 - r) * outer_1
            + r * r * ((4.0 / 9.0) * yo - P * P * ho)
        )
        w = w - np.clip(2.0 * g * dg / (2.0 * dg * dg - g * d2g), -4.0, 4.0)
    return np.exp(w)


def rhs_numpy(t, y, c):
    """The same right-hand side in numpy (vectorized over balls), for scipy.integrate.solve_ivp."""
    n = y.shape[0] // 2
    loc, nball = int(c[27]), int(c[28])
    cp, sp = c[29 : 29 + nball], c[29 + nball : 29 + 2 * nball]
    inv_m, load = c[29 + 2 * nball : 37 + 2 * nball], c[37 + 2 * nball : 45 + 2 * nball]
    cage, shaft = c[2] + c[1] * (c[0] * t), c[0] * t
    cc, sc, ch, sh = np.cos(cage), np.sin(cage), np.cos(shaft), np.sin(shaft)
    dcos, dsin = ch * c[3] - sh * c[4], sh * c[3] + ch * c[4]
    cj, sj = cc * cp - sc * sp, sc * cp + cc * sp
    j = y[6:8] if loc else np.zeros(2)
    rel_a = y[2:4] - (j if loc == 1 else 0.0)
    rel_b = y[4:6] - (j if loc == 2 else 0.0)
    qa = _ball_loads_numpy(rel_a[0] * cj + rel_a[1] * sj - c[5], c)
    chord = c[16] * np.abs(sj * dcos - cj * dsin)
    inside = ((cj * dcos + sj * dsin) > 0.0) & (chord < c[14])
    if c[19] == 0.0:
        depth = np.where(inside, c[17], 0.0)
    else:
        edge = np.where(inside, c[14] - chord, 0.0)
        depth = np.where(inside, np.minimum(c[15] - np.sqrt(c[15] ** 2 - edge**2), c[18]), 0.0)
    qb = _ball_loads_numpy(rel_b[0] * cj + rel_b[1] * sj - c[5] - depth, c)
    fa = np.array([-np.sum(qa * cj), -np.sum(qa * sj)])
    fb = np.array([-np.sum(qb * cj), -np.sum(qb * sj)])
    k, cd, co = c[20], c[21], c[22]
    v = y[n:]
    f = np.empty(n)
    f[0:2] = -cd * v[0:2] - k * (2 * y[0:2] - y[2:4] - y[4:6]) + c[23] * np.array([ch, sh])
    f[2:4] = -co * v[2:4] - k * (y[2:4] - y[0:2]) + fa
    f[4:6] = -co * v[4:6] - k * (y[4:6] - y[0:2]) + fb
    if loc:
        sx, sy = _sfd.py_func(y[6], y[7], v[6], v[7], c)  # pyright: ignore[reportFunctionMemberAccess]  (numba)
        f[6:8] = -c[26] * y[6:8] + np.array([sx, sy]) - (fa if loc == 1 else fb)
    return np.concatenate([v, (f + load[:n]) * inv_m[:n]])
