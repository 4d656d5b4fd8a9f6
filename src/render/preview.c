/* The OpenGL preview (thesis sec. 4.1.3) through OSMesa: fixed-function
 * OpenGL 1.x, which Mesa's software rasteriser draws without any display.
 * Framing is the ray tracer's to the pixel: the view matrix is the
 * camera's basis and the frustum spans tan(fov/2) across the image's
 * width, so OpenGL's pixel centres (x + 1/2, y + 1/2) fall on the rays of
 * render.c's camera_ray(). */
#include "preview.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "stage.h"

#include <GL/osmesa.h>
#include <GL/gl.h>

/* so that faces no light reaches still show: 0.12 of the brightest light
 * in display values, or 0.02 in linear light (about the same once
 * encoded); under the studio rig its sky's share */
#define PREVIEW_AMBIENT 0.12f
#define PREVIEW_AMBIENT_LINEAR 0.02f
#define PREVIEW_MAX_LIGHTS 8 /* OpenGL 1.x guarantees eight */

struct preview_context {
    OSMesaContext ctx;
    int w, h;            /* the frame */
    int tw, th;          /* a tile: the frame, or a part within OpenGL's limits */
    unsigned char *rgba; /* tw * th * 4, OSMesa's buffer (8-bit) */
    float *rgbaf;        /* or float: the linear-light preview */
    int linear;          /* lighting in linear light, the sum encoded at the end */
    GLuint *tex;         /* per material, 0 where none */
    int ntex;
};

/* With color_encoding srgb the preview lights in linear light, as the ray
 * tracer does: linear kd and texels under OpenGL's lights into a float
 * framebuffer, the sum encoded by the sRGB curve at the end (a face half
 * lit looks as in the render, not half as bright in display values).
 * Where Mesa has no float framebuffer, and with linear (the thesis, which
 * showed the raw values), values are drawn as display values: a linear
 * value encoded by the sRGB curve (srgb), or as it is (linear). */
static double display(const preview_context *p, const scene_scene *s, double v)
{
    if (p->linear || s->set.color_encoding != COLOR_ENCODING_SRGB)
        return v;
    return tex_srgb_encode(v < 0 ? 0 : v > 1 ? 1 : v);
}


/* the largest viewport this OpenGL draws into (GL_MAX_VIEWPORT_DIMS) and
 * OSMesa's largest buffer (OSMESA_MAX_WIDTH/HEIGHT): 16384 x 16384 in
 * Mesa 22, which draws a larger buffer into a viewport of that size (a
 * 32768-pixel frame got its geometry at half the scale, a 65536-pixel one
 * none); needs a current context */
static void max_tile(int *mw, int *mh)
{
    GLint v[2] = {0, 0}, ow = 0, oh = 0;
    glGetIntegerv(GL_MAX_VIEWPORT_DIMS, v);
    OSMesaGetIntegerv(OSMESA_MAX_WIDTH, &ow);
    OSMesaGetIntegerv(OSMESA_MAX_HEIGHT, &oh);
    *mw = v[0] > 0 ? v[0] : 1;
    *mh = v[1] > 0 ? v[1] : 1;
    if (ow > 0 && ow < *mw)
        *mw = ow;
    if (oh > 0 && oh < *mh)
        *mh = oh;
}

/* n pixels in tiles of at most max: as few as can be, of equal size */
static int tile_size(int n, int max)
{
    int tiles = (n + max - 1) / max;
    return (n + tiles - 1) / tiles;
}

static int make_current(preview_context *p)
{
    return p->linear ? OSMesaMakeCurrent(p->ctx, p->rgbaf, GL_FLOAT, p->tw, p->th)
                     : OSMesaMakeCurrent(p->ctx, p->rgba, GL_UNSIGNED_BYTE, p->tw, p->th);
}

