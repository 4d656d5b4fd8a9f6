/* The .3ds reader and keyframer against the real files: counts and values
 * against lib3ds (an independent reader), the ground truth inside every
 * file (at the saved current time each mesh node's N T(-pivot) is the mesh's
 * own local matrix), the keyframer against lib3ds' evaluation with the end
 * keys lib3ds gets wrong corrected by the rule of doc/conventions.md, and the
 * smoothing-group normals against lib3ds_mesh_calculate_normals. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <lib3ds/camera.h>
#include <lib3ds/file.h>
#include <lib3ds/light.h>
#include <lib3ds/material.h>
#include <lib3ds/mesh.h>
#include <lib3ds/node.h>
#include <lib3ds/quat.h>
#include <lib3ds/tracks.h>

#include "lib3ds_fix.h"
#include "tds.h"
#include "util.h"

static tds_file *load_ours(const char *path)
{
    tds_file *f = NULL;
    err_ctx e;
    err_init(&e, NULL, NULL);
    ck_assert_msg(tds_load(path, &f, &e) == 0, "%s: %s", path, e.msg);
    return f;
}

static Lib3dsFile *load_lib3ds(const char *path)
{
    Lib3dsFile *l = lib3ds_file_load(path);
    ck_assert_msg(l != NULL, "lib3ds cannot read %s", path);
    return l;
}

/* lib3ds keeps materials (and meshes) sorted by name: match by name */
static int by_name(const void *arr, int n, size_t stride, const char *name)
{
    int i;
    for (i = 0; i < n; i++)
        if (!strcmp((const char *)arr + (size_t)i * stride, name))
            return i;
    ck_abort_msg("'%s' read by lib3ds is missing", name);
    return -1;
}

static mx_mat4 from_lib3ds(Lib3dsMatrix m)
{
    mx_mat4 r;
    int i, j;
    for (i = 0; i < 4; i++)
        for (j = 0; j < 4; j++)
            r.m[i][j] = m[j][i]; /* lib3ds stores columns */
    return r;
}

START_TEST(real_files_exist)
{
    const char *const *p = ut_real_files();
    int n = 0;
    while (p[n])
        n++;
    ck_assert_msg(n >= 8, "expected the real scenes in %s, found %d", ut_scene_dir(), n);
}
END_TEST

