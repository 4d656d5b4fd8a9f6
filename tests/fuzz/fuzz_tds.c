/* fuzz_tds: libFuzzer harness of the .3ds reader and keyframer.
 *
 * For every input it calls tds_load_mem().  When the load fails it checks
 * the error contract of err.h/tds.h (fuzz.h): the message is non-empty and
 * starts with "fuzz.3ds: ", and no file is returned.  When the load
 * succeeds it checks that no fatal error was recorded, then evaluates the
 * keyframer (tds_pose_new, tds_eval at the first, last, middle and a
 * fractional frame of tds_frames()) and checks that no mesh's object or
 * file_to_world matrix holds a NaN, computes the smooth normals of every
 * mesh (tds_mesh_normals) and checks that they are finite, and frees
 * everything.  Every warning must name the file.  A violated check prints
 * one line to stderr and traps, so libFuzzer reports it as a crash;
 * AddressSanitizer and UBSan report memory errors, leaks and undefined
 * behaviour (the fuzz build stops at UBSan's first report).
 *
 * Build and run (from the repository root): make fuzz; tools/fuzz-all
 * (doc/fuzzing.md), or by hand
 *   build/fuzz/fuzz_tds -max_total_time=600 -timeout=5 -rss_limit_mb=2048 \
 *       -max_len=65536 CORPUS_DIR
 * Reproduce a saved crash with: build/fuzz/fuzz_tds tests/fuzz/crashes/FILE
 */
#define FUZZ_HARNESS "fuzz_tds"

#include <math.h>

#include "fuzz.h"
#include "mx.h"
#include "tds.h"

#define FUZZ_NAME "fuzz.3ds"

static int mat_has_nan(const mx_mat4 *m)
{
    int i, j;
    for (i = 0; i < 4; i++)
        for (j = 0; j < 4; j++)
            if (isnan(m->m[i][j]))
                return 1;
    return 0;
}

static void eval_at(const tds_file *f, tds_pose *p, double frame)
{
    int i;
    char where[160];
    tds_eval(f, frame, p);
    for (i = 0; i < f->nmeshes; i++) {
        if (mat_has_nan(&p->object[i])) {
            snprintf(where, sizeof where, "mesh %d ('%.64s') at frame %g", i, f->meshes[i].name,
                     frame);
            fuzz_fail("NaN in pose->object", where);
        }
        if (mat_has_nan(&p->file_to_world[i])) {
            snprintf(where, sizeof where, "mesh %d ('%.64s') at frame %g", i, f->meshes[i].name,
                     frame);
            fuzz_fail("NaN in pose->file_to_world", where);
        }
    }
}

static void check_normals(const tds_mesh *m)
{
    size_t n = (size_t)m->nfaces * 3, i;
    mx_vec3 *out = malloc(sizeof *out * (n ? n : 1));
    if (!out)
        return;
    if (tds_mesh_normals(m, out) == 0) {
        for (i = 0; i < n; i++)
            if (!isfinite(out[i].x) || !isfinite(out[i].y) || !isfinite(out[i].z))
                fuzz_fail("non-finite normal from tds_mesh_normals", m->name);
    }
    free(out);
}

/* a non-NULL value that tds_load_mem() must overwrite */
static tds_file not_loaded;

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    err_ctx e;
    tds_file *f = &not_loaded;
    err_init(&e, fuzz_warning, (void *)FUZZ_NAME);
    if (tds_load_mem(data, size, FUZZ_NAME, &f, &e) != 0) {
        if (f != NULL)
            fuzz_fail("tds_load_mem failed but returned a file", NULL);
        fuzz_check_failed(&e, FUZZ_NAME, ": ");
        return 0;
    }
    if (f == NULL)
        fuzz_fail("tds_load_mem succeeded without a file", NULL);
    fuzz_check_ok(&e);
    {
        int first, last, i;
        tds_pose *p = tds_pose_new(f);
        tds_frames(f, &first, &last);
        if (last < first)
            fuzz_fail("tds_frames: last < first", NULL);
        if (p) {
            double mid = 0.5 * ((double)first + (double)last);
            eval_at(f, p, (double)first);
            eval_at(f, p, (double)last);
            eval_at(f, p, floor(mid));
            eval_at(f, p, mid + 0.37);
            tds_pose_free(p);
        }
        for (i = 0; i < f->nmeshes; i++)
            check_normals(&f->meshes[i]);
    }
    tds_free(f);
    return 0;
}
