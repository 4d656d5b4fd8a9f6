/* The photon map's kd-tree against brute force: random, clustered and
 * duplicated point sets, k from 1 to more than the map holds, tiny and huge
 * search radii, the normal filter; the heap layout; direction compression. */
#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "photon.h"
#include "pm.h"
#include "util.h"

static double rnd(uint64_t *s)
{
    *s ^= *s << 13;
    *s ^= *s >> 7;
    *s ^= *s << 17;
    return (double)(*s >> 11) / 9007199254740992.0;
}

static int cmpf(const void *a, const void *b)
{
    float x = *(const float *)a, y = *(const float *)b;
    return x < y ? -1 : x > y;
}

/* squared distances the same way as the map computes them */
static float d2_of(const pm_photon *p, const double x[3])
{
    double dx = p->pos[0] - x[0], dy = p->pos[1] - x[1], dz = p->pos[2] - x[2];
    return (float)(dx * dx + dy * dy + dz * dz);
}

static void check_against_brute(pm_map *m, uint64_t *s, int k, double max_d2, int filter)
{
    size_t n = m->n, i;
    float *all = malloc(sizeof *all * (n + 1)), *got = malloc(sizeof *got * (size_t)(k + 1));
    pm_found *f = malloc(sizeof *f * (size_t)(k + 1));
    int q;
    for (q = 0; q < 50; q++) {
        double x[3], r2, nrm[3] = {0, 0, 1};
        int cnt, j, nb = 0;
        for (j = 0; j < 3; j++)
            x[j] = (rnd(s) - 0.25) * 12;
        cnt = pm_locate(m, x, filter ? nrm : NULL, 0.5, k, max_d2, f, &r2);
        for (i = 1; i <= n; i++) {
            float d2 = d2_of(&m->ph[i], x);
            double pn[3];
            pm_normal(m, &m->ph[i], pn);
            if (d2 < max_d2 && (!filter || pn[2] >= 0.5))
                all[nb++] = d2;
        }
        qsort(all, (size_t)nb, sizeof *all, cmpf);
        ck_assert_int_eq(cnt, nb < k ? nb : k);
        for (j = 0; j < cnt; j++)
            got[j] = f[j].d2;
        qsort(got, (size_t)cnt, sizeof *got, cmpf);
        /* the same distances (ties may pick other photons) */
        for (j = 0; j < cnt; j++)
            ck_assert_msg(got[j] == all[j], "k=%d rank %d: %g vs %g", k, j, got[j], all[j]);
        ck_assert(cnt == 0 ? r2 == 0 : r2 == got[cnt - 1]);
        /* the heap property of the result */
        for (j = 1; j < cnt; j++)
            ck_assert_double_ge(f[(j - 1) / 2].d2, f[j].d2);
    }
    free(all);
    free(got);
    free(f);
}

static void fill(pm_map *m, size_t n, int kind, uint64_t *s)
{
    size_t i;
    pm_init(m);
    for (i = 0; i < n; i++) {
        double p[3], pw[3] = {1, 2, 3}, d[3] = {0, 0, 1}, nr[3];
        double a = 2 * 3.141592653589793 * rnd(s), z = 2 * rnd(s) - 1;
        int j;
        for (j = 0; j < 3; j++)
            p[j] = rnd(s) * 10;
        if (kind == 1) { /* clustered: a few tight blobs */
            double c = (double)(i % 5);
            for (j = 0; j < 3; j++)
                p[j] = c + 0.01 * rnd(s);
        } else if (kind == 2) { /* many exact duplicates: ties */
            for (j = 0; j < 3; j++)
                p[j] = (double)((i / 7) % 4);
        } else if (kind == 3) { /* all on a plane */
            p[2] = 1;
        }
        nr[0] = sqrt(1 - z * z) * cos(a);
        nr[1] = sqrt(1 - z * z) * sin(a);
        nr[2] = z;
        ck_assert_int_eq(pm_store(m, p, pw, d, nr), 0);
    }
    ck_assert_int_eq(pm_balance(m), 0);
}

START_TEST(search_matches_brute_force)
{
    static const size_t sizes[] = {0, 1, 2, 3, 7, 8, 9, 100, 1000, 20000};
    static const int ks[] = {1, 2, 50, 300};
    uint64_t s = 0x1234567;
    unsigned a, b;
    int kind;
    for (kind = 0; kind < 4; kind++)
        for (a = 0; a < sizeof sizes / sizeof sizes[0]; a++) {
            pm_map m;
            fill(&m, sizes[a], kind, &s);
            for (b = 0; b < sizeof ks / sizeof ks[0]; b++) {
                check_against_brute(&m, &s, ks[b], HUGE_VAL, 0);
                check_against_brute(&m, &s, ks[b], 4.0, 0);  /* max_search_dist 2 */
                check_against_brute(&m, &s, ks[b], 1e-6, 0); /* tiny */
                check_against_brute(&m, &s, ks[b], HUGE_VAL, 1);
            }
            pm_release(&m);
        }
}
END_TEST

