/*
 * count_main.c: a driver for instruction counts (valgrind --tool=callgrind) of simlie's
 * C kernel and the printed-formula baseline on the same inputs as bench_baseline_c.py's
 * distribution (theta <= 3.5 rad, |lam| <= 2; log inputs exp of 0.85 theta), from a
 * fixed-seed generator.  benchmarks/callgrind_c.py builds it with each library and
 * reads the counts of the four batch functions.
 *
 *     count_main N
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "simlie_sim3.h"

void paper_sim3_exp_batch(size_t n, const double *x, double *a);
void paper_sim3_log_batch(size_t n, const double *a, double *x);
void paper_sim3_v_batch(size_t n, const double *w, const double *lam, double *v);
void paper_sim3_v_inv_batch(size_t n, const double *w, const double *lam, double *v_inv);

static unsigned long long state = 88172645463325252ULL;

/* Uniform on [0, 1) (xorshift64*). */
static double uniform(void)
{
    state ^= state >> 12;
    state ^= state << 25;
    state ^= state >> 27;
    return (double)((state * 2685821657736338717ULL) >> 11) * 0x1.0p-53;
}

/* Standard normal (Box-Muller). */
static double normal(void)
{
    const double r = sqrt(-2.0 * log(1.0 - uniform())), t = 6.283185307179586 * uniform();
    return r * cos(t);
}

static void hat(const double xi[7], double x[16])
{
    const double e[16] = {xi[6], -xi[5], xi[4],  xi[0], xi[5], xi[6], -xi[3], xi[1],
                          -xi[4], xi[3], xi[6], xi[2], 0,     0,     0,      0};
    int k;
    for (k = 0; k < 16; ++k) {
        x[k] = e[k];
    }
}

int main(int argc, char **argv)
{
    const size_t n = argc > 1 ? (size_t)strtoull(argv[1], NULL, 10) : 100000;
    double *x = malloc(n * 16 * sizeof *x), *a = malloc(n * 16 * sizeof *a);
    double *out = malloc(n * 16 * sizeof *out), *w = malloc(n * 3 * sizeof *w);
    double *lam = malloc(n * sizeof *lam), xi[7], xl[16];
    size_t i, bad;
    int k;
    for (i = 0; i < n; ++i) {
        double axis[3], norm, theta;
        for (k = 0; k < 3; ++k) {
            xi[k] = normal();
            axis[k] = normal();
        }
        norm = sqrt(axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]);
        theta = 3.5 * uniform();
        for (k = 0; k < 3; ++k) {
            xi[3 + k] = axis[k] / norm * theta;
            w[3 * i + k] = xi[3 + k];
        }
        xi[6] = lam[i] = 4.0 * uniform() - 2.0;
        hat(xi, x + 16 * i);
        for (k = 3; k < 6; ++k) {
            xi[k] *= 0.85;
        }
        hat(xi, xl);
        if (simlie_sim3_exp(xl, a + 16 * i, 1e-6) != SIMLIE_OK) {
            return 2;
        }
    }
    if (simlie_sim3_exp_batch(n, x, out, 1e-6, &bad) != SIMLIE_OK
        || simlie_sim3_log_batch(n, a, out, 1e-6, &bad) != SIMLIE_OK
        || simlie_sim3_v_batch(n, w, lam, out, &bad) != SIMLIE_OK
        || simlie_sim3_v_inv_batch(n, w, lam, out, &bad) != SIMLIE_OK) {
        return 1;
    }
    paper_sim3_exp_batch(n, x, out);
    paper_sim3_log_batch(n, a, out);
    paper_sim3_v_batch(n, w, lam, out);
    paper_sim3_v_inv_batch(n, w, lam, out);
    printf("%g\n", out[0]);
    return 0;
}
