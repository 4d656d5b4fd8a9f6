/* clash.h: output names that would overwrite what the run reads or writes
 * (issue 22: `-t a --sheet a/frame_0000.hdr` replaced a frame the run read
 * with a JPEG; `--stats b/frame_0000.hdr` truncated a frame that --resume
 * then counted as done). */
/* realpath(): POSIX's XSI part, which -D_POSIX_C_SOURCE alone leaves out */
#define _XOPEN_SOURCE 700
#include "clash.h"

#include "img.h"

#include <ctype.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

static int same_file(const char *a, const char *b)
{
    struct stat sa, sb;
    return stat(a, &sa) == 0 && stat(b, &sb) == 0 && sa.st_dev == sb.st_dev &&
           sa.st_ino == sb.st_ino;
}

/* the folder part of path ("." when there is none) into out */
static void folder_of(const char *path, char *out, size_t n)
{
    const char *slash = strrchr(path, '/');
    if (!slash)
        snprintf(out, n, ".");
    else if (slash == path)
        snprintf(out, n, "/");
    else
        snprintf(out, n, "%.*s", (int)(slash - path), path);
}

/* two folder names, the same folder: by identity when both exist, else by
 * their names with "./" and trailing slashes dropped */
static int same_folder(const char *a, const char *b)
{
    struct stat sa, sb;
    char na[4200], nb[4200];
    size_t l;
    if (stat(a, &sa) == 0 && stat(b, &sb) == 0)
        return same_file(a, b);
    while (a[0] == '.' && a[1] == '/')
        a += 2;
    while (b[0] == '.' && b[1] == '/')
        b += 2;
    snprintf(na, sizeof na, "%s", a);
    snprintf(nb, sizeof nb, "%s", b);
    for (l = strlen(na); l > 1 && na[l - 1] == '/'; l--)
        na[l - 1] = 0;
    for (l = strlen(nb); l > 1 && nb[l - 1] == '/'; l--)
        nb[l - 1] = 0;
    return !strcmp(na, nb);
}

int clash_in_sequence(const char *path, const char *dir, const char *stem)
{
    const char *base = strrchr(path, '/');
    char folder[4200];
    base = base ? base + 1 : path;
    if (strncmp(base, stem, strlen(stem)))
        return 0;
    folder_of(path, folder, sizeof folder);
    return same_folder(folder, dir);
}

int clash_tone_mapped(const char *path, const char *dir)
{
    const char *base = strrchr(path, '/');
    char folder[4200], frame[4200];
    size_t len;
    int i;
    base = base ? base + 1 : path;
    len = strlen(base);
    if (len < 5 || strcmp(base + len - 4, ".jpg"))
        return 0;
    folder_of(path, folder, sizeof folder);
    if (!same_folder(folder, dir))
        return 0;
    /* -t writes stem.jpg beside every frame file it converts (any format) */
    for (i = 0; i < IMG_FORMAT_COUNT; i++) {
        snprintf(frame, sizeof frame, "%s/%.*s.%s", dir, (int)(len - 4), base,
                 img_formats[i].ext);
        if (access(frame, F_OK) == 0)
            return 1;
    }
    return 0;
}

/* path's extension (after its base name's last dot) is ext, in any case */
static int has_ext(const char *path, const char *ext)
{
    const char *base = strrchr(path, '/'), *dot;
    size_t i;
    base = base ? base + 1 : path;
    dot = strrchr(base, '.');
    if (!dot || strlen(dot) != strlen(ext))
        return 0;
    for (i = 0; dot[i]; i++)
        if (tolower((unsigned char)dot[i]) != tolower((unsigned char)ext[i]))
            return 0;
    return 1;
}

int clash_output(const char *path, const clash_run *run, char *why, size_t n)
{
    char *real;
    int i;
    for (i = 0; run->inputs && run->inputs[i]; i++)
        if (same_file(path, run->inputs[i])) {
            snprintf(why, n, "is %s, which the run reads", run->inputs[i]);
            return 1;
        }
    /* an existing name may be a link: what a write that opens it (not
     * one that renames onto it) would overwrite is where it leads */
    real = realpath(path, NULL);
    for (i = 0; run->folders && run->folders[i]; i++)
        if (clash_in_sequence(path, run->folders[i], run->stems[i]) ||
            (real && clash_in_sequence(real, run->folders[i], run->stems[i]))) {
            free(real);
            snprintf(why, n, "names a file of the sequence (%s*) in %s/", run->stems[i],
                     run->folders[i]);
            return 1;
        }
    free(real);
    for (i = 0; run->refused_ext && run->refused_ext[i]; i++)
        if (has_ext(path, run->refused_ext[i])) {
            snprintf(why, n, "has the extension %s of the renderer's frames and inputs",
                     run->refused_ext[i]);
            return 1;
        }
    return 0;
}
