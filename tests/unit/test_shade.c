/* Shading against closed forms: a diffuse plane under an omni light
 * (thesis eq. 1.4: L = kd/pi Phi cos(theta) / (4 pi r^2)), a spot light's
 * cone, Snell's law and total internal reflection, the Phong lobe's peak,
 * a mirror showing what it faces, and the image's independence of the
 * thread count. */
#include <math.h>
#include <png.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "bsdf.h"
#include "mc.h"
#include "pt.h"
#include "render.h"
#include "scene.h"
#include "shade.h"
#include "tds_chunks.h"
#include "util.h"

/* a mesh of nv vertices and nf faces, face k of material mat[k] (one
 * group per material, in the order of first use) and, when smooth is not
 * NULL, of smoothing groups smooth[k] */
static void mesh(ut_buf *b, const char *name, int nv, const float (*v)[3], int nf,
                 const unsigned (*f)[3], const char *const *mat, const uint32_t *smooth)
{
    int i, j, k;
    ut_open(b, TDS_NAMED_OBJECT);
    ut_str(b, name);
    ut_open(b, TDS_N_TRI_OBJECT);
    ut_open(b, TDS_POINT_ARRAY);
    ut_u16(b, (unsigned)nv);
    for (i = 0; i < nv; i++)
        for (k = 0; k < 3; k++)
            ut_f32(b, v[i][k]);
    ut_close(b);
    ut_open(b, TDS_FACE_ARRAY);
    ut_u16(b, (unsigned)nf);
    for (i = 0; i < nf; i++) {
        for (k = 0; k < 3; k++)
            ut_u16(b, f[i][k]);
        ut_u16(b, 0);
    }
    for (i = 0; i < nf; i++) {
        int n = 0, seen = 0;
        for (j = 0; j < i; j++)
            seen |= !strcmp(mat[j], mat[i]);
        if (seen)
            continue;
        for (j = i; j < nf; j++)
            n += !strcmp(mat[j], mat[i]);
        ut_open(b, TDS_MSH_MAT_GROUP);
        ut_str(b, mat[i]);
        ut_u16(b, (unsigned)n);
        for (j = i; j < nf; j++)
            if (!strcmp(mat[j], mat[i]))
                ut_u16(b, (unsigned)j);
        ut_close(b);
    }
    if (smooth) {
        ut_open(b, TDS_SMOOTH_GROUP);
        for (i = 0; i < nf; i++)
            ut_u32(b, smooth[i]);
        ut_close(b);
    }
    ut_close(b);
    ut_close(b);
    ut_close(b);
}

/* a quad of one material: the faces (0,1,2) and (0,2,3) */
static void quad(ut_buf *b, const float v[4][3], const char *name, const char *mat)
{
    static const unsigned f[2][3] = {{0, 1, 2}, {0, 2, 3}};
    const char *m[2];
    m[0] = m[1] = mat;
    mesh(b, name, 4, v, 2, f, m, NULL);
}

static void material_rgb(ut_buf *b, const char *name, float grey)
{
    ut_open(b, TDS_MAT_ENTRY);
    ut_open(b, TDS_MAT_NAME);
    ut_str(b, name);
    ut_close(b);
    if (grey >= 0) {
        ut_open(b, TDS_MAT_DIFFUSE);
        ut_open(b, TDS_COLOR_F);
        ut_f32(b, grey);
        ut_f32(b, grey);
        ut_f32(b, grey);
        ut_close(b);
        ut_close(b);
    }
    ut_close(b);
}

static void material(ut_buf *b, const char *name)
{
    material_rgb(b, name, -1);
}

static void camera(ut_buf *b, float px, float py, float pz, float tx, float ty, float tz)
{
    ut_open(b, TDS_NAMED_OBJECT);
    ut_str(b, "Cam");
    ut_open(b, TDS_N_CAMERA);
    ut_f32(b, px);
    ut_f32(b, py);
    ut_f32(b, pz);
    ut_f32(b, tx);
    ut_f32(b, ty);
    ut_f32(b, tz);
    ut_f32(b, 0);
    ut_f32(b, 20);
    ut_close(b);
    ut_close(b);
}

/* an omni light "Lamp" at pos of colour (1, 0.5, 0.25), or with target a
 * spot light aimed there, hotspot 40 and falloff 60 degrees (full cones) */
static void lamp(ut_buf *b, const float pos[3], const float *target)
{
    int k;
    ut_open(b, TDS_NAMED_OBJECT);
    ut_str(b, "Lamp");
    ut_open(b, TDS_N_DIRECT_LIGHT);
    for (k = 0; k < 3; k++)
        ut_f32(b, pos[k]);
    ut_open(b, TDS_COLOR_F);
    ut_f32(b, 1);
    ut_f32(b, 0.5f);
    ut_f32(b, 0.25f);
    ut_close(b);
    if (target) {
        ut_open(b, TDS_DL_SPOTLIGHT);
        for (k = 0; k < 3; k++)
            ut_f32(b, target[k]);
        ut_f32(b, 40);
        ut_f32(b, 60);
        ut_close(b);
    }
    ut_close(b);
    ut_close(b);
}

/* a square 100 x 100 plane at z = 0 (two triangles, facing +z), grey
 * material of diffuse 0.5 and no specular part; an omni light at (0,0,h),
 * a spot light pointing down when asked; a camera above, looking down */
static void plane_scene(ut_buf *b, double h, int spot)
{
    static const float v[4][3] = {{-50, -50, 0}, {50, -50, 0}, {50, 50, 0}, {-50, 50, 0}};
    static const float down[3] = {0, 0, 0};
    float pos[3];
    pos[0] = pos[1] = 0;
    pos[2] = (float)h;
    memset(b, 0, sizeof *b);
    ut_open(b, TDS_M3DMAGIC);
    ut_open(b, TDS_MDATA);
    material_rgb(b, "Grey", 0.5f);
    quad(b, v, "Plane", "Grey");
    lamp(b, pos, spot ? down : NULL);
    camera(b, 0.01f, 0, 30, 0, 0, 0);
    ut_close(b);
    ut_close(b);
}

static const char *write_tmp(const ut_buf *b, const char *name)
{
    static char path[256];
    FILE *fp;
    snprintf(path, sizeof path, "/tmp/r_shade_%d_%s", (int)getpid(), name);
    fp = fopen(path, "wb");
    ck_assert_ptr_nonnull(fp);
    ck_assert_uint_eq(fwrite(b->d, 1, b->n, fp), b->n);
    fclose(fp);
    return path;
}

/* the integrators as these tests call them: with the parameters of the
 * options o, or of ut_options() when o is NULL */
static void params(const cfg_options *o, surface_params *sp, pt_params *pp)
{
    cfg_options d;
    if (!o) {
        ut_options(&d);
        o = &d;
    }
    surface_params_init(sp, o);
    pt_params_init(pp, o);
}

/* the radiance by RM_DIRECT_LIGHT (path 0) or the path tracer (1) */
static void radiance(int path, const cfg_options *o, const scene_scene *s, const scene_frame *fr,
                     mx_vec3 org, mx_vec3 dir, double L[3], surface_counters *c, rng_state *r)
{
    surface_params sp;
    pt_params pp;
    surface_ctx x;
    params(o, &sp, &pp);
    x.s = s;
    x.fr = fr;
    x.p = &sp;
    x.cancel = NULL;
    if (path) {
        /* the tests' own stream: independent numbers, drawn in order */
        sampler smp;
        smp.r = *r;
        smp.sobol = 0;
        smp.key = 0;
        smp.index = smp.rindex = 0;
        pt_radiance(&x, &pp, org, dir, L, c, &smp);
        *r = smp.r;
    } else
        shade_radiance(&x, org, dir, L, c, r);
}

static void dl(const cfg_options *o, const scene_scene *s, const scene_frame *fr, mx_vec3 org,
               mx_vec3 dir, double L[3], surface_counters *c, rng_state *r)
{
    radiance(0, o, s, fr, org, dir, L, c, r);
}

static void pt(const cfg_options *o, const scene_scene *s, const scene_frame *fr, mx_vec3 org,
               mx_vec3 dir, double L[3], surface_counters *c, rng_state *r)
{
    radiance(1, o, s, fr, org, dir, L, c, r);
}

static void build(scene_scene *s, const char *path, const char *set)
{
    cfg_options o;
    err_ctx e;
    ut_options(&o);
    o.render_mode = RM_DIRECT_LIGHT;
    err_init(&e, NULL, NULL);
    if (set)
        ck_assert_int_eq(cfg_set_arg(&o, set, &e), 0);
    ck_assert_msg(scene_build(s, path, &o, NULL, 0, &e) == 0, "%s", e.msg);
}