preview_context *preview_open(const scene_scene *s, int w, int h, err_ctx *e)
{
    preview_context *p = calloc(1, sizeof *p);
    unsigned char probe[4];
    int i, mw, mh;
    GLint mt = 0;
    if (!p) {
        err_record(e, "preview: out of memory");
        return NULL;
    }
    p->w = w;
    p->h = h;
    p->tex = calloc((size_t)(s->nmats ? s->nmats : 1), sizeof *p->tex);
    p->ctx = OSMesaCreateContextExt(OSMESA_RGBA, 24, 0, 0, NULL);
    if (!p->tex || !p->ctx || !OSMesaMakeCurrent(p->ctx, probe, GL_UNSIGNED_BYTE, 1, 1)) {
        preview_close(p);
        err_record(e, "preview: cannot create an OSMesa context");
        return NULL;
    }
    /* a frame larger than OpenGL draws at once is drawn in tiles, each
     * with its part of the frustum: the pixels a viewport of the whole
     * frame would give (tests/cli/test_longwork.py), and a frame within
     * the limits is one tile, drawn as before */
    max_tile(&mw, &mh);
    p->tw = tile_size(w, mw);
    p->th = tile_size(h, mh);
    p->rgba = malloc((size_t)p->tw * p->th * 4);
    if (s->set.color_encoding == COLOR_ENCODING_SRGB)
        p->rgbaf = malloc(sizeof *p->rgbaf * (size_t)p->tw * p->th * 4);
    if (!p->rgba) {
        preview_close(p);
        err_record(e, "preview: out of memory for a %dx%d frame", w, h);
        return NULL;
    }
    p->linear = p->rgbaf != NULL;
    if (!(p->linear && make_current(p))) {
        p->linear = 0;
        if (!make_current(p)) {
            err_record(e, "preview: OSMesaMakeCurrent failed for %dx%d", p->tw, p->th);
            preview_close(p);
            return NULL;
        }
    }
    OSMesaPixelStore(OSMESA_Y_UP, 0); /* row 0 at the top, as the frames */
    p->ntex = s->nmats;
    glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
    glGetIntegerv(GL_MAX_TEXTURE_SIZE, &mt);
    for (i = 0; i < s->nmats; i++) {
        const scene_material *m = &s->mats[i];
        GLint wrap = (m->map.tiling & 0x10)  ? GL_CLAMP_TO_EDGE
                     : (m->map.tiling & 0x2) ? GL_MIRRORED_REPEAT
                                             : GL_REPEAT;
        float *lin = NULL;
        if (!tex_loaded(&m->tex))
            continue;
        if (mt > 0 && (m->tex.w > mt || m->tex.h > mt)) {
            err_record(e,
                       "preview: material '%s': its texture %s is %dx%d, OpenGL here takes "
                       "textures up to %dx%d",
                       m->name, m->texture_name, m->tex.w, m->tex.h, (int)mt, (int)mt);
            preview_close(p);
            return NULL;
        }
        if (m->tex.hdr || p->linear) { /* the texels as linear light draws them */
            size_t k, nt = (size_t)m->tex.w * m->tex.h * 3;
            lin = malloc(sizeof *lin * nt);
            if (!lin) {
                preview_close(p);
                err_record(e, "preview: out of memory");
                return NULL;
            }
            for (k = 0; k < nt; k++) {
                double v = m->tex.hdr    ? m->tex.hdr[k]
                           : m->tex.srgb ? m->tex.lut[m->tex.rgb[k]]
                                         : m->tex.rgb[k] / 255.0;
                lin[k] = (float)display(p, s, v);
            }
        }
        glGenTextures(1, &p->tex[i]);
        glBindTexture(GL_TEXTURE_2D, p->tex[i]);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, wrap);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, wrap);
        /* rows top first: OpenGL's t = 0 is the top row, the file's v = 1;
         * 8-bit texels drawn as display values go as stored, linear ones
         * as 16-bit, which keeps the darks once encoded */
        if (lin)
            glTexImage2D(GL_TEXTURE_2D, 0, p->linear ? GL_RGB16 : GL_RGB, m->tex.w, m->tex.h, 0,
                         GL_RGB, GL_FLOAT, lin);
        else
            glTexImage2D(GL_TEXTURE_2D, 0, GL_RGB, m->tex.w, m->tex.h, 0, GL_RGB,
                         GL_UNSIGNED_BYTE, m->tex.rgb);
        free(lin);
    }
    if (glGetError() != GL_NO_ERROR) {
        preview_close(p);
        err_record(e, "preview: OpenGL refused the scene's textures");
        return NULL;
    }
    return p;
}

void preview_close(preview_context *p)
{
    if (!p)
        return;
    if (p->ctx) {
        if (p->tex)
            glDeleteTextures(p->ntex, p->tex); /* zeros are ignored */
        /* unbind first, so that Mesa frees the buffer it made for us */
        OSMesaMakeCurrent(NULL, NULL, GL_UNSIGNED_BYTE, 0, 0);
        OSMesaDestroyContext(p->ctx);
    }
    free(p->rgba);
    free(p->rgbaf);
    free(p->tex);
    free(p);
}

