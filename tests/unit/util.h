/* Helpers shared by the unit tests: real scene files, a byte buffer for
 * building synthetic .3ds files chunk by chunk. */
#ifndef TEST_UTIL_H
#define TEST_UTIL_H

#include <stddef.h>
#include <stdint.h>

#include <check.h>

/* A passing ck_assert marks its place (_mark_point) by writing a message
 * to Check's channel: about 4 us each, which in the loops of the pm, surface,
 * pt, mc and kd suites (millions of checks) was half of the ASan unit run's time.
 * Only a crash in fork mode would report that place; a failure reports
 * its own file and line, and a crash under ASan its stack.  So a passing
 * check costs nothing here. */
#undef mark_point
#define _mark_point(file, line) ((void)(file), (void)(line))
#define mark_point() ((void)0)

#include "cfg.h"
#include "tex.h"

/* the project's folder of the real .3ds files, the assimp test models
 * (scenes/assimp/3DS, relative to the repository root) */
const char *ut_scene_dir(void);
/* paths of the real .3ds files (found by their magic number), sorted by
 * name: those of ut_scene_dir() and, deduplicated by name, those of the
 * shared folder ($R_SHARED, else ../shared if it is there; see util.c);
 * NULL-ended, static storage */
const char *const *ut_real_files(void);
/* the path of the real file of that name (e.g. "test1.3ds"); if there is
 * none, its would-be path in ut_scene_dir(), so that opening it fails with
 * its name */
const char *ut_real_file(const char *name);
/* cfg_defaults(), then `profile` from $R_PROFILE when set ("thesis"), so
 * that the analytic tests run in both profiles (make check runs them
 * twice) */
void ut_options(cfg_options *o);

/* tex_load(srgb 1), with the largest texture tex.h allows where tex_load
 * takes a budget (TEX_BUDGET), so that the tests of the fuzzers' findings
 * build with either */
#ifdef TEX_BUDGET
#define LOAD_TEXTURE(path, t, e) tex_load(path, 1, TEX_BUDGET, t, e)
#else
#define LOAD_TEXTURE(path, t, e) tex_load(path, 1, t, e)
#endif

/* whole file in memory, NULL when it cannot be read */
unsigned char *ut_read(const char *path, size_t *n);

/* 1 in an AddressSanitizer build: its shadow memory takes terabytes of
 * address space, so a test under an address-space limit cannot run */
int ut_asan(void);
/* fn(arg, msg, n) in a forked child whose address space is limited to
 * `limit` bytes (RLIMIT_AS), so that a reader that allocates what a file
 * claims fails there: fn's return value (-128..127), or -1000 when the
 * child died of a signal; msg gets what fn wrote into its msg (n bytes
 * at most, NUL-ended).  Not under ASan (ut_asan). */
int ut_limited(size_t limit, int (*fn)(void *arg, char *msg, size_t n), void *arg, char *msg,
               size_t n);

/* chunk builder */
typedef struct {
    unsigned char *d;
    size_t n, cap;
    size_t open[32];
    int depth;
} ut_buf;

void ut_open(ut_buf *b, uint16_t id);
void ut_close(ut_buf *b);
void ut_u8(ut_buf *b, unsigned v);
void ut_u16(ut_buf *b, unsigned v);
void ut_u32(ut_buf *b, uint32_t v);
void ut_f32(ut_buf *b, float v);
void ut_str(ut_buf *b, const char *s);
void ut_free(ut_buf *b);

/* a valid little scene: one triangle mesh "Tri" with a material "Red",
 * keyframer with one object node (used as the base of corruption tests) */
void ut_small_scene(ut_buf *b);
/* its pieces: the 0x4100 chunk of the triangle (0,0,0), (1,0,0), (0,1,0),
 * with a face group of material mat, smoothing and a local matrix when
 * mat is not NULL; a keyframer node's 0xB010 header (a root) */
void ut_triangle(ut_buf *b, const char *mat);
void ut_node_header(ut_buf *b, const char *name);
/* a position key (x, 0, 0) at frame, without spline parameters */
void ut_x_key(ut_buf *b, uint32_t frame, float x);
/* keyframer data (the segment 0..10) with one object node, name, that
 * moves from the origin at frame 0 to (10, 0, 0) at frame 10 */
void ut_moving_node(ut_buf *b, const char *name);

Suite *suite_mx(void);
Suite *suite_arr(void);
Suite *suite_tds(void);
Suite *suite_tracks(void);
Suite *suite_corrupt(void);
Suite *suite_cfg(void);
Suite *suite_tde(void);
Suite *suite_img(void);
Suite *suite_kd(void);
Suite *suite_surface(void);
Suite *suite_bsdf(void);
Suite *suite_pt(void);
Suite *suite_photon(void);
Suite *suite_mc(void);
Suite *suite_tex(void);
Suite *suite_pm(void);
Suite *suite_tf(void);
Suite *suite_integrator(void);
Suite *suite_fio(void);

#endif
