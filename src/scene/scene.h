/* scene: what light transport sees of a loaded scene (thesis sec. 1.2).
 *
 * Contract: scene_build() turns the file data (.3ds, .3de, options) into
 * objects with object-space triangles, one acceleration structure each
 * (accel.h: a kd-tree, or a BVH8) where the scene casts through two levels
 * (built once: rigid motion between frames changes only matrices), smooth
 * normals, texture coordinates, materials with textures decoded (only
 * those some face uses), and lights.  A scene is read-only afterwards.
 * scene_frame_set() evaluates the keyframer at a frame into a separate
 * scene_frame: world matrices M and M^-1 per object, world bounds, camera
 * and lights, and for scene_scene.world the frame's world-space BVH8.
 * scene_intersect() and scene_occluded() are pure functions of (scene,
 * frame, ray), safe to call from many threads.
 *
 * Three rooms: scene_build.c builds (and calls the stage, stage.h, for a
 * default camera and lights), scene_frame.c poses a frame (what the stage
 * needs back: it calls nothing of the build), scene_query.c answers rays
 * and the integrators' other questions; scene_parts.h is what they share.
 */
#ifndef SCENE_H
#define SCENE_H

#include <stdint.h>

#include "accel.h"
#include "bvh.h"
#include "bvh8.h"
#include "cfg.h"
#include "err.h"
#include "kd.h"
#include "mx.h"
#include "tde.h"
#include "tds.h"
#include "tex.h"

/* a material's maps beside its diffuse texture (issue 26): the specular
 * map's colour replaces the specular colour (times the strength), the
 * opacity map's luminance is the share that is not transparent (white:
 * opaque: scene_intersect passes a ray through the rest, as pbrt-v4's
 * alpha textures do), the bump map's luminance a height that tilts the shading
 * normal, the self-illumination map's luminance the share of glow
 * (scene_glow); each blended with its amount */
enum { SCENE_MAP_SPECULAR, SCENE_MAP_OPACITY, SCENE_MAP_BUMP, SCENE_MAP_GLOW, SCENE_NMAPS };
typedef struct {
    char name[TDS_PATH_MAX];     /* as in the file; empty: none */
    char path[TDS_PATH_MAX * 4]; /* the file found beside the scene, or empty */
    tex_image tex;               /* decoded when some face uses the material */
    tex_mapping map;
    double amount; /* 0..1 */
} scene_map;

/* a bump map's strength: at amount 100 % a height step from black to white
 * over one texel tilts the normal by 45 degrees */
#define SCENE_BUMP_SLOPE 1.0

typedef struct {
    char name[TDS_NAME_MAX];
    double kd[3], ks[3], kt[3], kr[3], ri, ns; /* after energy conservation */
    double ks_raw[3]; /* ks before it, for textured points (scene_coefficients) */
    double emit[3];   /* radiant exitance of a 'lom' area light, W per unit area */
    int is_light;
    int two_sided;
    char texture_name[TDS_PATH_MAX]; /* as in the file */
    char texture[TDS_PATH_MAX * 4];  /* the file found beside the scene, or empty */
    tex_image tex;                   /* decoded when some face uses the material */
    tex_mapping map;
    scene_map maps[SCENE_NMAPS];
    double spec_gain; /* what the specular map's colour is multiplied by: the strength */
    double glow;      /* self-illumination, 0..1 (0xA084): scene_glow */
    int used;         /* some face uses it */
} scene_material;

/* a mesh made render-ready at load: its own compact arrays, so that
 * nothing after loading reads the reader's tds_mesh */
