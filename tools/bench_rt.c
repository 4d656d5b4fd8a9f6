/* make bench: ray casting against Intel Embree 3 on exactly the same
 * triangles and rays (issues 9 and 17).  A benchmark-only tool: Embree is
 * not a dependency of ./r.
 *
 *   build/release/bench_rt [--runs N] [--res R] SCENE.3ds ...    the scenes at frame 0
 *   build/release/bench_rt [--runs N] --mesh N ...               generated meshes of N triangles
 *
 * For every case three ray sets: primary rays (one per pixel centre, R x R,
 * from the scene's camera), incoherent diffuse bounce rays (a cosine-
 * distributed direction from every primary hit) and shadow rays (from every
 * primary hit to a point on a light).  Each set is cast single-threaded by
 * ours three ways - the renderer's scene_intersect / scene_occluded with the
 * default `accel bvh` (bvh8.h), and with `accel kdtree` of SAH and of
 * mid-split kd-trees (the thesis' two-level structure) - and by Embree's
 * rtcIntersect1 / rtcOccluded1 (one BVH over the world triangles, built
 * with RTC_BUILD_QUALITY_HIGH, one thread); the time is the median of
 * --runs casts, the four casters taking turns in each run so that the
 * shared machine's load falls on all of them alike.  Hits are compared
 * with Embree's: the share of rays where both agree on hit or miss and,
 * for hits, on t within 1e-4 relative.  One line per case and ray set,
 * tab-separated, for tools/perf.py. */
#include <embree3/rtcore.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "bvh8.h"
#include "kd.h"
#include "mc.h"
#include "rng.h"
#include "scene.h"
#include "surface.h"

typedef struct {
    mx_vec3 o, d;
    double tmax;
} ray;

static double now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return t.tv_sec + 1e-9 * t.tv_nsec;
}

/* the casts are timed in this thread's CPU time: on a shared machine the
 * wall clock also counts the time other processes held the core */
static double cpu_now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
    return t.tv_sec + 1e-9 * t.tv_nsec;
}

static int cmp_d(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

static double median(double *v, int n)
{
    qsort(v, (size_t)n, sizeof *v, cmp_d);
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

/* ---- what is cast: a scene through sc_, or one generated mesh's tree ----- */

typedef struct {
    const scene_scene *s;
    const scene_frame *fr;
    const kd_tree *tree; /* a generated mesh: world = object space */
    const bvh8_tree *b4;   /* ... or its BVH8 */
    const mx_vec3 *v;    /* ... its vertices and triangles, for the normal */
    const uint32_t (*tri)[3];
} caster;

static int cast(const caster *c, const ray *r, double *t, mx_vec3 *n, long *tests)
{
    if (c->tree || c->b4) {
        geom_hit h;
        if (c->tree ? !kd_intersect(c->tree, r->o, r->d, 1e-9, r->tmax, &h, tests)
                    : !bvh8_intersect(c->b4, r->o, r->d, 1e-9, r->tmax, &h, tests))
            return 0;
        *t = h.t;
        if (n) {
            const uint32_t *f = c->tri[h.tri];
            *n = mx_norm(mx_cross(mx_sub(c->v[f[1]], c->v[f[0]]), mx_sub(c->v[f[2]], c->v[f[0]])));
        }
        return 1;
    } else {
        scene_hit h;
        if (!scene_intersect(c->s, c->fr, r->o, r->d, 1e-9, r->tmax, &h, tests))
            return 0;
        *t = h.t;
        if (n)
            *n = h.ng;
        return 1;
    }
}

static int occluded(const caster *c, const ray *r, long *tests)
{
    if (c->tree)
        return kd_occluded(c->tree, r->o, r->d, 1e-9, r->tmax, tests);
    if (c->b4)
        return bvh8_occluded(c->b4, r->o, r->d, 1e-9, r->tmax, tests);
    return scene_occluded(c->s, c->fr, r->o, r->d, 1e-9, r->tmax, tests);
}

/* ---- Embree --------------------------------------------------------------- */

static RTCScene embree_scene(RTCDevice dev, const float *v, unsigned nv, const unsigned *idx,
                             unsigned nt, double *seconds)
{
    RTCScene sc = rtcNewScene(dev);
    RTCGeometry g = rtcNewGeometry(dev, RTC_GEOMETRY_TYPE_TRIANGLE);
    float *vb = rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                        3 * sizeof(float), nv);
    unsigned *ib = rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                           3 * sizeof(unsigned), nt);
    double t0;
    memcpy(vb, v, sizeof *v * 3 * nv);
    memcpy(ib, idx, sizeof *idx * 3 * nt);
    rtcSetSceneBuildQuality(sc, RTC_BUILD_QUALITY_HIGH);
    t0 = now();
    rtcCommitGeometry(g);
    rtcAttachGeometry(sc, g);
    rtcReleaseGeometry(g);
    rtcCommitScene(sc);
    *seconds = now() - t0;
    return sc;
}