START_TEST(counts_match_lib3ds)
{
    const char *const *p;
    for (p = ut_real_files(); *p; p++) {
        tds_file *f = load_ours(*p);
        Lib3dsFile *l = load_lib3ds(*p);
        Lib3dsMesh *lm;
        Lib3dsCamera *lc;
        Lib3dsLight *ll;
        Lib3dsMaterial *lmat;
        int n = 0, i;
        for (lm = l->meshes; lm; lm = lm->next, n++) {
            const tds_mesh *m;
            uint32_t k;
            ck_assert_msg(n < f->nmeshes, "%s: lib3ds has more meshes", *p);
            m = &f->meshes[by_name(f->meshes, f->nmeshes, sizeof *f->meshes, lm->name)];
            ck_assert_str_eq(m->name, lm->name);
            ck_assert_uint_eq(m->nverts, lm->points);
            ck_assert_uint_eq(m->nfaces, lm->faces);
            ck_assert_uint_eq(m->uv ? m->nverts : 0, lm->texels);
            for (k = 0; k < m->nverts; k++)
                for (i = 0; i < 3; i++)
                    ck_assert_double_eq(m->verts[k][i], lm->pointL[k].pos[i]);
            for (k = 0; k < m->nfaces; k++) {
                const tds_face *fc = &m->faces[k];
                const char *mn = fc->material == TDS_NONE ? "" : f->materials[fc->material].name;
                for (i = 0; i < 3; i++)
                    ck_assert_uint_eq(fc->v[i], lm->faceL[k].points[i]);
                ck_assert_uint_eq(fc->smoothing, lm->faceL[k].smoothing);
                ck_assert_str_eq(mn, lm->faceL[k].material);
            }
            ck_assert_msg(mx_rel_diff(m->local, from_lib3ds(lm->matrix)) < 1e-7, "%s: %s matrix",
                          *p, m->name);
        }
        ck_assert_int_eq(n, f->nmeshes);
        for (n = 0, lc = l->cameras; lc; lc = lc->next, n++) {
            const tds_camera *c;
            ck_assert_int_lt(n, f->ncameras);
            c = &f->cameras[by_name(f->cameras, f->ncameras, sizeof *f->cameras, lc->name)];
            ck_assert_str_eq(c->name, lc->name);
            ck_assert_double_eq(c->position.x, lc->position[0]);
            ck_assert_double_eq(c->position.y, lc->position[1]);
            ck_assert_double_eq(c->position.z, lc->position[2]);
            ck_assert_double_eq(c->target.x, lc->target[0]);
            ck_assert_double_eq(c->target.z, lc->target[2]);
            ck_assert_double_eq(c->roll, lc->roll);
            /* lib3ds stores the lens as a field of view, 2400 / lens */
            ck_assert_msg(fabs(2400.0 / c->lens - lc->fov) < 1e-4, "%s fov %.9g vs lib3ds %.9g",
                          *p, 2400.0 / c->lens, lc->fov);
        }
        ck_assert_int_eq(n, f->ncameras);
        for (n = 0, ll = l->lights; ll; ll = ll->next, n++) {
            const tds_light *t;
            ck_assert_int_lt(n, f->nlights);
            t = &f->lights[by_name(f->lights, f->nlights, sizeof *f->lights, ll->name)];
            ck_assert_str_eq(t->name, ll->name);
            ck_assert_int_eq(t->spot, ll->spot_light != 0);
            ck_assert_int_eq(t->off, ll->off != 0);
            ck_assert_double_eq_tol(t->multiplier, ll->multiplier, 1e-6);
        }
        ck_assert_int_eq(n, f->nlights);
        for (n = 0, lmat = l->materials; lmat; lmat = lmat->next, n++) {
            const tds_material *t;
            ck_assert_int_lt(n, f->nmaterials);
            t = &f->materials[by_name(f->materials, f->nmaterials, sizeof *f->materials,
                                      lmat->name)];
            ck_assert_str_eq(t->name, lmat->name);
            for (i = 0; i < 3; i++) {
                ck_assert_msg(fabs(t->diffuse[i] - lmat->diffuse[i]) < 1e-6,
                              "%s %s diffuse[%d] %.9g vs lib3ds %.9g", *p, t->name, i,
                              t->diffuse[i], lmat->diffuse[i]);
                ck_assert_double_eq_tol(t->ambient[i], lmat->ambient[i], 1e-6);
                ck_assert_double_eq_tol(t->specular[i], lmat->specular[i], 1e-6);
            }
            ck_assert_msg(fabs(t->shininess - lmat->shininess) < 1e-6, "%s %s shininess %g %g",
                          *p, t->name, t->shininess, lmat->shininess);
            ck_assert_double_eq_tol(t->shin_strength, lmat->shin_strength, 1e-6);
            ck_assert_double_eq_tol(t->transparency, lmat->transparency, 1e-6);
            ck_assert_int_eq(t->two_sided, lmat->two_sided != 0);
            ck_assert_str_eq(t->tex1.file, lmat->texture1_map.name);
            if (t->tex1.present)
                ck_assert_double_eq_tol(t->tex1.amount, lmat->texture1_map.percent, 1e-6);
        }
        ck_assert_int_eq(n, f->nmaterials);
        {
            int a, b;
            tds_frames(f, &a, &b);
            if (f->has_segment) {
                ck_assert_int_eq(a, l->segment_from);
                ck_assert_int_eq(b, l->segment_to);
            }
        }
        lib3ds_file_free(l);
        tds_free(f);
    }
}
END_TEST

/* At the saved current time N(f) T(-pivot) is M_local (doc/conventions.md). */
START_TEST(ground_truth_current_frame)
{
    const char *const *p;
    int checked = 0;
    for (p = ut_real_files(); *p; p++) {
        tds_file *f = load_ours(*p);
        tds_pose *ps = tds_pose_new(f);
        int i;
        ck_assert_ptr_nonnull(ps);
        tds_eval(f, f->current_frame, ps);
        for (i = 0; i < f->nnodes; i++) {
            const tds_node *nd = &f->nodes[i];
            if (nd->type != TDS_NODE_OBJECT || nd->mesh == TDS_NONE)
                continue;
            ck_assert_msg(mx_rel_diff(ps->node_object[i], f->meshes[nd->mesh].local) < 1e-4,
                          "%s: node %s at frame %g: N T(-pivot) differs from M_local by %g", *p,
                          nd->name, f->current_frame,
                          mx_rel_diff(ps->node_object[i], f->meshes[nd->mesh].local));
            checked++;
        }
        tds_pose_free(ps);
        tds_free(f);
    }
    ck_assert_int_ge(checked, 10);
}
END_TEST

/* ---- the keyframer against lib3ds ---------------------------------------- */

static int loops(const Lib3dsNode *n)
{
    if (n->type == LIB3DS_OBJECT_NODE)
        return ((n->data.object.pos_track.flags | n->data.object.rot_track.flags |
                 n->data.object.scl_track.flags) &
                3) != 0;
    return 0;
}

