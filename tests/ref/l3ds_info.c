/* l3ds_info: the --info report computed with lib3ds instead of this
 * renderer, as an independent reference for tests/cli/test_cli.py.
 *   l3ds_info FILE.3ds [FIRST LAST]
 * lib3ds' end-key tangents are corrected first (lib3ds_fix.h); objects
 * under a camera are listed in "under_camera", since lib3ds gives them only
 * the camera's position (a known lib3ds fault; the unit tests hold them to
 * the file's own ground truth instead).  Test-only code. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <lib3ds/camera.h>
#include <lib3ds/file.h>
#include <lib3ds/light.h>
#include <lib3ds/material.h>
#include <lib3ds/matrix.h>
#include <lib3ds/mesh.h>
#include <lib3ds/node.h>
#include <lib3ds/vector.h>

#include "lib3ds_fix.h"

static void str(const char *s)
{
    putchar('"');
    for (; *s; s++) {
        unsigned char c = (unsigned char)*s;
        if (c == '"' || c == '\\')
            printf("\\%c", c);
        else if (c < 0x20 || c >= 0x7f)
            printf("\\u%04x", c);
        else
            putchar(c);
    }
    putchar('"');
}

int main(int argc, char **argv)
{
    Lib3dsFile *f;
    Lib3dsMesh *m;
    Lib3dsCamera *c;
    Lib3dsLight *l;
    Lib3dsMaterial *mt;
    int first = 0, last = -1, fr, k;
    static Lib3dsMatrix bm[1024];
    if (argc != 2 && argc != 4) {
        fprintf(stderr, "usage: l3ds_info FILE.3ds [FIRST LAST]\n");
        return 2;
    }
    f = lib3ds_file_load(argv[1]);
    if (!f) {
        fprintf(stderr, "lib3ds cannot read %s\n", argv[1]);
        return 1;
    }
    if (argc == 4) {
        first = atoi(argv[2]);
        last = atoi(argv[3]);
    }
    l3fix_nodes(f->nodes);
    printf("{\"frames\":[%d,%d],\"current_frame\":%d,\n\"objects\":[", f->segment_from,
           f->segment_to, f->current_frame);
    for (m = f->meshes, k = 0; m; m = m->next, k++) {
        unsigned i, j;
        printf("%s{\"name\":", k ? "," : "");
        str(m->name);
        printf(",\"vertices\":%u,\"faces\":%u,\"materials\":[", (unsigned)m->points,
               (unsigned)m->faces);
        for (i = 0, j = 0; i < m->faces; i++) {
            unsigned q;
            for (q = 0; q < i; q++)
                if (!strcmp(m->faceL[q].material, m->faceL[i].material))
                    break;
            if (q == i) {
                printf("%s", j++ ? "," : "");
                str(m->faceL[i].material);
            }
        }
        printf("]}");
    }
    printf("],\n\"cameras\":[");
    for (c = f->cameras, k = 0; c; c = c->next, k++) {
        printf("%s", k ? "," : "");
        str(c->name);
    }
    printf("],\n\"lights\":[");
    for (l = f->lights, k = 0; l; l = l->next, k++) {
        printf("%s", k ? "," : "");
        str(l->name);
    }
    printf("],\n\"materials\":[");
    for (mt = f->materials, k = 0; mt; mt = mt->next, k++) {
        printf("%s", k ? "," : "");
        str(mt->name);
    }
    printf("],\n\"frames_eval\":[");
    for (fr = first; fr <= last; fr++) {
        lib3ds_file_eval(f, (float)fr);
        printf("%s\n{\"frame\":%d,\"objects\":{", fr > first ? "," : "", fr);
        for (m = f->meshes, k = 0; m; m = m->next) {
            Lib3dsNode *n = l3_find_node(f->nodes, m->name, LIB3DS_OBJECT_NODE);
            Lib3dsMatrix M, inv;
            int i, j;
            if (n) {
                lib3ds_matrix_copy(M, n->matrix);
                lib3ds_matrix_translate_xyz(M, -n->data.object.pivot[0], -n->data.object.pivot[1],
                                            -n->data.object.pivot[2]);
                lib3ds_matrix_copy(inv, m->matrix);
                lib3ds_matrix_inv(inv);
                lib3ds_matrix_mult(M, inv);
            } else {
                lib3ds_matrix_identity(M);
            }
            printf("%s", k++ ? "," : "");
            str(m->name);
            printf(":[");
            for (i = 0; i < 4; i++)
                for (j = 0; j < 4; j++)
                    printf("%s%.9g", i || j ? "," : "", M[j][i]); /* lib3ds: columns */
            printf("]");
            lib3ds_matrix_copy(bm[k - 1], M);
        }
        printf("},\"objects_bbox\":{");
        for (m = f->meshes, k = 0; m; m = m->next, k++) {
            float lo[3] = {0, 0, 0}, hi[3] = {0, 0, 0};
            unsigned v;
            int i;
            for (v = 0; v < m->points; v++) {
                Lib3dsVector w;
                lib3ds_vector_transform(w, bm[k], m->pointL[v].pos);
                for (i = 0; i < 3; i++) {
                    if (v == 0 || w[i] < lo[i])
                        lo[i] = w[i];
                    if (v == 0 || w[i] > hi[i])
                        hi[i] = w[i];
                }
            }
            printf("%s", k ? "," : "");
            str(m->name);
            printf(":[[%.9g,%.9g,%.9g],[%.9g,%.9g,%.9g]]", lo[0], lo[1], lo[2], hi[0], hi[1], hi[2]);
        }
        printf("},\"objects_vertices\":{");
        for (m = f->meshes, k = 0; m; m = m->next, k++) {
            unsigned v;
            printf("%s", k ? "," : "");
            str(m->name);
            printf(":[");
            for (v = 0; v < m->points; v++) {
                Lib3dsVector w;
                lib3ds_vector_transform(w, bm[k], m->pointL[v].pos);
                printf("%s[%.9g,%.9g,%.9g]", v ? "," : "", w[0], w[1], w[2]);
            }
            printf("]");
        }
        printf("},\"under_camera\":[");
        for (m = f->meshes, k = 0; m; m = m->next) {
            Lib3dsNode *n = l3_find_node(f->nodes, m->name, LIB3DS_OBJECT_NODE);
            if (n && l3_under_camera(n)) {
                printf("%s", k++ ? "," : "");
                str(m->name);
            }
        }
        printf("],\"cameras\":{");
        for (c = f->cameras, k = 0; c; c = c->next) {
            Lib3dsNode *cn = l3_find_node(f->nodes, c->name, LIB3DS_CAMERA_NODE);
            Lib3dsNode *tn = l3_find_node(f->nodes, c->name, LIB3DS_TARGET_NODE);
            float *p = cn ? cn->data.camera.pos : c->position, *t = tn ? tn->data.target.pos : c->target;
            printf("%s", k++ ? "," : "");
            str(c->name);
            printf(":{\"position\":[%.9g,%.9g,%.9g],\"target\":[%.9g,%.9g,%.9g],\"fov\":%.9g,"
                   "\"roll\":%.9g,\"parented\":%s}",
                   p[0], p[1], p[2], t[0], t[1], t[2],
                   cn && cn->data.camera.fov_track.keyL ? cn->data.camera.fov : c->fov,
                   cn && cn->data.camera.roll_track.keyL ? cn->data.camera.roll : c->roll,
                   (cn && cn->parent) || (tn && tn->parent) ? "true" : "false");
        }
        printf("}}");
    }
    printf("]}\n");
    lib3ds_file_free(f);
    return 0;
}
