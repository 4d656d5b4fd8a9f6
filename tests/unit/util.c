#include "util.h"

#include "tds_chunks.h"

#include <dirent.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

/* The real files' folders, in the order of preference: the project's copy
 * of the assimp test models, and the shared folder's ($R_SHARED, else
 * ../shared when it is there; R_SHARED set but empty: none), whose files
 * the project lacks are added; set explicitly, R_SHARED's files override
 * the project's of the same name (the rule of tools/realfiles.py). */
static int scene_dirs(const char *dirs[2])
{
    static char shared[1024];
    const char *s = getenv("R_SHARED");
    int n = 0;
    if (!s || *s)
        snprintf(shared, sizeof shared, "%s/scenes/assimp/3DS", s ? s : "../shared");
    if (s && *s)
        dirs[n++] = shared;
    dirs[n++] = ut_scene_dir();
    if (!s)
        dirs[n++] = shared;
    return n;
}

const char *ut_scene_dir(void)
{
    return "scenes/assimp/3DS";
}

static const char *base(const char *p)
{
    const char *s = strrchr(p, '/');
    return s ? s + 1 : p;
}

static int cmp(const void *a, const void *b)
{
    return strcmp(base(*(const char *const *)a), base(*(const char *const *)b));
}

const char *const *ut_real_files(void)
{
    static char paths[64][1400];
    static const char *list[65];
    static int done;
    const char *dirs[2];
    int n = 0, nd, k, i;
    if (done)
        return list;
    nd = scene_dirs(dirs);
    for (k = 0; k < nd; k++) {
        DIR *d = opendir(dirs[k]);
        struct dirent *de;
        if (!d)
            continue;
        while ((de = readdir(d)) != NULL && n < 64) {
            char p[1400];
            unsigned char h[2];
            FILE *fp;
            for (i = 0; i < n && strcmp(base(list[i]), de->d_name) != 0; i++)
                ;
            if (i < n)
                continue; /* a file of this name from a preferred folder */
            snprintf(p, sizeof p, "%s/%s", dirs[k], de->d_name);
            fp = fopen(p, "rb");
            if (!fp)
                continue;
            if (fread(h, 1, 2, fp) == 2 && h[0] == 0x4D && h[1] == 0x4D) {
                snprintf(paths[n], sizeof paths[n], "%s", p);
                list[n] = paths[n];
                n++;
            }
            fclose(fp);
        }
        closedir(d);
    }
    qsort(list, (size_t)n, sizeof list[0], cmp);
    list[n] = NULL;
    done = 1;
    return list;
}

const char *ut_real_file(const char *name)
{
    static char fallback[1400];
    const char *const *p;
    for (p = ut_real_files(); *p; p++)
        if (strcmp(base(*p), name) == 0)
            return *p;
    snprintf(fallback, sizeof fallback, "%s/%s", ut_scene_dir(), name);
    return fallback;
}

unsigned char *ut_read(const char *path, size_t *n)
{
    FILE *fp = fopen(path, "rb");
    unsigned char *buf;
    long len;
    if (!fp)
        return NULL;
    fseek(fp, 0, SEEK_END);
    len = ftell(fp);
    fseek(fp, 0, SEEK_SET);
    buf = malloc((size_t)len + 1);
    if (buf && fread(buf, 1, (size_t)len, fp) != (size_t)len) {
        free(buf);
        buf = NULL;
    }
    fclose(fp);
    *n = (size_t)len;
    return buf;
}

static void put(ut_buf *b, const void *p, size_t n)
{
    if (b->n + n > b->cap) {
        b->cap = (b->n + n) * 2 + 64;
        b->d = realloc(b->d, b->cap);
    }
    memcpy(b->d + b->n, p, n);
    b->n += n;
}

void ut_u8(ut_buf *b, unsigned v)
{
    unsigned char c = (unsigned char)v;
    put(b, &c, 1);
}

void ut_u16(ut_buf *b, unsigned v)
{
    ut_u8(b, v & 0xFF);
    ut_u8(b, (v >> 8) & 0xFF);
}

void ut_u32(ut_buf *b, uint32_t v)
{
    ut_u16(b, v & 0xFFFF);
    ut_u16(b, v >> 16);
}

void ut_f32(ut_buf *b, float v)
{
    uint32_t u;
    memcpy(&u, &v, 4);
    ut_u32(b, u);
}

void ut_str(ut_buf *b, const char *s)
{
    put(b, s, strlen(s) + 1);
}

void ut_open(ut_buf *b, uint16_t id)
{
    b->open[b->depth++] = b->n;
    ut_u16(b, id);
    ut_u32(b, 0);
}

void ut_close(ut_buf *b)
{
    size_t at = b->open[--b->depth];
    uint32_t len = (uint32_t)(b->n - at);
    b->d[at + 2] = len & 0xFF;
    b->d[at + 3] = (len >> 8) & 0xFF;
    b->d[at + 4] = (len >> 16) & 0xFF;
    b->d[at + 5] = (len >> 24) & 0xFF;
}

void ut_free(ut_buf *b)
{
    free(b->d);
    memset(b, 0, sizeof *b);
}

