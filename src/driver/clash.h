/* clash: output names that would overwrite what the run reads or writes.
 *
 * Contract: a run's side outputs (-t's --sheet, a render's --stats) and its
 * frames must not land on its inputs (the scene, its .3de and .cfg,
 * default.cfg, --reference) nor on the files of the sequence (frame_*.hdr,
 * .exr and .jpg in the frames' folder, photons_* in the photon folders);
 * clash_output() says whether `path` would, and why.  Names are compared
 * as the file system sees them: an existing file by device and inode (a
 * link or another spelling of one path is the same file), a new one by its
 * folder's identity and its base name.  Driver-only: nothing is printed.
 */
#ifndef CLASH_H
#define CLASH_H

#include <stddef.h>

/* the run's files: inputs (NULL-ended) that no output may be; folders
 * (NULL-ended, each with the stem of its sequence's names: "frame_",
 * "photons_") whose sequence no side output may be; the side output's
 * extensions that name a frame or an input (NULL-ended) */
typedef struct {
    const char *const *inputs;
    const char *const *folders, *const *stems;
    const char *const *refused_ext;
} clash_run;

/* 1 when path would overwrite one of the run's files, with why (a phrase:
 * "is the scene's .cfg", "names a frame of the sequence in out/", "has the
 * extension .hdr of a frame") in why[0..n); else 0 */
int clash_output(const char *path, const clash_run *run, char *why, size_t n);

/* 1 when path names a file of folder `dir` whose base name begins with
 * stem ("frame_"): the folder compared by identity when both exist */
int clash_in_sequence(const char *path, const char *dir, const char *stem);

/* 1 when path is the JPEG that -t writes in folder dir for one of its
 * frames (any stem.hdr or stem.exr there, not only frame_*: -t converts
 * them all), so that a --sheet of that name would be overwritten by the
 * run or overwrite its picture */
int clash_tone_mapped(const char *path, const char *dir);

#endif