static void load_matrix(GLenum mode, const mx_mat4 *m)
{
    GLdouble g[16];
    int r, c;
    for (r = 0; r < 4; r++) /* OpenGL: column-major */
        for (c = 0; c < 4; c++)
            g[c * 4 + r] = m->m[r][c];
    glMatrixMode(mode);
    glLoadMatrixd(g);
}

/* camera space as OpenGL wants it: x right, y up, looking down -z */
static mx_mat4 view_matrix(const scene_camera *c)
{
    mx_mat4 v = mx_identity();
    const mx_vec3 ax[3] = {c->right, c->up, mx_scale3(c->forward, -1)};
    int r;
    for (r = 0; r < 3; r++) {
        v.m[r][0] = ax[r].x;
        v.m[r][1] = ax[r].y;
        v.m[r][2] = ax[r].z;
        v.m[r][3] = -mx_dot(ax[r], c->position);
    }
    return v;
}

/* near and far planes around what the frame places in the world */
static void depth_range(const scene_scene *s, const scene_frame *fr, double *n, double *f)
{
    double lo = HUGE_VAL, hi = 0;
    int i, k;
    for (i = 0; i < s->nplaces; i++) {
        const geom_box *b = &fr->inst[i].box;
        if (!fr->inst[i].visible)
            continue;
        for (k = 0; k < 8; k++) {
            mx_vec3 p = mx_v3(k & 1 ? b->hi.x : b->lo.x, k & 2 ? b->hi.y : b->lo.y,
                              k & 4 ? b->hi.z : b->lo.z);
            double d = mx_dot(mx_sub(p, fr->cam.position), fr->cam.forward);
            if (d > hi)
                hi = d;
            if (d < lo)
                lo = d;
        }
    }
    if (!(hi > 0)) {
        *n = 1e-3;
        *f = 1;
        return;
    }
    *f = hi * 1.01;
    /* a 24-bit depth buffer keeps about 1e-4 of far..near well apart */
    *n = lo > hi * 1e-4 ? lo * 0.99 : hi * 1e-4;
}

