/* The error a frame knows without a reference (est.h). */
#include "est.h"

#define EST_FLOOR 0.01 /* render_compare's (ref^2 + 0.01) */

int est_known(const est_passes *p)
{
    return p->n >= 2;
}

void est_value(const est_passes *p, double s0, double s2, double h, double b1, double b2,
               double *noise, double *bias2)
{
    int n = p->n;
    double mean = s0 / n, w = 1 / (mean * mean + EST_FLOOR);
    if (p->halves) {
        int na = (n + 1) / 2, nb = n / 2;
        double d = h / na - (s0 - h) / nb;
        /* E[d^2] = sigma^2 (1/na + 1/nb): one pass's variance, over n */
        *noise = d * d / (1.0 / na + 1.0 / nb) / n * w;
    } else {
        double sxx = s2 - s0 * mean;
        *noise = (sxx > 0 ? sxx : 0) / (n - 1) / n * w;
    }
    *bias2 = 0;
    if (p->biased) {
        double bm = b1 / n, bxx = b2 - b1 * bm;
        *bias2 = (bm * bm - (bxx > 0 ? bxx : 0) / (n - 1) / n) * w;
    }
}
