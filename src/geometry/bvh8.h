/* b8: a bounding volume hierarchy of eight-wide nodes over triangles, in
 * float, for ray casting (issue 17: `accel bvh`, the default; the thesis'
 * kd-trees of kd.h stay as `accel kdtree`).
 *
 * Contract: bvh8_build() copies the triangles into the tree (the caller's
 * arrays may go), in leaf order, as float coordinates relative to the
 * tree's centre and scaled by a power of two to a size of about 1 (for the
 * traversal; kd.h's "Scale") and as the caller's doubles (for the
 * distance); the tree is then read-only and may be shared by threads.
 * bvh8_new() allocates a tree for up to n triangles once, so that a tree
 * rebuilt for every frame (a world-space tree of moving objects) costs no
 * allocation; bvh8_make() builds one tree and trims it.
 *
 * Build: binned surface area heuristic (16 bins per axis, Wald 2007),
 * eight children per node by splitting the largest child until there are
 * eight, leaves of at most 4 triangles (one four-lane block), or 8 (two)
 * where a node is full.
 *
 * Traversal: nearest child first, a node's boxes tested as two groups of
 * four (SSE where the compiler has it, else a portable scalar kernel that
 * gives the same bits; bvh8_*_scalar call it directly, for the tests), or
 * all eight at once with AVX where the processor has it (the same bits
 * again; bvh8_*_sse call the four-wide kernel, for the tests).  Eight
 * children rather than four: traversal waits on each node's test before it
 * can load the next, so fewer levels pay more than the wider tests cost
 * (measured in doc/performance.md).  Box tests are conservative (Ize 2013:
 * far distances scaled by more than 1 + 2 gamma(3), boxes rounded
 * outwards), so no box that the float ray touches is skipped.
 *
 * Triangle test: watertight (Woop, Benthin & Wald 2013; the axes of
 * geom_shear_axes, the edge functions of geom_edges in double) in float, four
 * triangles at once, with the paper's double-precision recomputation of an
 * edge function that comes out exactly 0, so that the signs of the edge
 * functions are exact for the float ray and no ray slips through a shared
 * edge or vertex.  Which triangles a ray passes through is decided there;
 * the distance t, u and v of a triangle the float test accepts are then
 * computed in double from the double ray and vertices, and tmin < t < tmax
 * is checked on that t, so hit points keep the double precision that the
 * self-intersection offsets (kd.h's KD_EPS) assume.
 */
#ifndef BVH8_H
#define BVH8_H

#include <stdint.h>

#include "err.h"
#include "geom.h"
#include "mx.h"

typedef struct bvh8_tree bvh8_tree;

typedef struct {
    long nodes, leaves, tris, max_depth;
    double sah; /* expected box tests + triangle tests of a random ray hitting the root */
} bvh8_stats;

/* a tree with room for up to ntris triangles; NULL with the error set when
 * out of memory.  Empty until bvh8_build. */
bvh8_tree *bvh8_new(uint32_t ntris, err_ctx *e);
void bvh8_free(bvh8_tree *t);
/* the tree over tris[0..n) (indices into verts), n at most the room;
 * a hit on triangle i reports ids[i] (ids NULL: i).  Allocates nothing. */
void bvh8_build(bvh8_tree *t, const mx_vec3 *verts, const uint32_t (*tris)[3],
                const uint32_t *ids, uint32_t n);
/* the triangles of the tree's last bvh8_build (the same tris[0..n), the
 * same ids) moved to verts: every box, double and float vertex recomputed
 * over the same nodes and leaves, in a pass over them (a refit: the hits
 * are a fresh build's, but for which of two triangles at the very same
 * distance is found first, and the tree may be slower where things moved
 * apart).  Returns the SAH measure (bvh8_stats.sah) the tree then has;
 * write 0 computes it and changes nothing.  -1 when n is not the build's
 * or the tree came from bvh8_make. */
double bvh8_refit(bvh8_tree *t, const mx_vec3 *verts, const uint32_t (*tris)[3], uint32_t n,
                  int write);
/* bvh8_new, bvh8_build, and the memory trimmed to what the tree uses */
bvh8_tree *bvh8_make(const mx_vec3 *verts, const uint32_t (*tris)[3], uint32_t n, err_ctx *e);
geom_box bvh8_bounds(const bvh8_tree *t);
bvh8_stats bvh8_get_stats(const bvh8_tree *t);

/* as kd_intersect and kd_occluded (geom.h's box and hit): the nearest hit (any hit) with
 * tmin < t < tmax; *tests counts ray-triangle tests (may be NULL) */
int bvh8_intersect(const bvh8_tree *t, mx_vec3 org, mx_vec3 dir, double tmin, double tmax,
                   geom_hit *hit, long *tests);
int bvh8_occluded(const bvh8_tree *t, mx_vec3 org, mx_vec3 dir, double tmin, double tmax,
                  long *tests);
/* n shadow rays from one origin, along dirs[0..n) to tmax each (the
 * origin's part of a ray's preparation done once): blocked[i] whether
 * bvh8_occluded would say ray i is, the same answers; returns how many */
int bvh8_occluded_n(const bvh8_tree *t, mx_vec3 org, const mx_vec3 *dirs, int n, double tmin,
                    double tmax, int *blocked, long *tests);
/* the same through the portable scalar kernel: the same answers, bit for
 * bit (tested), on machines without SSE too */
int bvh8_intersect_scalar(const bvh8_tree *t, mx_vec3 org, mx_vec3 dir, double tmin, double tmax,
                          geom_hit *hit, long *tests);
int bvh8_occluded_scalar(const bvh8_tree *t, mx_vec3 org, mx_vec3 dir, double tmin, double tmax,
                         long *tests);
int bvh8_occluded_n_scalar(const bvh8_tree *t, mx_vec3 org, const mx_vec3 *dirs, int n,
                           double tmin, double tmax, int *blocked, long *tests);
/* ... and through the four-wide SSE kernel (the scalar one without SSE),
 * which bvh8_intersect passes over for AVX2 where the processor has it */
int bvh8_intersect_sse(const bvh8_tree *t, mx_vec3 org, mx_vec3 dir, double tmin, double tmax,
                       geom_hit *hit, long *tests);
int bvh8_occluded_sse(const bvh8_tree *t, mx_vec3 org, mx_vec3 dir, double tmin, double tmax,
                      long *tests);

#endif