START_TEST(heap_is_a_kd_tree)
{
    pm_map m;
    uint64_t s = 77;
    size_t i, n = 5000;
    fill(&m, n, 0, &s);
    ck_assert_uint_le(sizeof(pm_photon), 28);
    for (i = 1; i <= n; i++) {
        /* every node of the left subtree lies at or below the split, the
         * right at or above (walk each node's ancestors) */
        size_t c = i;
        while (c > 1) {
            size_t p = c / 2;
            int ax = m.axis[p];
            size_t child = c;
            (void)child;
            if (c % 2 == 0)
                ck_assert_double_le(m.ph[i].pos[ax], m.ph[p].pos[ax]);
            else
                ck_assert_double_ge(m.ph[i].pos[ax], m.ph[p].pos[ax]);
            c = p;
        }
    }
    pm_release(&m);
}
END_TEST

START_TEST(direction_compression)
{
    pm_map m;
    uint64_t s = 5;
    int i;
    pm_init(&m);
    for (i = 0; i < 2000; i++) {
        double z = 2 * rnd(&s) - 1, a = 2 * 3.141592653589793 * rnd(&s);
        double d[3] = {sqrt(1 - z * z) * cos(a), sqrt(1 - z * z) * sin(a), z}, p[3] = {0, 0, 0},
               e[3];
        ck_assert_int_eq(pm_store(&m, p, p, d, d), 0);
        pm_direction(&m, &m.ph[m.n], e);
        /* 256 x 256 bins: within about 1.5 degrees (more near the poles in
         * phi, but phi matters little there) */
        ck_assert_msg(d[0] * e[0] + d[1] * e[1] + d[2] * e[2] >
                          cos(1.6 * 3.141592653589793 / 180),
                      "direction %d", i);
    }
    pm_release(&m);
}
END_TEST

START_TEST(kernels_integrate_to_one)
{
    int kern, i;
    for (kern = 0; kern < 4; kern++) {
        /* midpoint rule over the disc of radius 2 in rings */
        double sum = 0, r = 2;
        int n = 200000;
        for (i = 0; i < n; i++) {
            double d = (i + 0.5) * r / n;
            sum += pm_kernel(kern, d * d, r * r) * 2 * 3.141592653589793 * d * (r / n);
        }
        ck_assert_msg(fabs(sum - 1) < 1e-6, "kernel %d integrates to %.9f", kern, sum);
        ck_assert_double_eq(pm_kernel(kern, 4.01, 4), 0);
    }
}
END_TEST

START_TEST(uniform_density_same_under_every_kernel)
{
    /* photons of power 1 scattered uniformly over the square [0,10]^2:
     * density 0.01 * N per unit area.  Each kernel's estimate, averaged
     * over independent maps and query points, must be that density within
     * four standard errors, for k = 10 and k = 100 */
    uint64_t s = 99991;
    int kern, trial, kk;
    static const int ks[] = {10, 100};
    for (kk = 0; kk < 2; kk++) {
        int k = ks[kk];
        double sum[4] = {0, 0, 0, 0}, sum2[4] = {0, 0, 0, 0};
        int trials = 60, q, nq = 40;
        size_t N = 20000;
        double want = N / 100.0;
        pm_found *f = malloc(sizeof *f * (size_t)k);
        for (trial = 0; trial < trials; trial++) {
            pm_map m;
            size_t i;
            pm_init(&m);
            for (i = 0; i < N; i++) {
                double p[3] = {rnd(&s) * 10, rnd(&s) * 10, 0}, pw[3] = {1, 1, 1},
                       d[3] = {0, 0, 1};
                ck_assert_int_eq(pm_store(&m, p, pw, d, d), 0);
            }
            ck_assert_int_eq(pm_balance(&m), 0);
            for (q = 0; q < nq; q++) {
                double x[3] = {3 + 4 * rnd(&s), 3 + 4 * rnd(&s), 0}, n[3] = {0, 0, 1}, E[3];
                for (kern = 0; kern < 4; kern++) {
                    ck_assert_int_eq(pm_irradiance(&m, x, n, 0.9, k, HUGE_VAL, kern, f, E, NULL),
                                     k - 1);
                    sum[kern] += E[0];
                    sum2[kern] += E[0] * E[0];
                }
            }
            pm_release(&m);
        }
        for (kern = 0; kern < 4; kern++) {
            double n = (double)trials * nq, mean = sum[kern] / n;
            double se = sqrt((sum2[kern] / n - mean * mean) / (n - 1));
            ck_assert_msg(fabs(mean - want) < 4 * se, "k=%d kernel %d: %g +- %g, want %g", k,
                          kern, mean, se, want);
        }
        free(f);
    }
}
END_TEST