typedef struct {
    const tds_file *f;
    const tds_pose *p;
    const char *path;
    double frame;
    int compared;
} cmp_ctx;

static void compare_nodes(cmp_ctx *c, Lib3dsNode *n)
{
    for (; n; n = n->next) {
        if (n->type == LIB3DS_OBJECT_NODE && !l3_under_camera(n) && !loops(n)) {
            int i;
            for (i = 0; i < c->f->nnodes; i++) {
                const tds_node *nd = &c->f->nodes[i];
                mx_mat4 ref;
                double d;
                if (nd->type != TDS_NODE_OBJECT || nd->id != n->node_id)
                    continue;
                ref = mx_mul(from_lib3ds(n->matrix),
                             mx_translate(mx_v3(-n->data.object.pivot[0],
                                                -n->data.object.pivot[1],
                                                -n->data.object.pivot[2])));
                d = mx_rel_diff(c->p->node_object[i], ref);
                ck_assert_msg(d < 2e-5, "%s: node %s at frame %g differs from lib3ds by %g",
                              c->path, nd->name, c->frame, d);
                c->compared++;
            }
        }
        compare_nodes(c, n->childs);
    }
}

START_TEST(keyframer_matches_lib3ds)
{
    const char *const *p;
    int total = 0, cams = 0;
    for (p = ut_real_files(); *p; p++) {
        tds_file *f = load_ours(*p);
        Lib3dsFile *l = load_lib3ds(*p);
        tds_pose *ps = tds_pose_new(f);
        int a, b, step, fr;
        l3fix_nodes(l->nodes);
        tds_frames(f, &a, &b);
        step = (b - a) / 37 + 1;
        for (fr = a; fr <= b; fr += step) {
            int sub;
            for (sub = 0; sub < 2; sub++) {
                double t = fr + (sub ? 0.37 : 0.0);
                cmp_ctx c;
                int i;
                if (t > b)
                    continue;
                lib3ds_file_eval(l, (float)t);
                tds_eval(f, t, ps);
                c.f = f;
                c.p = ps;
                c.path = *p;
                c.frame = t;
                c.compared = 0;
                compare_nodes(&c, l->nodes);
                total += c.compared;
                for (i = 0; i < f->ncameras; i++) {
                    Lib3dsNode *cn = l3_find_node(l->nodes, f->cameras[i].name,
                                                  LIB3DS_CAMERA_NODE);
                    Lib3dsNode *tn = l3_find_node(l->nodes, f->cameras[i].name,
                                                  LIB3DS_TARGET_NODE);
                    const tds_camera_state *cs = &ps->camera[i];
                    if (!cn || !tn || cn->parent || tn->parent)
                        continue;
                    ck_assert_msg(fabs(cs->position.x - cn->data.camera.pos[0]) < 1e-3 &&
                                      fabs(cs->position.y - cn->data.camera.pos[1]) < 1e-3 &&
                                      fabs(cs->position.z - cn->data.camera.pos[2]) < 1e-3,
                                  "%s camera position at %g: (%g %g %g) vs lib3ds (%g %g %g)", *p,
                                  t, cs->position.x, cs->position.y, cs->position.z,
                                  cn->data.camera.pos[0], cn->data.camera.pos[1],
                                  cn->data.camera.pos[2]);
                    ck_assert_msg(fabs(cs->target.x - tn->data.target.pos[0]) < 1e-3 &&
                                      fabs(cs->target.y - tn->data.target.pos[1]) < 1e-3 &&
                                      fabs(cs->target.z - tn->data.target.pos[2]) < 1e-3,
                                  "%s camera target at %g: (%g %g %g) vs lib3ds (%g %g %g)", *p,
                                  t, cs->target.x, cs->target.y, cs->target.z,
                                  tn->data.target.pos[0], tn->data.target.pos[1],
                                  tn->data.target.pos[2]);
                    if (cn->data.camera.fov_track.keyL)
                        ck_assert_double_eq_tol(cs->fov, cn->data.camera.fov, 1e-4);
                    if (cn->data.camera.roll_track.keyL)
                        ck_assert_msg(fabs(cs->roll - cn->data.camera.roll) < 1e-3,
                                      "%s roll at %g: %g vs %g", *p, t, cs->roll,
                                      cn->data.camera.roll);
                    cams++;
                }
            }
        }
        tds_pose_free(ps);
        lib3ds_file_free(l);
        tds_free(f);
    }
    ck_assert_int_ge(total, 200);
    ck_assert_int_ge(cams, 50);
}
END_TEST

