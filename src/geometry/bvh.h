/* bv: the top level of the two-level acceleration structures (accel kdtree,
 * bvh_objects, and bvh on scenes too large for one world-space tree): a
 * bounding volume hierarchy over the objects' world boxes, rebuilt for
 * every frame (objects move; their own trees, in object space, do not
 * change).
 *
 * Contract: bvh_build() sorts the n boxes into a binary tree of nodes, each
 * the union of its children's boxes; a leaf holds up to BVH_LEAF items,
 * given by their indices into the caller's array.  Node 0 is the root; an
 * inner node's children are nodes a and a + 1.  The tree is read-only
 * afterwards and may be shared by threads.  The arrays are the caller's
 * (bvh_alloc for n items), so a frame rebuilds without allocating.
 */
#ifndef BVH_H
#define BVH_H

#include <stdint.h>

#include "geom.h"

#define BVH_LEAF 2

typedef struct {
    geom_box box;
    uint32_t a; /* inner: first child; leaf: first entry of idx */
    uint32_t n; /* leaf: number of items (> 0); inner: 0 */
} bvh_node;

typedef struct {
    bvh_node *nodes;  /* at most 2 n - 1 */
    uint32_t *idx;    /* n item indices, leaves' ranges */
    double (*cen)[3]; /* per item index: the split's key (build scratch) */
    uint32_t nnodes, cap;
} bvh_tree;

/* room for n items; 0, or -1 when out of memory */
int bvh_alloc(bvh_tree *t, uint32_t n);
void bvh_free(bvh_tree *t);
/* the tree over boxes[items[0..n)], each item below the room bvh_alloc
 * was given; splits at the median of the centres along the widest axis of
 * the centres' bounds (geom_select) */
void bvh_build(bvh_tree *t, const geom_box *boxes, const uint32_t *items, uint32_t n);

#endif