START_TEST(diffuse_plane_under_omni_light)
{
    ut_buf b;
    scene_scene s;
    scene_frame *fr;
    const char *path;
    double h = 7.0, x;
    /* the file's diffuse 0.5 as stored (color_encoding linear, the
     * thesis), and decoded by IEC 61966-2-1's formula (the default) */
    int srgb = _i;
    double kd = srgb ? pow((0.5 + 0.055) / 1.055, 2.4) : 0.5;
    plane_scene(&b, h, 0);
    path = write_tmp(&b, "plane.3ds");
    build(&s, path, srgb ? "color_encoding=srgb" : "color_encoding=linear");
    fr = scene_frame_new(&s);
    scene_frame_set(&s, fr, 0);
    for (x = 0; x < 40; x += 3.7) {
        double L[3], r2 = x * x + h * h, cost = h / sqrt(r2), phi[3] = {1000, 500, 250};
        surface_counters c;
        rng_state rs = rng_seed(1, 0, 0, 0);
        int k;
        memset(&c, 0, sizeof c);
        /* looking at (x, 0.3, 0) from above, at a slant */
        dl(NULL, &s, fr, mx_v3(x + 1, 0.3 - 2, 10), mx_v3(-1, 2, -10), L, &c, &rs);
        r2 += 0.09;
        cost = h / sqrt(r2);
        for (k = 0; k < 3; k++) {
            double want = kd / MX_PI * phi[k] * cost / (4 * MX_PI * r2);
            ck_assert_msg(fabs(L[k] - want) <= 1e-4 * want, "x=%g ch %d: %.9g vs %.9g", x, k,
                          L[k], want);
        }
    }
    /* seen from below, the plane's back is shaded as its own side, and
     * the light above does not reach it */
    {
        double L[3];
        surface_counters c;
        rng_state rs = rng_seed(1, 0, 0, 0);
        memset(&c, 0, sizeof c);
        dl(NULL, &s, fr, mx_v3(1, 1, -10), mx_v3(0, 0, 1), L, &c, &rs);
        ck_assert_double_eq(L[0], 0);
        ck_assert_double_eq(L[1], 0);
        ck_assert_double_eq(L[2], 0);
    }
    scene_frame_free(fr);
    scene_release(&s);
    unlink(path);
    ut_free(&b);
}
END_TEST

START_TEST(spot_light_cone)
{
    ut_buf b;
    scene_scene s;
    scene_frame *fr;
    const char *path;
    double h = 10, L[3];
    surface_counters c;
    rng_state rs = rng_seed(1, 0, 0, 0);
    plane_scene(&b, h, 1);
    path = write_tmp(&b, "spot.3ds");
    /* the expected values take the file's diffuse 0.5 as stored */
    build(&s, path, "color_encoding=linear");
    fr = scene_frame_new(&s);
    scene_frame_set(&s, fr, 0);
    memset(&c, 0, sizeof c);
    /* inside the hotspot (half angle 20 degrees): full omni value */
    dl(NULL, &s, fr, mx_v3(2, 0, 5), mx_v3(0, 0, -1), L, &c, &rs);
    {
        double r2 = 4 + h * h, want = 0.5 / MX_PI * 1000 * (h / sqrt(r2)) / (4 * MX_PI * r2);
        ck_assert_msg(fabs(L[0] - want) <= 1e-6 * want, "%.12g vs %.12g", L[0], want);
    }
    /* outside the falloff (half angle 30 degrees): dark */
    dl(NULL, &s, fr, mx_v3(6.5, 0, 5), mx_v3(0, 0, -1), L, &c, &rs);
    ck_assert_double_eq(L[0], 0);
    /* between: strictly between 0 and the omni value */
    dl(NULL, &s, fr, mx_v3(4.5, 0, 5), mx_v3(0, 0, -1), L, &c, &rs);
    {
        double r2 = 4.5 * 4.5 + h * h,
               omni = 0.5 / MX_PI * 1000 * (h / sqrt(r2)) / (4 * MX_PI * r2);
        ck_assert_double_gt(L[0], 0);
        ck_assert_double_lt(L[0], omni);
    }
    scene_frame_free(fr);
    scene_release(&s);
    unlink(path);
    ut_free(&b);
}
END_TEST

START_TEST(snell_and_total_internal_reflection)
{
    mx_vec3 n = mx_v3(0, 0, 1), t;
    double a = 30 * MX_PI / 180;
    mx_vec3 d = mx_v3(sin(a), 0, -cos(a));
    /* into glass: sin(theta_t) = sin(30) / 1.5 */
    ck_assert(bsdf_refract(d, n, 1 / 1.5, &t));
    ck_assert_double_eq_tol(t.x, 0.5 / 1.5, 1e-15);
    ck_assert_double_lt(t.z, 0);
    ck_assert_double_eq_tol(mx_len(t), 1, 1e-15);
    /* out of glass at 45 degrees: beyond the critical angle asin(1/1.5) */
    a = 45 * MX_PI / 180;
    d = mx_v3(sin(a), 0, -cos(a));
    ck_assert(!bsdf_refract(d, n, 1.5, &t));
    /* just below the critical angle it still refracts, nearly grazing */
    a = asin(1 / 1.5) - 1e-6;
    d = mx_v3(sin(a), 0, -cos(a));
    ck_assert(bsdf_refract(d, n, 1.5, &t));
    ck_assert_double_gt(t.x, 0.999);
    /* index 1: straight through */
    ck_assert(bsdf_refract(d, n, 1.0, &t));
    ck_assert_double_lt(mx_len(mx_sub(t, d)), 1e-15);
    /* mirror: r = d - 2 (n.d) n */
    t = bsdf_reflect(d, n);
    ck_assert_double_eq_tol(t.x, d.x, 1e-15);
    ck_assert_double_eq_tol(t.z, -d.z, 1e-15);
}
END_TEST

/* issue 15: the ray tree's cutoff (ray_weight_cutoff).  Two facing
 * planes of kr 0.5: a ray between them bounces until `recursion`; with
 * the cutoff 1e-3 its branch stops once its weight 0.5^k falls below it
 * (k = 10), with 0 (profile thesis) it goes the whole depth, unless the
 * render is cancelled */
START_TEST(ray_weight_cutoff_bounds_the_tree)
{
    static const float lo[4][3] = {{-5e3f, -5e3f, 0},
                                   {5e3f, -5e3f, 0},
                                   {5e3f, 5e3f, 0},
                                   {-5e3f, 5e3f, 0}};
    static const float hi[4][3] = {{-5e3f, -5e3f, 1},
                                   {-5e3f, 5e3f, 1},
                                   {5e3f, 5e3f, 1},
                                   {5e3f, -5e3f, 1}};
    static const char *const cuts[] = {"ray_weight_cutoff=1e-3", "ray_weight_cutoff=0"};
    static const long want[] = {10, 1001};
    double k3[3] = {0.5, 0.25, 0.1}, w;
    ut_buf b;
    const char *path;
    char tde[300];
    FILE *fp;
    int i;
    memset(&b, 0, sizeof b);
    ut_open(&b, TDS_M3DMAGIC);
    ut_open(&b, TDS_MDATA);
    material(&b, "Half");
    quad(&b, lo, "Low", "Half");
    quad(&b, hi, "High", "Half");
    ut_close(&b);
    ut_close(&b);
    path = write_tmp(&b, "mirrors.3ds");
    snprintf(tde, sizeof tde, "%.*s.3de", (int)strlen(path) - 4, path);
    fp = fopen(tde, "w");
    ck_assert_ptr_nonnull(fp);
    fputs("mat Half\nkd 0 0 0\nks 0 0 0\nkr 0.5 0.5 0.5\n", fp);
    fclose(fp);
    for (i = 0; i < 2; i++) {
        scene_scene s;
        scene_frame *fr;
        cfg_options o;
        err_ctx e;
        surface_counters c;
        surface_params sp;
        rng_state rs = rng_seed(1, 0, 0, 0);
        double L[3];
        ut_options(&o);
        o.render_mode = RM_DIRECT_LIGHT;
        err_init(&e, NULL, NULL);
        ck_assert_int_eq(cfg_set_arg(&o, "recursion=1000", &e), 0);
        ck_assert_int_eq(cfg_set_arg(&o, cuts[i], &e), 0);
        ck_assert_msg(scene_build(&s, path, &o, NULL, 0, &e) == 0, "%s", e.msg);
        fr = scene_frame_new(&s);
        scene_frame_set(&s, fr, 0);
        memset(&c, 0, sizeof c);
        dl(&o, &s, fr, mx_v3(0, 0, 0.5), mx_v3(0.01, 0.003, -1), L, &c, &rs);
        ck_assert_msg(c.rays == want[i], "%s: %ld rays, not %ld", cuts[i], c.rays, want[i]);
        /* the weight is the largest channel's product */
        surface_params_init(&sp, &o);
        ck_assert(surface_branch(&sp, 0.5, k3, &w) == (i == 1 || 0.25 >= 1e-3));
        ck_assert_double_eq_tol(w, 0.25, 1e-15);
        ck_assert_int_eq(surface_branch(&sp, 1e-3, k3, &w), i == 1);
        if (i == 1) {
            /* issue 22: once the render is cancelled the tree ends at
             * once, black (the frame is abandoned): 1001 rays become none */
            volatile sig_atomic_t cancel = 1;
            surface_ctx x;
            x.s = &s;
            x.fr = fr;
            x.p = &sp;
            x.cancel = &cancel;
            memset(&c, 0, sizeof c);
            shade_radiance(&x, mx_v3(0, 0, 0.5), mx_v3(0.01, 0.003, -1), L, &c, &rs);
            ck_assert_msg(c.rays == 0 && L[0] == 0 && L[1] == 0 && L[2] == 0, "%ld rays", c.rays);
        }
        scene_frame_free(fr);
        scene_release(&s);
    }
    unlink(tde);
    unlink(path);
    ut_free(&b);
}
END_TEST

/* issue 22: the ray tree's bound (SURFACE_TREE_RAYS).  A surface of kr
 * and kt that every branch meets again (a synthetic tree: each ray sees
 * radiance 1 and the surface): recursion 13 is the full binary tree,
 * 2^14 - 1 rays, to the bit; at 1000 the budget, split by the branches'
 * weights, keeps the full tree to depth 13 and the mirror side's one ray
 * more, and cuts the rest (the thesis' tree would be 2^1001 - 1 rays); a
 * light refraction branch (kt 0.1 beside kr 0.9) gets a tenth of it */
