/* tf: temporal filtering of photon-map estimates across frames (thesis
 * sec. 3.7).
 *
 * Contract: pure functions over the estimates L(x, j) of one point x in the
 * frames j = -m..k around the current one (m <= M and k <= K: the window is
 * cut at the animation's ends).  Weights follow eq. 3.19 with
 * N = 2 max(M, K) + 1 from the window's maximum extents, so that they stay
 * symmetric when one side is cut (conventions.md); the variable window of
 * eq. 3.20 and the bilateral weights of eq. 3.21-3.23 are applied per point.
 * Filter types and bilateral forms are the cfg.h enums.
 */
#ifndef TF_H
#define TF_H

/* the filter shape f on [-1, 1]: simple 0.5, cone 1 - |x|, Gauss
 * sqrt(8/pi) exp(-8x^2), Epanechnikov 0.75 (1 - x^2) */
double tf_shape(int type, double x);

/* eq. 3.19: w[j + m] for j = -m..k, normalised to sum 1 */
void tf_weights(int type, int M, int K, int m, int k, double *w);

/* The filtered estimate (eq. 3.18) from L[j + m], j = -m..k (RGB).  The
 * window grows from the current frame in each direction while
 * |L_j - L_0| < alpha |L_0| (eq. 3.20, Euclidean norms) and stops at the
 * first frame that fails; with bilateral, the weights become
 * w_j g(d_j / d_max) renormalised, d_j = |L_j - L_0|, g = (1 - u)^2
 * (BILATERAL_SQUARED), 1 - u (eq. 3.21) or 1 - u^2 (eq. 3.23 as printed),
 * b_j = w_j when d_max = 0.  *used_m, *used_k get the window used (may be
 * NULL).  TEMPORAL_FILTER_NONE gives L_0. */
void tf_filter(int type, int M, int K, int m, int k, double alpha, int bilateral,
               int bilateral_weight, const double (*L)[3], double out[3], int *used_m,
               int *used_k);

/* the window of the options: M and K from temporal_filter_back/forward,
 * or (size - 1) / 2 each when those are -1 */
void tf_window(int size, int back, int forward, int *M, int *K);

#endif
