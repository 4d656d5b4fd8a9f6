/* tf: temporal filtering of photon-map estimates across frames (thesis
 * sec. 3.7).
 *
 * Contract: pure functions over the estimates L(x, j) of one point x in the
 * frames j = -m..k around the current one (m <= M and k <= K: the window is
 * cut at the animation's ends).  Weights follow eq. 3.19 with
 * N = 2 max(M, K) + 1 from the window's maximum extents, so that they stay
 * symmetric when one side is cut (doc/conventions.md); the variable window of
 * eq. 3.20 and the bilateral weights of eq. 3.21-3.23 are applied per point,
 * optionally telling change from noise by the estimates' own variances
 * (tf_params.noise).  Filter types and bilateral forms are the cfg.h enums.
 */
#ifndef TF_H
#define TF_H

/* the filter shape f on [-1, 1]: simple 0.5, cone 1 - |x|, Gauss
 * sqrt(8/pi) exp(-8x^2), Epanechnikov 0.75 (1 - x^2) */
double tf_shape(int type, double x);

/* eq. 3.19: w[j + m] for j = -m..k, normalised to sum 1 */
void tf_weights(int type, int M, int K, int m, int k, double *w);

/* What one filter does: the cfg options of sec. 3.7 */
typedef struct {
    int type;             /* TEMPORAL_FILTER_* */
    int M, K;             /* the window's largest extents back and forward */
    double alpha;         /* eq. 3.20 */
    int bilateral;        /* 1: the weights of sec. 3.7.3-3.7.4 */
    int bilateral_weight; /* BILATERAL_* */
    double noise;         /* z >= 0: differences up to z standard errors are noise [extension] */
} tf_params;

/* The filtered estimate (eq. 3.18) from L[j + m], j = -m..k (RGB).  The
 * window grows from the current frame in each direction while
 * |L_j - L_0| < alpha |L_0| (eq. 3.20, Euclidean norms) and stops at the
 * first frame that fails; with bilateral, the weights become
 * w_j g(d_j / d_max) renormalised, d_j = |L_j - L_0|, g = (1 - u)^2
 * (BILATERAL_SQUARED), 1 - u (eq. 3.21) or 1 - u^2 (eq. 3.23 as printed),
 * b_j = w_j when d_max = 0.
 * With noise z > 0 and var (var[j + m]: the variance of L_j summed over
 * the channels) the difference that photon noise alone explains,
 * z sqrt(var_j + var_0), is taken off d_j first, both in eq. 3.20 and in
 * the bilateral weights: per-frame estimates of a still point differ by
 * their noise, and measuring that noise as change would stop the window
 * and keep the current frame's noise (doc/temporal.md).  z = 0 or
 * var = NULL is the thesis exactly.
 * *used_m, *used_k get the window used (may be NULL).
 * TEMPORAL_FILTER_NONE gives L_0. */
void tf_filter(const tf_params *p, int m, int k, const double (*L)[3], const double *var,
               double out[3], int *used_m, int *used_k);

/* the window of the options: M and K from temporal_filter_back/forward,
 * or (size - 1) / 2 each when those are -1 */
void tf_window(int size, int back, int forward, int *M, int *K);

#endif