typedef struct {
    const surface_ctx *x;
    const surface_point *sp;
    surface_counters *c;
    long rays;
    long first; /* the rays of the camera ray's first branch (the refraction) */
} synthetic_tree;

static long synthetic_trace(void *user, mx_vec3 org, mx_vec3 dir, int depth, double weight,
                            long budget, double out[3])
{
    synthetic_tree *t = user;
    long used;
    (void)org;
    (void)dir;
    out[0] = out[1] = out[2] = 1;
    t->rays++;
    used = 1 + surface_specular(t->x, t->sp, depth, weight, budget - 1, synthetic_trace, t, t->c,
                                out);
    if (depth == 1 && t->first < 0)
        t->first = used;
    return used;
}

START_TEST(ray_tree_budget)
{
    static const int depth[] = {13, 1000, 1000};
    static const double kr[] = {0.4, 0.4, 0.9}, kt[] = {0.4, 0.4, 0.1};
    int i, k;
    for (i = 0; i < 3; i++) {
        scene_scene s;
        scene_material m;
        surface_point sp;
        surface_params p;
        surface_ctx x;
        surface_counters c;
        synthetic_tree t;
        double L[3], want = 0;
        long used;
        memset(&s, 0, sizeof s);
        memset(&m, 0, sizeof m);
        memset(&sp, 0, sizeof sp);
        memset(&c, 0, sizeof c);
        s.extent = 1;
        for (k = 0; k < 3; k++) {
            m.kr[k] = kr[i];
            m.kt[k] = kt[i];
        }
        m.ri = 1; /* straight through: every refraction is one */
        sp.m = &m;
        bsdf_of(&m, &sp.b); /* the material at the point, as surface_at sets it */
        sp.d = mx_v3(0, 0, -1);
        sp.wo = mx_v3(0, 0, 1);
        sp.n = sp.ngf = mx_v3(0, 0, 1);
        sp.front = 1;
        sp.above = mx_v3(0, 0, 1e-9);
        p.shadow_samples = 1;
        p.recursion = depth[i];
        p.cutoff = 0; /* profile thesis: by depth alone */
        x.s = &s;
        x.fr = NULL;
        x.p = &p;
        x.cancel = NULL;
        t.x = &x;
        t.sp = &sp;
        t.c = &c;
        t.rays = 0;
        t.first = -1;
        used = synthetic_trace(&t, sp.above, sp.d, 0, 1.0, SURFACE_TREE_RAYS, L);
        ck_assert_int_eq(used, t.rays);
        ck_assert_int_le(used, SURFACE_TREE_RAYS);
        if (i == 0) {
            for (k = 0; k <= 13; k++)
                want += pow(0.8, k);
            ck_assert_int_eq(used, 16383);
            ck_assert_int_eq(c.tree_cuts, 0);
        } else if (i == 1) {
            /* levels 0..13 whole, then one ray of 14 mirror reflections */
            for (k = 0; k <= 13; k++)
                want += pow(0.8, k);
            want += pow(0.4, 14);
            ck_assert_int_eq(used, 16384);
            ck_assert_int_eq(c.tree_cuts, 2 * 8192 + 1); /* the extra ray cuts its own two */
        }
        if (i < 2)
            ck_assert_msg(fabs(L[0] - want) < 1e-12 * want, "depth %d: %.15g, not %.15g",
                          depth[i], L[0], want);
        if (i == 2) {
            /* the refraction branch: 16383 x 0.1 rays at most, the
             * mirror's the rest */
            ck_assert_int_le(t.first, 1638);
            ck_assert_int_ge(t.first, 1500);
            ck_assert_int_ge(used, 16000);
            ck_assert_int_gt(c.tree_cuts, 0);
        }
    }
}
END_TEST

START_TEST(phong_lobe)
{
    bsdf b;
    double f[3];
    mx_vec3 n = mx_v3(0, 0, 1), wi = mx_norm(mx_v3(1, 0, 1)), wo = mx_norm(mx_v3(-1, 0, 1));
    int c;
    memset(&b, 0, sizeof b);
    for (c = 0; c < 3; c++) {
        b.k[BSDF_DIFFUSE][c] = 0.2;
        b.k[BSDF_GLOSSY][c] = 0.5;
    }
    b.ns = 64;
    bsdf_eval(&b, n, wi, wo, f); /* at the mirror direction: cos = 1 */
    ck_assert_double_eq_tol(f[0], 0.2 / MX_PI + 0.5 * 66 / (2 * MX_PI), 1e-12);
    wo = mx_norm(mx_v3(1, 0, 1)); /* back towards the light: cos = 0 */
    bsdf_eval(&b, n, wi, wo, f);
    ck_assert_double_eq_tol(f[0], 0.2 / MX_PI, 1e-12);
}
END_TEST

START_TEST(threads_do_not_change_the_image)
{
    char path[1200];
    cfg_options o;
    err_ctx e;
    render_scene *s;
    render_load_options lo;
    render_options ro;
    render_frame_stats st;
    img_rgb a, b2, c;
    snprintf(path, sizeof path, "%s", ut_real_file("test1.3ds"));
    ut_options(&o);
    /* loop 1: the path tracer with its default sampler (sobol), whose
     * scrambles take (seed, frame, pixel) and the pass, never the thread */
    o.render_mode = _i ? RM_PATH_TRACING : RM_DIRECT_LIGHT;
    o.res_x = 61;
    o.res_y = 37;
    o.pixel_samples = 3;
    o.path_samples = 3;
    err_init(&e, NULL, NULL);
    memset(&lo, 0, sizeof lo);
    ck_assert_int_eq(render_load(path, &o, &lo, &s, &e), 0);
    memset(&ro, 0, sizeof ro);
    ro.seed = 7;
    ro.threads = 1;
    ck_assert_int_eq(render_frame(s, 40, &ro, &a, &st, NULL, NULL, &e), 0);
    ro.threads = 3;
    ck_assert_int_eq(render_frame(s, 40, &ro, &b2, &st, NULL, NULL, &e), 0);
    ck_assert(memcmp(a.px, b2.px, sizeof *a.px * 3 * 61 * 37) == 0);
    ro.seed = 8; /* the jitter follows the seed */
    ck_assert_int_eq(render_frame(s, 40, &ro, &c, &st, NULL, NULL, &e), 0);
    ck_assert(memcmp(a.px, c.px, sizeof *a.px * 3 * 61 * 37) != 0);
    ck_assert_int_gt(st.rays, 61 * 37 * 3);
    img_free(&a);
    img_free(&b2);
    img_free(&c);
    render_free(s);
}
END_TEST

/* ---- Monte Carlo: closed forms the path tracer must meet -------------------- */

/* the six inward faces of the cube [-1,1]^3 (counter-clockwise seen from
 * inside), material `mat` */
static void inward_cube(ut_buf *b, const char *mat)
{
    static const float f[6][4][3] = {
        {{-1, -1, -1}, {-1, 1, -1}, {1, 1, -1}, {1, -1, -1}}, /* floor */
        {{-1, -1, 1}, {1, -1, 1}, {1, 1, 1}, {-1, 1, 1}},     /* ceiling */
        {{-1, -1, -1}, {1, -1, -1}, {1, -1, 1}, {-1, -1, 1}}, /* y = -1 */
        {{-1, 1, -1}, {-1, 1, 1}, {1, 1, 1}, {1, 1, -1}},     /* y = 1 */
        {{-1, -1, -1}, {-1, -1, 1}, {-1, 1, 1}, {-1, 1, -1}}, /* x = -1 */
        {{1, -1, -1}, {1, 1, -1}, {1, 1, 1}, {1, -1, 1}}};    /* x = 1 */
    static const char *names[6] = {"F0", "F1", "F2", "F3", "F4", "F5"};
    int i, k;
    for (i = 0; i < 6; i++) {
        float r[4][3]; /* listed outward: reversed to face the inside */
        for (k = 0; k < 4; k++)
            memcpy(r[k], f[i][3 - k], sizeof r[k]);
        quad(b, (const float(*)[3])r, names[i], mat);
    }
}

static const char *write_pair(const ut_buf *b, const char *name, const char *tde)
{
    static char path[256];
    char p2[300];
    FILE *fp;
    snprintf(path, sizeof path, "/tmp/r_mc_%d_%s.3ds", (int)getpid(), name);
    fp = fopen(path, "wb");
    ck_assert_ptr_nonnull(fp);
    ck_assert_uint_eq(fwrite(b->d, 1, b->n, fp), b->n);
    fclose(fp);
    snprintf(p2, sizeof p2, "/tmp/r_mc_%d_%s.3de", (int)getpid(), name);
    fp = fopen(p2, "w");
    fputs(tde, fp);
    fclose(fp);
    return path;
}

static void remove_pair(const char *path)
{
    char p2[300];
    snprintf(p2, sizeof p2, "%.*s.3de", (int)(strlen(path) - 4), path);
    unlink(p2);
    unlink(path);
}

/* a material with float diffuse and specular colours, shininess strength
 * in percent and, when tex is not NULL, texture map 1 */