typedef struct {
    int mesh; /* index into tds->meshes: its keyframer pose, and reports */
    uint32_t nverts, nfaces;
    const char *name;  /* the mesh's, for messages */
    int hidden;        /* the mesh's hidden flag (instances of it stay hidden) */
    int local_ok;      /* M_local is invertible (else the stored vertices are object space) */
    mx_mat4 local_inv; /* M_local^-1, where local_ok: stored -> object space */
    /* object space: a kd-tree (accel kdtree) or a BVH8 (accel bvh_objects,
     * bvh on scenes too large for scene_scene.world), chosen once at build;
     * no structure (ops NULL) where the frame's world BVH8 serves */
    accel acc;
    geom_box box; /* object-space bounds of the faces' vertices */
    mx_vec3 *ov;  /* the object-space vertices ... */
    uint32_t nov;
    uint32_t (*otri)[3]; /* ... and faces (vertex indices, the stored winding): what the
                           * trees are built from */
    float (*sv)[3];      /* the stored (file-space) vertices, as the file has them */
    mx_vec3 *normals;    /* 3 per face, in the stored (file) space, unit */
    float (*uv)[2];      /* per vertex, or NULL */
    int *mat;            /* per face: index into scene_scene.mats */
    /* a planar mirror (scene_build): every face's material reflects (kr >
     * 0 on some channel), every vertex lies on one plane and every
     * smoothed normal is that plane's normal, so that a mirror image of
     * a light is exact through it (the path tracer's next event through
     * mirrors); the plane in the stored (file) space */
    int planar_mirror;
    mx_vec3 plane_p, plane_n; /* a point of it and its unit normal */
} scene_object;

/* lights a file without lights gets (stage.h): the thesis' one omni at
 * the camera, or the studio rig's key and fill, fixed in the world */
enum { SCENE_RIG_NONE, SCENE_RIG_CAMERA, SCENE_RIG_KEY, SCENE_RIG_FILL };

/* the most a light emits, per channel: an omni or spot light's power in W
 * (its colour x multiplier x light_power is clamped to 0..SCENE_EMIT_MAX, a
 * warning at load saying so), a 'lom' exitance in W per unit area (more
 * is an error in the .3de); beyond it pixels and photon powers overflow */
#define SCENE_EMIT_MAX TDE_EXITANCE_MAX

typedef struct {
    int on;
    int spot;
    int node_light;  /* index into tds->lights, TDS_NONE for a default light */
    int rig;         /* SCENE_RIG_*: which default light, or none */
    mx_vec3 pos;     /* SCENE_RIG_KEY, SCENE_RIG_FILL: the world position */
    double power[3]; /* Phi = colour * multiplier * light_power, W */
} scene_light;

/* where an object appears: its mesh's primary keyframer node (or none:
 * the file's own pose), or a further instance node of the same mesh; the
 * placements share the object's kd-tree */
typedef struct {
    int obj;
    int node; /* index into tds->nodes, TDS_NONE for the primary */
} scene_placement;

/* a 'lom' area light: the triangles of one placed object with one emitting
 * material (thesis sec. 1.2: every such triangle emits) */
typedef struct {
    int obj, mat; /* obj: the placement */
    uint32_t *tris;
    uint32_t ntris;
} scene_area;

/* what the scene itself takes from the options, once (scene_build): how
 * the file's colours, materials and lights are read, what a file without
 * a camera or lights gets, the environment, the objects' kd-tree builder */
typedef struct {
    double light_power;
    int color_encoding;      /* COLOR_ENCODING_*: .3ds colours and 8-bit textures */
    int energy_conservation; /* ENERGY_* */
    int highlight_rule;      /* HIGHLIGHT_* */
    int backdrop;            /* BACKDROP_* */
    double refraction_index;
    int background; /* 1: rays leaving the scene see the file's background colour */
    int default_light, default_light_rig, default_camera;
    double camera_position[3], camera_target[3]; /* NaN: as the file says */
    double camera_fov, camera_lens, camera_roll; /* 0, 0, NaN: as the file says */
    int kdtree_build;                            /* KDTREE_* = kd.h's builders */
    int accel;        /* ACCEL_*: what rays are cast against (bvh8.h, or kd.h's trees) */
    int res_x, res_y; /* the image the default camera frames */
} scene_settings;

