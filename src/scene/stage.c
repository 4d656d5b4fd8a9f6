/* The default camera and light rig of files that bring none (stage.h). */
#include "stage.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* frames sampled over the animation, and points kept per frame in all:
 * the camera frames what the objects sweep, at a bounded cost */
#define STAGE_FRAMES 16
/* frames at which the following camera frames the objects (stage.h) */
#define STAGE_FOLLOW 61
#define STAGE_POINTS 200000
#define STAGE_DIRS 13

typedef struct {
    mx_vec3 *p;
    size_t n, cap;
} pointset;

static int put(pointset *ps, mx_vec3 p)
{
    if (ps->n == ps->cap) {
        size_t cap = ps->cap ? 2 * ps->cap : 4096;
        mx_vec3 *q = realloc(ps->p, sizeof *q * cap);
        if (!q)
            return -1;
        ps->p = q;
        ps->cap = cap;
    }
    ps->p[ps->n++] = p;
    return 0;
}

/* the 26 directions of a k-DOP (13 axes): a mesh's vertices extreme along
 * them keep its outline when the rest are thinned out */
static mx_vec3 dop_axis(int k)
{
    static const signed char a[STAGE_DIRS][3] = {{1, 0, 0},  {0, 1, 0}, {0, 0, 1},  {1, 1, 0},
                                                 {1, -1, 0}, {1, 0, 1}, {1, 0, -1}, {0, 1, 1},
                                                 {0, 1, -1}, {1, 1, 1}, {1, 1, -1}, {1, -1, 1},
                                                 {-1, 1, 1}};
    return mx_v3(a[k][0], a[k][1], a[k][2]);
}

/* the k-th of nf frames spread over the animation */
static double sample_frame(const scene_scene *s, int k, int nf)
{
    double t = nf > 1 ? s->first_frame + ((double)s->last_frame - s->first_frame) * k / (nf - 1)
                      : s->first_frame;
    return floor(t + 0.5);
}

/* how many frames of the animation up to max_frames */
static int frames_of(const scene_scene *s, int max_frames)
{
    double n = (double)s->last_frame - s->first_frame + 1;
    return n > max_frames ? max_frames : (int)n;
}

/* world points of the visible objects at up to max_frames frames spread
 * over the animation (1: its first frame; with only >= 0, the only-th of
 * max_frames alone): every vertex of small meshes, a stride of large ones
 * plus their extremes */
static int collect(const scene_scene *s, int max_frames, int only, pointset *ps)
{
    int nf = frames_of(s, max_frames), k, i;
    scene_frame *fr = scene_frame_new_pose(s);
    size_t budget;
    if (!fr)
        return -1;
    budget = STAGE_POINTS / ((size_t)nf * (size_t)(s->nplaces ? s->nplaces : 1)) + 64;
    for (k = 0; k < nf; k++) {
        if (only >= 0 && k != only)
            continue;
        scene_frame_set(s, fr, sample_frame(s, k, nf));
        for (i = 0; i < s->nplaces; i++) {
            const scene_instance *in = &fr->inst[i];
            const scene_object *m = &s->objs[s->places[i].obj];
            uint32_t v, stride = (uint32_t)(m->nverts / budget + 1);
            int d;
            if (!in->visible || !m->nverts)
                continue;
            for (v = 0; v < m->nverts; v += stride)
                if (put(ps, mx_point(in->ftw, mx_v3(m->sv[v][0], m->sv[v][1], m->sv[v][2]))))
                    goto oom;
            for (d = 0; stride > 1 && d < STAGE_DIRS; d++) {
                mx_vec3 ax = dop_axis(d);
                uint32_t lo = 0, hi = 0;
                double dlo = HUGE_VAL, dhi = -HUGE_VAL;
                for (v = 0; v < m->nverts; v++) {
                    double t2 = ax.x * m->sv[v][0] + ax.y * m->sv[v][1] + ax.z * m->sv[v][2];
                    if (t2 < dlo)
                        dlo = t2, lo = v;
                    if (t2 > dhi)
                        dhi = t2, hi = v;
                }
                if (put(ps, mx_point(in->ftw, mx_v3(m->sv[lo][0], m->sv[lo][1], m->sv[lo][2]))) ||
                    put(ps, mx_point(in->ftw, mx_v3(m->sv[hi][0], m->sv[hi][1], m->sv[hi][2]))))
                    goto oom;
            }
        }
    }
    scene_frame_free(fr);
    return 0;
oom:
    scene_frame_free(fr);
    return -1;
}

