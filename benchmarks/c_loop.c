/* The jaxrotor model as a hand-written C loop: the floor jaxrotor is measured against.
 *
 * The same right-hand side as benchmarks/numba_model.py (and jaxrotor.model.machine.vector_field on machines.paper): Eq. 18
 * with both bearings, the EHL load read from the per-run quintic Hermite table (or the dry Newton
 * iteration), the inner-race defect window as a dot product, the pi-film closed forms, classic
 * RK4 with time from the step index. It reads the same flat constants vector as numba_model.py
 * (built from jaxrotor.build_model), so both integrate one model.
 *
 * Built when the benchmark runs (benchmarks/c_loop.py: cc -O3 -march=native
 * -mprefer-vector-width=512 -fno-math-errno -ffinite-math-only -fno-signed-zeros
 * -fno-trapping-math -fopenmp). The ball loop is written for the vectoriser: the N balls of a
 * bearing are one loop with no branches (the defect's depth masked, the law's branches selects),
 * so that one bearing's 8 balls fill one AVX-512 register, the table reads are gathers and exp and
 * log are glibc's vector variants (libmvec, _ZGVeN8v_exp/_log). No reassociation: the arithmetic
 * keeps its order. The six angles of a step come from two sincos (cage, shaft) and angle
 * addition; constants are unpacked once per run; nothing is allocated in the step. Benchmarks
 * only: the library never uses it.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#define MAXB 32

/* glibc's vector variants of exp and log (libmvec): declared so that the vectoriser may call
 * them from the ball loop (glibc's own declarations need -ffast-math, which would reorder the
 * arithmetic and change the trajectory). */
__attribute__((simd("notinbranch"))) extern double exp(double);
__attribute__((simd("notinbranch"))) extern double log(double);

typedef struct {
  double speed, cage_ratio, cage0, dcos0, dsin0, mu, a_i, a_o, fc, seated, c_i, c_o;
  int ehl, iters;
  double half_width, rb, window_radius, drop, depth_cap;
  int smooth;
  double k, cd, co, unb, sfd_k, sfd_c, ka;
  int loc, n;
  double cp[MAXB], sp[MAXB], inv_m[8], load[8];
  int nodes;
  double step, xi0;
  const double *table; /* (ln Q, slope, curvature) per node */
} Model;

static void unpack(const double *c, double xi0, Model *m) {
  m->speed = c[0]; m->cage_ratio = c[1]; m->cage0 = c[2]; m->dcos0 = c[3]; m->dsin0 = c[4];
  m->mu = c[5]; m->a_i = c[6]; m->a_o = c[7]; m->fc = c[8]; m->seated = c[9];
  m->c_i = c[10]; m->c_o = c[11]; m->ehl = c[12] != 0.0; m->iters = (int)c[13];
  m->half_width = c[14]; m->rb = c[15]; m->window_radius = c[16]; m->drop = c[17];
  m->depth_cap = c[18]; m->smooth = c[19] != 0.0;
  m->k = c[20]; m->cd = c[21]; m->co = c[22]; m->unb = c[23]; m->sfd_k = c[24];
  m->sfd_c = c[25]; m->ka = c[26]; m->loc = (int)c[27]; m->n = (int)c[28];
  int n = m->n;
  for (int j = 0; j < n; j++) { m->cp[j] = c[29 + j]; m->sp[j] = c[29 + n + j]; }
  for (int i = 0; i < 8; i++) { m->inv_m[i] = c[29 + 2 * n + i]; m->load[i] = c[37 + 2 * n + i]; }
  int top = 45 + 2 * n;
  m->nodes = (int)c[top]; m->step = c[top + 1]; m->table = c + top + 2; m->xi0 = xi0;
}

/* Dry Hertz: Newton on the ball's inner-contact deflection (scalar; not the benchmark's law). */
static double dry_load(double approach, const Model *m) {
  if (approach <= 0.0) return 0.0;
  double y_max = approach / m->a_i, rhs = approach + m->seated, y = approach / (m->a_i + m->a_o);
  for (int it = 0; it < m->iters; it++) {
    double z = (rhs - m->a_i * y) / m->a_o, ry = sqrt(y), rz = sqrt(z);
    double g = y * ry + m->fc - z * rz, dg = fmax(1.5 * (ry + rz * m->a_i / m->a_o), 1e-300);
    y = fmin(fmax(y - g / dg, 0.0), y_max);
  }
  return y * sqrt(y);
}

/* One bearing's force [N] on its inner race; the ball loop vectorises (no branches: the
 * defect's depth is computed for every ball and masked, the law's branches are selects). */