START_TEST(variance_estimate_matches_spread_across_maps)
{
    /* independent maps of photons with powers in [0.5, 1.5] scattered
     * uniformly over [0,10]^2: the variance the estimate reports must match
     * the spread of the estimates themselves across maps, for every kernel,
     * and the uniform-density formula for equal powers (the check fails
     * with the squares left out or with the k-th photon counted) */
    uint64_t s = 4242;
    int kern, trial, q, equal;
    const int k = 50, trials = 200;
    const size_t N = 20000;
    static const double qx[4][2] = {{3, 3}, {3, 7}, {7, 3}, {7, 7}};
    pm_found *f = malloc(sizeof *f * (size_t)k);
    for (equal = 0; equal < 2; equal++) {
        double sum[4] = {0}, sum2[4] = {0}, vsum[4] = {0};
        for (trial = 0; trial < trials; trial++) {
            pm_map m;
            size_t i;
            pm_init(&m);
            for (i = 0; i < N; i++) {
                double p[3] = {rnd(&s) * 10, rnd(&s) * 10, 0}, d[3] = {0, 0, 1}, pw[3];
                pw[0] = pw[1] = pw[2] = equal ? 1 : 0.5 + rnd(&s);
                ck_assert_int_eq(pm_store(&m, p, pw, d, d), 0);
            }
            ck_assert_int_eq(pm_balance(&m), 0);
            for (q = 0; q < 4; q++) {
                double x[3] = {qx[q][0], qx[q][1], 0}, n[3] = {0, 0, 1}, E[3], v[3];
                for (kern = 0; kern < 4; kern++) {
                    pm_irradiance(&m, x, n, 0.9, k, HUGE_VAL, kern, f, E, v);
                    sum[kern] += E[0];
                    sum2[kern] += E[0] * E[0];
                    vsum[kern] += v[0];
                }
            }
            pm_release(&m);
        }
        for (kern = 0; kern < 4; kern++) {
            double n = trials * 4.0, mean = sum[kern] / n;
            double spread = (sum2[kern] / n - mean * mean) * n / (n - 1), est = vsum[kern] / n;
            ck_assert_msg(fabs(est / spread - 1) < 0.2, "kernel %d: reported %g, spread %g", kern,
                          est, spread);
            if (equal)
                ck_assert_msg(fabs(pm_relvar_uniform(kern, k) * mean * mean / spread - 1) < 0.2,
                              "kernel %d: uniform formula %g, spread %g", kern,
                              pm_relvar_uniform(kern, k) * mean * mean, spread);
        }
    }
    free(f);
}
END_TEST

/* issue 15: k = 2^31 - 1 (estimate_photon_count's largest) needs no more
 * scratch than the map holds, and finds what it holds */
START_TEST(huge_k_capped_at_the_map)
{
    pm_map m;
    uint64_t s = 7;
    pm_found *f;
    double x[3] = {0, 0, 0}, r2;
    int i;
    pm_init(&m);
    ck_assert_int_eq(pm_k(&m, 2147483647), 1);
    for (i = 0; i < 20; i++) {
        double p[3] = {rnd(&s), rnd(&s), rnd(&s)}, pw[3] = {1, 1, 1}, d[3] = {0, 0, 1};
        ck_assert_int_eq(pm_store(&m, p, pw, d, d), 0);
    }
    ck_assert_int_eq(pm_balance(&m), 0);
    ck_assert_int_eq(pm_k(&m, 2147483647), 20);
    ck_assert_int_eq(pm_k(&m, 5), 5);
    ck_assert_int_eq(pm_k(&m, 0), 1);
    f = malloc(sizeof *f * (size_t)pm_k(&m, 2147483647)); /* 20 entries, not 2^31 */
    ck_assert_int_eq(pm_locate(&m, x, NULL, 0, 2147483647, 1e30, f, &r2), 20);
    free(f);
    pm_release(&m);
}
END_TEST

/* A map's count of emitted photons beyond a long is refused (fuzz_photon,
 * doc/fuzzing.md: 2^64 - 1 loaded as -1, reported as a negative count) */