/* half the larger projected span of the points seen from pos along the
 * basis, in units of the half image (1: the points just fill it), and
 * the projected centre; HUGE_VAL when a point is not in front */
static double spread(const pointset *ps, mx_vec3 pos, const mx_vec3 basis[3], double tx,
                     double ty, double *cx, double *cy)
{
    double x0 = HUGE_VAL, x1 = -HUGE_VAL, y0 = HUGE_VAL, y1 = -HUGE_VAL;
    size_t i;
    for (i = 0; i < ps->n; i++) {
        mx_vec3 q = mx_sub(ps->p[i], pos);
        double z = mx_dot(q, basis[2]), x, y;
        if (!(z > 0))
            return HUGE_VAL;
        x = mx_dot(q, basis[0]) / (z * tx);
        y = mx_dot(q, basis[1]) / (z * ty);
        x0 = fmin(x0, x);
        x1 = fmax(x1, x);
        y0 = fmin(y0, y);
        y1 = fmax(y1, y);
    }
    *cx = 0.5 * (x0 + x1);
    *cy = 0.5 * (y0 + y1);
    return fmax(0.5 * (x1 - x0), 0.5 * (y1 - y0));
}

/* the thesis' default: the bounding sphere of the stored vertices, seen
 * along +y from slightly above */
static void front_view(scene_scene *s)
{
    mx_vec3 lo = mx_v3(1e300, 1e300, 1e300), hi = mx_v3(-1e300, -1e300, -1e300), c, dir;
    double r, dist, aspect, half;
    int i;
    uint32_t v;
    for (i = 0; i < s->nobjs; i++)
        for (v = 0; v < s->objs[i].nverts; v++) {
            const float *p = s->objs[i].sv[v];
            lo = mx_v3(fmin(lo.x, p[0]), fmin(lo.y, p[1]), fmin(lo.z, p[2]));
            hi = mx_v3(fmax(hi.x, p[0]), fmax(hi.y, p[1]), fmax(hi.z, p[2]));
        }
    if (lo.x > hi.x)
        lo = hi = mx_v3(0, 0, 0);
    c = mx_scale3(mx_add(lo, hi), 0.5);
    r = 0.5 * mx_len(mx_sub(hi, lo));
    if (!(r > 0))
        r = 1;
    /* the narrower of the two fields of view must hold the sphere */
    aspect = (double)s->set.res_y / s->set.res_x;
    half = atan(tan(24.0 * MX_PI / 180) * fmin(1.0, aspect));
    dist = 1.1 * r / sin(half);
    dir = mx_norm(mx_v3(0, -1, 0.35));
    s->default_camera.target = c;
    s->default_camera.position = mx_add(c, mx_scale3(dir, dist));
}

/* the distance along back at which the points fill `fill` of the image
 * (the spread falls with distance: bisection), the target *t moved so
 * that they are centred; a few rounds settle both */
static double fit(const pointset *ps, mx_vec3 back, const mx_vec3 basis[3], double tx, double ty,
                  double size, double fill, mx_vec3 *t)
{
    double d = size, cx = 0, cy = 0;
    int it;
    for (it = 0; it < 4; it++) {
        double a = 0, b = size;
        int k;
        for (k = 0; k < 200 &&
                    spread(ps, mx_add(*t, mx_scale3(back, b)), basis, tx, ty, &cx, &cy) > fill;
             k++)
            b *= 2;
        for (k = 0; k < 60; k++) {
            double m = 0.5 * (a + b);
            if (spread(ps, mx_add(*t, mx_scale3(back, m)), basis, tx, ty, &cx, &cy) > fill)
                a = m;
            else
                b = m;
        }
        d = b;
        spread(ps, mx_add(*t, mx_scale3(back, d)), basis, tx, ty, &cx, &cy);
        *t = mx_add(*t,
                    mx_add(mx_scale3(basis[0], cx * tx * d), mx_scale3(basis[1], cy * ty * d)));
    }
    return d;
}