static void set_lights(const preview_context *p, const scene_scene *s, const scene_frame *fr)
{
    double top = 0;
    int i, k, n = 0;
    GLfloat ambient = p->linear ? PREVIEW_AMBIENT_LINEAR : PREVIEW_AMBIENT, amb[4];
    for (i = 0; i < s->nlights; i++)
        if (p->linear && s->lights[i].rig == SCENE_RIG_KEY)
            ambient = (GLfloat)STAGE_SKY_RATIO; /* the key gives white 1 here, the sky this */
    amb[0] = amb[1] = amb[2] = ambient;
    amb[3] = 1;
    glLightModelfv(GL_LIGHT_MODEL_AMBIENT, amb);
    /* two-sided: the ray tracer shades the side it sees; highlights as
     * seen from the camera, added after the texture */
    glLightModeli(GL_LIGHT_MODEL_TWO_SIDE, GL_TRUE);
    glLightModeli(GL_LIGHT_MODEL_LOCAL_VIEWER, GL_TRUE);
    glLightModeli(GL_LIGHT_MODEL_COLOR_CONTROL, GL_SEPARATE_SPECULAR_COLOR);
    /* the brightest light gets colour 1; no fall-off with distance: a
     * preview shows where light comes from, not how much arrives */
    for (i = 0; i < s->nlights; i++)
        for (k = 0; k < 3; k++)
            if (s->lights[i].on && fr->lights[i].power[k] > top)
                top = fr->lights[i].power[k];
    for (i = 0; i < s->nareas; i++)
        for (k = 0; k < 3; k++)
            if (fr->areas[i].power[k] > top)
                top = fr->areas[i].power[k];
    for (i = 0; i < s->nlights + s->nareas && n < PREVIEW_MAX_LIGHTS; i++) {
        GLenum L = GL_LIGHT0 + (GLenum)n;
        GLfloat col[4] = {0, 0, 0, 1}, pos[4] = {0, 0, 0, 1}, zero[4] = {0, 0, 0, 1};
        mx_vec3 at;
        const double *pw;
        if (i < s->nlights) {
            if (!s->lights[i].on)
                continue;
            at = fr->lights[i].position;
            pw = fr->lights[i].power;
        } else {
            const scene_area_state *a = &fr->areas[i - s->nlights];
            uint32_t t;
            if (!a->visible || !a->ntris)
                continue;
            at = mx_v3(0, 0, 0);
            for (t = 0; t < a->ntris; t++)
                at = mx_add(at, mx_scale3(mx_add(a->v[t][0], mx_add(a->v[t][1], a->v[t][2])),
                                          1.0 / (3.0 * a->ntris)));
            pw = a->power;
        }
        for (k = 0; k < 3; k++)
            col[k] = top > 0 ? (GLfloat)(pw[k] / top) : 0;
        pos[0] = (GLfloat)at.x;
        pos[1] = (GLfloat)at.y;
        pos[2] = (GLfloat)at.z;
        glEnable(L);
        glLightfv(L, GL_DIFFUSE, col);
        glLightfv(L, GL_SPECULAR, col);
        glLightfv(L, GL_AMBIENT, zero);
        glLightfv(L, GL_POSITION, pos); /* world space: the modelview is the view here */
        if (i < s->nlights && s->lights[i].spot) {
            const scene_light_state *l = &fr->lights[i];
            GLfloat dir[3];
            dir[0] = (GLfloat)l->axis.x;
            dir[1] = (GLfloat)l->axis.y;
            dir[2] = (GLfloat)l->axis.z;
            glLightfv(L, GL_SPOT_DIRECTION, dir);
            double cut = acos(l->cos_fall) * 180 / MX_PI;
            /* OpenGL takes cones up to 90 degrees (or 180: none); 3D
             * Studio's falloff may be wider */
            glLightf(L, GL_SPOT_CUTOFF, (GLfloat)(cut > 90 ? 180 : cut));
            glLightf(L, GL_SPOT_EXPONENT, 2);
        } else {
            glLightf(L, GL_SPOT_CUTOFF, 180);
        }
        n++;
    }
    for (; n < PREVIEW_MAX_LIGHTS; n++)
        glDisable(GL_LIGHT0 + (GLenum)n);
}

static void draw_object(const preview_context *p, const scene_scene *s, const scene_frame *fr,
                        int pl)
{
    const scene_instance *in = &fr->inst[pl];
    const scene_object *ob = &s->objs[s->places[pl].obj];
    mx_mat4 mv = mx_mul(view_matrix(&fr->cam), in->ftw);
    uint32_t f;
    int cur = -1;
    /* stored (file) vertices and normals, carried by file -> world; OpenGL
     * takes the inverse transpose for the normals itself */
    load_matrix(GL_MODELVIEW, &mv);
    for (f = 0; f < ob->nfaces; f++) {
        const uint32_t *fv = ob->otri[f];
        int mat = ob->mat[f], k;
        if (mat != cur) {
            const scene_material *sm = &s->mats[mat];
            GLfloat kd[4] = {(GLfloat)display(p, s, sm->kd[0]), (GLfloat)display(p, s, sm->kd[1]),
                             (GLfloat)display(p, s, sm->kd[2]), 1};
            GLfloat em[4] = {0, 0, 0, 1};
            double top = fmax(sm->emit[0], fmax(sm->emit[1], sm->emit[2]));
            if (cur >= 0)
                glEnd();
            if (sm->is_light && top > 0)
                for (k = 0; k < 3; k++)
                    em[k] = (GLfloat)(sm->emit[k] / top);
            if (mat < p->ntex && p->tex[mat] && ob->uv) {
                /* the texture replaces kd (conventions); 3D Studio's scale
                 * and offset, and v = 0 at the image's bottom */
                kd[0] = kd[1] = kd[2] = 1;
                glEnable(GL_TEXTURE_2D);
                glBindTexture(GL_TEXTURE_2D, p->tex[mat]);
                glMatrixMode(GL_TEXTURE);
                glLoadIdentity();
                glTranslated(0, 1, 0);
                glScaled(1, -1, 1);
                glTranslated(sm->map.u_offset, sm->map.v_offset, 0);
                glScaled(sm->map.u_scale, sm->map.v_scale, 1);
            } else {
                glDisable(GL_TEXTURE_2D);
            }
            glMaterialfv(GL_FRONT_AND_BACK, GL_AMBIENT_AND_DIFFUSE, kd);
            glMaterialfv(GL_FRONT_AND_BACK, GL_EMISSION, em);
            {
                /* Phong highlights, OpenGL's exponent being at most 128 */
                GLfloat ks[4] = {(GLfloat)display(p, s, sm->ks[0]),
                                 (GLfloat)display(p, s, sm->ks[1]),
                                 (GLfloat)display(p, s, sm->ks[2]), 1};
                glMaterialfv(GL_FRONT_AND_BACK, GL_SPECULAR, ks);
                glMaterialf(GL_FRONT_AND_BACK, GL_SHININESS,
                            (GLfloat)(sm->ns < 128 ? sm->ns : 128));
            }
            glBegin(GL_TRIANGLES);
            cur = mat;
        }
        for (k = 0; k < 3; k++) {
            const float *v = ob->sv[fv[k]];
            mx_vec3 n = ob->normals[3 * f + k];
            if (ob->uv)
                glTexCoord2f(ob->uv[fv[k]][0], ob->uv[fv[k]][1]);
            glNormal3d(n.x, n.y, n.z);
            glVertex3f(v[0], v[1], v[2]);
        }
    }
    if (cur >= 0)
        glEnd();
}

