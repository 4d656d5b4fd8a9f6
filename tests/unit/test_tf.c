/* Temporal filters (thesis sec. 3.7): weights that sum to 1 and stay
 * symmetric at the animation's ends, a static scene filtered into the mean
 * of its frames, a step change stopping the window (eq. 3.20), and the
 * bilateral forms. */
#include <math.h>
#include <string.h>

#include "cfg.h"
#include "tf.h"
#include "util.h"

/* tf_filter with the options spelled out, the thesis' test (noise 0) */
static void filt(int type, int M, int K, int m, int k, double alpha, int bilateral, int form,
                 const double (*L)[3], double out[3], int *um, int *uk)
{
    tf_params p;
    p.type = type;
    p.M = M;
    p.K = K;
    p.alpha = alpha;
    p.bilateral = bilateral;
    p.bilateral_weight = form;
    p.noise = 0;
    tf_filter(&p, m, k, L, NULL, out, um, uk);
}

START_TEST(weights)
{
    int type, M, K, m, k;
    double w[64];
    for (type = TEMPORAL_FILTER_SIMPLE; type <= TEMPORAL_FILTER_EPANECHNIKOV; type++)
        for (M = 0; M <= 5; M++)
            for (K = 0; K <= 5; K++)
                for (m = 0; m <= M; m++)
                    for (k = 0; k <= K; k++) {
                        double sum = 0;
                        int j, s = m < k ? m : k;
                        tf_weights(type, M, K, m, k, w);
                        for (j = 0; j <= m + k; j++) {
                            sum += w[j];
                            ck_assert_double_gt(w[j], 0);
                        }
                        ck_assert_double_eq_tol(sum, 1, 1e-12);
                        /* equal on [-min(m,k), min(m,k)] (sec. 3.7.1) */
                        for (j = 1; j <= s; j++)
                            ck_assert_double_eq_tol(w[m - j], w[m + j], 1e-15);
                    }
    /* by hand: cone, M = K = 2, N = 5: f(0) = 1, f(0.4) = 0.6, f(0.8) = 0.2 */
    tf_weights(TEMPORAL_FILTER_CONE, 2, 2, 2, 2, w);
    ck_assert_double_eq_tol(w[2], 1.0 / 2.6, 1e-15);
    ck_assert_double_eq_tol(w[1], 0.6 / 2.6, 1e-15);
    ck_assert_double_eq_tol(w[0], 0.2 / 2.6, 1e-15);
    /* at the start of the animation (m = 0) the window is cut, not reshaped */
    tf_weights(TEMPORAL_FILTER_CONE, 2, 2, 0, 2, w);
    ck_assert_double_eq_tol(w[0], 1.0 / 1.8, 1e-15);
    ck_assert_double_eq_tol(w[2], 0.2 / 1.8, 1e-15);
}
END_TEST

START_TEST(static_scene_is_the_mean)
{
    /* noisy estimates of an unchanging scene (within alpha): the simple
     * filter gives their mean */
    double L[7][3], out[3], mean[3] = {0, 0, 0};
    int j, c, um, uk;
    for (j = 0; j < 7; j++)
        for (c = 0; c < 3; c++) {
            L[j][c] = 1 + 0.05 * sin(3.0 * j + c);
            mean[c] += L[j][c] / 7;
        }
    filt(TEMPORAL_FILTER_SIMPLE, 3, 3, 3, 3, 0.33, 0, 0, (const double(*)[3])L, out, &um, &uk);
    ck_assert_int_eq(um, 3);
    ck_assert_int_eq(uk, 3);
    for (c = 0; c < 3; c++)
        ck_assert_double_eq_tol(out[c], mean[c], 1e-15);
    /* identical frames: every filter and bilateral form gives the value */
    for (j = 0; j < 7; j++)
        L[j][0] = L[j][1] = L[j][2] = 0.7;
    for (c = TEMPORAL_FILTER_SIMPLE; c <= TEMPORAL_FILTER_EPANECHNIKOV; c++) {
        filt(c, 3, 3, 3, 3, 0.33, 1, BILATERAL_SQUARED, (const double(*)[3])L, out, NULL, NULL);
        ck_assert_double_eq_tol(out[0], 0.7, 1e-15);
    }
}
END_TEST