/* lib3ds gives a camera's child only the camera's position; the file's
 * ground truth says the child hangs from the camera's full frame: the
 * child's local matrix at the saved frame is the camera frame (right, up,
 * back; doc/conventions.md) times the child's own T R S. */
START_TEST(camera_child_full_frame)
{
    char path[1200];
    tds_file *f;
    tds_pose *ps;
    int i, found = 0;
    snprintf(path, sizeof path, "%s", ut_real_file("CameraRollAnimWithChildObject.3ds"));
    f = load_ours(path);
    ps = tds_pose_new(f);
    tds_eval(f, 0, ps);
    for (i = 0; i < f->nnodes; i++) {
        const tds_node *nd = &f->nodes[i];
        if (nd->type == TDS_NODE_OBJECT && nd->parent != TDS_NONE &&
            f->nodes[nd->parent].type == TDS_NODE_CAMERA) {
            const tds_camera_state *cs = &ps->camera[f->nodes[nd->parent].camera];
            /* the camera frame built here by hand from position and target */
            mx_vec3 fwd = mx_norm(mx_sub(cs->target, cs->position));
            mx_vec3 right = mx_norm(mx_cross(fwd, mx_v3(0, 0, 1)));
            mx_vec3 up = mx_cross(right, fwd);
            mx_vec3 pos = mx_v3(nd->pos.keys[0].v[0], nd->pos.keys[0].v[1], nd->pos.keys[0].v[2]);
            mx_vec3 w = mx_add(cs->position,
                               mx_add(mx_scale3(right, pos.x),
                                      mx_add(mx_scale3(up, pos.y), mx_scale3(fwd, -pos.z))));
            const mx_mat4 *m = &f->meshes[nd->mesh].local;
            ck_assert_double_eq_tol(cs->roll, 0, 1e-9); /* roll 0 at frame 0 in this file */
            ck_assert_msg(fabs(w.x - m->m[0][3]) < 1e-3 && fabs(w.y - m->m[1][3]) < 1e-3 &&
                              fabs(w.z - m->m[2][3]) < 1e-3,
                          "child origin (%g %g %g) vs M_local (%g %g %g)", w.x, w.y, w.z,
                          m->m[0][3], m->m[1][3], m->m[2][3]);
            ck_assert_double_lt(mx_rel_diff(ps->node_object[i], *m), 1e-4);
            found = 1;
        }
    }
    ck_assert(found);
    tds_pose_free(ps);
    tds_free(f);
}
END_TEST

START_TEST(normals_match_lib3ds)
{
    const char *const *p;
    int checked = 0;
    for (p = ut_real_files(); *p; p++) {
        tds_file *f = load_ours(*p);
        Lib3dsFile *l = load_lib3ds(*p);
        Lib3dsMesh *lm;
        int n = 0;
        for (lm = l->meshes; lm; lm = lm->next, n++) {
            const tds_mesh *m =
                &f->meshes[by_name(f->meshes, f->nmeshes, sizeof *f->meshes, lm->name)];
            Lib3dsVector *ref = malloc(sizeof(Lib3dsVector) * 3 * (lm->faces + 1));
            mx_vec3 *ours = malloc(sizeof *ours * 3 * (m->nfaces + 1));
            char *degen = calloc(m->nverts + 1, 1);
            uint32_t k;
            ck_assert_int_eq(tds_mesh_normals(m, ours), 0);
            lib3ds_mesh_calculate_normals(lm, ref);
            /* lib3ds gives a zero-area face the normal (1,0,0) and adds it
             * into its neighbours' sums; here such a face adds nothing.
             * Corners at the vertices of zero-area faces are compared
             * only where no such face is around. */
            for (k = 0; k < m->nfaces; k++) {
                const float *a = m->verts[m->faces[k].v[0]], *b = m->verts[m->faces[k].v[1]],
                            *c = m->verts[m->faces[k].v[2]];
                mx_vec3 x = mx_cross(mx_v3(b[0] - a[0], b[1] - a[1], b[2] - a[2]),
                                     mx_v3(c[0] - a[0], c[1] - a[1], c[2] - a[2]));
                if (mx_len(x) == 0)
                    degen[m->faces[k].v[0]] = degen[m->faces[k].v[1]] = degen[m->faces[k].v[2]] =
                        1;
            }
            for (k = 0; k < 3 * m->nfaces; k++) {
                double d = fabs(ours[k].x - ref[k][0]) + fabs(ours[k].y - ref[k][1]) +
                           fabs(ours[k].z - ref[k][2]);
                if (degen[m->faces[k / 3].v[k % 3]])
                    continue;
                ck_assert_msg(d < 1e-5, "%s mesh %s corner %u: (%g %g %g) vs lib3ds (%g %g %g)",
                              *p, m->name, k, ours[k].x, ours[k].y, ours[k].z, ref[k][0],
                              ref[k][1], ref[k][2]);
                checked++;
            }
            free(degen);
            free(ref);
            free(ours);
        }
        lib3ds_file_free(l);
        tds_free(f);
    }
    ck_assert_int_ge(checked, 1000);
}
END_TEST

