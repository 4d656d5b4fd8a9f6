/* Monte Carlo building blocks (mc.h, the sampler): the Phong and cosine
 * samplers against their densities (chi-square), the sincos of a turn,
 * and the Sobol sampler's stratification. */
#include <math.h>
#include <png.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "bsdf.h"
#include "mc.h"
#include "pt.h"
#include "render.h"
#include "scene.h"
#include "shade.h"
#include "shading.h"
#include "tds_chunks.h"
#include "util.h"

START_TEST(phong_sampler_chi_square)
{
    static const double exps[] = {1, 2, 10, 64, 300, 1000, 10000};
    unsigned e;
    for (e = 0; e < sizeof exps / sizeof exps[0]; e++) {
        double ns = exps[e], amax = fmin(MX_PI / 2, 6 / sqrt(ns + 1)), chi = 0, chiphi = 0;
        enum { B = 40, N = 200000 };
        long bins[B + 1], phib[B];
        mx_vec3 axis = mx_norm(mx_v3(0.3, -0.5, 0.8)), t1, t2;
        rng_state r = rng_seed(11, (uint64_t)e, 0, 0);
        int i;
        memset(bins, 0, sizeof bins);
        memset(phib, 0, sizeof phib);
        mc_basis(axis, &t1, &t2);
        for (i = 0; i < N; i++) {
            mx_vec3 w = mc_phong(axis, ns, rng_uniform(&r), rng_uniform(&r));
            double a = acos(fmin(1, mx_dot(w, axis))), ph = atan2(mx_dot(w, t2), mx_dot(w, t1));
            int k = (int)(a / amax * B);
            ck_assert_double_eq_tol(mx_len(w), 1, 1e-12);
            bins[k < B ? k : B]++;
            k = (int)((ph + MX_PI) / (2 * MX_PI) * B);
            phib[k < B ? (k < 0 ? 0 : k) : B - 1]++;
            /* the density the estimator divides by is the same one */
            ck_assert_msg(fabs(mc_phong_pdf(axis, ns, w) -
                               (ns + 1) / (2 * MX_PI) * pow(cos(a), ns)) <=
                              1e-9 * (1 + mc_phong_pdf(axis, ns, w)),
                          "pdf %.17g vs %.17g", mc_phong_pdf(axis, ns, w),
                          (ns + 1) / (2 * MX_PI) * pow(cos(a), ns));
        }
        /* expected from the analytic density (ns+1)/(2 pi) cos^ns a:
         * P(a0 <= alpha < a1) = cos^(ns+1)(a0) - cos^(ns+1)(a1) */
        for (i = 0; i <= B; i++) {
            double a0 = amax * i / B, a1 = i < B ? amax * (i + 1) / B : MX_PI / 2;
            double p = pow(cos(a0), ns + 1) - pow(cos(a1), ns + 1), ex = p * N;
            if (ex < 5) /* too few to test: counted with the rest */
                continue;
            chi += (bins[i] - ex) * (bins[i] - ex) / ex;
        }
        for (i = 0; i < B; i++) {
            double ex = (double)N / B;
            chiphi += (phib[i] - ex) * (phib[i] - ex) / ex;
        }
        ck_assert_msg(chi < sh_chi2_critical(B), "n = %g: chi-square %g of alpha", ns, chi);
        ck_assert_msg(chiphi < sh_chi2_critical(B - 1), "n = %g: chi-square %g of phi", ns,
                      chiphi);
    }
}
END_TEST

START_TEST(sincos_turn_matches_libm)
{
    int i, k;
    for (i = 0; i <= 400000; i++) {
        double u0 = i / 400000.0;
        for (k = -1; k <= 1; k++) {
            double u = k < 0 ? nextafter(u0, 0) : k > 0 ? nextafter(u0, 1) : u0, s, c;
            if (u > 1)
                continue;
            mc_sincos_turn(u, &s, &c);
            ck_assert_msg(fabs(s - sin(2 * MX_PI * u)) < 1.5e-15 &&
                              fabs(c - cos(2 * MX_PI * u)) < 1.5e-15,
                          "u %.17g: %.17g %.17g", u, s, c);
        }
    }
}
END_TEST