START_TEST(photon_file_emitted_beyond_long_refused)
{
    photon_maps maps, back;
    uint64_t s = 5;
    err_ctx e;
    char path[256];
    int kind;
    memset(&maps, 0, sizeof maps);
    fill(&maps.global, 50, 0, &s);
    fill(&maps.caustic, 20, 0, &s);
    pm_init(&maps.irradiance);
    snprintf(path, sizeof path, "/tmp/r_pm_%d_emitted_0000.phm", (int)getpid());
    for (kind = 0; kind < 3; kind++) {
        /* photon_save writes the count as a u64: -1 is 2^64 - 1 */
        maps.emitted_global = kind == 1 ? -1 : 1000;
        maps.emitted_caustic = kind == 2 ? LONG_MIN : 400;
        err_init(&e, NULL, NULL);
        ck_assert_int_eq(photon_save(path, &maps, 0, RM_MONTE_CARLO_FAST, 0x5e771465ull, &e), 0);
        if (kind == 0) {
            ck_assert_msg(photon_load(path, &back, 0, RM_MONTE_CARLO_FAST, 0x5e771465ull, &e) ==
                              0,
                          "%s", e.msg);
            ck_assert(back.emitted_global == 1000 && back.emitted_caustic == 400);
            photon_release(&back);
            continue;
        }
        ck_assert_int_eq(photon_load(path, &back, 0, RM_MONTE_CARLO_FAST, 0x5e771465ull, &e), -1);
        ck_assert_msg(strstr(e.msg, kind == 1 ? "18446744073709551615 photons emitted"
                                              : "9223372036854775808 photons emitted"),
                      "%s", e.msg);
    }
    unlink(path);
    photon_release(&maps);
}
END_TEST

/* Photons so far apart that their squared distances overflow the float the
 * search keeps (fuzz_photon, doc/fuzzing.md: a loaded map queried far from
 * its photons): every kernel is 0 at an infinite radius, and the estimate
 * 0, not NaN (inf / inf in three of the four kernels) */
START_TEST(infinite_radius_estimates_zero)
{
    pm_map m;
    double x[3] = {0, 0, 0}, n[3] = {0, 0, 1}, E[3], var[3];
    pm_found f[8];
    int i, kernel;
    pm_init(&m);
    for (i = 0; i < 8; i++) {
        double p[3] = {i % 2 ? 3e19 : -3e19, 1e19 * i, 0}, pw[3] = {1, 2, 3}, d[3] = {0, 0, 1};
        ck_assert_int_eq(pm_store(&m, p, pw, d, n), 0);
    }
    ck_assert_int_eq(pm_balance(&m), 0);
    for (kernel = PM_KERNEL_SIMPLE; kernel <= PM_KERNEL_EPANECHNIKOV; kernel++) {
        ck_assert_msg(pm_kernel(kernel, HUGE_VAL, HUGE_VAL) == 0, "kernel %d", kernel);
        ck_assert_msg(pm_kernel(kernel, 1e300, HUGE_VAL) == 0, "kernel %d", kernel);
        pm_irradiance(&m, x, n, 0.5, 8, 1e60, kernel, f, E, var);
        for (i = 0; i < 3; i++)
            ck_assert_msg(E[i] == 0 && var[i] == 0, "kernel %d: E %g, variance %g", kernel, E[i],
                          var[i]);
    }
    pm_release(&m);
}
END_TEST

/* issue 22: a map whose count memory cannot hold fails at once (the
 * count's bytes overflowing a size_t too), and a balance asked to stop
 * stops, leaving the map as it was, which balances later all the same */
