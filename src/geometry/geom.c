/* The ray-box clip and the quickselect that geom.h declares: shared by the
 * kd-trees, the BVH8 and the two-level top level (bvh.h). */
#include "geom.h"

int geom_box_clip(geom_box b, mx_vec3 org, mx_vec3 dir, double tmin, double tmax, double *t0,
                  double *t1)
{
    double o[3], d[3], lo[3], hi[3];
    int i;
    o[0] = org.x;
    o[1] = org.y;
    o[2] = org.z;
    d[0] = dir.x;
    d[1] = dir.y;
    d[2] = dir.z;
    lo[0] = b.lo.x;
    lo[1] = b.lo.y;
    lo[2] = b.lo.z;
    hi[0] = b.hi.x;
    hi[1] = b.hi.y;
    hi[2] = b.hi.z;
    for (i = 0; i < 3; i++) {
        if (d[i] == 0) {
            if (o[i] < lo[i] || o[i] > hi[i])
                return 0;
            continue;
        }
        {
            double inv = 1.0 / d[i], ta = (lo[i] - o[i]) * inv, tb = (hi[i] - o[i]) * inv;
            if (ta > tb) {
                double s = ta;
                ta = tb;
                tb = s;
            }
            /* widen by a few ulps: a ray grazing the box's face must not be
             * lost to rounding (the triangles decide) */
            ta -= 1e-12 * fabs(ta);
            tb += 1e-12 * fabs(tb);
            if (ta > tmin)
                tmin = ta;
            if (tb < tmax)
                tmax = tb;
            if (tmin > tmax)
                return 0;
        }
    }
    *t0 = tmin;
    *t1 = tmax;
    return 1;
}

void geom_select(uint32_t *idx, uint32_t lo, uint32_t hi, uint32_t k, const double (*key)[3],
                 int axis)
{
    while (hi - lo > 1) {
        double pv = key[idx[lo + (hi - lo) / 2]][axis];
        uint32_t lt = lo, i = lo, gt = hi, s;
        while (i < gt) {
            double c = key[idx[i]][axis];
            if (c < pv) {
                s = idx[lt], idx[lt] = idx[i], idx[i] = s;
                lt++, i++;
            } else if (c > pv) {
                gt--;
                s = idx[gt], idx[gt] = idx[i], idx[i] = s;
            } else {
                i++;
            }
        }
        /* [lo, lt) below the pivot, [lt, gt) equal to it, [gt, hi) above */
        if (k < lt)
            hi = lt;
        else if (k >= gt)
            lo = gt;
        else
            return;
    }
}