static void bearing(double dx, double dy, double cc, double sc, double dcos, double dsin,
                    int with_defect, const Model *m, double *fx, double *fy) {
  const int n = m->n;
  double q[MAXB], cj[MAXB], sj[MAXB];
  const double inv_scale = 1.0 / fmax(m->c_i + m->c_o, 1e-300);
  const double defect_on = with_defect ? 1.0 : 0.0, smooth = m->smooth ? 1.0 : 0.0;
  const double ehl = m->ehl ? 1.0 : 0.0, top = (double)(m->nodes - 2);
  const double inv_step = 1.0 / m->step;
  const double *table = m->table;
#pragma omp simd
  for (int j = 0; j < n; j++) {
    double c = cc * m->cp[j] - sc * m->sp[j], s = sc * m->cp[j] + cc * m->sp[j];
    cj[j] = c;
    sj[j] = s;
    double approach = dx * c + dy * s - m->mu;
    double cos_rel = c * dcos + s * dsin, sin_rel = s * dcos - c * dsin;
    double chord = m->window_radius * fabs(sin_rel);
    double inside = (cos_rel > 0.0 && chord < m->half_width) ? defect_on : 0.0;
    double edge = fmax(m->half_width - chord, 0.0);
    double smooth_drop = fmin(m->rb - sqrt(fmax(m->rb * m->rb - edge * edge, 0.0)), m->depth_cap);
    approach -= inside * (smooth * smooth_drop + (1.0 - smooth) * m->drop);
    /* the tabulated inverse law: xi = asinh(delta / s), quintic Hermite in xi, then exp */
    double x = approach * inv_scale;
    double xi = copysign(log(fabs(x) + sqrt(x * x + 1.0)), x);
    double u_node = (xi - m->xi0) * inv_step;
    double kf = fmin(fmax(floor(u_node), 0.0), top);
    double t = u_node - kf;
    int b = 3 * (int)kf;
    double w0 = table[b], m0 = table[b + 1], k0 = table[b + 2];
    double w1 = table[b + 3], m1 = table[b + 4], k1 = table[b + 5];
    double u = fmin(fmax(t, 0.0), 1.0), u2 = u * u, u3 = u2 * u, v = 1.0 - u;
    double w = v * v * v * ((1.0 + 3.0 * u + 6.0 * u2) * w0 + u * (1.0 + 3.0 * u) * m0 +
                            0.5 * u2 * k0) +
               u3 * ((10.0 - 15.0 * u + 6.0 * u2) * w1 + v * (-4.0 + 3.0 * u) * m1 +
                     0.5 * v * v * k1);
    w += fmin(t, 0.0) * m0 + fmax(t - 1.0, 0.0) * m1; /* linear beyond the table */
    q[j] = ehl * exp(w) + (1.0 - ehl) * approach; /* dry: the approach, solved below */
  }
  if (!m->ehl)
    for (int j = 0; j < n; j++) q[j] = dry_load(q[j], m);
  double sx = 0.0, sy = 0.0;
#pragma omp simd reduction(+ : sx, sy)
  for (int j = 0; j < n; j++) {
    sx += q[j] * cj[j];
    sy += q[j] * sj[j];
  }
  *fx = -sx;
  *fy = -sy;
}

static void sfd(double x, double y, double vx, double vy, const Model *m, double *fx,
                double *fy) {
  double r2 = x * x + y * y, nx = 1.0, ny = 0.0, e = 0.0;
  if (r2 != 0.0) { e = sqrt(r2); nx = x / e; ny = y / e; }
  double v_r = nx * vx + ny * vy, v_t = nx * vy - ny * vx, w2 = v_r * v_r + v_t * v_t;
  double s1 = 0.0, c1 = -1.0;
  if (w2 != 0.0) { double sp = sqrt(w2); s1 = v_r / sp; c1 = -v_t / sp; }
  double eps = e / m->sfd_c;
  if (eps >= 1.0) { *fx = NAN; *fy = NAN; return; }
  double q2 = 1.0 - eps * eps, q = sqrt(q2), d = 1.0 - (eps * c1) * (eps * c1);
  double phi = M_PI + 2.0 * atan(eps * s1 / q), es = eps * s1 / (q2 * q2 * d * d);
  double i1 = (1.0 + 2.0 * eps * eps) * phi / (2.0 * q2 * q2 * q) + es * (5.0 * d - 2.0 * s1 * s1);
  double i2 = -2.0 * eps * c1 * c1 * c1 / (d * d);
  double i3 = phi / (2.0 * q2 * q) + es * ((eps * eps - 3.0) * d + 2.0 * q2 + 2.0 * s1 * s1);
  double f_r = -m->sfd_k * (i1 * v_r + i2 * v_t), f_t = -m->sfd_k * (i2 * v_r + i3 * v_t);
  *fx = f_r * nx - f_t * ny; *fy = f_r * ny + f_t * nx;
}

