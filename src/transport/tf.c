#include "tf.h"

#include <math.h>

#include "cfg.h"

#define TF_MAX                                                                                   \
    1001 /* frames a window may span: temporal_filter_size, back and forward are bounded so */

double tf_shape(int type, double x)
{
    switch (type) {
    case TEMPORAL_FILTER_CONE:
        return 1 - fabs(x);
    case TEMPORAL_FILTER_GAUSS:
        return sqrt(8 / 3.14159265358979323846) * exp(-8 * x * x);
    case TEMPORAL_FILTER_EPANECHNIKOV:
        return 0.75 * (1 - x * x); /* the thesis prints 0.75 (x+1)(x-1): same weights */
    default:
        return 0.5;
    }
}

void tf_weights(int type, int M, int K, int m, int k, double *w)
{
    int j, n = 2 * (M > K ? M : K) + 1;
    double sum = 0;
    for (j = -m; j <= k; j++) {
        w[j + m] = tf_shape(type, 2.0 * j / n) * (2.0 / n);
        sum += w[j + m];
    }
    for (j = -m; j <= k; j++)
        w[j + m] = sum > 0 ? w[j + m] / sum : 1.0 / (m + k + 1);
}

static double dist(const double a[3], const double b[3])
{
    double x = a[0] - b[0], y = a[1] - b[1], z = a[2] - b[2];
    return sqrt(x * x + y * y + z * z);
}

/* d_j less what noise explains (never below 0) */
static double excess(const double (*L)[3], const double *var, double z, int m, int j)
{
    double d = dist(L[m + j], L[m]);
    if (var && z > 0)
        d -= z * sqrt(var[m + j] + var[m]);
    return d > 0 ? d : 0;
}

/* eq. 3.20 for frame j: d_j < alpha |L_0| (+ z sigma); with z = 0 the
 * plain test, which fails at L_0 = 0 for every frame */
static int accept(const double (*L)[3], const double *var, double z, double lim, int m, int j)
{
    double d = excess(L, var, z, m, j);
    return d < lim || (d <= 0 && var && z > 0);
}

void tf_filter(const tf_params *p, int m, int k, const double (*L)[3], const double *var,
               double out[3], int *used_m, int *used_k)
{
    const double *l0 = L[m];
    double n0 = sqrt(l0[0] * l0[0] + l0[1] * l0[1] + l0[2] * l0[2]), w[TF_MAX], dmax = 0, sum = 0;
    double z = p->noise, lim = p->alpha * n0;
    int mm = 0, kk = 0, j, c;
    out[0] = l0[0];
    out[1] = l0[1];
    out[2] = l0[2];
    if (p->type == TEMPORAL_FILTER_NONE || m + k + 1 > TF_MAX) {
        if (used_m)
            *used_m = 0;
        if (used_k)
            *used_k = 0;
        return;
    }
    /* eq. 3.20, growing each way until a frame differs too much */
    while (mm < m && accept(L, var, z, lim, m, -mm - 1))
        mm++;
    while (kk < k && accept(L, var, z, lim, m, kk + 1))
        kk++;
    tf_weights(p->type, p->M, p->K, mm, kk, w);
    if (p->bilateral) {
        for (j = -mm; j <= kk; j++) {
            double d = excess(L, var, z, m, j);
            if (d > dmax)
                dmax = d;
        }
        if (dmax > 0) {
            for (j = -mm; j <= kk; j++) {
                double u = excess(L, var, z, m, j) / dmax, g;
                g = p->bilateral_weight == BILATERAL_LINEAR             ? 1 - u
                    : p->bilateral_weight == BILATERAL_ONE_MINUS_SQUARE ? 1 - u * u
                                                                        : (1 - u) * (1 - u);
                w[j + mm] *= g;
                sum += w[j + mm];
            }
            for (j = -mm; j <= kk; j++)
                w[j + mm] /= sum; /* sum > 0: the current frame has d = 0 */
        }
    }
    out[0] = out[1] = out[2] = 0;
    for (j = -mm; j <= kk; j++)
        for (c = 0; c < 3; c++)
            out[c] += w[j + mm] * L[m + j][c];
    if (used_m)
        *used_m = mm;
    if (used_k)
        *used_k = kk;
}

void tf_window(int size, int back, int forward, int *M, int *K)
{
    int half = (size - 1) / 2;
    *M = back >= 0 ? back : half;
    *K = forward >= 0 ? forward : half;
}
