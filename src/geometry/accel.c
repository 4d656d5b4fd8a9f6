/* The accel_ops of the kd-trees and of the BVH8 (accel.h): each
 * structure's own functions behind the record's untyped tree. */
#include "accel.h"

#include "bvh8.h"
#include "kd.h"

/* the four forwarders of a structure whose functions are PRE_intersect,
 * PRE_occluded, PRE_bounds and PRE_free over a TYPE *: one body for every
 * structure, so that they cannot drift apart */
#define ACCEL_FORWARD(pre, type)                                                                 \
    static int accel_##pre##_intersect(const void *t, mx_vec3 o, mx_vec3 d, double tmin,         \
                                       double tmax, geom_hit *h, long *tests)                    \
    {                                                                                            \
        return pre##_intersect((const type *)t, o, d, tmin, tmax, h, tests);                     \
    }                                                                                            \
    static int accel_##pre##_occluded(const void *t, mx_vec3 o, mx_vec3 d, double tmin,          \
                                      double tmax, long *tests)                                  \
    {                                                                                            \
        return pre##_occluded((const type *)t, o, d, tmin, tmax, tests);                         \
    }                                                                                            \
    static geom_box accel_##pre##_bounds(const void *t)                                          \
    {                                                                                            \
        return pre##_bounds((const type *)t);                                                    \
    }                                                                                            \
    static void accel_##pre##_free(void *t)                                                      \
    {                                                                                            \
        pre##_free((type *)t);                                                                   \
    }

ACCEL_FORWARD(kd, kd_tree)
ACCEL_FORWARD(bvh8, bvh8_tree)

static void *accel_kd_build(const mx_vec3 *verts, const uint32_t (*tris)[3], uint32_t n,
                            int builder, err_ctx *e)
{
    return kd_build(verts, tris, n, (kd_builder)builder, e);
}

static void *accel_bvh8_build(const mx_vec3 *verts, const uint32_t (*tris)[3], uint32_t n,
                              int builder, err_ctx *e)
{
    (void)builder; /* one builder: the binned SAH */
    return bvh8_make(verts, tris, n, e);
}

const accel_ops accel_kd = {"kd-tree",         accel_kd_build,  accel_kd_intersect,
                            accel_kd_occluded, accel_kd_bounds, accel_kd_free};
const accel_ops accel_bvh8 = {"BVH8",
                              accel_bvh8_build,
                              accel_bvh8_intersect,
                              accel_bvh8_occluded,
                              accel_bvh8_bounds,
                              accel_bvh8_free};

int accel_build(accel *a, const accel_ops *ops, const mx_vec3 *verts, const uint32_t (*tris)[3],
                uint32_t n, int builder, err_ctx *e)
{
    a->ops = NULL;
    a->tree = ops->build(verts, tris, n, builder, e);
    if (!a->tree)
        return -1;
    a->ops = ops;
    return 0;
}

void accel_free(accel *a)
{
    if (a->ops)
        a->ops->free(a->tree);
    a->ops = NULL;
    a->tree = NULL;
}