static void rhs(double t, const double *y, const Model *m, int dim, double *out) {
  const int n = dim / 2;
  const double shaft = m->speed * t, cage = m->cage0 + m->cage_ratio * shaft;
  const double cc = cos(cage), sc = sin(cage), ch = cos(shaft), sh = sin(shaft);
  const double dcos = ch * m->dcos0 - sh * m->dsin0, dsin = sh * m->dcos0 + ch * m->dsin0;
  const double *v = y + n;
  double jx = m->loc ? y[6] : 0.0, jy = m->loc ? y[7] : 0.0;
  double ax = y[2] - (m->loc == 1 ? jx : 0.0), ay = y[3] - (m->loc == 1 ? jy : 0.0);
  double bx = y[4] - (m->loc == 2 ? jx : 0.0), by = y[5] - (m->loc == 2 ? jy : 0.0);
  double fax, fay, fbx, fby, f[8];
  bearing(ax, ay, cc, sc, dcos, dsin, 0, m, &fax, &fay);
  bearing(bx, by, cc, sc, dcos, dsin, 1, m, &fbx, &fby);
  f[0] = -m->cd * v[0] - m->k * (2 * y[0] - y[2] - y[4]) + m->unb * ch;
  f[1] = -m->cd * v[1] - m->k * (2 * y[1] - y[3] - y[5]) + m->unb * sh;
  f[2] = -m->co * v[2] - m->k * (y[2] - y[0]) + fax;
  f[3] = -m->co * v[3] - m->k * (y[3] - y[1]) + fay;
  f[4] = -m->co * v[4] - m->k * (y[4] - y[0]) + fbx;
  f[5] = -m->co * v[5] - m->k * (y[5] - y[1]) + fby;
  if (m->loc) {
    double sx, sy;
    sfd(y[6], y[7], v[6], v[7], m, &sx, &sy);
    double rx = m->loc == 1 ? fax : fbx, ry = m->loc == 1 ? fay : fby;
    f[6] = -m->ka * y[6] + sx - rx;
    f[7] = -m->ka * y[7] + sy - ry;
  }
  for (int i = 0; i < n; i++) { out[i] = v[i]; out[n + i] = (f[i] + m->load[i]) * m->inv_m[i]; }
}

static void integrate_model(double *y, const Model *m, int dim, long first, long steps,
                            double dt) {
  double k1[16], k2[16], k3[16], k4[16], tmp[16];
  for (long i = 0; i < steps; i++) {
    double t = (double)(first + i) * dt;
    rhs(t, y, m, dim, k1);
    for (int j = 0; j < dim; j++) tmp[j] = y[j] + (dt * 0.5) * k1[j];
    rhs(t + 0.5 * dt, tmp, m, dim, k2);
    for (int j = 0; j < dim; j++) tmp[j] = y[j] + (dt * 0.5) * k2[j];
    rhs(t + 0.5 * dt, tmp, m, dim, k3);
    for (int j = 0; j < dim; j++) tmp[j] = y[j] + dt * k3[j];
    rhs(t + dt, tmp, m, dim, k4);
    for (int j = 0; j < dim; j++)
      y[j] = y[j] + dt * (k1[j] / 6.0 + k2[j] / 3.0 + k3[j] / 3.0 + k4[j] / 6.0);
  }
}

/* y [dim] is advanced in place by n_steps RK4 steps from step index `first`. 0, or -1 if the
 * model is outside what this loop handles (more than MAXB balls, Halley steps). */
int integrate(double *y, const double *c, double xi0, int dim, long first, long steps,
              double dt) {
  Model m;
  unpack(c, xi0, &m);
  if (m.n > MAXB || (m.ehl && m.iters > 0) || dim > 16) return -1;
  integrate_model(y, &m, dim, first, steps, dt);
  return 0;
}

/* One trajectory per row (ys [batch, dim], cs [batch, clen]) over the OpenMP threads. */
int integrate_batch(double *ys, const double *cs, double xi0, int batch, int dim, int clen,
                    long steps, double dt) {
  int bad = 0;
#pragma omp parallel for schedule(static) reduction(| : bad)
  for (int b = 0; b < batch; b++) {
    Model m;
    unpack(cs + (long)b * clen, xi0, &m);
    if (m.n > MAXB || (m.ehl && m.iters > 0) || dim > 16) { bad |= 1; continue; }
    integrate_model(ys + (long)b * dim, &m, dim, 0, steps, dt);
  }
  return bad ? -1 : 0;
}
