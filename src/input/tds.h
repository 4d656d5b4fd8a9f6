/* tds: the 3D Studio (.3ds) reader and keyframer (thesis sec. 1.2).
 *
 * Contract: tds_load_mem() walks the chunk tree defensively: every chunk's
 * length is checked against its parent and the file, nesting is bounded,
 * every count is checked against the bytes left before anything is
 * allocated.  On damage that makes the scene unusable it returns non-zero
 * with "file: byte N: problem" in the error context and frees everything;
 * on local damage it warns and goes on.  The result is read-only data.
 *
 * tds_eval() evaluates the keyframer at any (fractional) frame: TCB splines
 * with ease for positions, scales, FOV and roll, quaternion squad for
 * rotations, the hierarchy parent first (doc/conventions.md, "Geometry and
 * time").  It is pure and allocation-free given a pose from tds_pose_new().
 */
#ifndef TDS_H
#define TDS_H

#include <stddef.h>
#include <stdint.h>

#include "err.h"
#include "mx.h"

#define TDS_NAME_MAX 64
#define TDS_PATH_MAX 256
#define TDS_NONE (-1)

typedef struct {
    int present;
    char file[TDS_PATH_MAX];
    double amount;   /* 0..1 */
    unsigned tiling; /* 0xA351 flags */
    double blur;
    double u_scale, v_scale, u_offset, v_offset, rotation;
} tds_map;

typedef struct {
    char name[TDS_NAME_MAX];
    double ambient[3], diffuse[3], specular[3];
    double shininess;     /* 0..1 (0xA040 percent / 100) */
    double shin_strength; /* 0..1 (0xA041) */
    double transparency;  /* 0..1 (0xA050) */
    double self_illum;    /* 0..1 (0xA084), 1 when only 0xA080 is set */
    int two_sided;
    int shading;
    tds_map tex1;  /* 0xA200 texture map 1 */
    tds_map refl;  /* 0xA220 reflection map */
    tds_map spec;  /* 0xA204 specular map */
    tds_map opac;  /* 0xA210 opacity map */
    tds_map bump;  /* 0xA230 bump map */
    tds_map tex2;  /* 0xA33A texture map 2 */
    tds_map shin;  /* 0xA33C shininess map */
    tds_map selfi; /* 0xA33D self-illumination map */
    int masks;     /* how many mask maps (0xA33E-0xA34C) the material has */
} tds_material;

typedef struct {
    uint32_t v[3];
    uint16_t flags;
    int32_t material;   /* index into tds_file.materials, or TDS_NONE */
    uint32_t smoothing; /* smoothing-group bits, 0 = flat */
} tds_face;

typedef struct {
    char name[TDS_NAME_MAX];
    uint32_t nverts, nfaces;
    float (*verts)[3]; /* as stored: world space at the saved time */
    float (*uv)[2];    /* nverts entries, or NULL */
    tds_face *faces;
    mx_mat4 local; /* 0x4160: object space -> saved pose (identity if absent) */
    int has_local;
    int hidden;
    int color; /* 0x4165, -1 if absent */
} tds_mesh;

typedef struct {
    char name[TDS_NAME_MAX];
    mx_vec3 position, target;
    double roll; /* bank, degrees */
    double lens; /* mm */
    double near_range, far_range;
    int hidden;
} tds_camera;

typedef struct {
    char name[TDS_NAME_MAX];
    mx_vec3 position;
    double color[3];
    double multiplier; /* 0x465B, default 1 */
    int off;           /* 0x4620 */
    int spot;          /* 0x4610 present */
    mx_vec3 target;
    double hotspot, falloff, roll; /* degrees */
    int attenuate;
    double inner_range, outer_range;
} tds_light;

/* keyframer */
enum {
    TDS_KEY_TENS = 1,
    TDS_KEY_CONT = 2,
    TDS_KEY_BIAS = 4,
    TDS_KEY_EASE_TO = 8,
    TDS_KEY_EASE_FROM = 16
};
enum { TDS_TRACK_SINGLE = 0, TDS_TRACK_REPEAT = 2, TDS_TRACK_LOOP = 3 };

typedef struct {
    double frame;
    double tens, cont, bias, ease_to, ease_from;
    double v[4]; /* value; rotation keys: axis xyz in v[0..2], angle in v[3] */
    /* derived by tds_track_setup() */
    double ds[4], dd[4]; /* incoming / outgoing tangents (rotation: quats) */
    mx_quat q;           /* rotation keys: absolute orientation */
} tds_key;

typedef enum { TDS_TRACK_BOOL, TDS_TRACK_FLOAT, TDS_TRACK_VEC3, TDS_TRACK_ROT } tds_track_type;

typedef struct {
    tds_track_type type;
    unsigned flags; /* bits 0-1: single (0/1), repeat (2), loop (3) */
    uint32_t nkeys;
    tds_key *keys; /* sorted by frame; NULL for a TDS_TRACK_BOOL track */
    /* a TDS_TRACK_BOOL (hide) track's keys: their frames only, sorted, one
     * per frame (a hide key needs no value or tangent); NULL otherwise */
    int32_t *frames;
} tds_track;