static void material_spec(ut_buf *b, const char *name, const float kd[3], const float ks[3],
                          int strength, const char *tex)
{
    int k;
    ut_open(b, TDS_MAT_ENTRY);
    ut_open(b, TDS_MAT_NAME);
    ut_str(b, name);
    ut_close(b);
    ut_open(b, TDS_MAT_DIFFUSE);
    ut_open(b, TDS_COLOR_F);
    for (k = 0; k < 3; k++)
        ut_f32(b, kd[k]);
    ut_close(b);
    ut_close(b);
    ut_open(b, TDS_MAT_SPECULAR);
    ut_open(b, TDS_COLOR_F);
    for (k = 0; k < 3; k++)
        ut_f32(b, ks[k]);
    ut_close(b);
    ut_close(b);
    ut_open(b, TDS_MAT_SHIN2PCT);
    ut_open(b, TDS_INT_PERCENTAGE);
    ut_u16(b, (unsigned)strength);
    ut_close(b);
    ut_close(b);
    if (tex) {
        ut_open(b, TDS_MAT_TEXMAP);
        ut_open(b, TDS_MAT_MAPNAME);
        ut_str(b, tex);
        ut_close(b);
        ut_close(b);
    }
    ut_close(b);
}

static int mat_index(const scene_scene *s, const char *name)
{
    int i;
    for (i = 0; i < s->nmats; i++)
        if (!strcmp(s->mats[i].name, name))
            return i;
    ck_abort_msg("no material %s", name);
    return -1;
}

static double srgb(double c) /* IEC 61966-2-1, from the standard */
{
    return c <= 0.04045 ? c / 12.92 : pow((c + 0.055) / 1.055, 2.4);
}

/* Energy conservation (conventions.md, "Materials"): pyramob's case, a
 * gold diffuse colour with a grey specular one whose sum exceeds 1.  By
 * default kd and ks are scaled by one factor, so the specular colour stays
 * grey and the diffuse keeps its hue, and a coloured kt + kr above 1 is
 * divided by its largest channel; `profile thesis` scales each channel
 * alone (the grey turns blue).  The textured path (scene_coefficients) does
 * the same with the texel as kd. */
