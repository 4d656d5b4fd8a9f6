/* lib3ds as an independent reference, corrected where doc/conventions.md says
 * it is wrong: l3fix_nodes() gives the end keys of every spline of the node
 * tree the half-chord tangents of the conventions (lib3ds uses the full
 * chord).  Test-only code, shared by the unit tests and l3ds_info. */
#ifndef LIB3DS_FIX_H
#define LIB3DS_FIX_H

#include <lib3ds/node.h>

void l3fix_nodes(Lib3dsNode *n);
/* the first node of that name and type in the tree, or NULL */
Lib3dsNode *l3_find_node(Lib3dsNode *n, const char *name, Lib3dsNodeTypes type);
/* whether a camera is among the node's ancestors */
int l3_under_camera(const Lib3dsNode *n);

#endif
