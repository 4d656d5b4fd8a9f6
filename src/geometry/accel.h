/* accel: one record for the acceleration structures over a set of
 * triangles in one space (an object's, thesis sec. 1.3.2), so that the
 * scene chooses a structure once, when it builds an object, and casts
 * rays without knowing which it chose.
 *
 * Contract: accel_build() builds the structure ops describes over tris
 * (indices into verts), copying what it keeps (the caller's arrays may
 * go); the record is then read-only and may be shared by threads.
 * accel_intersect() is the nearest hit with tmin < t < tmax (t along the
 * direction as given), accel_occluded() any hit there (shadow rays);
 * *tests counts ray-triangle tests (may be NULL).  accel_bounds() is the
 * box the structure holds, accel_free() releases it (a record of zeros
 * too).  Adding a structure is one file of its own and one accel_ops here
 * (doc/design.md, "Adding an acceleration structure").
 *
 * The structures: accel_kd, the thesis' kd-trees (kd.h; builder a
 * kd_builder) and accel_bvh8, the eight-wide float BVH (bvh8.h; builder
 * ignored).  The frame's world-space BVH8 (scene.h) is rebuilt in place
 * every frame (bvh8_new, bvh8_build) and is not behind this record.
 */
#ifndef ACCEL_H
#define ACCEL_H

#include <stdint.h>

#include "err.h"
#include "geom.h"
#include "mx.h"

typedef struct {
    const char *name; /* for messages and tests */
    /* NULL with the error set when it cannot be built (out of memory) */
    void *(*build)(const mx_vec3 *verts, const uint32_t (*tris)[3], uint32_t n, int builder,
                   err_ctx *e);
    int (*intersect)(const void *tree, mx_vec3 org, mx_vec3 dir, double tmin, double tmax,
                     geom_hit *hit, long *tests);
    int (*occluded)(const void *tree, mx_vec3 org, mx_vec3 dir, double tmin, double tmax,
                    long *tests);
    geom_box (*bounds)(const void *tree);
    void (*free)(void *tree);
} accel_ops;

typedef struct {
    const accel_ops *ops; /* NULL: none built */
    void *tree;
} accel;

extern const accel_ops accel_kd, accel_bvh8;

/* 0, or -1 with the error set (and *a a record of zeros) */
int accel_build(accel *a, const accel_ops *ops, const mx_vec3 *verts, const uint32_t (*tris)[3],
                uint32_t n, int builder, err_ctx *e);
void accel_free(accel *a);

static inline int accel_intersect(const accel *a, mx_vec3 org, mx_vec3 dir, double tmin,
                                  double tmax, geom_hit *hit, long *tests)
{
    return a->ops->intersect(a->tree, org, dir, tmin, tmax, hit, tests);
}

static inline int accel_occluded(const accel *a, mx_vec3 org, mx_vec3 dir, double tmin,
                                 double tmax, long *tests)
{
    return a->ops->occluded(a->tree, org, dir, tmin, tmax, tests);
}

static inline geom_box accel_bounds(const accel *a)
{
    return a->ops->bounds(a->tree);
}

#endif