static void to_embree(const ray *r, struct RTCRay *e)
{
    e->org_x = (float)r->o.x;
    e->org_y = (float)r->o.y;
    e->org_z = (float)r->o.z;
    e->dir_x = (float)r->d.x;
    e->dir_y = (float)r->d.y;
    e->dir_z = (float)r->d.z;
    e->tnear = 1e-9f;
    e->tfar = r->tmax > 3e38 ? INFINITY : (float)r->tmax;
    e->time = 0;
    e->mask = 0xFFFFFFFFu;
    e->id = 0;
    e->flags = 0;
}

/* ---- one ray set: ours (three structures) against Embree ----------------- */

#define NOURS 3 /* accel bvh, kd-tree SAH, kd-tree mid-split */

/* seconds to cast every ray once with c; tests counts ray-triangle tests
 * (may be NULL) */
static double time_ours(const caster *c, const ray *rays, int n, int shadow, long *tests,
                        long *hits)
{
    double t0 = cpu_now();
    int i;
    for (i = 0; i < n; i++) {
        double t;
        *hits += shadow ? occluded(c, &rays[i], tests) : cast(c, &rays[i], &t, NULL, tests);
    }
    return cpu_now() - t0;
}

static double time_embree(RTCScene es, const ray *rays, int n, int shadow, long *hits)
{
    struct RTCIntersectContext ctx;
    double t0 = cpu_now();
    int i;
    rtcInitIntersectContext(&ctx);
    for (i = 0; i < n; i++) {
        if (shadow) {
            struct RTCRay er;
            to_embree(&rays[i], &er);
            rtcOccluded1(es, &ctx, &er);
            *hits += er.tfar < 0;
        } else {
            struct RTCRayHit rh;
            to_embree(&rays[i], &rh.ray);
            rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
            rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
            rtcIntersect1(es, &ctx, &rh);
            *hits += rh.hit.geomID != RTC_INVALID_GEOMETRY_ID;
        }
    }
    return cpu_now() - t0;
}

static void bench_set(const char *name, const char *set, const caster *ours, RTCScene es,
                      const ray *rays, int n, int shadow, int runs, const double *build,
                      double build_embree, long ntris)
{
    double *ts = malloc(sizeof *ts * (size_t)runs * (NOURS + 1)), t[NOURS + 1];
    int k, i, j, agree = 0;
    long tests[NOURS] = {0, 0, 0};
    struct RTCIntersectContext ctx;
    volatile long sink = 0;
    rtcInitIntersectContext(&ctx);
    for (k = 0; k < runs; k++) { /* in turns: the machine's load falls on all alike */
        long hits = 0;
        for (j = 0; j < NOURS; j++)
            ts[j * runs + k] = time_ours(&ours[j], rays, n, shadow, k ? NULL : &tests[j], &hits);
        ts[NOURS * runs + k] = time_embree(es, rays, n, shadow, &hits);
        sink += hits;
    }
    for (j = 0; j <= NOURS; j++)
        t[j] = median(ts + j * runs, runs);
    for (i = 0; i < n; i++) { /* the same answers? */
        double th = 0;
        if (shadow) {
            struct RTCRay er;
            to_embree(&rays[i], &er);
            rtcOccluded1(es, &ctx, &er);
            agree += (er.tfar < 0) == occluded(&ours[0], &rays[i], NULL);
        } else {
            struct RTCRayHit rh;
            int a;
            to_embree(&rays[i], &rh.ray);
            rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
            rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
            rtcIntersect1(es, &ctx, &rh);
            a = cast(&ours[0], &rays[i], &th, NULL, NULL);
            agree += a == (rh.hit.geomID != RTC_INVALID_GEOMETRY_ID) &&
                     (!a || fabs(th - rh.ray.tfar) <= 1e-4 * (th + 1e-3));
        }
    }
    /* name set rays triangles | Mrays/s: bvh sah mid embree | ratios bvh/embree sah/embree
     * bvh/sah | agree (bvh, embree) | builds s: bvh sah mid embree | tests per ray: bvh sah */
    printf("%s\t%s\t%d\t%ld\t%.4g\t%.4g\t%.4g\t%.4g\t%.3f\t%.3f\t%.2f\t%.5f\t%.4g\t%.4g\t%.4g\t%.4g"
           "\t%.1f\t%.1f\n",
           name, set, n, ntris, n / t[0] / 1e6, n / t[1] / 1e6, n / t[2] / 1e6, n / t[3] / 1e6,
           t[3] / t[0], t[3] / t[1], t[1] / t[0], (double)agree / n, build[0], build[1], build[2],
           build_embree, (double)tests[0] / n, (double)tests[1] / n);
    fflush(stdout);
    free(ts);
    (void)sink;
}

