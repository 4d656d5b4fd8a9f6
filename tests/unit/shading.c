/* Helpers of the shading tests (shading.h). */
#include "shading.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "shade.h"
#include "tds_chunks.h"

/* a mesh of nv vertices and nf faces, face k of material mat[k] (one
 * group per material, in the order of first use) and, when smooth is not
 * NULL, of smoothing groups smooth[k] */
void sh_mesh(ut_buf *b, const char *name, int nv, const float (*v)[3], int nf,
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
void sh_quad(ut_buf *b, const float v[4][3], const char *name, const char *mat)
{
    static const unsigned f[2][3] = {{0, 1, 2}, {0, 2, 3}};
    const char *m[2];
    m[0] = m[1] = mat;
    sh_mesh(b, name, 4, v, 2, f, m, NULL);
}

void sh_material_rgb(ut_buf *b, const char *name, float grey)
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

void sh_material(ut_buf *b, const char *name)
{
    sh_material_rgb(b, name, -1);
}

void sh_camera(ut_buf *b, float px, float py, float pz, float tx, float ty, float tz)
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
void sh_lamp(ut_buf *b, const float pos[3], const float *target)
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
void sh_plane_scene(ut_buf *b, double h, int spot)
{
    static const float v[4][3] = {{-50, -50, 0}, {50, -50, 0}, {50, 50, 0}, {-50, 50, 0}};
    static const float down[3] = {0, 0, 0};
    float pos[3];
    pos[0] = pos[1] = 0;
    pos[2] = (float)h;
    memset(b, 0, sizeof *b);
    ut_open(b, TDS_M3DMAGIC);
    ut_open(b, TDS_MDATA);
    sh_material_rgb(b, "Grey", 0.5f);
    sh_quad(b, v, "Plane", "Grey");
    sh_lamp(b, pos, spot ? down : NULL);
    sh_camera(b, 0.01f, 0, 30, 0, 0, 0);
    ut_close(b);
    ut_close(b);
}

const char *sh_write_tmp(const ut_buf *b, const char *name)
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
void sh_params(const cfg_options *o, surface_params *sp, pt_params *pp)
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
void sh_radiance(int path, const cfg_options *o, const scene_scene *s, const scene_frame *fr,
                 mx_vec3 org, mx_vec3 dir, double L[3], surface_counters *c, rng_state *r)
{
    surface_params sp;
    pt_params pp;
    surface_ctx x;
    sh_params(o, &sp, &pp);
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

void sh_dl(const cfg_options *o, const scene_scene *s, const scene_frame *fr, mx_vec3 org,
           mx_vec3 dir, double L[3], surface_counters *c, rng_state *r)
{
    sh_radiance(0, o, s, fr, org, dir, L, c, r);
}

void sh_pt(const cfg_options *o, const scene_scene *s, const scene_frame *fr, mx_vec3 org,
           mx_vec3 dir, double L[3], surface_counters *c, rng_state *r)
{
    sh_radiance(1, o, s, fr, org, dir, L, c, r);
}

void sh_build(scene_scene *s, const char *path, const char *set)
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

/* the six inward faces of the cube [-1,1]^3 (counter-clockwise seen from
 * inside), material `mat` */
void sh_inward_cube(ut_buf *b, const char *mat)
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
        sh_quad(b, (const float(*)[3])r, names[i], mat);
    }
}

const char *sh_write_pair(const ut_buf *b, const char *name, const char *tde)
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

void sh_remove_pair(const char *path)
{
    char p2[300];
    snprintf(p2, sizeof p2, "%.*s.3de", (int)(strlen(path) - 4), path);
    unlink(p2);
    unlink(path);
}

/* mean and standard error of the pixel values of channel 0 */
void sh_image_mean(const img_rgb *im, double *mean, double *se)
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

/* irradiance from a Lambertian polygon of exitance M at point x with normal
 * n: E = M/(2 pi) sum_i beta_i n.(R_i x R_i+1)/|R_i x R_i+1| (Lambert) */
double sh_polygon_irradiance(const mx_vec3 *v, int nv, mx_vec3 x, mx_vec3 n, double M)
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

double sh_chi2_critical(int df)
{
    /* Wilson-Hilferty approximation of the 0.999 quantile */
    double z = 3.090232, h = 2.0 / (9 * df);
    return df * pow(1 - h + z * sqrt(h), 3);
}