void ut_triangle(ut_buf *b, const char *mat)
{
    int i;
    ut_open(b, TDS_N_TRI_OBJECT);
    ut_open(b, TDS_POINT_ARRAY);
    ut_u16(b, 3);
    for (i = 0; i < 9; i++) /* (0,0,0), (1,0,0), (0,1,0) */
        ut_f32(b, i == 3 || i == 7 ? 1.0f : 0.0f);
    ut_close(b);
    ut_open(b, TDS_FACE_ARRAY);
    ut_u16(b, 1);
    ut_u16(b, 0);
    ut_u16(b, 1);
    ut_u16(b, 2);
    ut_u16(b, 7);
    if (mat) {
        ut_open(b, TDS_MSH_MAT_GROUP);
        ut_str(b, mat);
        ut_u16(b, 1);
        ut_u16(b, 0);
        ut_close(b);
        ut_open(b, TDS_SMOOTH_GROUP);
        ut_u32(b, 1);
        ut_close(b);
    }
    ut_close(b);
    if (mat) {
        ut_open(b, TDS_MESH_MATRIX);
        for (i = 0; i < 12; i++)
            ut_f32(b, i % 4 == 0 && i < 12 ? 1.0f : 0.0f);
        ut_close(b);
    }
    ut_close(b);
}

void ut_x_key(ut_buf *b, uint32_t frame, float x)
{
    ut_u32(b, frame);
    ut_u16(b, 0);
    ut_f32(b, x);
    ut_f32(b, 0);
    ut_f32(b, 0);
}

void ut_node_header(ut_buf *b, const char *name)
{
    ut_open(b, TDS_NODE_HDR);
    ut_str(b, name);
    ut_u16(b, 0x4000);
    ut_u16(b, 0);
    ut_u16(b, 0xFFFF);
    ut_close(b);
}

void ut_small_scene(ut_buf *b)
{
    memset(b, 0, sizeof *b);
    ut_open(b, TDS_M3DMAGIC);
    ut_open(b, TDS_MDATA);
    ut_open(b, TDS_MAT_ENTRY);
    ut_open(b, TDS_MAT_NAME);
    ut_str(b, "Red");
    ut_close(b);
    ut_open(b, TDS_MAT_DIFFUSE);
    ut_open(b, TDS_COLOR_24);
    ut_u8(b, 255);
    ut_u8(b, 0);
    ut_u8(b, 0);
    ut_close(b);
    ut_close(b);
    ut_close(b);
    ut_open(b, TDS_NAMED_OBJECT);
    ut_str(b, "Tri");
    ut_triangle(b, "Red");
    ut_close(b);
    ut_close(b);
    ut_moving_node(b, "Tri");
    ut_close(b);
}

void ut_moving_node(ut_buf *b, const char *name)
{
    ut_open(b, TDS_KFDATA);
    ut_open(b, TDS_KFSEG);
    ut_u32(b, 0);
    ut_u32(b, 10);
    ut_close(b);
    ut_open(b, TDS_OBJECT_NODE_TAG);
    ut_open(b, TDS_NODE_ID);
    ut_u16(b, 0);
    ut_close(b);
    ut_node_header(b, name);
    ut_open(b, TDS_POS_TRACK_TAG); /* position: 0 at frame 0, (10,0,0) at frame 10 */
    ut_u16(b, 0);
    ut_u32(b, 0);
    ut_u32(b, 0);
    ut_u32(b, 2);
    ut_x_key(b, 0, 0);
    ut_x_key(b, 10, 10);
    ut_close(b);
    ut_close(b);
    ut_close(b);
}

void ut_options(cfg_options *o)
{
    const char *p = getenv("R_PROFILE");
    err_ctx e;
    cfg_defaults(o);
    err_init(&e, NULL, NULL);
    if (p && *p)
        ck_assert_msg(cfg_set(o, "profile", p, "R_PROFILE", &e) == 0, "%s", e.msg);
}

int ut_asan(void)
{
#if defined(__SANITIZE_ADDRESS__)
    return 1;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
    return 1;
#else
    return 0;
#endif
#else
    return 0;
#endif
}

int ut_limited(size_t limit, int (*fn)(void *arg, char *msg, size_t n), void *arg, char *msg,
               size_t n)
{
    int fd[2], status;
    pid_t pid;
    ssize_t got;
    size_t have = 0;
    ck_assert_int_eq(pipe(fd), 0);
    fflush(NULL);
    pid = fork();
    ck_assert_int_ge(pid, 0);
    if (pid == 0) {
        struct rlimit rl;
        int rc;
        close(fd[0]);
        rl.rlim_cur = rl.rlim_max = (rlim_t)limit;
        msg[0] = 0;
        rc = setrlimit(RLIMIT_AS, &rl) == 0 ? fn(arg, msg, n) : -99;
        if (write(fd[1], msg, strlen(msg)) < 0)
            rc = -98;
        _exit(rc & 0xFF);
    }
    close(fd[1]);
    while (have + 1 < n && (got = read(fd[0], msg + have, n - 1 - have)) > 0)
        have += (size_t)got;
    msg[have] = 0;
    close(fd[0]);
    ck_assert_int_eq(waitpid(pid, &status, 0), pid);
    return WIFEXITED(status) ? (signed char)WEXITSTATUS(status) : -1000;
}