/* the three sets from a camera: primary through pixel centres, then from
 * each primary hit a cosine bounce and a shadow ray to `light` (or, with
 * lights, to a point surface_sample_light picks) */
static int make_rays(const caster *c, const scene_camera *cam, int res, mx_vec3 light, ray **prim,
                     ray **bounce, ray **shadow, int *nb)
{
    int x, y, n = 0;
    double tx = tan(0.5 * cam->fov * MX_PI / 180.0);
    *prim = malloc(sizeof **prim * (size_t)res * res);
    *bounce = malloc(sizeof **bounce * (size_t)res * res);
    *shadow = malloc(sizeof **shadow * (size_t)res * res);
    if (!*prim || !*bounce || !*shadow)
        return -1;
    for (y = 0; y < res; y++)
        for (x = 0; x < res; x++) {
            ray *r = &(*prim)[y * res + x];
            double ndx = (2 * (x + 0.5) / res - 1) * tx, ndy = (1 - 2 * (y + 0.5) / res) * tx, t;
            mx_vec3 ng;
            r->o = cam->position;
            r->d = mx_norm(mx_add(cam->forward, mx_add(mx_scale3(cam->right, ndx),
                                                       mx_scale3(cam->up, ndy))));
            r->tmax = HUGE_VAL;
            if (cast(c, r, &t, &ng, NULL)) {
                rng_state rs = rng_seed(7, 0, (uint64_t)(y * res + x), 0);
                mx_vec3 p = mx_add(r->o, mx_scale3(r->d, t)), nn;
                double u1 = rng_uniform(&rs), u2 = rng_uniform(&rs);
                nn = mx_dot(ng, r->d) > 0 ? mx_scale3(ng, -1) : ng;
                p = mx_add(p, mx_scale3(nn, 1e-5 * (mx_len(p) + 1))); /* clear of float self-hits */
                (*bounce)[n].o = p;
                (*bounce)[n].d = mc_cosine(nn, u1, u2);
                (*bounce)[n].tmax = HUGE_VAL;
                if (c->s && c->s->nlights + c->s->nareas > 0) {
                    surface_light_sample ls;
                    if (surface_sample_light(c->s, c->fr, rng_uniform(&rs), rng_uniform(&rs),
                                        rng_uniform(&rs), p, &ls))
                        light = ls.x;
                }
                (*shadow)[n].o = p;
                (*shadow)[n].d = mx_sub(light, p);
                (*shadow)[n].tmax = 1 - 1e-3;
                n++;
            }
        }
    *nb = n;
    return 0;
}