START_TEST(step_change_stops_the_window)
{
    /* frames 2 and later twice as bright: |L_2 - L_0| = |L_0| > 0.33 |L_0| */
    double L[7][3], out[3];
    int j, um, uk;
    for (j = 0; j < 7; j++)
        L[j][0] = L[j][1] = L[j][2] = j - 3 >= 2 ? 2.0 : 1.0;
    filt(TEMPORAL_FILTER_CONE, 3, 3, 3, 3, 0.33, 0, 0, (const double(*)[3])L, out, &um, &uk);
    ck_assert_int_eq(um, 3);
    ck_assert_int_eq(uk, 1);
    ck_assert_double_eq_tol(out[0], 1.0, 1e-15); /* the bright frames are left out */
    /* a huge alpha lets them in (thesis Fig. 3.12 b) */
    filt(TEMPORAL_FILTER_CONE, 3, 3, 3, 3, 2.333, 0, 0, (const double(*)[3])L, out, &um, &uk);
    ck_assert_int_eq(uk, 3);
    ck_assert_double_gt(out[0], 1.0);
    /* none: the current frame alone */
    filt(TEMPORAL_FILTER_NONE, 3, 3, 3, 3, 0.33, 0, 0, (const double(*)[3])L, out, &um, &uk);
    ck_assert_int_eq(um, 0);
    ck_assert_int_eq(uk, 0);
    ck_assert_double_eq(out[0], 1.0);
}
END_TEST

START_TEST(bilateral_forms)
{
    /* L = 1, 1.1, 1.2 (j = -1, 0, 1): d = 0.1 sqrt(3) for both neighbours,
     * d_max the same: u = 1 there, so the linear and squared forms give
     * them weight 0; 1 - u^2 too.  With u = 1/2 for one of them the forms
     * differ as (1-u)^2 = 0.25 < 1-u = 0.5 < 1-u^2 = 0.75. */
    double L[3][3], out[3], w[3];
    int j;
    for (j = 0; j < 3; j++)
        L[j][0] = L[j][1] = L[j][2] = 1.0 + 0.1 * j;
    filt(TEMPORAL_FILTER_SIMPLE, 1, 1, 1, 1, 10, 1, BILATERAL_LINEAR, (const double(*)[3])L, out,
         NULL, NULL);
    ck_assert_double_eq_tol(out[0], 1.1, 1e-15);
    L[0][0] = L[0][1] = L[0][2] = 1.05; /* u = 1/2 on the left, 1 on the right */
    tf_weights(TEMPORAL_FILTER_SIMPLE, 1, 1, 1, 1, w);
    {
        static const int forms[3] = {BILATERAL_SQUARED, BILATERAL_LINEAR,
                                     BILATERAL_ONE_MINUS_SQUARE};
        static const double g[3] = {0.25, 0.5, 0.75};
        int f;
        for (f = 0; f < 3; f++) {
            double want = (w[0] * g[f] * 1.05 + w[1] * 1.1) / (w[0] * g[f] + w[1]);
            filt(TEMPORAL_FILTER_SIMPLE, 1, 1, 1, 1, 10, 1, forms[f], (const double(*)[3])L, out,
                 NULL, NULL);
            ck_assert_msg(fabs(out[0] - want) < 1e-14, "form %d: %.15g vs %.15g", f, out[0],
                          want);
        }
    }
}
END_TEST

START_TEST(window_from_options)
{
    int M, K;
    tf_window(7, -1, -1, &M, &K);
    ck_assert_int_eq(M, 3);
    ck_assert_int_eq(K, 3);
    tf_window(8, -1, -1, &M, &K);
    ck_assert_int_eq(M, 3);
    ck_assert_int_eq(K, 3);
    tf_window(7, 0, 5, &M, &K); /* the thesis' M = 0, K = 5 */
    ck_assert_int_eq(M, 0);
    ck_assert_int_eq(K, 5);
}
END_TEST

