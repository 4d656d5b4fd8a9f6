/* outdir: a run's folders, frame names and --resume (outdir.h). */
#include "outdir.h"

#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "cfg.h"
#include "img.h"
#include "say.h"

/* mkdir -p; *made gets the length of the first folder it made (0: it
 * made none), for outdir_undo */
static int make_dirs(const char *path, size_t *made)
{
    char buf[4096];
    size_t i, n = strlen(path);
    *made = 0;
    if (n >= sizeof buf) {
        errno = ENAMETOOLONG;
        return -1;
    }
    memcpy(buf, path, n + 1);
    for (i = 1; i <= n; i++)
        if (buf[i] == '/' || buf[i] == 0) {
            char c = buf[i];
            buf[i] = 0;
            if (mkdir(buf, 0777) == 0) {
                if (!*made)
                    *made = i;
            } else if (errno != EEXIST) {
                return -1;
            }
            buf[i] = c;
        }
    return 0;
}

/* after an error: the folders of path that outdir_make made (made > 0)
 * are removed again, deepest first, as long as they are empty */
void outdir_undo(const char *path, size_t made)
{
    char buf[4096];
    char *slash;
    if (!path || !made || strlen(path) >= sizeof buf)
        return;
    snprintf(buf, sizeof buf, "%s", path);
    while (strlen(buf) >= made && rmdir(buf) == 0 && (slash = strrchr(buf, '/')) != NULL)
        *slash = 0;
}

/* dir takes files: a probe made and removed (access() says yes to root
 * on a read-only file system or a folder like /sys) */
static int dir_writable(const char *dir)
{
    char probe[4200];
    int fd, tries;
    for (tries = 0; tries < 2; tries++) {
        snprintf(probe, sizeof probe, "%s/.r-probe.%ld", dir, (long)getpid());
        fd = open(probe, O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0600);
        if (fd >= 0) {
            close(fd);
            unlink(probe);
            return 0;
        }
        if (errno != EEXIST)
            return -1;
        unlink(probe); /* a probe a killed run with this pid left */
    }
    return -1;
}

/* the longest path a run writes into dir: dir + longest (a frame name of
 * the longest number, "/frame_-2147483648...") and its temporary's
 * ".NAME.PID-999.tmp"; 0 when it fits in PATH_CHARS, else 1 with the error
 * said, before anything is made */
#define PATH_CHARS 4095
#define TMP_CHARS 18
int outdir_fits(const char *option, const char *dir, const char *longest)
{
    size_t n = strlen(dir), need = n + strlen(longest) + TMP_CHARS;
    if (need <= PATH_CHARS)
        return 0;
    say_error("%s: a path of %zu characters: the files it would hold (%s) would pass the %d "
              "characters a path may have",
              option, n, longest, PATH_CHARS);
    return 1;
}

/* where frame f (or its rows part) goes: DIR/frame_NNNN.EXT, or
 * DIR/frame_NNNN.rows_A-B_of_H.EXT for --rows A:B of a frame H rows high
 * (render_frame_file: frame -1 is frame_-0001) */
void outdir_frame_path(char *out, size_t n, const char *dir, int f, const outdir_names *nm,
                       const char *ext)
{
    outdir_file_path(out, n, dir, "frame", f, nm, ext);
}

void outdir_file_path(char *out, size_t n, const char *dir, const char *stem, int f,
                      const outdir_names *nm, const char *ext)
{
    char rest[96];
    if (nm->rows_given)
        snprintf(rest, sizeof rest, ".rows_%d-%d_of_%d.%s", nm->row_first, nm->row_last,
                 nm->height, ext);
    else
        snprintf(rest, sizeof rest, ".%s", ext);
    render_frame_file(out, n, dir, stem, f, rest);
}

/* --resume: every file this run would write for frame f is there already
 * (frames are renamed into place only when complete, so an existing one
 * is whole), made with this run's settings (render_frame_match: the
 * settings digest and what it hashes); 1: done, 0: to render, -1: there
 * but made with other settings (e says which) */
int outdir_frame_done(const render_scene *s, long seed, const char *dir, int f,
                      const outdir_names *nm, err_ctx *e)
{
    char path[4200];
    int fmt, rc;
    if (nm->rows_given) { /* a part is done too once ./r --join made the frame of it */
        outdir_names whole = *nm;
        whole.rows_given = 0;
        if ((rc = outdir_frame_done(s, seed, dir, f, &whole, e)) != 0)
            return rc;
    }
    if (nm->photons_only) {
        render_frame_file(path, sizeof path, nm->save_photons, "photons", f, ".phm");
        return render_photons_match(s, (unsigned long)seed, path, e);
    }
    for (fmt = 0; fmt < IMG_FORMAT_COUNT; fmt++) {
        if (nm->format != FORMAT_BOTH && nm->format != fmt)
            continue;
        outdir_frame_path(path, sizeof path, dir, f, nm, img_formats[fmt].ext);
        if ((rc = render_frame_match(s, (unsigned long)seed, path, e)) != 1)
            return rc;
    }
    return 1;
}

/* a frame --resume may not keep: the error said, with what to do */
void outdir_say_mixed(const err_ctx *e)
{
    say_error("%s; --resume keeps only frames of this run's settings: render into another "
              "folder (-o), or without --resume to render these frames again",
              e->msg);
}

/* the folder `dir` for a run's files: made (mkdir -p) and checked to take
 * files before anything renders; *made as make_dirs sets it.  0, or 1
 * with the error said */
int outdir_make(const char *what, const char *dir, size_t *made)
{
    if (make_dirs(dir, made)) {
        say_error("%s: cannot create the %s: %s", dir, what, strerror(errno));
        return 1;
    }
    if (dir_writable(dir)) {
        say_error("%s: cannot write into the %s: %s", dir, what, strerror(errno));
        outdir_undo(dir, *made);
        return 1;
    }
    return 0;
}
/* the longest of the frame formats' extensions, for outdir_fits */
const char *outdir_longest_ext(void)
{
    int i, k = 0;
    for (i = 1; i < IMG_FORMAT_COUNT; i++)
        if (strlen(img_formats[i].ext) > strlen(img_formats[k].ext))
            k = i;
    return img_formats[k].ext;
}