/* one tile, columns x0.. and rows y0.. (0 at the top) of the frame: its
 * part of the frustum that spans tan(fov/2) across the frame's width (for
 * the whole frame the planes -tx n, tx n, -ty n, ty n to the bit) */
static void draw_tile(preview_context *p, const scene_scene *s, const scene_frame *fr, int x0,
                      int y0, double tx, double ty, double n, double f)
{
    mx_mat4 view = view_matrix(&fr->cam);
    int pl;
    glViewport(0, 0, p->tw, p->th);
    glClearColor(0, 0, 0, 1);
    glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    glEnable(GL_DEPTH_TEST);
    glDisable(GL_CULL_FACE);
    glEnable(GL_LIGHTING);
    glEnable(GL_NORMALIZE);
    glShadeModel(GL_SMOOTH);
    glMatrixMode(GL_PROJECTION);
    glLoadIdentity();
    glFrustum((2.0 * x0 / p->w - 1) * (tx * n), (2.0 * (x0 + p->tw) / p->w - 1) * (tx * n),
              (1 - 2.0 * (y0 + p->th) / p->h) * (ty * n), (1 - 2.0 * y0 / p->h) * (ty * n), n, f);
    load_matrix(GL_MODELVIEW, &view);
    set_lights(p, s, fr);
    for (pl = 0; pl < s->nplaces; pl++)
        if (fr->inst[pl].visible)
            draw_object(p, s, fr, pl);
    glFinish();
}

int preview_draw(preview_context *p, const scene_scene *s, const scene_frame *fr,
                 unsigned char *rgb8, err_ctx *e)
{
    const scene_camera *c = &fr->cam;
    double tx = tan(0.5 * c->fov * MX_PI / 180.0), ty = tx * p->h / p->w, n, f;
    int x0, y0, x, y, k;
    if (!make_current(p))
        return err_set(e, "preview: OSMesaMakeCurrent failed");
    depth_range(s, fr, &n, &f);
    for (y0 = 0; y0 < p->h; y0 += p->th)
        for (x0 = 0; x0 < p->w; x0 += p->tw) {
            int cw = p->w - x0 < p->tw ? p->w - x0 : p->tw;
            int ch = p->h - y0 < p->th ? p->h - y0 : p->th;
            draw_tile(p, s, fr, x0, y0, tx, ty, n, f);
            if (glGetError() != GL_NO_ERROR)
                return err_set(e, "preview: OpenGL reported an error drawing frame %g",
                               fr->frame);
            for (y = 0; y < ch; y++)
                for (x = 0; x < cw; x++) {
                    size_t i = (size_t)y * p->tw + x, o = ((size_t)(y0 + y) * p->w + x0 + x) * 3;
                    for (k = 0; k < 3; k++) {
                        if (p->linear) {
                            double v = p->rgbaf[4 * i + k];
                            v = v > 0 ? (v < 1 ? v : 1) : 0;
                            rgb8[o + k] = (unsigned char)(int)(255 * tex_srgb_encode(v) + 0.5);
                        } else {
                            rgb8[o + k] = p->rgba[4 * i + k];
                        }
                    }
                }
        }
    return 0;
}