typedef struct scene_scene {
    tds_file *tds;
    tde_file *tde;
    scene_settings set;
    scene_material *mats; /* tds->nmaterials entries, then the default material */
    int nmats;
    scene_object *objs;
    int nobjs;
    scene_placement *places; /* what the frames place in the world */
    int nplaces;
    scene_light *lights;
    int nlights;
    scene_area *areas;
    int nareas;
    double extent; /* diagonal of the stored vertices' bounding box */
    int cutouts;   /* some material a face uses has an opacity map: rays pass its holes */
    int camera;    /* index into tds->cameras, or TDS_NONE: default camera */
    tds_camera default_camera;
    /* the default camera following the objects (stage.c), where what they
     * sweep over the animation would leave them small in a fixed view:
     * its target at frame follow_frame[k] is follow_target[k], between
     * them a Catmull-Rom spline (no jump, no kink), its position the
     * target plus follow_offset; nfollow 0: the fixed default_camera */
    int nfollow;
    double *follow_frame;
    mx_vec3 *follow_target;
    mx_vec3 follow_offset;
    int first_frame, last_frame; /* the animation's (tds_frames) */
    /* a uniform environment (`environment`, or the studio rig's sky):
     * radiance from every direction no surface blocks; env_bg what camera
     * rays leaving the scene see instead (has_env_bg) */
    int has_env, has_env_bg;
    double env[3], env_bg[3];
    /* what rays that leave the scene bring, resolved once:
     * scene_background's and scene_environment's colours */
    double background[3], sky[3];
    /* accel bvh on a scene of at most SCENE_WORLD_MAX triangles: every frame
     * casts against one BVH8 over the world triangles of its visible
     * placements (built by scene_frame_set, again only when something moved),
     * so that a ray meets no object boxes and no transforms; larger scenes
     * keep one BVH8 per object in object space under the top-level BVH.
     * The bound is measured (issue 28, doc/performance.md): on many-object
     * scenes at 256 x 256 with a rebuild in every frame, the world tree was
     * 1.43 times as fast at 1M triangles and 1.09 at 2M, where its build
     * (0.8 s a million) nears what the object boxes and transforms cost;
     * since the tree is built once a run of frames and refitted between
     * (world_build), memory is what bounds it: about 115 bytes a triangle
     * more than the objects' trees */
    int world;
    uint32_t
        *place_first; /* nplaces + 1: placement i's faces are world ids [first[i], first[i+1]) */
    uint32_t *place_of;   /* world id -> its placement */
    uint32_t world_verts; /* every placement's vertices, and faces: the room a frame needs */
    /* the placements of planar mirrors (scene_object.planar_mirror), in
     * placement order; each frame keeps the visible ones' planes */
    int *mirrors;
    int nmirrors;
} scene_scene;

#ifndef SCENE_WORLD_MAX
#define SCENE_WORLD_MAX 2097152
#endif

typedef struct {
    mx_mat4 m, minv; /* object -> world and back */
    mx_mat4 ftw;     /* stored (file) space -> world */
    mx_mat4 fnrm;    /* the same for stored-space normals: (file -> world)^-T */
    double fsign;    /* sign of det(file -> world): a mirroring flips the front */
    geom_box box;    /* world bounds */
    int visible;
} scene_instance;

typedef struct {
    mx_vec3 position, target, right, up, forward; /* unit axes */
    double fov;                                   /* horizontal, degrees, within [0.1, 179] */
    double roll;
    int fov_clamped; /* the file's field of view was outside that range */
    int at_target;   /* the camera sits on its target: it looks along +y */
} scene_camera;

typedef struct {
    mx_vec3 position, axis;   /* spot axis: unit, towards the target */
    double cos_hot, cos_fall; /* cosines of the half angles */
    double power[3];
} scene_light_state;

typedef struct {
    uint32_t ntris;
    mx_vec3 (*v)[3]; /* world vertices of each triangle */
    mx_vec3 *n;      /* their front normals, unit */
    double *cdf;     /* cumulative triangle areas */
    double area;
    double exitance[3]; /* M, W per unit area */
    double power[3];    /* M * area, W */
    int visible;
} scene_area_state;