static void run_case(const char *name, const caster *ours, const scene_camera *cam, mx_vec3 light,
                     const float *v, unsigned nv, const unsigned *idx, unsigned nt,
                     const double *build, int res, int runs)
{
    RTCDevice dev = rtcNewDevice("threads=1");
    double build_em;
    RTCScene es = embree_scene(dev, v, nv, idx, nt, &build_em);
    ray *prim, *bounce, *shadow;
    int nb;
    /* the rays from the SAH kd-tree's hits (double precision throughout) */
    if (make_rays(&ours[1], cam, res, light, &prim, &bounce, &shadow, &nb) == 0) {
        bench_set(name, "primary", ours, es, prim, res * res, 0, runs, build, build_em, nt);
        bench_set(name, "diffuse", ours, es, bounce, nb, 0, runs, build, build_em, nt);
        bench_set(name, "shadow", ours, es, shadow, nb, 1, runs, build, build_em, nt);
    }
    free(prim);
    free(bounce);
    free(shadow);
    rtcReleaseScene(es);
    rtcReleaseDevice(dev);
}

/* ---- a scene file ----------------------------------------------------------- */

static int bench_scene(const char *path, int res, int runs)
{
    scene_scene s[NOURS];
    scene_frame *fr[NOURS];
    caster c[NOURS];
    cfg_options opt;
    err_ctx e;
    double build[NOURS];
    int k, i;
    float *v;
    unsigned *idx, nv = 0, nt = 0;
    const char *slash = strrchr(path, '/');
    for (k = 0; k < NOURS; k++) {
        double t0;
        cfg_defaults(&opt);
        opt.accel = k ? ACCEL_KDTREE : ACCEL_BVH;
        opt.kdtree_build = k == 2 ? KDTREE_MIDSPLIT : KDTREE_SAH;
        err_init(&e, NULL, NULL);
        t0 = now();
        if (scene_build(&s[k], path, &opt, NULL, 0, &e)) {
            fprintf(stderr, "bench_rt: %s\n", e.msg);
            return 1;
        }
        fr[k] = scene_frame_new(&s[k]);
        scene_frame_set(&s[k], fr[k], 0);
        /* the whole scene and its first frame: reading, normals, trees
         * (a world-space BVH is the frame's) */
        build[k] = now() - t0;
        c[k].s = &s[k];
        c[k].fr = fr[k];
        c[k].tree = NULL;
        c[k].b4 = NULL;
        c[k].v = NULL;
        c[k].tri = NULL;
    }
    /* the world triangles of frame 0, as Embree gets them */
    for (i = 0; i < s[0].nplaces; i++)
        if (fr[0]->inst[i].visible) {
            const tds_mesh *m = &s[0].tds->meshes[s[0].objs[s[0].places[i].obj].mesh];
            nv += m->nverts;
            nt += m->nfaces;
        }
    v = malloc(sizeof *v * 3 * (nv + 1));
    idx = malloc(sizeof *idx * 3 * (nt + 1));
    nv = nt = 0;
    for (i = 0; i < s[0].nplaces; i++)
        if (fr[0]->inst[i].visible) {
            const tds_mesh *m = &s[0].tds->meshes[s[0].objs[s[0].places[i].obj].mesh];
            uint32_t j;
            for (j = 0; j < m->nverts; j++) {
                mx_vec3 w = mx_point(fr[0]->inst[i].ftw,
                                     mx_v3(m->verts[j][0], m->verts[j][1], m->verts[j][2]));
                v[3 * (nv + j)] = (float)w.x;
                v[3 * (nv + j) + 1] = (float)w.y;
                v[3 * (nv + j) + 2] = (float)w.z;
            }
            for (j = 0; j < m->nfaces; j++) {
                idx[3 * (nt + j)] = nv + m->faces[j].v[0];
                idx[3 * (nt + j) + 1] = nv + m->faces[j].v[1];
                idx[3 * (nt + j) + 2] = nv + m->faces[j].v[2];
            }
            nv += m->nverts;
            nt += m->nfaces;
        }
    run_case(slash ? slash + 1 : path, c, &fr[0]->cam, fr[0]->cam.position, v, nv, idx, nt, build,
             res, runs);
    free(v);
    free(idx);
    for (k = 0; k < NOURS; k++) {
        scene_frame_free(fr[k]);
        scene_release(&s[k]);
    }
    return 0;
}

/* ---- a generated mesh: a bumpy sphere of about n triangles ----------------- */

