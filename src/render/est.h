/* est: the error a frame knows without a reference (issue 24).
 *
 * Contract: pure functions over the running sums that the frame scheduler
 * keeps per pixel and channel over the passes p = 1..n of a frame: s0 =
 * sum x_p and s2 = sum x_p^2 of the pass values; with halves, h = the sum
 * over the even passes (p = 0, 2, ... from 0); for a biased integrator
 * (the photon maps') b1 = sum B_p and b2 = sum B_p^2 of each pass's own
 * bias estimate (photon.h: the excess of each density estimate over its
 * disc's inner half's).  The error of the mean x = s0 / n is split, as
 * Hachisuka, Jarosz and Jensen 2010 split a photon estimate's, into noise
 * and bias: the noise is the variance of the mean from the spread of the
 * passes (independent draws) or, with halves, from the difference of the
 * two halves' means (the path tracer's Sobol passes, and the other modes'
 * passes whose pixel positions are Sobol points, whose error falls faster
 * than 1/n, are two independent sequences, the even and the odd passes);
 * the bias^2 is the square of the passes' mean bias estimate less
 * its own noise (its spread over the passes, over n).  Errors are relMSE
 * as render_compare weighs them: squared error over (x^2 + 0.01).
 */
#ifndef EST_H
#define EST_H

typedef struct {
    int n;      /* passes summed */
    int halves; /* the noise from the halves (h) */
    int biased; /* b1, b2 hold the passes' bias estimates */
} est_passes;

/* 1 when the passes are enough for an estimate (2) */
int est_known(const est_passes *p);

/* one value's (pixel and channel) relative noise and bias^2; the latter
 * unclamped, so that a frame's sum of them, clamped at 0, lets the noise
 * of unbiased pixels' bias estimates cancel rather than add */
void est_value(const est_passes *p, double s0, double s2, double h, double b1, double b2,
               double *noise, double *bias2);

#endif
