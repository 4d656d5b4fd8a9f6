/* kd: one kd-tree per object over its object-space triangles (thesis
 * sec. 1.3.2, Algorithms 1 and 2).
 *
 * Contract: kd_build() copies the triangles into the tree, so the caller's
 * arrays may go; the tree is then read-only and may be shared by threads.
 * Rays are in the tree's (object) space; t is the parameter along the
 * direction as given (not normalised), so hits in different objects compare
 * by t (geom.h's box and hit).  The triangle test is watertight (Woop,
 * Benthin & Wald 2013, geom.h's edge functions): a ray through a shared
 * edge or vertex of a closed mesh always hits one of the triangles (thesis
 * sec. 1.9 saw leaks with Moller's test).  Builders are
 * behind kd_builder so that a better one can replace the mid-split.
 *
 * Precision: the stored triangles, the tree's planes and the ray-triangle
 * test use kd_real, double by default and float in the float build
 * (-DKD_FLOAT, build/float: the thesis' single precision, kept to show that
 * its sec. 1.9 worst case holds there too).  KD_EPS is that arithmetic's
 * relative precision with a margin; self-intersection offsets scale by it.
 *
 * Scale: the trees (and bvh8.h's) store their coordinates times a power of
 * two that brings them to about 1, and test a ray whose direction is
 * scaled by another to about 1, so that the triangle test's products, of
 * degree up to 3 in lengths, stay within float's range for any scene the
 * reader accepts (coordinates up to 1e15, and down to 1e-18 and below;
 * issue 22; geom_exponent, geom_pow2).  A power of two changes no
 * rounding: a scene of ordinary size gets the answers it got unscaled, bit
 * for bit.
 */
#ifndef KD_H
#define KD_H

#include <stdint.h>

#include "err.h"
#include "geom.h"
#include "mx.h"

#ifdef KD_FLOAT
typedef float kd_real;
#define KD_EPS 2e-5 /* a few hundred float ulps */
#else
typedef double kd_real;
#define KD_EPS 1e-9
#endif

/* in the order of cfg.h's KDTREE_* (kdtree_build), which scene_build.c checks */
typedef enum {
    KD_SAH,      /* surface area heuristic, O(N log N) (Wald & Havran 2006) */
    KD_MIDSPLIT, /* Algorithm 1: halve the cell, cycling x, y, z with depth */
    KD_BUILDERS  /* how many there are */
} kd_builder;

typedef struct {
    long nodes, leaves, refs, max_depth, empty_leaves;
} kd_stats;

typedef struct kd_tree kd_tree;

/* tris[i] indexes verts; degenerate triangles are kept (they never hit).
 * Returns NULL with the error set when out of memory. */
kd_tree *kd_build(const mx_vec3 *verts, const uint32_t (*tris)[3], uint32_t ntris, kd_builder b,
                  err_ctx *e);
void kd_free(kd_tree *t);
geom_box kd_bounds(const kd_tree *t);
kd_stats kd_get_stats(const kd_tree *t);

/* nearest hit with tmin < t < tmax; 1 if there is one.  *tests counts
 * ray-triangle tests (may be NULL). */
int kd_intersect(const kd_tree *t, mx_vec3 org, mx_vec3 dir, double tmin, double tmax,
                 geom_hit *hit, long *tests);
/* any hit with tmin < t < tmax (shadow rays) */
int kd_occluded(const kd_tree *t, mx_vec3 org, mx_vec3 dir, double tmin, double tmax,
                long *tests);

/* the kd-trees' watertight ray-triangle test on one triangle, in kd_real
 * (the tests compare it with brute force); 1 with t, u, v on a hit in
 * (tmin, tmax) */
int kd_triangle(mx_vec3 a, mx_vec3 b, mx_vec3 c, mx_vec3 org, mx_vec3 dir, double tmin,
                double tmax, double *t, double *u, double *v);
#endif
