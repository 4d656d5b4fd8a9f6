/* outdir: where a run's files go (the driver's): output folders made
 * (mkdir -p), checked to take files and removed again after an error,
 * names checked to fit before anything is made, the frames' and parts'
 * names, and --resume's test of a frame written before.
 *
 * Contract: the folder functions say their errors (say.h) and return 1,
 * as the driver's steps do; nothing here exits.  A frame's file is
 * DIR/frame_NNNN.EXT, a --rows part's DIR/frame_NNNN.rows_A-B_of_H.EXT
 * (render_frame_file: frame -1 is frame_-0001), one per format of
 * img.h's table that --format names; with --photons-only the photon file
 * stands for the frame. */
#ifndef OUTDIR_H
#define OUTDIR_H

#include <stddef.h>

#include "err.h"
#include "render.h"

/* how a run names its frames' files */
typedef struct {
    int rows_given, row_first, row_last; /* --rows A:B */
    int height;                          /* of the whole frame, for a part's name */
    int format;                          /* IMG_FORMAT_* or FORMAT_BOTH */
    int photons_only;                    /* --photons-only: the photon files are the frames */
    const char *save_photons;            /* their folder */
} outdir_names;

/* the folder `dir` for a run's files (`what`: "output directory"): made
 * and checked to take files before anything renders; *made: the length
 * of the first folder it made (0: none), for outdir_undo.  0, or 1 with
 * the error said (and what it made removed) */
int outdir_make(const char *what, const char *dir, size_t *made);
/* after an error: the folders of path that outdir_make made (made > 0)
 * removed again, deepest first, as long as they are empty */
void outdir_undo(const char *path, size_t made);
/* 0 when dir + longest (and a writer's temporary name) fits a path, else
 * 1 with the error said, naming the option */
int outdir_fits(const char *option, const char *dir, const char *longest);
/* the longest extension of the frame formats, for outdir_fits */
const char *outdir_longest_ext(void);

/* where frame f (or its rows part) goes, with the extension ext */
void outdir_frame_path(char *out, size_t n, const char *dir, int f, const outdir_names *nm,
                       const char *ext);
/* the same for another stem than "frame" (--error-image's "error") */
void outdir_file_path(char *out, size_t n, const char *dir, const char *stem, int f,
                      const outdir_names *nm, const char *ext);
/* --resume: 1 when every file of frame f is there, made with this run's
 * settings; 0: to render; -1: there but made with other settings (e says
 * which; outdir_say_mixed says it with what to do) */
int outdir_frame_done(const render_scene *s, long seed, const char *dir, int f,
                      const outdir_names *nm, err_ctx *e);
void outdir_say_mixed(const err_ctx *e);

#endif