START_TEST(energy_conservation_keeps_hue)
{
    static const float v1[4][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
    static const float v2[4][3] = {{2, 0, 0}, {3, 0, 0}, {3, 1, 0}, {2, 1, 0}};
    static const float v3[4][3] = {{4, 0, 0}, {5, 0, 0}, {5, 1, 0}, {4, 1, 0}};
    static const float gold[3] = {1.0f, 0.766f, 0.336f}, grey[3] = {0.44f, 0.44f, 0.44f};
    static const float white[3] = {1, 1, 1}, half[3] = {0.5f, 0.5f, 0.5f};
    static const unsigned char yellow[3] = {255, 255, 0};
    char texname[64], texpath[128];
    const char *path;
    ut_buf b;
    png_image im;
    int thesis, k;
    snprintf(texname, sizeof texname, "r_mc_%d_yellow.png", (int)getpid());
    snprintf(texpath, sizeof texpath, "/tmp/%s", texname);
    memset(&im, 0, sizeof im);
    im.version = PNG_IMAGE_VERSION;
    im.width = im.height = 1;
    im.format = PNG_FORMAT_RGB;
    ck_assert(png_image_write_to_file(&im, texpath, 0, yellow, 0, NULL));
    memset(&b, 0, sizeof b);
    ut_open(&b, TDS_M3DMAGIC);
    ut_open(&b, TDS_MDATA);
    material_spec(&b, "Gold", gold, grey, 100, NULL);
    material_spec(&b, "Glass", white, white, 0, NULL);
    material_spec(&b, "Tex", white, half, 100, texname);
    quad(&b, v1, "A", "Gold");
    quad(&b, v2, "B", "Glass");
    quad(&b, v3, "C", "Tex");
    camera(&b, 0, -5, 5, 2, 0, 0);
    ut_close(&b);
    ut_close(&b);
    path = write_pair(&b, "energy_hue",
                      "mat Glass\nkd 0 0 0\nks 0 0 0\nkt 0.9 0.5 0.2\nkr 0.5 0.5 0.5\n");
    for (thesis = 0; thesis < 2; thesis++) {
        scene_scene s;
        cfg_options o;
        err_ctx e;
        const scene_material *g, *gl;
        double kd0[3], ks0[3], f, kd[3], ks[3];
        scene_hit h;
        cfg_defaults(&o); /* both profiles here, whatever R_PROFILE says */
        err_init(&e, NULL, NULL);
        if (thesis)
            ck_assert_int_eq(cfg_set(&o, "profile", "thesis", "test", &e), 0);
        ck_assert_msg(scene_build(&s, path, &o, NULL, 0, &e) == 0, "%s", e.msg);
        g = &s.mats[mat_index(&s, "Gold")];
        gl = &s.mats[mat_index(&s, "Glass")];
        for (k = 0; k < 3; k++) { /* the colours as read, before conservation */
            kd0[k] = thesis ? gold[k] : srgb(gold[k]);
            ks0[k] = thesis ? grey[k] : srgb(grey[k]);
        }
        ck_assert_double_gt(kd0[0] + ks0[0], 1); /* the case: red exceeds 1 */
        if (!thesis) {
            f = (1 - 0) / (kd0[0] + ks0[0]); /* red needs the most */
            for (k = 0; k < 3; k++) {
                ck_assert_double_eq_tol(g->kd[k], kd0[k] * f, 1e-12);
                ck_assert_double_eq_tol(g->ks[k], ks0[k] * f, 1e-12);
            }
            ck_assert_double_eq(g->ks[0], g->ks[1]);
            ck_assert_double_eq(g->ks[1], g->ks[2]); /* grey stays grey */
            for (k = 0; k < 3; k++) { /* kt + kr = 1.4 at most: all divided by 1.4 */
                ck_assert_double_eq_tol(gl->kt[k],
                                        (k == 0   ? 0.9
                                         : k == 1 ? 0.5
                                                  : 0.2) /
                                            1.4,
                                        1e-12);
                ck_assert_double_eq_tol(gl->kr[k], 0.5 / 1.4, 1e-12);
            }
        } else {
            for (k = 0; k < 3; k++) { /* each channel alone: to 1 where it exceeded */
                double sum = kd0[k] + ks0[k], fk = sum > 1 ? 1 / sum : 1;
                ck_assert_double_eq_tol(g->kd[k], kd0[k] * fk, 1e-12);
                ck_assert_double_eq_tol(g->ks[k], ks0[k] * fk, 1e-12);
            }
            ck_assert_double_gt(g->ks[2], g->ks[0] + 0.05); /* the grey turns blue */
            ck_assert_double_eq_tol(gl->kt[0], 0.9 / 1.4, 1e-12);
            ck_assert_double_eq_tol(gl->kr[0], 0.5 / 1.4, 1e-12);
            ck_assert_double_eq(gl->kt[1], 0.5);
            ck_assert_double_eq(gl->kt[2], 0.2);
            ck_assert_double_eq(gl->kr[1], 0.5);
        }
        /* a texel (1, 1, 0) as kd under a grey ks 0.5 (decoded by default) */
        memset(&h, 0, sizeof h);
        h.mat = mat_index(&s, "Tex");
        h.has_uv = 1;
        h.uv[0] = h.uv[1] = 0.5;
        ck_assert(tex_loaded(&s.mats[h.mat].tex));
        scene_coefficients(&s, &h, kd, ks);
        {
            double ksd = thesis ? 0.5 : srgb(0.5), fr = 1 / (1 + ksd);
            ck_assert_double_eq_tol(kd[0], fr, 1e-12);
            ck_assert_double_eq_tol(kd[1], fr, 1e-12);
            ck_assert_double_eq_tol(kd[2], 0, 1e-12);
            ck_assert_double_eq_tol(ks[0], ksd * fr, 1e-12);
            ck_assert_double_eq_tol(ks[2], thesis ? ksd : ksd * fr, 1e-12);
        }
        scene_release(&s);
    }
    remove_pair(path);
    unlink(texpath);
    ut_free(&b);
}
END_TEST

/* mean and standard error of the pixel values of channel 0 */
static void image_mean(const img_rgb *im, double *mean, double *se)
{
    double s = 0, s2 = 0;
    int i, n = im->w * im->h;
    for (i = 0; i < n; i++) {
        s += im->px[3 * i];
        s2 += (double)im->px[3 * i] * im->px[3 * i];
    }
    *mean = s / n;
    *se = sqrt(fmax(0, s2 / n - *mean * *mean) / (n - 1));
}

START_TEST(white_furnace)
{
    /* a closed diffuse enclosure of albedo a emitting Le everywhere: the
     * radiance is Le / (1 - a) (Le = M / pi = 1 here, a = 0.5 -> 2); with
     * pt_split chosen by the pilot (0), none (1) and four branches */
    static const int splits[] = {0, 1, 4};
    ut_buf b;
    const char *path;
    cfg_options o;
    err_ctx e;
    render_scene *s;
    render_options ro;
    render_frame_stats st;
    img_rgb im;
    double mean, se;
    memset(&b, 0, sizeof b);
    ut_open(&b, TDS_M3DMAGIC);
    ut_open(&b, TDS_MDATA);
    material(&b, "Wall");
    inward_cube(&b, "Wall");
    camera(&b, 0.1f, -0.2f, 0.05f, 0.5f, 0.7f, 0.3f);
    ut_close(&b);
    ut_close(&b);
    path = write_pair(&b, "furnace",
                      "lom Wall 1 1 1 3.14159265358979\nmat Wall\nkd 0.5 0.5 0.5\nks 0 0 0\n");
    ut_options(&o);
    o.render_mode = RM_PATH_TRACING;
    o.res_x = o.res_y = 24;
    o.path_samples = 64;
    o.pt_split = splits[_i];
    err_init(&e, NULL, NULL);
    ck_assert_msg(render_load(path, &o, NULL, &s, &e) == 0, "%s", e.msg);
    memset(&ro, 0, sizeof ro);
    ro.seed = 3;
    ck_assert_int_eq(render_frame(s, 0, &ro, &im, &st, NULL, NULL, &e), 0);
    ck_assert_int_eq(st.split >= 1 && (!splits[_i] || st.split == splits[_i]), 1);
    image_mean(&im, &mean, &se);
    /* se below 0.03, not 0.02: the next event's 1/r^2 on the cube's own
     * walls near its edges has a heavy tail, so that se itself scatters
     * with the random numbers (the independent sampler of profile thesis:
     * 0.008-0.021 over seeds 3-7 at the same mean); a 5 % error in the
     * mean is still more than three times 0.03 */
    ck_assert_msg(fabs(mean - 2.0) < 4 * se && se < 0.03,
                  "furnace, pt_split %d (%d): %g +- %g, want 2", splits[_i], st.split, mean, se);
    img_free(&im);
    render_free(s);
    remove_pair(path);
    ut_free(&b);
}
END_TEST

/* irradiance from a Lambertian polygon of exitance M at point x with normal
 * n: E = M/(2 pi) sum_i beta_i n.(R_i x R_i+1)/|R_i x R_i+1| (Lambert) */
static double polygon_irradiance(const mx_vec3 *v, int nv, mx_vec3 x, mx_vec3 n, double M)
{
    double sum = 0;
    int i;
    for (i = 0; i < nv; i++) {
        mx_vec3 a = mx_norm(mx_sub(v[i], x)), c = mx_norm(mx_sub(v[(i + 1) % nv], x));
        mx_vec3 g = mx_norm(mx_cross(a, c));
        sum += acos(fmax(-1, fmin(1, mx_dot(a, c)))) * mx_dot(n, g);
    }
    return M / (2 * MX_PI) * fabs(sum);
}

START_TEST(white_furnace_photon_modes)
{
    /* the same furnace, photon modes: direct light from shadow rays and
     * indirect from the global map (directly, or by final gathering) must
     * add up to Le / (1 - a) = 2 as well, within the estimate's bias */
    ut_buf b;
    const char *path;
    cfg_options o;
    err_ctx e;
    render_scene *s;
    render_options ro;
    render_frame_stats st;
    img_rgb im;
    double mean, se;
    int mode;
    memset(&b, 0, sizeof b);
    ut_open(&b, TDS_M3DMAGIC);
    ut_open(&b, TDS_MDATA);
    material(&b, "Wall");
    inward_cube(&b, "Wall");
    camera(&b, 0.1f, -0.2f, 0.05f, 0.5f, 0.7f, 0.3f);
    ut_close(&b);
    ut_close(&b);
    path = write_pair(&b, "furnace_pm",
                      "lom Wall 1 1 1 3.14159265358979\nmat Wall\nkd 0.5 0.5 0.5\nks 0 0 0\n");
    for (mode = RM_MONTE_CARLO_FAST; mode <= RM_MONTE_CARLO; mode++) {
        ut_options(&o);
        o.render_mode = mode;
        o.res_x = o.res_y = 16;
        o.shadow_ray_samples = 64;
        o.max_photon_count = 50000;
        o.final_gather_diffuse_samples = 8;
        err_init(&e, NULL, NULL);
        ck_assert_msg(render_load(path, &o, NULL, &s, &e) == 0, "%s", e.msg);
        memset(&ro, 0, sizeof ro);
        ro.seed = 4;
        ck_assert_int_eq(render_frame(s, 0, &ro, &im, &st, NULL, NULL, &e), 0);
        ck_assert_int_eq(st.photons_global, 50000); /* max_photon_count bounds the map */
        ck_assert_int_eq(st.photons_caustic, 0);    /* no specular surface: none traced */
        image_mean(&im, &mean, &se);
        ck_assert_msg(fabs(mean - 2.0) < 0.06, "mode %d: furnace %g, want 2", mode, mean);
        img_free(&im);
        render_free(s);
    }
    remove_pair(path);
    ut_free(&b);
}
END_TEST

START_TEST(plane_under_square_light)
{
    static const float lv[4][3] = {{-1, -1, 3},
                                   {-1, 1, 3},
                                   {1, 1, 3},
                                   {1, -1, 3}}; /* faces down */
    static const float pv[4][3] = {{-50, -50, 0}, {50, -50, 0}, {50, 50, 0}, {-50, 50, 0}};
    mx_vec3 poly[4];
    ut_buf b;
    const char *path;
    scene_scene s;
    scene_frame *fr;
    cfg_options o;
    err_ctx e;
    int i, k;
    memset(&b, 0, sizeof b);
    ut_open(&b, TDS_M3DMAGIC);
    ut_open(&b, TDS_MDATA);
    material(&b, "Grey");
    material(&b, "Light");
    quad(&b, pv, "Plane", "Grey");
    quad(&b, lv, "Lamp", "Light");
    camera(&b, 0, -5, 5, 0, 0, 0);
    ut_close(&b);
    ut_close(&b);
    path = write_pair(&b, "square",
                      "lom Light 1 1 1 10\nmat Light\nkd 0 0 0\nmat Grey\nkd 0.5 0.5 0.5\n");
    for (i = 0; i < 4; i++)
        poly[i] = mx_v3(lv[i][0], lv[i][1], lv[i][2]);
    ut_options(&o);
    o.shadow_ray_samples = 4096;
    err_init(&e, NULL, NULL);
    ck_assert_msg(scene_build(&s, path, &o, NULL, 0, &e) == 0, "%s", e.msg);
    fr = scene_frame_new(&s);
    scene_frame_set(&s, fr, 0);
    for (k = 0; k < 5; k++) {
        mx_vec3 x = mx_v3(0.7 * k, 0.3 * k, 0);
        double want = 0.5 / MX_PI * polygon_irradiance(poly, 4, x, mx_v3(0, 0, 1), 10), L[3],
               sum = 0, sum2 = 0, mean, se;
        surface_counters c;
        rng_state r = rng_seed(5, 0, (uint64_t)k, 0);
        int n = 20000;
        memset(&c, 0, sizeof c);
        /* RM_DIRECT_LIGHT: eq. 2.10 with 4096 stratified samples */
        dl(&o, &s, fr, mx_add(x, mx_v3(0.2, 0.1, 1)), mx_v3(-0.2, -0.1, -1), L, &c, &r);
        ck_assert_msg(fabs(L[0] - want) < 0.005 * want, "direct at %d: %g vs %g", k, L[0], want);
        /* the path tracer: unbiased, within 4 standard errors */
        for (i = 0; i < n; i++) {
            pt(&o, &s, fr, mx_add(x, mx_v3(0.2, 0.1, 1)), mx_v3(-0.2, -0.1, -1), L, &c, &r);
            sum += L[0];
            sum2 += L[0] * L[0];
        }
        mean = sum / n;
        se = sqrt((sum2 / n - mean * mean) / (n - 1));
        ck_assert_msg(fabs(mean - want) < 4 * se + 1e-12, "path tracer at %d: %g +- %g vs %g", k,
                      mean, se, want);
    }
    scene_frame_free(fr);
    scene_release(&s);
    remove_pair(path);
    ut_free(&b);
}
END_TEST

static double chi2_critical(int df)
{
    /* Wilson-Hilferty approximation of the 0.999 quantile */
    double z = 3.090232, h = 2.0 / (9 * df);
    return df * pow(1 - h + z * sqrt(h), 3);
}

START_TEST(phong_sampler_chi_square)
{
    static const double exps[] = {1, 2, 10, 64, 300, 1000, 10000};
    unsigned e;
    for (e = 0; e < sizeof exps / sizeof exps[0]; e++) {
        double ns = exps[e], amax = fmin(MX_PI / 2, 6 / sqrt(ns + 1)), chi = 0, chiphi = 0;
        enum { B = 40, N = 200000 };
        long bins[B + 1], phib[B];
        mx_vec3 axis = mx_norm(mx_v3(0.3, -0.5, 0.8)), t1, t2;
        rng_state r = rng_seed(11, (uint64_t)e, 0, 0);
        int i;
        memset(bins, 0, sizeof bins);
        memset(phib, 0, sizeof phib);
        mc_basis(axis, &t1, &t2);
        for (i = 0; i < N; i++) {
            mx_vec3 w = mc_phong(axis, ns, rng_uniform(&r), rng_uniform(&r));
            double a = acos(fmin(1, mx_dot(w, axis))), ph = atan2(mx_dot(w, t2), mx_dot(w, t1));
            int k = (int)(a / amax * B);
            ck_assert_double_eq_tol(mx_len(w), 1, 1e-12);
            bins[k < B ? k : B]++;
            k = (int)((ph + MX_PI) / (2 * MX_PI) * B);
            phib[k < B ? (k < 0 ? 0 : k) : B - 1]++;
            /* the density the estimator divides by is the same one */
            ck_assert_msg(fabs(mc_phong_pdf(axis, ns, w) -
                               (ns + 1) / (2 * MX_PI) * pow(cos(a), ns)) <=
                              1e-9 * (1 + mc_phong_pdf(axis, ns, w)),
                          "pdf %.17g vs %.17g", mc_phong_pdf(axis, ns, w),
                          (ns + 1) / (2 * MX_PI) * pow(cos(a), ns));
        }
        /* expected from the analytic density (ns+1)/(2 pi) cos^ns a:
         * P(a0 <= alpha < a1) = cos^(ns+1)(a0) - cos^(ns+1)(a1) */
        for (i = 0; i <= B; i++) {
            double a0 = amax * i / B, a1 = i < B ? amax * (i + 1) / B : MX_PI / 2;
            double p = pow(cos(a0), ns + 1) - pow(cos(a1), ns + 1), ex = p * N;
            if (ex < 5) /* too few to test: counted with the rest */
                continue;
            chi += (bins[i] - ex) * (bins[i] - ex) / ex;
        }
        for (i = 0; i < B; i++) {
            double ex = (double)N / B;
            chiphi += (phib[i] - ex) * (phib[i] - ex) / ex;
        }
        ck_assert_msg(chi < chi2_critical(B), "n = %g: chi-square %g of alpha", ns, chi);
        ck_assert_msg(chiphi < chi2_critical(B - 1), "n = %g: chi-square %g of phi", ns, chiphi);
    }
}
END_TEST

/* mc_sincos_turn, the samplers' polynomial sin and cos of 2 pi u, against
 * libm over [0, 1] (every octant, its ends and the points either side) */
/* pt_split 0's choice from the pilot's numbers: the whole k least in
 * (v_first + v_branch / k) (cost_first + k cost_branch), near the
 * closed form sqrt(v_branch cost_first / (v_first cost_branch)) */
START_TEST(split_choice_minimises_error_times_cost)
{
    pt_pilot pl;
    struct {
        double vf, vb, cf, cb;
        int want;
    } c[] = {
        {1, 4, 1, 1, 2},         /* sqrt(4) */
        {1, 16, 1, 1, 4},        /* sqrt(16) */
        {1, 16, 1, 4, 2},        /* dearer branches: sqrt(4) */
        {1, 1, 1, 1, 1},         /* sqrt(1) */
        {1, 1000, 1, 1, 8},      /* sqrt(1000) = 31.6, capped at PT_SPLIT_MAX */
        {0, 1, 1, 1, 8},         /* the first part does not vary: as many as allowed */
        {-0.1, 1, 1, 1, 8},      /* nor does it where the pilot's estimate falls below 0 */
        {1, 0, 1, 1, 1},         /* the branches do not differ */
        {1, 4, 1, 0, 1},         /* no path reached a rough vertex */
        {2, 3 * 3 * 2, 1, 1, 3}, /* sqrt(9) */
    };
    size_t i;
    for (i = 0; i < sizeof c / sizeof c[0]; i++) {
        memset(&pl, 0, sizeof pl);
        pl.v_first = c[i].vf;
        pl.v_branch = c[i].vb;
        pl.cost_first = c[i].cf;
        pl.cost_branch = c[i].cb;
        ck_assert_msg(pt_pilot_split(&pl) == c[i].want, "case %zu: %d, want %d", i,
                      pt_pilot_split(&pl), c[i].want);
    }
}
END_TEST

START_TEST(sincos_turn_matches_libm)
{
    int i, k;
    for (i = 0; i <= 400000; i++) {
        double u0 = i / 400000.0;
        for (k = -1; k <= 1; k++) {
            double u = k < 0 ? nextafter(u0, 0) : k > 0 ? nextafter(u0, 1) : u0, s, c;
            if (u > 1)
                continue;
            mc_sincos_turn(u, &s, &c);
            ck_assert_msg(fabs(s - sin(2 * MX_PI * u)) < 1.5e-15 &&
                              fabs(c - cos(2 * MX_PI * u)) < 1.5e-15,
                          "u %.17g: %.17g %.17g", u, s, c);
        }
    }
}
END_TEST

START_TEST(cosine_sampler_chi_square)
{
    enum { B = 40, N = 200000 };
    long bins[B];
    double chi = 0;
    mx_vec3 n = mx_norm(mx_v3(-0.2, 0.9, 0.1));
    rng_state r = rng_seed(12, 0, 0, 0);
    int i;
    memset(bins, 0, sizeof bins);
    for (i = 0; i < N; i++) {
        double c = mx_dot(mc_cosine(n, rng_uniform(&r), rng_uniform(&r)), n);
        int k = (int)(c * c * B); /* p = cos/pi: cos^2 is uniform */
        ck_assert_double_ge(c, 0);
        bins[k < B ? k : B - 1]++;
    }
    for (i = 0; i < B; i++)
        chi += (bins[i] - (double)N / B) * (bins[i] - (double)N / B) / ((double)N / B);
    ck_assert_msg(chi < chi2_critical(B - 1), "chi-square %g", chi);
}
END_TEST

START_TEST(white_phong_sphere_conserves_energy)
{
    /* a sphere with kd + ks = 1 inside an enclosure that only emits
     * (Le = 1, albedo 0): it can reflect at most what it receives */
    ut_buf b;
    const char *path;
    scene_scene s;
    scene_frame *fr;
    cfg_options o;
    err_ctx e;
    rng_state r = rng_seed(9, 0, 0, 0);
    surface_counters c;
    double sum = 0, sum2 = 0, mean, se, L[3];
    int i, n = 40000, hits = 0;
    static const float sv[6][3] = {{0.3f, 0, 0},  {-0.3f, 0, 0}, {0, 0.3f, 0},
                                   {0, -0.3f, 0}, {0, 0, 0.3f},  {0, 0, -0.3f}};
    static const unsigned sf[8][3] = {{0, 2, 4}, {2, 1, 4}, {1, 3, 4}, {3, 0, 4},
                                      {2, 0, 5}, {1, 2, 5}, {3, 1, 5}, {0, 3, 5}};
    memset(&b, 0, sizeof b);
    ut_open(&b, TDS_M3DMAGIC);
    ut_open(&b, TDS_MDATA);
    material(&b, "Wall");
    material(&b, "White");
    inward_cube(&b, "Wall");
    ut_open(&b, TDS_NAMED_OBJECT); /* an octahedron: flat facets, every normal direction */
    ut_str(&b, "Ball");
    ut_open(&b, TDS_N_TRI_OBJECT);
    ut_open(&b, TDS_POINT_ARRAY);
    ut_u16(&b, 6);
    for (i = 0; i < 6; i++) {
        ut_f32(&b, sv[i][0]);
        ut_f32(&b, sv[i][1]);
        ut_f32(&b, sv[i][2]);
    }
    ut_close(&b);
    ut_open(&b, TDS_FACE_ARRAY);
    ut_u16(&b, 8);
    for (i = 0; i < 8; i++) {
        ut_u16(&b, sf[i][0]);
        ut_u16(&b, sf[i][1]);
        ut_u16(&b, sf[i][2]);
        ut_u16(&b, 0);
    }
    ut_open(&b, TDS_MSH_MAT_GROUP);
    ut_str(&b, "White");
    ut_u16(&b, 8);
    for (i = 0; i < 8; i++)
        ut_u16(&b, (unsigned)i);
    ut_close(&b);
    ut_close(&b);
    ut_close(&b);
    ut_close(&b);
    camera(&b, 0, -0.9f, 0, 0, 0, 0);
    ut_close(&b);
    ut_close(&b);
    path = write_pair(&b, "energy",
                      "lom Wall 1 1 1 3.14159265358979\nmat Wall\nkd 0 0 0\n"
                      "mat White\nkd 0.5 0.5 0.5\nks 0.5 0.5 0.5\nns 20\n");
    ut_options(&o);
    err_init(&e, NULL, NULL);
    ck_assert_msg(scene_build(&s, path, &o, NULL, 0, &e) == 0, "%s", e.msg);
    fr = scene_frame_new(&s);
    scene_frame_set(&s, fr, 0);
    memset(&c, 0, sizeof c);
    for (i = 0; i < n; i++) {
        /* rays from the camera at the ball, over its visible facets */
        mx_vec3 d = mx_sub(mx_v3(0.2 * (rng_uniform(&r) - 0.5), 0, 0.2 * (rng_uniform(&r) - 0.5)),
                           mx_v3(0, -0.9, 0));
        scene_hit h;
        if (!scene_intersect(&s, fr, mx_v3(0, -0.9, 0), d, 0, HUGE_VAL, &h, NULL) ||
            s.mats[h.mat].is_light)
            continue;
        pt(&o, &s, fr, mx_v3(0, -0.9, 0), d, L, &c, &r);
        sum += L[0];
        sum2 += L[0] * L[0];
        hits++;
    }
    mean = sum / hits;
    se = sqrt((sum2 / hits - mean * mean) / (hits - 1));
    ck_assert_int_gt(hits, n / 2);
    ck_assert_msg(mean <= 1 + 4 * se, "reflects %g +- %g of 1", mean, se);
    ck_assert_msg(mean > 0.7, "reflects only %g", mean); /* and not nothing */
    scene_frame_free(fr);
    scene_release(&s);
    remove_pair(path);
    ut_free(&b);
}
END_TEST

START_TEST(path_tracer_equals_direct_light_where_only_that_exists)
{
    /* one omni light over a plane that sees nothing else: no indirect
     * light, one light chosen with probability 1, so every path sample is
     * the direct-light value itself */
    ut_buf b;
    scene_scene s;
    scene_frame *fr;
    const char *path;
    double x;
    plane_scene(&b, 6.0, 0);
    path = write_tmp(&b, "ptdl.3ds");
    build(&s, path, NULL);
    fr = scene_frame_new(&s);
    scene_frame_set(&s, fr, 0);
    for (x = 0; x < 30; x += 2.9) {
        double a[3], p[3];
        surface_counters c;
        rng_state r = rng_seed(1, 0, 0, 0);
        int k;
        memset(&c, 0, sizeof c);
        dl(NULL, &s, fr, mx_v3(x + 1, 2, 10), mx_v3(-1, -2, -10), a, &c, &r);
        pt(NULL, &s, fr, mx_v3(x + 1, 2, 10), mx_v3(-1, -2, -10), p, &c, &r);
        for (k = 0; k < 3; k++)
            ck_assert_msg(fabs(a[k] - p[k]) <= 1e-12 * a[k] && a[k] > 0, "%g: %g vs %g", x, a[k],
                          p[k]);
    }
    scene_frame_free(fr);
    scene_release(&s);
    unlink(path);
    ut_free(&b);
}
END_TEST

/* rng.h's sampler: SAMPLER_SOBOL's first 2^m samples of every pixel and
 * dimension are a (0,m,2)-net (one point in every elementary interval of
 * area 2^-m, of every shape) and stratified in 1D; SAMPLER_INDEPENDENT is
 * rng_seed's stream */
START_TEST(sobol_sampler_stratifies)
{
    int px, dim, m, a, k;
    for (px = 0; px < 40; px++)
        for (dim = 0; dim < 12; dim++)
            for (m = 2; m <= 6; m += 2) {
                int n = 1 << m, cells[64], c1[64];
                double u[64][2];
                for (k = 0; k < n; k++) {
                    sampler smp;
                    double v;
                    sampler_start(&smp, SAMPLER_SOBOL, 7, 3, (uint64_t)px, (uint64_t)k);
                    sampler_2d(&smp, dim, &u[k][0], &u[k][1]);
                    v = sampler_1d(&smp, dim);
                    ck_assert(u[k][0] >= 0 && u[k][0] < 1 && u[k][1] >= 0 && u[k][1] < 1);
                    ck_assert(v >= 0 && v < 1);
                    c1[k] = (int)(v * n);
                }
                for (k = 0; k < n; k++)
                    cells[k] = 0;
                for (k = 0; k < n; k++)
                    cells[c1[k]]++;
                for (k = 0; k < n; k++)
                    ck_assert_int_eq(cells[k], 1);
                for (a = 0; a <= m; a++) { /* 2^a columns, 2^(m-a) rows */
                    for (k = 0; k < n; k++)
                        cells[k] = 0;
                    for (k = 0; k < n; k++)
                        cells[(int)(u[k][0] * (1 << a)) * (1 << (m - a)) +
                              (int)(u[k][1] * (1 << (m - a)))]++;
                    for (k = 0; k < n; k++)
                        ck_assert_msg(cells[k] == 1, "pixel %d dim %d n %d shape %d", px, dim, n,
                                      a);
                }
            }
    { /* each pixel and each dimension its own scramble: the first points of
       * pixels 0 and 1, and of dimensions 0 and 1, all differ */
        sampler a0, a1;
        double p0[2], p1[2], d1[2];
        sampler_start(&a0, SAMPLER_SOBOL, 7, 3, 0, 0);
        sampler_start(&a1, SAMPLER_SOBOL, 7, 3, 1, 0);
        sampler_2d(&a0, 0, &p0[0], &p0[1]);
        sampler_2d(&a1, 0, &p1[0], &p1[1]);
        sampler_2d(&a0, 1, &d1[0], &d1[1]);
        ck_assert(p0[0] != p1[0] && p0[1] != p1[1]);
        ck_assert(p0[0] != d1[0] && p0[1] != d1[1]);
        ck_assert(sampler_1d(&a0, 2) != sampler_1d(&a1, 2));
        ck_assert(sampler_1d(&a0, 2) != sampler_1d(&a0, 3));
    }
    {
        sampler smp;
        rng_state r = rng_seed(7, 3, 5, 2);
        double u1, u2;
        sampler_start(&smp, SAMPLER_INDEPENDENT, 7, 3, 5, 2);
        ck_assert(sampler_1d(&smp, 4) == rng_uniform(&r));
        sampler_2d(&smp, 9, &u1, &u2);
        ck_assert(u1 == rng_uniform(&r));
        ck_assert(u2 == rng_uniform(&r));
    }
}
END_TEST

/* ---- next events through planar mirrors (pt_mirror_nee) ---------------------- */

/* scene.c's planar mirrors: an object whose every face reflects, on one
 * plane, with smoothed normals on that plane's normal; its plane follows
 * its keyframer node from frame to frame */
START_TEST(planar_mirrors_are_found)
{
    /* on the plane x = z, smoothed (a flat group keeps its normals) */
    static const float flat[4][3] = {{0, 0, 0}, {0, 2, 0}, {1, 2, 1}, {1, 0, 1}};
    /* a corner lifted by 0.5 % of the size: folded */
    static const float bent[4][3] = {{0, 0, 5}, {2, 0, 5}, {2, 2, 5.01f}, {0, 2, 5}};
    static const float matte[4][3] = {{0, 0, 8}, {2, 0, 8}, {2, 2, 8}, {0, 2, 8}};
    /* a big face and a sliver whose far vertex is off the plane by less
     * than the plane's tolerance, but whose normal tilts by 8 degrees:
     * smoothed over both, every normal bends */
    static const float sliver[4][3] = {{20, 0, 0}, {30, 0, 0}, {20, 10, 0}, {25, 5.0001f, 1e-5f}};
    static const unsigned quadf[2][3] = {{0, 1, 2}, {0, 2, 3}},
                          sliverf[2][3] = {{0, 1, 2}, {1, 3, 2}};
    static const uint32_t one[2] = {1, 1};
    static const char *const mirror2[2] = {"Mirror", "Mirror"}, *const half[2] = {"Mirror",
                                                                                  "Grey"};
    ut_buf b;
    const char *path;
    scene_scene s;
    scene_frame *fr;
    cfg_options o;
    err_ctx e;
    int i, f;
    memset(&b, 0, sizeof b);
    ut_open(&b, TDS_M3DMAGIC);
    ut_open(&b, TDS_MDATA);
    material(&b, "Mirror");
    material(&b, "Grey");
    mesh(&b, "Flat", 4, flat, 2, quadf, mirror2, one);
    mesh(&b, "Bent", 4, bent, 2, quadf, mirror2, NULL);
    mesh(&b, "Half", 4, matte, 2, quadf, half, NULL);
    mesh(&b, "Sliver", 4, sliver, 2, sliverf, mirror2, one);
    camera(&b, 0, -20, 5, 0, 0, 0);
    ut_close(&b);
    ut_moving_node(&b, "Flat"); /* by (10, 0, 0) from frame 0 to 10 */
    ut_close(&b);
    path = write_pair(&b, "planar",
                      "mat Mirror\nkd 0 0 0\nkr 0.9 0.9 0.9\nmat Grey\nkd 0.5 0.5 0.5\n");
    ut_options(&o);
    err_init(&e, NULL, NULL);
    ck_assert_msg(scene_build(&s, path, &o, NULL, 0, &e) == 0, "%s", e.msg);
    for (i = 0; i < s.nobjs; i++)
        ck_assert_msg(s.objs[i].planar_mirror == !strcmp(s.objs[i].name, "Flat"),
                      "%s: planar_mirror %d", s.objs[i].name, s.objs[i].planar_mirror);
    ck_assert_int_eq(s.nmirrors, 1);
    ck_assert_str_eq(s.objs[s.places[s.mirrors[0]].obj].name, "Flat");
    fr = scene_frame_new(&s);
    for (f = 0; f <= 10; f += 5) {
        const scene_mirror_state *ms = &fr->mirrors[0];
        mx_vec3 corner = mx_v3(f, 0, 0), far = mx_v3(f + 1, 2, 1);
        scene_frame_set(&s, fr, f);
        ck_assert_int_eq(fr->nmirrors, 1);
        ck_assert_int_eq(ms->place, s.mirrors[0]);
        ck_assert_double_eq_tol(fabs(mx_dot(ms->n, mx_v3(1, 0, -1))), sqrt(2), 1e-12);
        ck_assert_double_eq_tol(mx_dot(mx_sub(corner, ms->p), ms->n), 0, 1e-9);
        ck_assert_double_eq_tol(mx_dot(mx_sub(far, ms->p), ms->n), 0, 1e-9);
        ck_assert_double_eq_tol(ms->box.lo.x, f, 1e-9);
        ck_assert_double_eq_tol(ms->box.hi.z, 1, 1e-9);
    }
    scene_frame_free(fr);
    scene_release(&s);
    remove_pair(path);
    ut_free(&b);
}
END_TEST

/* a floor of three small diffuse patches (kd 0.5, 0.2 x 0.2) at z = 0,
 * x = 0, 7.46 and 12; a mirror (kr 0.8, 20 x 20) at z = 10 above them;
 * and either a light at (0, 0, 4) (an omni, or a spot aimed up at the
 * mirror) or an area light "Light" of exitance 10, 1 x 1 around
 * (3, 0, 4), facing up; with `under` a second mirror, 1 x 1 upright at
 * x = -30 far below the floor, which nothing above the floor's front can
 * reach and which sends what falls on it further down (so a next event
 * through it, chosen half the time, finds nothing and the other counts
 * twice; one parallel to the first would add images of images).
 * The patches are so small that the light they send each other through
 * the mirror is below 1e-4 of what they receive. */
static const double patch_x[3] = {0, 7.46, 12};

static const char *mirror_scene(ut_buf *b, int light, int under)
{
    static const float mv[4][3] = {{-10, -10, 10}, {-10, 10, 10}, {10, 10, 10}, {10, -10, 10}};
    static const float uv[4][3] = {{-30, -0.5f, -20.5f},
                                   {-30, 0.5f, -20.5f},
                                   {-30, 0.5f, -19.5f},
                                   {-30, -0.5f, -19.5f}};
    static const float lv[4][3] = {{2.5f, -0.5f, 4},
                                   {3.5f, -0.5f, 4},
                                   {3.5f, 0.5f, 4},
                                   {2.5f, 0.5f, 4}};
    static const float at[3] = {0, 0, 4}, up[3] = {0, 0, 10};
    static const char *const names[3] = {"P0", "P1", "P2"};
    int i;
    memset(b, 0, sizeof *b);
    ut_open(b, TDS_M3DMAGIC);
    ut_open(b, TDS_MDATA);
    material(b, "Grey");
    material(b, "Mirror");
    material(b, "Light");
    for (i = 0; i < 3; i++) {
        float x = (float)patch_x[i];
        float v[4][3] = {{x - 0.1f, -0.1f, 0},
                         {x + 0.1f, -0.1f, 0},
                         {x + 0.1f, 0.1f, 0},
                         {x - 0.1f, 0.1f, 0}};
        quad(b, (const float(*)[3])v, names[i], "Grey");
    }
    quad(b, mv, "Mirror", "Mirror");
    if (under)
        quad(b, uv, "Under", "Mirror");
    if (light == 2)
        quad(b, lv, "Lamp", "Light");
    else
        lamp(b, at, light ? up : NULL);
    camera(b, 0, -20, 5, 0, 0, 5);
    ut_close(b);
    ut_close(b);
    return write_pair(b, "mirror",
                      "lom Light 1 1 1 10\nmat Light\nkd 0 0 0\nmat Grey\nkd 0.5 0.5 0.5\n"
                      "mat Mirror\nkd 0 0 0\nkr 0.8 0.8 0.8\n");
}

/* what a point (omni, or a spot aimed up) at (0, 0, 4) gives a patch at
 * x through the mirror: a second light at its image (0, 0, 16), times kr,
 * in the spot's cone along the reflected way (conventions.md's smoothstep
 * in the cosine between the half angles 20 and 30 degrees) */
static double mirrored_point(mx_vec3 x, int spot, int k)
{
    static const double phi[3] = {1000, 500, 250};
    double h2 = x.x * x.x + x.y * x.y, r2 = h2 + 16 * 16, cosp = 16 / sqrt(r2), f = 1;
    if (spot) {
        /* the way meets the mirror at 0.375 x + (0, 0, 10): from the light
         * 0.375 x + (0, 0, 6), against the axis +z */
        double ca = 6 / sqrt(0.140625 * h2 + 36), cf = cos(MX_PI / 6), ch = cos(MX_PI / 9),
               u = (ca - cf) / (ch - cf);
        f = ca <= cf ? 0 : ca >= ch ? 1 : u * u * (3 - 2 * u);
    }
    return 0.5 / MX_PI * 0.8 * phi[k] / (4 * MX_PI) * cosp / r2 * f;
}

/* a point or spot light through a planar mirror, against that closed form:
 * pt_mirror_nee 1 finds it (every path the same: one light, one mirror,
 * both found by deterministic connections), 0 never does; the omni's own
 * direct light is there either way */
START_TEST(point_light_through_a_planar_mirror)
{
    int spot = _i, nee, i, k;
    ut_buf b;
    const char *path = mirror_scene(&b, spot, 0);
    scene_scene s;
    scene_frame *fr;
    cfg_options o;
    err_ctx e;
    ut_options(&o);
    err_init(&e, NULL, NULL);
    ck_assert_msg(scene_build(&s, path, &o, NULL, 0, &e) == 0, "%s", e.msg);
    fr = scene_frame_new(&s);
    scene_frame_set(&s, fr, 0);
    ck_assert_int_eq(fr->nmirrors, 1);
    for (nee = 0; nee < 2; nee++) {
        o.pt_mirror_nee = nee;
        for (i = 0; i < 3; i++) {
            double L[3], a = patch_x[i];
            surface_counters c;
            rng_state r = rng_seed(7, 0, (uint64_t)i, 0);
            mx_vec3 x = mx_v3(a + 0.03, 0.02, 0);
            double r2 = mx_dot(x, x) + 16;
            memset(&c, 0, sizeof c);
            pt(&o, &s, fr, mx_add(x, mx_v3(0.1, 0.05, 1)), mx_v3(-0.1, -0.05, -1), L, &c, &r);
            for (k = 0; k < 3; k++) {
                static const double phi[3] = {1000, 500, 250};
                double direct = spot ? 0
                                     : 0.5 / MX_PI * phi[k] * (4 / sqrt(r2)) / (4 * MX_PI * r2);
                double want = direct + (nee ? mirrored_point(x, spot, k) : 0);
                ck_assert_msg(fabs(L[k] - want) <= 1e-4 * want + 1e-12 * phi[k],
                              "spot %d nee %d patch %d ch %d: %.9g vs %.9g", spot, nee, i, k,
                              L[k], want);
            }
            if (nee && spot && i == 1) /* the smoothstep's middle: a fair test of the cone */
                ck_assert_double_gt(L[0], 0.2 * mirrored_point(x, 0, 0));
            if (nee && spot && i == 2) /* outside the falloff: dark */
                ck_assert_double_eq(L[0], 0);
        }
    }
    scene_frame_free(fr);
    scene_release(&s);
    remove_pair(path);
    ut_free(&b);
}
END_TEST

/* an area light seen only through a planar mirror (it faces up, away from
 * the patches): the path tracer with pt_mirror_nee 0 finds it when a
 * diffuse bounce meets the mirror and then the light, with 1 by its image
 * as well and then not again; both converge to the closed form of the
 * image (Lambert's polygon formula times kr), the next event with a
 * fraction of the noise although it picks the mirror under the floor, which
 * gives nothing, half the time */
START_TEST(area_light_through_a_planar_mirror)
{
    ut_buf b;
    const char *path = mirror_scene(&b, 2, 1);
    scene_scene s;
    scene_frame *fr;
    cfg_options o;
    err_ctx e;
    mx_vec3 image[4], x = mx_v3(0.03, 0.02, 0);
    double want, se_of[2];
    int nee, i;
    for (i = 0; i < 4; i++) /* (3 -+ 0.5, -+ 0.5, 4) mirrored in z = 10 */
        image[i] = mx_v3(i == 1 || i == 2 ? 3.5 : 2.5, i < 2 ? -0.5 : 0.5, 16);
    want = 0.5 / MX_PI * 0.8 * polygon_irradiance(image, 4, x, mx_v3(0, 0, 1), 10);
    ut_options(&o);
    err_init(&e, NULL, NULL);
    ck_assert_msg(scene_build(&s, path, &o, NULL, 0, &e) == 0, "%s", e.msg);
    fr = scene_frame_new(&s);
    scene_frame_set(&s, fr, 0);
    ck_assert_int_eq(fr->nmirrors, 2);
    for (nee = 0; nee < 2; nee++) {
        double sum = 0, sum2 = 0, mean, L[3];
        surface_counters c;
        rng_state r = rng_seed(11, 0, (uint64_t)nee, 0);
        int n = 200000;
        o.pt_mirror_nee = nee;
        memset(&c, 0, sizeof c);
        for (i = 0; i < n; i++) {
            pt(&o, &s, fr, mx_add(x, mx_v3(0.1, 0.05, 1)), mx_v3(-0.1, -0.05, -1), L, &c, &r);
            sum += L[0];
            sum2 += L[0] * L[0];
        }
        mean = sum / n;
        se_of[nee] = sqrt((sum2 / n - mean * mean) / (n - 1));
        ck_assert_msg(fabs(mean - want) < 4 * se_of[nee] + 1e-4 * want,
                      "pt_mirror_nee %d: %g +- %g vs %g", nee, mean, se_of[nee], want);
    }
    /* the point of it: the image is sampled, not found by chance */
    ck_assert_msg(se_of[1] < 0.1 * se_of[0], "standard errors %g (1) and %g (0)", se_of[1],
                  se_of[0]);
    scene_frame_free(fr);
    scene_release(&s);
    remove_pair(path);
    ut_free(&b);
}
END_TEST

Suite *suite_shade(void)
{
    Suite *s = suite_create("shade");
    TCase *t = tcase_create("shade");
    tcase_set_timeout(t, 120);
    tcase_add_loop_test(t, diffuse_plane_under_omni_light, 0, 2);
    tcase_add_test(t, energy_conservation_keeps_hue);
    tcase_add_test(t, spot_light_cone);
    tcase_add_test(t, snell_and_total_internal_reflection);
    tcase_add_test(t, ray_weight_cutoff_bounds_the_tree);
    tcase_add_test(t, ray_tree_budget);
    tcase_add_test(t, phong_lobe);
    tcase_add_loop_test(t, threads_do_not_change_the_image, 0, 2);
    tcase_add_loop_test(t, white_furnace, 0, 3);
    tcase_add_test(t, split_choice_minimises_error_times_cost);
    tcase_add_test(t, white_furnace_photon_modes);
    tcase_add_test(t, plane_under_square_light);
    tcase_add_test(t, phong_sampler_chi_square);
    tcase_add_test(t, cosine_sampler_chi_square);
    tcase_add_test(t, sincos_turn_matches_libm);
    tcase_add_test(t, white_phong_sphere_conserves_energy);
    tcase_add_test(t, path_tracer_equals_direct_light_where_only_that_exists);
    tcase_add_test(t, sobol_sampler_stratifies);
    tcase_add_test(t, planar_mirrors_are_found);
    tcase_add_loop_test(t, point_light_through_a_planar_mirror, 0, 2);
    tcase_add_test(t, area_light_through_a_planar_mirror);
    suite_add_tcase(s, t);
    return s;
}
