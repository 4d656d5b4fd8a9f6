/* kernel_bias: the measured bias of the photon-map kernels (thesis sec.
 * 3.6), for doc/kernels.md.  `make kernel-bias` builds and runs it.
 *
 * Photons of power 1 are scattered over the square [0,10]^2 with a uniform
 * density or a linear gradient rho(x) = rho0 (1 + x/10); the irradiance
 * estimate (pm_irradiance) at query points is compared with the true
 * density there, averaged over 40 maps x 50 points: in the middle of the
 * square, and 0.15 from its left edge (where the disc of k photons reaches
 * past the edge).  The farthest photon sets the radius and is not counted
 * (src/transport/pm.h); the last column counts it, for comparison. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "pm.h"

static double rnd(unsigned long long *s)
{
    *s ^= *s << 13;
    *s ^= *s >> 7;
    *s ^= *s << 17;
    return (double)(*s >> 11) / 9007199254740992.0;
}

int main(void)
{
    static const char *names[] = {"simple", "cone", "Gauss", "Epanechnikov"};
    unsigned long long s = 12345;
    int field, where, kk, kern;
    const int N = 20000, maps = 40, queries = 50;
    pm_found *f = malloc(sizeof *f * 400);
    printf("| density | query | k | simple | cone | Gauss | Epanechnikov | simple, k-th counted |\n"
           "|---|---|---|---|---|---|---|---|\n");
    for (field = 0; field < 2; field++)
        for (where = 0; where < 2; where++)
            for (kk = 0; kk < 2; kk++) {
                int k = kk ? 300 : 50, m, q;
                double bias[5] = {0, 0, 0, 0, 0};
                for (m = 0; m < maps; m++) {
                    pm_map map;
                    int i;
                    pm_init(&map);
                    for (i = 0; i < N; i++) {
                        double u = rnd(&s), x;
                        double p[3], pw[3] = {1, 1, 1}, d[3] = {0, 0, 1};
                        /* inverse CDF of 1 + x/10 on [0, 10]: x^2/20 + x = 15 u */
                        x = field ? -10 + sqrt(100 + 300 * u) : 10 * u;
                        p[0] = x;
                        p[1] = 10 * rnd(&s);
                        p[2] = 0;
                        pm_store(&map, p, pw, d, d);
                    }
                    pm_balance(&map);
                    for (q = 0; q < queries; q++) {
                        double x[3] = {where ? 0.15 : 3 + 4 * rnd(&s), 3 + 4 * rnd(&s), 0};
                        double n[3] = {0, 0, 1}, E[3], r2, truth, all = 0;
                        int c, j;
                        truth = field ? N / 150.0 * (1 + x[0] / 10) : N / 100.0;
                        for (kern = 0; kern < 4; kern++) {
                            pm_irradiance(&map, x, n, 0.9, k, HUGE_VAL, kern, f, E, NULL);
                            bias[kern] += E[0] / truth - 1;
                        }
                        c = pm_locate(&map, x, n, 0.9, k, HUGE_VAL, f, &r2);
                        for (j = 0; j < c; j++)
                            all += 1.0 / (3.14159265358979 * r2);
                        bias[4] += all / truth - 1;
                    }
                    pm_release(&map);
                }
                printf("| %s | %s | %d |", field ? "linear gradient" : "uniform",
                       where ? "0.15 from an edge" : "middle", k);
                for (kern = 0; kern < 5; kern++)
                    printf(" %+.2f%% |", 100 * bias[kern] / (maps * queries));
                printf("\n");
            }
    (void)names;
    free(f);
    return 0;
}