/* a visible planar mirror at a frame (scene_scene.mirrors): its plane
 * follows its placement's matrix */
typedef struct {
    int place;    /* the placement (scene_hit.obj on it) */
    mx_vec3 p, n; /* a point of its world plane and the unit normal */
    geom_box box; /* its world bounds (scene_instance.box) */
} scene_mirror_state;

typedef struct {
    double frame;
    tds_pose *pose;
    scene_instance *inst; /* per placement */
    scene_camera cam;
    scene_light_state *lights;
    scene_area_state *areas;
    int nareas_alloc; /* area states with their arrays allocated */
    /* next-event estimation picks one light in proportion to its power:
     * entries 0..nlights-1 are the point lights, then the area lights */
    double *light_cdf;
    double light_total;
    /* the visible planar mirrors, nmirrors of scene_scene.nmirrors */
    scene_mirror_state *mirrors;
    int nmirrors;
    /* the two-level structure's top level (issue 9): a BVH over the
     * visible placements' world boxes, rebuilt by scene_frame_set */
    bvh_tree top;
    geom_box *boxes; /* per placement, the BVH's input */
    uint32_t *live;  /* the visible placements */
    /* scene_scene.world: the frame's world-space BVH8, its input, and the
     * matrices and visibility it was built for */
    bvh8_tree *world;
    mx_vec3 *wv;
    uint32_t (*wt)[3];
    uint32_t *wid;
    mx_vec3 *wng; /* per world id: the face's world normal (scene_hit.ng) */
    mx_mat4 *wm;
    int *wvis;
    int wvalid;
    /* the world tree of a frame f in an animation (scene_frame.c's
     * world_build): built at the key frame k that starts f's run of
     * SCENE_REFIT_FRAMES and refitted to f, where refitting keeps it
     * good over the run; so it is a function of f alone (a farm node
     * starting at any frame casts against the same tree).  wkey: the key
     * frame km and kvis are of (NAN: none yet), wtopo: the tree's nodes
     * are those built at wkey, wplain: the tree is as built (for wm),
     * not refitted, wd: whether the run refits (-1 not known yet), wsah:
     * the measure of the tree built at wkey; kpose, em and evis: scratch */
    double wkey, wsah;
    int wtopo, wplain, wd;
    tds_pose *kpose;
    mx_mat4 *km, *em;
    int *kvis, *evis;
} scene_frame;

/* the frames one world tree's nodes serve (scene_frame.wkey), and how much
 * worse than built its measure may grow at the run's last frame for the
 * run to refit: beyond, each frame of the run builds its own */
#define SCENE_REFIT_FRAMES 8
#define SCENE_REFIT_SAH 1.5


typedef struct {
    double t;
    mx_vec3 p;    /* world hit point */
    mx_vec3 ng;   /* geometric normal, world, unit, on the front side (CCW winding) */
    mx_vec3 ns;   /* interpolated shading normal, world, unit, same side as ng */
    double u, v;  /* barycentrics (eq. 1.11 in conventions' form) */
    double uv[2]; /* texture coordinates, if the mesh has them */
    int has_uv;
    int obj, mat; /* obj: the placement */
    uint32_t tri;
} scene_hit;

/* the camera of the scene at a pose (of frame `frame`): the file's (or
 * the default one, which may follow the objects), with camera_position,
 * camera_target, camera_fov / camera_lens and camera_roll applied; fov
 * unclamped, as the file gives it */
void scene_camera_state(const scene_scene *s, const tds_pose *pose, double frame,
                        tds_camera_state *out);
/* the bounding sphere of what a frame shows (0 when nothing): photon
 * emission aims at it */
int scene_frame_sphere(const scene_frame *fr, mx_vec3 *centre, double *radius);