START_TEST(noise_aware_window)
{
    /* Frames of a still point whose estimates scatter by their noise
     * (standard error 0.15 per channel, 0.26 on the RGB norm): the
     * thesis' test (alpha 0.33) stops at the first frame 0.4 away; with
     * z = 2 (2 sqrt(2) 0.26 = 0.73 of slack on the norm) the whole window
     * is used and the simple filter gives the mean.  A real step of 3
     * (about 8 standard errors of the difference) still stops it, and
     * with var = NULL or z = 0 the result is the thesis' bit for bit. */
    double L[7][3], var[7], out[3], ref[3], mean = 0;
    static const double v[7] = {1.0, 0.75, 1.2, 1.0, 1.4, 0.8, 1.1};
    int j, um, uk;
    tf_params p = {TEMPORAL_FILTER_SIMPLE, 3, 3, 0.33, 0, BILATERAL_SQUARED, 2};
    for (j = 0; j < 7; j++) {
        L[j][0] = L[j][1] = L[j][2] = v[j];
        var[j] = 3 * 0.15 * 0.15; /* 0.15 per channel */
        mean += v[j] / 7;
    }
    filt(TEMPORAL_FILTER_SIMPLE, 3, 3, 3, 3, 0.33, 0, 0, (const double(*)[3])L, ref, &um, &uk);
    ck_assert_int_eq(uk, 0); /* 1.4 vs 1.0: 0.4 > 0.33 */
    tf_filter(&p, 3, 3, (const double(*)[3])L, var, out, &um, &uk);
    ck_assert_int_eq(um, 3);
    ck_assert_int_eq(uk, 3);
    ck_assert_double_eq_tol(out[0], mean, 1e-14);
    tf_filter(&p, 3, 3, (const double(*)[3])L, NULL, out, &um, &uk);
    ck_assert_double_eq(out[0], ref[0]);
    ck_assert_int_eq(uk, 0);
    /* bilateral: differences within the noise keep full weight */
    p.bilateral = 1;
    tf_filter(&p, 3, 3, (const double(*)[3])L, var, out, NULL, NULL);
    ck_assert_double_eq_tol(out[0], mean, 1e-14);
    /* a step change far beyond the noise stops the window */
    L[5][0] = L[5][1] = L[5][2] = 4;
    p.bilateral = 0;
    tf_filter(&p, 3, 3, (const double(*)[3])L, var, out, &um, &uk);
    ck_assert_int_eq(um, 3);
    ck_assert_int_eq(uk, 1);
    /* L_0 = 0 with nothing around it: neighbours within the noise join */
    for (j = 0; j < 7; j++)
        L[j][0] = L[j][1] = L[j][2] = j == 3 ? 0 : 0.05;
    tf_filter(&p, 3, 3, (const double(*)[3])L, var, out, &um, &uk);
    ck_assert_int_eq(um, 3);
    ck_assert_int_eq(uk, 3);
    ck_assert_double_gt(out[0], 0);
    filt(TEMPORAL_FILTER_SIMPLE, 3, 3, 3, 3, 0.33, 0, 0, (const double(*)[3])L, out, &um, &uk);
    ck_assert_int_eq(um, 0);
    ck_assert_int_eq(uk, 0);
    ck_assert_double_eq(out[0], 0); /* the thesis' test never passes at 0 */
}
END_TEST

Suite *suite_tf(void)
{
    Suite *s = suite_create("tf");
    TCase *t = tcase_create("tf");
    tcase_add_test(t, weights);
    tcase_add_test(t, static_scene_is_the_mean);
    tcase_add_test(t, step_change_stops_the_window);
    tcase_add_test(t, bilateral_forms);
    tcase_add_test(t, noise_aware_window);
    tcase_add_test(t, window_from_options);
    suite_add_tcase(s, t);
    return s;
}