/* the target along basis that centres ps in a view from distance d */
static mx_vec3 centre(const pointset *ps, mx_vec3 back, const mx_vec3 basis[3], double tx,
                      double ty, double d, mx_vec3 t)
{
    int it;
    for (it = 0; it < 4; it++) {
        double cx, cy;
        if (spread(ps, mx_add(t, mx_scale3(back, d)), basis, tx, ty, &cx, &cy) == HUGE_VAL)
            break;
        t = mx_add(t, mx_add(mx_scale3(basis[0], cx * tx * d), mx_scale3(basis[1], cy * ty * d)));
    }
    return t;
}

/* The following camera (scene_scene.nfollow): at STAGE_FOLLOW frames
 * spread over the animation (every frame of a short one) each frame's
 * objects framed alone to STAGE_FILL_ALONE; the camera keeps the largest
 * of those distances (what moves keeps its size: no zoom from frame to
 * frame) and centres each sample's objects at it; between the samples the
 * spline (scene_camera_state).  A frame where nothing is visible keeps the
 * sample before it.  0, or -1 out of memory. */
static int follow(scene_scene *s, mx_vec3 back, const mx_vec3 basis[3], double tx, double ty,
                  double size, mx_vec3 mid)
{
    int nf = frames_of(s, STAGE_FOLLOW), k;
    double d = 0, *dk = malloc(sizeof *dk * (size_t)nf);
    pointset *pk = calloc((size_t)nf, sizeof *pk);
    s->follow_frame = malloc(sizeof *s->follow_frame * (size_t)nf);
    s->follow_target = malloc(sizeof *s->follow_target * (size_t)nf);
    if (!dk || !pk || !s->follow_frame || !s->follow_target)
        goto oom;
    for (k = 0; k < nf; k++) {
        mx_vec3 t = mid;
        if (collect(s, nf, k, &pk[k]))
            goto oom;
        s->follow_frame[k] = sample_frame(s, k, nf);
        dk[k] = pk[k].n ? fit(&pk[k], back, basis, tx, ty, size, STAGE_FILL_ALONE, &t) : 0;
        d = fmax(d, dk[k]);
    }
    for (k = 0; k < nf; k++)
        s->follow_target[k] = pk[k].n ? centre(&pk[k], back, basis, tx, ty, d,
                                               k ? s->follow_target[k - 1] : mid)
                              : k     ? s->follow_target[k - 1]
                                      : mid;
    s->nfollow = nf;
    s->follow_offset = mx_scale3(back, d);
    s->default_camera.target = s->follow_target[0];
    s->default_camera.position = mx_add(s->follow_target[0], s->follow_offset);
    for (k = 0; k < nf; k++)
        free(pk[k].p);
    free(pk);
    free(dk);
    return 0;
oom:
    for (k = 0; pk && k < nf; k++)
        free(pk[k].p);
    free(pk);
    free(dk);
    free(s->follow_frame);
    free(s->follow_target);
    s->follow_frame = NULL;
    s->follow_target = NULL;
    return -1;
}