/* "a/b/scene.3ds" -> "scene"; and the path with another extension */
void scene_base_name(const char *path, char *out, size_t n);
/* path with its extension replaced by ext ("a/b.3ds" -> "a/b.3de") into out:
 * 0, or -1 when it does not fit in n (SCENE_SIBLING_MAX holds any path) */
#define SCENE_SIBLING_MAX (4096 + 8)
int scene_sibling(const char *path, const char *ext, char *out, size_t n);

int scene_build(scene_scene *s, const char *path, const cfg_options *opt, const char *camera,
                int no_leave_out, err_ctx *e);
void scene_release(scene_scene *s);

scene_frame *scene_frame_new(const scene_scene *s);
/* a frame for its pose, lights and camera only: no ray may be cast at it */
scene_frame *scene_frame_new_pose(const scene_scene *s);
void scene_frame_free(scene_frame *fr);
void scene_frame_set(const scene_scene *s, scene_frame *fr, double frame);
/* 1 when everything that affects the light transport (every placement's
 * matrix and visibility, every light and area light) is bitwise the same in
 * a and b: photon maps traced in one serve the other.  The camera does not
 * count (except through the default light, which sits at it). */
int scene_frame_same_light(const scene_scene *s, const scene_frame *a, const scene_frame *b);

int scene_intersect(const scene_scene *s, const scene_frame *fr, mx_vec3 org, mx_vec3 dir,
                    double tmin, double tmax, scene_hit *hit, long *tests);
int scene_occluded(const scene_scene *s, const scene_frame *fr, mx_vec3 org, mx_vec3 dir,
                   double tmin, double tmax, long *tests);
/* scene_occluded for n rays from one origin along dirs[0..n): blocked[i]
 * its answer for ray i (a world tree prepares the origin once); returns
 * how many are blocked */
int scene_occluded_n(const scene_scene *s, const scene_frame *fr, mx_vec3 org,
                     const mx_vec3 *dirs, int n, double tmin, double tmax, int *blocked,
                     long *tests);

/* one light in proportion to its power (point lights 0..nlights-1, then
 * the area lights), with its probability; -1 when no light has power */
int scene_pick_light(const scene_scene *s, const scene_frame *fr, double u, double *prob);

/* a uniform point on area light a (u1 picks the triangle by area, then is
 * reused inside it; stratified u1, u2 stay stratified); pdf = 1/area */
void scene_area_point(const scene_area_state *a, double u1, double u2, mx_vec3 *x, mx_vec3 *n);
/* the spot cone's factor for a point in direction -wi from light i
 * (1 for omni lights) */
double scene_spot_factor(const scene_scene *s, const scene_frame *fr, int i, mx_vec3 wi);

/* what a camera ray (or one after mirrors and glass only) that leaves the
 * scene sees: environment_background when set, else the file's background
 * colour with `background 1` (when it has one), else the environment, else
 * black */
void scene_background(const scene_scene *s, double bg[3]);
/* what a ray that leaves the scene after a diffuse or glossy bounce
 * brings: the environment when there is one, else scene_background's file
 * colour or black (the thesis' behaviour) */
void scene_environment(const scene_scene *s, double env[3]);

/* Self-illumination (3D Studio's: a surface that shows its colour without
 * light): at a hit of a material with glow > 0 (or a self-illumination
 * map), out = glow x kd x light_power / 1000 (kd at the hit, texture
 * applied: the radiance white paper has under the studio rig's key, the
 * renderer's unit of "lit"), and 1; else 0.  It is emission that camera
 * rays and specular paths see and that lights nothing, as in 3D Studio:
 * no light sampling, no photons. */
int scene_glow(const scene_scene *s, const scene_hit *h, const double kd[3], double out[3]);

/* kd and ks at a hit: the material's, or with its texture as kd and its
 * specular map's colour as ks (scaled together to conserve energy, thesis
 * sec. 1.8) */
void scene_coefficients(const scene_scene *s, const scene_hit *h, double kd[3], double ks[3]);


#endif
