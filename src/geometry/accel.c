/* The accel_ops of the kd-trees and of the BVH8 (accel.h): each
 * structure's own functions behind the record's untyped tree. */
#include "accel.h"

#include "bvh8.h"
#include "kd.h"

static void *accel_kd_make(const mx_vec3 *verts, const uint32_t (*tris)[3], uint32_t n,
                           int builder, err_ctx *e)
{
    return kd_build(verts, tris, n, (kd_builder)builder, e);
}

static int accel_kd_hit(const void *t, mx_vec3 o, mx_vec3 d, double tmin, double tmax,
                        geom_hit *h, long *tests)
{
    return kd_intersect(t, o, d, tmin, tmax, h, tests);
}

static int accel_kd_blocked(const void *t, mx_vec3 o, mx_vec3 d, double tmin, double tmax,
                            long *tests)
{
    return kd_occluded(t, o, d, tmin, tmax, tests);
}

static geom_box accel_kd_box(const void *t)
{
    return kd_bounds(t);
}

static void accel_kd_free(void *t)
{
    kd_free(t);
}

const accel_ops accel_kd = {"kd-tree",        accel_kd_make, accel_kd_hit,
                            accel_kd_blocked, accel_kd_box,  accel_kd_free};

static void *accel_bvh8_make(const mx_vec3 *verts, const uint32_t (*tris)[3], uint32_t n,
                             int builder, err_ctx *e)
{
    (void)builder; /* one builder: the binned SAH */
    return bvh8_make(verts, tris, n, e);
}

static int accel_bvh8_hit(const void *t, mx_vec3 o, mx_vec3 d, double tmin, double tmax,
                          geom_hit *h, long *tests)
{
    return bvh8_intersect(t, o, d, tmin, tmax, h, tests);
}

static int accel_bvh8_blocked(const void *t, mx_vec3 o, mx_vec3 d, double tmin, double tmax,
                              long *tests)
{
    return bvh8_occluded(t, o, d, tmin, tmax, tests);
}

static geom_box accel_bvh8_box(const void *t)
{
    return bvh8_bounds(t);
}

static void accel_bvh8_free(void *t)
{
    bvh8_free(t);
}

const accel_ops accel_bvh8 = {"BVH8",         accel_bvh8_make, accel_bvh8_hit, accel_bvh8_blocked,
                              accel_bvh8_box, accel_bvh8_free};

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