int stage_frame_camera(scene_scene *s, err_ctx *e)
{
    pointset all = {NULL, 0, 0}, one = {NULL, 0, 0};
    mx_vec3 lo = mx_v3(HUGE_VAL, HUGE_VAL, HUGE_VAL), hi = mx_v3(-HUGE_VAL, -HUGE_VAL, -HUGE_VAL);
    mx_vec3 back, basis[3], t;
    double ex, ey, ez, az, el, tx, ty, d, cx, cy, size, off;
    size_t i;
    memset(&s->default_camera, 0, sizeof s->default_camera);
    snprintf(s->default_camera.name, sizeof s->default_camera.name, "(default)");
    s->default_camera.lens = STAGE_LENS;
    if (s->set.default_camera == DEFAULT_CAMERA_FRONT) {
        front_view(s);
        return 0;
    }
    if (collect(s, STAGE_FRAMES, -1, &all) || collect(s, 1, -1, &one)) {
        free(all.p);
        free(one.p);
        return err_set(e, "%s: out of memory framing the default camera", s->tds->path);
    }
    for (i = 0; i < all.n; i++) {
        lo = mx_v3(fmin(lo.x, all.p[i].x), fmin(lo.y, all.p[i].y), fmin(lo.z, all.p[i].z));
        hi = mx_v3(fmax(hi.x, all.p[i].x), fmax(hi.y, all.p[i].y), fmax(hi.z, all.p[i].z));
    }
    size = mx_len(mx_sub(hi, lo));
    if (!one.n || !(size > 0)) { /* nothing to see at the start, or one point */
        free(all.p);
        free(one.p);
        front_view(s);
        return 0;
    }
    ex = hi.x - lo.x;
    ey = hi.y - lo.y;
    ez = hi.z - lo.z;
    /* seen across the long horizontal axis: from -y for an object long in
     * x, from +x for one long in y; then round to the right (35 degrees,
     * 20 for an object more than three times as long as it is wide) and
     * up (25 degrees; 15 for a tall one, 20 for a long one) */
    off = fmax(ex, ey) > 3 * fmin(ex, ey) ? 20.0 : 35.0;
    az = (ex >= ey ? -90.0 : 0.0) + off;
    el = ez > 1.5 * fmax(ex, ey) ? 15.0 : off < 30 ? 20.0 : 25.0;
    az *= MX_PI / 180;
    el *= MX_PI / 180;
    back = mx_v3(cos(el) * cos(az), cos(el) * sin(az), sin(el));
    {
        mx_mat4 cf = tds_camera_frame(back, mx_v3(0, 0, 0), 0);
        basis[0] = mx_v3(cf.m[0][0], cf.m[1][0], cf.m[2][0]);
        basis[1] = mx_v3(cf.m[0][1], cf.m[1][1], cf.m[2][1]);
        basis[2] = mx_v3(-cf.m[0][2], -cf.m[1][2], -cf.m[2][2]);
    }
    tx = tan(0.5 * 2400.0 / STAGE_LENS * MX_PI / 180);
    ty = tx * s->set.res_y / s->set.res_x;
    /* the whole animation in view; but where the objects sweep much more
     * than they fill at the first frame (a box swung round a far pivot),
     * a camera that follows them instead, each frame framed a little
     * looser */
    t = mx_scale3(mx_add(lo, hi), 0.5);
    d = fit(&all, back, basis, tx, ty, size, STAGE_FILL, &t);
    if (spread(&one, mx_add(t, mx_scale3(back, d)), basis, tx, ty, &cx, &cy) < STAGE_FILL_FIRST) {
        int rc = follow(s, back, basis, tx, ty, size, mx_scale3(mx_add(lo, hi), 0.5));
        free(all.p);
        free(one.p);
        return rc ? err_set(e, "%s: out of memory framing the default camera", s->tds->path) : 0;
    }
    free(all.p);
    free(one.p);
    s->default_camera.target = t;
    s->default_camera.position = mx_add(t, mx_scale3(back, d));
    return 0;
}

void stage_place_rig(scene_scene *s, const scene_frame *first)
{
    const scene_camera *cam = &first->cam;
    mx_vec3 t = cam->target, back = mx_sub(cam->position, cam->target), z = mx_v3(0, 0, 1);
    double d = mx_len(back), ek = MX_PI * s->set.light_power / 1000;
    int i, c;
    if (!(d > 0)) { /* on its target: the camera's own axes, the scene's size */
        d = s->extent > 0 ? s->extent : 1;
        back = mx_scale3(cam->forward, -1);
    } else {
        back = mx_scale3(back, 1 / d);
    }
    for (i = 0; i < s->nlights; i++) {
        scene_light *l = &s->lights[i];
        mx_vec3 dir;
        double r2;
        if (!l->rig)
            continue;
        /* the key above the camera and to its left, the fill low on its
         * right: shadows fall down and to the right, as in a studio */
        dir = l->rig == SCENE_RIG_KEY
                  ? mx_norm(mx_add(back, mx_add(mx_scale3(cam->right, -0.8), mx_scale3(z, 1.0))))
                  : mx_norm(mx_add(back, mx_add(mx_scale3(cam->right, 1.0), mx_scale3(z, 0.15))));
        l->pos = mx_add(t, mx_scale3(dir, d));
        r2 = d * d;
        /* I cos / r^2 = Phi / (4 pi r^2) at the target, facing the light */
        for (c = 0; c < 3; c++)
            l->power[c] = (l->rig == SCENE_RIG_KEY ? 1.0 : STAGE_FILL_RATIO) * ek * 4 * MX_PI *
                          r2;
    }
}