START_TEST(cosine_sampler_chi_square)
{
    enum { B = 40, N = 200000 };
    long bins[B];
    double chi = 0;
    mx_vec3 n = mx_norm(mx_v3(-0.2, 0.9, 0.1));
    rng_state r = rng_seed(12, 0, 0, 0);
    int i;
    memset(bins, 0, sizeof bins);
    for (i = 0; i < N; i++) {
        double c = mx_dot(mc_cosine(n, rng_uniform(&r), rng_uniform(&r)), n);
        int k = (int)(c * c * B); /* p = cos/pi: cos^2 is uniform */
        ck_assert_double_ge(c, 0);
        bins[k < B ? k : B - 1]++;
    }
    for (i = 0; i < B; i++)
        chi += (bins[i] - (double)N / B) * (bins[i] - (double)N / B) / ((double)N / B);
    ck_assert_msg(chi < sh_chi2_critical(B - 1), "chi-square %g", chi);
}
END_TEST

/* rng.h's sampler: SAMPLER_SOBOL's first 2^m samples of every pixel and
 * dimension are a (0,m,2)-net (one point in every elementary interval of
 * area 2^-m, of every shape) and stratified in 1D; SAMPLER_INDEPENDENT is
 * rng_seed's stream */
START_TEST(sobol_sampler_stratifies)
{
    int px, dim, m, a, k;
    for (px = 0; px < 40; px++)
        for (dim = 0; dim < 12; dim++)
            for (m = 2; m <= 6; m += 2) {
                int n = 1 << m, cells[64], c1[64];
                double u[64][2];
                for (k = 0; k < n; k++) {
                    sampler smp;
                    double v;
                    sampler_start(&smp, SAMPLER_SOBOL, 7, 3, (uint64_t)px, (uint64_t)k);
                    sampler_2d(&smp, dim, &u[k][0], &u[k][1]);
                    v = sampler_1d(&smp, dim);
                    ck_assert(u[k][0] >= 0 && u[k][0] < 1 && u[k][1] >= 0 && u[k][1] < 1);
                    ck_assert(v >= 0 && v < 1);
                    c1[k] = (int)(v * n);
                }
                for (k = 0; k < n; k++)
                    cells[k] = 0;
                for (k = 0; k < n; k++)
                    cells[c1[k]]++;
                for (k = 0; k < n; k++)
                    ck_assert_int_eq(cells[k], 1);
                for (a = 0; a <= m; a++) { /* 2^a columns, 2^(m-a) rows */
                    for (k = 0; k < n; k++)
                        cells[k] = 0;
                    for (k = 0; k < n; k++)
                        cells[(int)(u[k][0] * (1 << a)) * (1 << (m - a)) +
                              (int)(u[k][1] * (1 << (m - a)))]++;
                    for (k = 0; k < n; k++)
                        ck_assert_msg(cells[k] == 1, "pixel %d dim %d n %d shape %d", px, dim, n,
                                      a);
                }
            }
    { /* each pixel and each dimension its own scramble: the first points of
       * pixels 0 and 1, and of dimensions 0 and 1, all differ */
        sampler a0, a1;
        double p0[2], p1[2], d1[2];
        sampler_start(&a0, SAMPLER_SOBOL, 7, 3, 0, 0);
        sampler_start(&a1, SAMPLER_SOBOL, 7, 3, 1, 0);
        sampler_2d(&a0, 0, &p0[0], &p0[1]);
        sampler_2d(&a1, 0, &p1[0], &p1[1]);
        sampler_2d(&a0, 1, &d1[0], &d1[1]);
        ck_assert(p0[0] != p1[0] && p0[1] != p1[1]);
        ck_assert(p0[0] != d1[0] && p0[1] != d1[1]);
        ck_assert(sampler_1d(&a0, 2) != sampler_1d(&a1, 2));
        ck_assert(sampler_1d(&a0, 2) != sampler_1d(&a0, 3));
    }
    {
        sampler smp;
        rng_state r = rng_seed(7, 3, 5, 2);
        double u1, u2;
        sampler_start(&smp, SAMPLER_INDEPENDENT, 7, 3, 5, 2);
        ck_assert(sampler_1d(&smp, 4) == rng_uniform(&r));
        sampler_2d(&smp, 9, &u1, &u2);
        ck_assert(u1 == rng_uniform(&r));
        ck_assert(u2 == rng_uniform(&r));
    }
}
END_TEST

Suite *suite_mc(void)
{
    Suite *s = suite_create("mc");
    TCase *t = tcase_create("mc");
    tcase_set_timeout(t, 120);
    tcase_add_test(t, phong_sampler_chi_square);
    tcase_add_test(t, cosine_sampler_chi_square);
    tcase_add_test(t, sincos_turn_matches_libm);
    tcase_add_test(t, sobol_sampler_stratifies);
    suite_add_tcase(s, t);
    return s;
}