START_TEST(reserve_and_balance_until_stop)
{
    pm_map m;
    pm_photon *copy;
    volatile sig_atomic_t stop = 1;
    size_t n = 3 * PM_BALANCE_POLL, i;
    uint64_t s = 0x5eed;
    double x[3] = {5, 5, 5}, r2;
    pm_found f[10];
    pm_init(&m);
    ck_assert_int_eq(pm_reserve(&m, SIZE_MAX), -1);
    ck_assert_int_eq(pm_reserve(&m, SIZE_MAX / sizeof(pm_photon)), -1);
    ck_assert_ptr_null(m.ph);
    ck_assert_int_eq(pm_reserve(&m, n), 0);
    ck_assert_uint_eq(m.cap, n + 1);
    pm_release(&m);
    pm_init(&m);
    for (i = 0; i < n; i++) {
        double p[3] = {10 * rnd(&s), 10 * rnd(&s), 10 * rnd(&s)}, pw[3] = {1, 1, 1},
               d[3] = {0, 0, 1};
        ck_assert_int_eq(pm_store(&m, p, pw, d, d), 0);
    }
    copy = malloc(sizeof *copy * (n + 1));
    ck_assert_ptr_nonnull(copy);
    memcpy(copy, m.ph, sizeof *copy * (n + 1));
    ck_assert_int_eq(pm_balance_until(&m, &stop), -2);
    ck_assert_int_eq(m.balanced, 0);
    ck_assert_uint_eq(m.n, n);
    ck_assert_int_eq(memcmp(copy, m.ph, sizeof *copy * (n + 1)), 0);
    stop = 0;
    ck_assert_int_eq(pm_balance_until(&m, &stop), 0);
    ck_assert_int_eq(m.balanced, 1);
    ck_assert_int_eq(pm_locate(&m, x, NULL, 0, 10, 1e30, f, &r2), 10);
    free(copy);
    pm_release(&m);
}
END_TEST

/* A photon file whose heap is no kd-tree is refused (fuzz_photon's finding,
 * doc/fuzzing.md: a photon moved across a split by damage loaded, and the
 * searches missed it): an intact file loads as saved; the root's left
 * child moved just beyond the root's split, or photon 37 just across its
 * grandparent's (37 is the right child of 18, the left child of 9), is
 * refused naming the photon and the split. */
START_TEST(photon_file_with_a_damaged_tree_refused)
{
    photon_maps maps, back;
    uint64_t s = 99;
    err_ctx e;
    char path[256];
    size_t n = 200, i;
    int ax, round;
    memset(&maps, 0, sizeof maps);
    fill(&maps.global, n, 0, &s);
    pm_init(&maps.caustic);
    pm_init(&maps.irradiance);
    snprintf(path, sizeof path, "/tmp/r_pm_%d_photons_0000.phm", (int)getpid());
    err_init(&e, NULL, NULL);
    ck_assert_int_eq(photon_save(path, &maps, 0, RM_MONTE_CARLO_FAST, 0x5e771465ull, &e), 0);
    ck_assert_msg(photon_load(path, &back, 0, RM_MONTE_CARLO_FAST, 0x5e771465ull, &e) == 0, "%s",
                  e.msg);
    ck_assert_uint_eq(back.global.n, n);
    for (i = 1; i <= n; i++)
        ck_assert(!memcmp(back.global.ph[i].pos, maps.global.ph[i].pos, sizeof(float) * 3));
    photon_release(&back);
    for (round = 0; round < 2; round++) {
        pm_photon saved;
        size_t moved = round ? 37 : 2, above = round ? 9 : 1;
        char want[200];
        ax = maps.global.axis[above];
        saved = maps.global.ph[moved];
        maps.global.ph[moved].pos[ax] = nextafterf(maps.global.ph[above].pos[ax], HUGE_VALF);
        err_init(&e, NULL, NULL);
        ck_assert_int_eq(photon_save(path, &maps, 0, RM_MONTE_CARLO_FAST, 0x5e771465ull, &e), 0);
        ck_assert_int_eq(photon_load(path, &back, 0, RM_MONTE_CARLO_FAST, 0x5e771465ull, &e), -1);
        snprintf(want, sizeof want, "photon %zu lies on the wrong side of photon %zu's split",
                 moved, above);
        ck_assert_msg(!strncmp(e.msg, path, strlen(path)) && strstr(e.msg, want), "%s", e.msg);
        ck_assert_ptr_null(back.global.ph);
        maps.global.ph[moved] = saved;
    }
    unlink(path);
    photon_release(&maps);
}
END_TEST

Suite *suite_pm(void)
{
    Suite *s = suite_create("pm");
    TCase *t = tcase_create("pm");
    tcase_set_timeout(t, 300);
    tcase_add_test(t, search_matches_brute_force);
    tcase_add_test(t, huge_k_capped_at_the_map);
    tcase_add_test(t, heap_is_a_kd_tree);
    tcase_add_test(t, photon_file_with_a_damaged_tree_refused);
    tcase_add_test(t, infinite_radius_estimates_zero);
    tcase_add_test(t, photon_file_emitted_beyond_long_refused);
    tcase_add_test(t, direction_compression);
    tcase_add_test(t, kernels_integrate_to_one);
    tcase_add_test(t, uniform_density_same_under_every_kernel);
    tcase_add_test(t, variance_estimate_matches_spread_across_maps);
    tcase_add_test(t, reserve_and_balance_until_stop);
    suite_add_tcase(s, t);
    return s;
}
