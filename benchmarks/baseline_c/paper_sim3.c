/*
 * paper_sim3.c: the SIM(3) exponential and logarithm exactly as the paper prints them,
 * in plain C99 with libm -- the speed baseline for simlie's generated C kernel
 * (benchmarks/bench_baseline_c.py builds both with the same flags).
 *
 * exp: Rodrigues' formula (15) for e^Omega and Eq. (20) for V, with the paper's clauses
 *      1)-4) chosen by exact tests theta == 0, lam == 0 (no series: this is the printed
 *      formula, accurate only away from its removable singularities).
 * log: Section VI: alpha = det(alpha R)^(1/3), lam = log alpha, the principal rotation
 *      log (theta = acos((tr R - 1) / 2)), then u = V^-1 t by solving V u = t (Cramer).
 * V and V^-1: Eq. (20) and its inverse by the adjugate.
 *
 * Layout as simlie_sim3.h: row-major 4x4 (16 doubles) and 3x3 (9 doubles) matrices;
 * X = [[lam I + hat(w), u], [0, 0]].  No validation: the inputs are assumed valid.
 * This file is a baseline for timing, not part of simlie.
 */
#include <math.h>
#include <stddef.h>

/* The coefficients of V = a I + b Omega + c Omega^2, Eq. (20) and clauses 1)-3). */
static void paper_v_coefficients(double theta, double lam, double *a, double *b, double *c)
{
    if (theta == 0.0) {
        *a = lam == 0.0 ? 1.0 : (exp(lam) - 1.0) / lam;
        *b = 0.0;
        *c = 0.0;
        return;
    }
    double s = sin(theta), co = cos(theta), t2 = theta * theta;
    if (lam == 0.0) {
        *a = 1.0;
        *b = (1.0 - co) / t2;
        *c = (theta - s) / (t2 * theta);
        return;
    }
    double el = exp(lam), d = lam * lam + t2;
    *a = (el - 1.0) / lam;
    *b = (theta * (1.0 - el * co) + el * lam * s) / (theta * d);
    *c = (el - 1.0) / (lam * t2) - el * s / (theta * d) - lam * (el * co - 1.0) / (t2 * d);
}

/* m = a I + b hat(w) + c hat(w)^2, row major. */
static void paper_quadratic(const double w[3], double a, double b, double c, double m[9])
{
    double w0 = w[0], w1 = w[1], w2 = w[2];
    double sq[9] = {-(w1 * w1 + w2 * w2), w0 * w1, w0 * w2,
                    w0 * w1, -(w0 * w0 + w2 * w2), w1 * w2,
                    w0 * w2, w1 * w2, -(w0 * w0 + w1 * w1)};
    double hat[9] = {0.0, -w2, w1, w2, 0.0, -w0, -w1, w0, 0.0};
    for (int k = 0; k < 9; ++k)
        m[k] = b * hat[k] + c * sq[k];
    m[0] += a;
    m[4] += a;
    m[8] += a;
}

static void paper_v(const double w[3], double lam, double v[9])
{
    double theta = sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]), a, b, c;
    paper_v_coefficients(theta, lam, &a, &b, &c);
    paper_quadratic(w, a, b, c, v);
}

/* inv = m^-1 by the adjugate; returns the determinant. */
static double paper_inverse3(const double m[9], double inv[9])
{
    double c00 = m[4] * m[8] - m[5] * m[7], c01 = m[5] * m[6] - m[3] * m[8];
    double c02 = m[3] * m[7] - m[4] * m[6];
    double det = m[0] * c00 + m[1] * c01 + m[2] * c02, r = 1.0 / det;
    inv[0] = c00 * r;
    inv[1] = (m[2] * m[7] - m[1] * m[8]) * r;
    inv[2] = (m[1] * m[5] - m[2] * m[4]) * r;
    inv[3] = c01 * r;
    inv[4] = (m[0] * m[8] - m[2] * m[6]) * r;
    inv[5] = (m[2] * m[3] - m[0] * m[5]) * r;
    inv[6] = c02 * r;
    inv[7] = (m[1] * m[6] - m[0] * m[7]) * r;
    inv[8] = (m[0] * m[4] - m[1] * m[3]) * r;
    return det;
}

static void paper_exp(const double x[16], double out[16])
{
    double w[3] = {x[9], x[2], x[4]}, u[3] = {x[3], x[7], x[11]};
    double lam = (x[0] + x[5] + x[10]) / 3.0;
    double theta = sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
    double rb = 0.0, rc = 0.0;
    if (theta != 0.0) { /* Rodrigues (15) */
        rb = sin(theta) / theta;
        rc = (1.0 - cos(theta)) / (theta * theta);
    }
    double r[9], v[9], el = exp(lam);
    paper_quadratic(w, 1.0, rb, rc, r);
    paper_v(w, lam, v);
    for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j)
            out[4 * i + j] = el * r[3 * i + j];
        out[4 * i + 3] = v[3 * i] * u[0] + v[3 * i + 1] * u[1] + v[3 * i + 2] * u[2];
    }
    out[12] = out[13] = out[14] = 0.0;
    out[15] = 1.0;
}

static void paper_log(const double a[16], double out[16])
{
    double m[9], inv[9];
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j)
            m[3 * i + j] = a[4 * i + j];
    double det = paper_inverse3(m, inv);
    double alpha = cbrt(det), lam = log(alpha);
    double cos_theta = ((m[0] + m[4] + m[8]) / alpha - 1.0) / 2.0;
    cos_theta = cos_theta > 1.0 ? 1.0 : (cos_theta < -1.0 ? -1.0 : cos_theta);
    double theta = acos(cos_theta), k = 0.5 / alpha;
    if (theta != 0.0)
        k *= theta / sin(theta);
    double w[3] = {k * (m[7] - m[5]), k * (m[2] - m[6]), k * (m[3] - m[1])};
    double v[9], vi[9], t[3] = {a[3], a[7], a[11]};
    paper_v(w, lam, v);
    paper_inverse3(v, vi);
    for (int i = 0; i < 3; ++i) {
        out[4 * i + 3] = vi[3 * i] * t[0] + vi[3 * i + 1] * t[1] + vi[3 * i + 2] * t[2];
        out[5 * i] = lam;
    }
    out[1] = -w[2];
    out[2] = w[1];
    out[4] = w[2];
    out[6] = -w[0];
    out[8] = -w[1];
    out[9] = w[0];
    out[12] = out[13] = out[14] = out[15] = 0.0;
}

void paper_sim3_exp_batch(size_t n, const double *x, double *a)
{
    for (size_t k = 0; k < n; ++k)
        paper_exp(x + 16 * k, a + 16 * k);
}

void paper_sim3_log_batch(size_t n, const double *a, double *x)
{
    for (size_t k = 0; k < n; ++k)
        paper_log(a + 16 * k, x + 16 * k);
}

void paper_sim3_v_batch(size_t n, const double *w, const double *lam, double *v)
{
    for (size_t k = 0; k < n; ++k)
        paper_v(w + 3 * k, lam[k], v + 9 * k);
}

void paper_sim3_v_inv_batch(size_t n, const double *w, const double *lam, double *v_inv)
{
    double v[9];
    for (size_t k = 0; k < n; ++k) {
        paper_v(w + 3 * k, lam[k], v);
        paper_inverse3(v, v_inv + 9 * k);
    }
}