typedef enum {
    TDS_NODE_AMBIENT,
    TDS_NODE_OBJECT,
    TDS_NODE_CAMERA,
    TDS_NODE_TARGET,
    TDS_NODE_LIGHT,
    TDS_NODE_SPOT,
    TDS_NODE_LIGHT_TARGET
} tds_node_type;

typedef struct {
    tds_node_type type;
    int id;        /* 0xB030, or the node's order */
    int parent_id; /* 0xB010, -1 for none */
    int parent;    /* index into nodes, TDS_NONE for a root */
    char name[TDS_NAME_MAX];
    char instance[TDS_NAME_MAX];
    uint16_t flags1, flags2;
    mx_vec3 pivot;
    int has_pivot;
    tds_track pos, rot, scl, fov, roll, hide, col, hot, fall;
    int mesh, camera, light; /* what the node drives, TDS_NONE otherwise */
    int primary;             /* first node of its mesh; later ones are instances */
    int under_camera;        /* a camera is among its ancestors */
} tds_node;

typedef struct {
    char path[TDS_PATH_MAX]; /* name used in messages */
    double master_scale;
    double ambient[3];
    double background[3];
    int has_background, use_background;

    tds_material *materials;
    int nmaterials;
    tds_mesh *meshes;
    int nmeshes;
    tds_camera *cameras;
    int ncameras;
    tds_light *lights;
    int nlights;

    int has_keyframer;
    int seg_first, seg_last, has_segment;
    int anim_length;
    double current_frame; /* 0xB009 ticks / 160 */
    int has_current_frame;
    tds_node *nodes;
    int nnodes;
    int *order; /* node indices, parents first */
} tds_file;

/* Loading. Returns 0 on success. */
int tds_load(const char *path, tds_file **out, err_ctx *e);
int tds_load_mem(const void *data, size_t size, const char *name, tds_file **out, err_ctx *e);
void tds_free(tds_file *f);

/* First and last frame to render (conventions: segment, else 0..length,
 * else 0..0). */
void tds_frames(const tds_file *f, int *first, int *last);

/* Keyframer evaluation. */
typedef struct {
    mx_vec3 position, target;
    double fov;  /* horizontal, degrees */
    double roll; /* degrees */
} tds_camera_state;

typedef struct {
    mx_vec3 position, target;
    double color[3];
    double hotspot, falloff;
} tds_light_state;

typedef struct {
    int nnodes, nmeshes, ncameras, nlights;
    mx_mat4 *node;          /* N(f): node matrix without pivot (per node) */
    mx_mat4 *node_object;   /* per object node: N(f) T(-pivot) (instances too) */
    mx_mat4 *object;        /* per mesh: N(f) T(-pivot), object space -> world */
    mx_mat4 *file_to_world; /* per mesh: object * inverse(M_local) */
    int *visible;           /* per mesh: not hidden at f */
    tds_camera_state *camera;
    tds_light_state *light;
    int overflows;   /* node transforms that overflowed at this frame and
                            were replaced by their parent's (hostile scales) */
    int zero_scales; /* object nodes with a zero scale component at this
                            frame, kept flat instead of singular */
} tds_pose;

tds_pose *tds_pose_new(const tds_file *f);
void tds_pose_free(tds_pose *p);
void tds_eval(const tds_file *f, double frame, tds_pose *p);

/* Track primitives, exposed for tests and for synthetic tracks. */
void tds_track_setup(tds_track *t);
/* value of a FLOAT/VEC3 track at frame t into out[0..2]; returns 0 when the
 * track has no keys (out untouched) */
int tds_track_eval(const tds_track *t, double frame, double out[3]);
/* rotation track: orientation at frame t; identity for no keys */
mx_quat tds_track_eval_rot(const tds_track *t, double frame);
/* bool (hide) track: state at frame t (its frames, O(log n)) */
int tds_track_eval_bool(const tds_track *t, double frame);
/* 3D Studio's ease curve: u in [0,1] -> [0,1] */
double tds_ease(double u, double ease_from, double ease_to);

/* Camera basis of doc/conventions.md: columns right, up, back and position;
 * it maps camera space (x right, y up, looking down -z) to world. */
mx_mat4 tds_camera_frame(mx_vec3 pos, mx_vec3 target, double roll_deg);

/* Smooth vertex normals by smoothing groups (rule of lib3ds'
 * lib3ds_mesh_calculate_normals): out has 3*nfaces normals, one per face
 * corner, in the mesh's stored space; a face whose group sum cancels keeps
 * its face normal, a zero-area face gets the zero vector.  At most
 * TDS_SMOOTH_DISTINCT distinct normals are remembered for merging (lib3ds:
 * 32), and a vertex of more than TDS_SMOOTH_MAX_FACES faces is shaded flat
 * so that hostile meshes cost bounded time.  Returns the number of such
 * flat vertices (the caller warns), or -1 when out of memory. */
#define TDS_SMOOTH_DISTINCT 32
#define TDS_SMOOTH_MAX_FACES 256
int tds_mesh_normals(const tds_mesh *m, mx_vec3 *out);

#endif