/* a cube with every face in group 1 has corner normals along the
 * diagonals; in group 0 the face normals; with two groups, each side keeps
 * its own */
START_TEST(normals_by_hand)
{
    float v[8][3];
    static const unsigned q[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                                     {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
    tds_face faces[12];
    tds_mesh m;
    mx_vec3 out[36];
    int i, j, g;
    for (i = 0; i < 8; i++) {
        v[i][0] = (float)(i & 1);
        v[i][1] = (float)((i >> 1) & 1);
        v[i][2] = (float)((i >> 2) & 1);
    }
    memset(&m, 0, sizeof m);
    m.nverts = 8;
    m.nfaces = 12;
    m.verts = v;
    m.faces = faces;
    for (g = 0; g < 3; g++) {
        for (i = 0; i < 6; i++) {
            unsigned grp = g == 0 ? 1u : g == 1 ? 0u : (i < 2 ? 1u : 2u);
            faces[2 * i].v[0] = q[i][0];
            faces[2 * i].v[1] = q[i][1];
            faces[2 * i].v[2] = q[i][2];
            faces[2 * i + 1].v[0] = q[i][0];
            faces[2 * i + 1].v[1] = q[i][2];
            faces[2 * i + 1].v[2] = q[i][3];
            faces[2 * i].smoothing = faces[2 * i + 1].smoothing = grp;
        }
        ck_assert_int_eq(tds_mesh_normals(&m, out), 0);
        for (i = 0; i < 12; i++)
            for (j = 0; j < 3; j++) {
                unsigned vi = faces[i].v[j];
                mx_vec3 c = mx_v3(v[vi][0] - 0.5, v[vi][1] - 0.5, v[vi][2] - 0.5),
                        n = out[3 * i + j];
                mx_vec3 fn = mx_norm(mx_cross(mx_v3(v[faces[i].v[1]][0] - v[faces[i].v[0]][0],
                                                    v[faces[i].v[1]][1] - v[faces[i].v[0]][1],
                                                    v[faces[i].v[1]][2] - v[faces[i].v[0]][2]),
                                              mx_v3(v[faces[i].v[2]][0] - v[faces[i].v[0]][0],
                                                    v[faces[i].v[2]][1] - v[faces[i].v[0]][1],
                                                    v[faces[i].v[2]][2] - v[faces[i].v[0]][2])));
                if (g == 0) {
                    mx_vec3 d = mx_norm(c);
                    ck_assert_msg(mx_len(mx_sub(n, d)) < 1e-12, "smooth corner");
                } else if (g == 1) {
                    ck_assert_double_lt(mx_len(mx_sub(n, fn)), 1e-12);
                    ck_assert_double_gt(mx_dot(fn, c), 0); /* outward winding */
                } else {
                    /* faces 0-3 (group 1: the two z faces) and the others
                     * (group 2): each corner sums only its own group's
                     * distinct normals */
                    mx_vec3 expect;
                    if (i < 4)
                        expect = fn;
                    else {
                        mx_vec3 s = mx_v3(0, 0, 0);
                        if (c.x != 0)
                            s.x = c.x > 0 ? 1 : -1;
                        if (c.y != 0)
                            s.y = c.y > 0 ? 1 : -1;
                        expect = mx_norm(s);
                    }
                    ck_assert_msg(mx_len(mx_sub(n, expect)) < 1e-12, "face %d corner %d", i, j);
                }
            }
    }
}
END_TEST

Suite *suite_tds(void)
{
    Suite *s = suite_create("tds");
    TCase *t = tcase_create("real");
    tcase_set_timeout(t, 120);
    tcase_add_test(t, real_files_exist);
    tcase_add_test(t, counts_match_lib3ds);
    tcase_add_test(t, ground_truth_current_frame);
    tcase_add_test(t, keyframer_matches_lib3ds);
    tcase_add_test(t, camera_child_full_frame);
    tcase_add_test(t, normals_match_lib3ds);
    tcase_add_test(t, normals_by_hand);
    suite_add_tcase(s, t);
    return s;
}