static int bench_mesh(long n, int res, int runs)
{
    int rings = (int)ceil(sqrt(n / 2.0)), segs = rings, i, j, k;
    unsigned nv = (unsigned)((rings + 1) * (segs + 1)), nt = (unsigned)(2 * rings * segs);
    mx_vec3 *vd = malloc(sizeof *vd * nv);
    float *v = malloc(sizeof *v * 3 * nv);
    unsigned *idx = malloc(sizeof *idx * 3 * nt);
    uint32_t (*tri)[3] = malloc(sizeof *tri * nt);
    kd_tree *t[2];
    bvh8_tree *b4;
    caster c[NOURS];
    double build[NOURS];
    scene_camera cam;
    err_ctx e;
    char name[64];
    err_init(&e, NULL, NULL);
    for (i = 0; i <= rings; i++)
        for (j = 0; j <= segs; j++) {
            double th = MX_PI * i / rings, ph = 2 * MX_PI * j / segs;
            /* bumps of many sizes make the tree's job uneven */
            double r = 1 + 0.15 * sin(7 * th) * cos(5 * ph) + 0.05 * sin(31 * th + 17 * ph);
            mx_vec3 p = mx_v3(r * sin(th) * cos(ph), r * sin(th) * sin(ph), r * cos(th));
            k = i * (segs + 1) + j;
            vd[k] = p;
            v[3 * k] = (float)p.x;
            v[3 * k + 1] = (float)p.y;
            v[3 * k + 2] = (float)p.z;
            vd[k] = mx_v3(v[3 * k], v[3 * k + 1], v[3 * k + 2]); /* both see the floats */
        }
    k = 0;
    for (i = 0; i < rings; i++)
        for (j = 0; j < segs; j++) {
            unsigned a = (unsigned)(i * (segs + 1) + j), b = a + 1, cc = a + (unsigned)segs + 1,
                     d = cc + 1;
            tri[k][0] = idx[3 * k] = a;
            tri[k][1] = idx[3 * k + 1] = cc;
            tri[k][2] = idx[3 * k + 2] = b;
            k++;
            tri[k][0] = idx[3 * k] = b;
            tri[k][1] = idx[3 * k + 1] = cc;
            tri[k][2] = idx[3 * k + 2] = d;
            k++;
        }
    for (k = 0; k < NOURS; k++) {
        double t0 = now();
        c[k].b4 = NULL;
        c[k].tree = NULL;
        if (k == 0)
            c[k].b4 = b4 = bvh8_make(vd, (const uint32_t(*)[3])tri, nt, &e);
        else
            c[k].tree = t[k - 1] =
                kd_build(vd, (const uint32_t(*)[3])tri, nt, k == 2 ? KD_MIDSPLIT : KD_SAH, &e);
        build[k] = now() - t0;
        c[k].s = NULL;
        c[k].fr = NULL;
        c[k].v = vd;
        c[k].tri = (const uint32_t(*)[3])tri;
    }
    memset(&cam, 0, sizeof cam);
    cam.position = mx_v3(0.3, -3.2, 1.1);
    cam.forward = mx_norm(mx_sub(mx_v3(0, 0, 0), cam.position));
    cam.right = mx_norm(mx_cross(cam.forward, mx_v3(0, 0, 1)));
    cam.up = mx_cross(cam.right, cam.forward);
    cam.fov = 40;
    snprintf(name, sizeof name, "bumpy sphere %u", nt);
    run_case(name, c, &cam, mx_v3(2, -2, 3), v, nv, idx, nt, build, res, runs);
    bvh8_free(b4);
    for (k = 0; k < 2; k++)
        kd_free(t[k]);
    free(vd);
    free(v);
    free(idx);
    free(tri);
    return 0;
}

int main(int argc, char **argv)
{
    int i, runs = 5, res = 256, rc = 0;
    for (i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--runs") && i + 1 < argc)
            runs = atoi(argv[++i]);
        else if (!strcmp(argv[i], "--res") && i + 1 < argc)
            res = atoi(argv[++i]);
        else if (!strcmp(argv[i], "--mesh") && i + 1 < argc)
            rc |= bench_mesh(atol(argv[++i]), res, runs);
        else
            rc |= bench_scene(argv[i], res, runs);
    }
    return rc;
}
