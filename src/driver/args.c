/* args: the driver's command line (args.h). */
#include "args.h"

#include <errno.h>
#include <limits.h>
#include <stdlib.h>
#include <string.h>

#include "cfg.h"
#include "img.h"
#include "render.h"
#include "say.h"


#define HELP_WIDTH 80

/* lead, then text from column indent (on the next line when lead reaches
 * it), wrapped at spaces so that no line passes HELP_WIDTH */
static void wrap(FILE *o, const char *lead, int indent, const char *text)
{
    int col = (int)strlen(lead);
    fputs(lead, o);
    if (col >= indent) {
        fputc('\n', o);
        col = 0;
    }
    while (*text) {
        const char *w;
        int n;
        while (*text == ' ')
            text++;
        for (w = text; *text && *text != ' '; text++)
            ;
        n = (int)(text - w);
        if (!n)
            break;
        if (col > indent && col + 1 + n > HELP_WIDTH) {
            fputc('\n', o);
            col = 0;
        }
        if (col < indent) {
            fprintf(o, "%*s", indent - col, "");
            col = indent;
        } else {
            fputc(' ', o);
            col++;
        }
        fwrite(w, 1, (size_t)n, o);
        col += n;
    }
    fputc('\n', o);
}

/* "hdr|exr|": img.h's formats for --format's help */
#define FORMAT_BAR(id, ext, write, read, read_pfs, pfs_in) ext "|"
#define FORMAT_BARS IMG_FORMATS(FORMAT_BAR)

/* v names a row of img.h's formats */
static int format_named(const char *v)
{
    int i;
    for (i = 0; i < IMG_FORMAT_COUNT; i++)
        if (!strcmp(v, img_formats[i].ext))
            return 1;
    return 0;
}

static const char *const option_help[][2] = {
    {"--help", "this text"},
    {"--version", "the program's name and version"},
    {"-v, --verbose", "also say what this scene lets the renderer leave out"},
    {"-q, --quiet", "warnings and errors only (drops the frame lines too)"},
    {"--info", "print the scene as JSON on stdout, render nothing"},
    {"-f A:B", "frames A to B inclusive (default: all); -f A is A:A"},
    {"--set key=value", "a .cfg option, after default.cfg and <scene>.cfg"},
    {"-o DIR", "write the frames into DIR instead of ./<scene>/"},
    {"-p", "OpenGL preview: <scene>/preview/*.png, sheet.jpg"},
    {"-t DIR", "tone-map DIR/*.hdr and DIR/*.exr to JPEG (no scene)"},
    {"--sheet F.jpg", "with -t: a contact sheet too, frames numbered"},
    {"--sheet-every N", "contact sheets show every N-th frame (default: enough for 64 at most)"},
    {"--join DIR", "join the --rows parts in DIR into whole frames"},
    {"--camera NAME", "use the camera NAME (default: the first in the file)"},
    {"--threads N", "worker threads (default, and 0: all cores)"},
    {"--seed N", "random seed (default 1)"},
    {"--no-leave-out", "do all work even where the scene cannot use it"},
    {"--reference FILE.hdr", "compare each pass with this converged image"},
    {"--stats FILE.csv", "a row per pass: seconds, samples, RMSE, relMSE, ..."},
    {"--time-budget SECONDS", "start no pass after this; the last finished is written"},
    {"--target-error E", "add passes until the frame's estimated relMSE is below E"},
    {"--error-image", "also write each frame's per-pixel estimated relMSE, error_NNNN.*"},
    {"--save-photons DIR", "photon modes: each frame's maps to DIR/photons_NNNN.phm"},
    {"--load-photons DIR", "photon modes: read the maps there instead of tracing"},
    {"--photons-only", "with --save-photons: write the maps, render no image"},
    {"--format " FORMAT_BARS "both", "frames as Radiance RGBE, OpenEXR half float, or both"},
    {"--resume", "skip the frames already written (an interrupted render)"},
    {"--rows A:B", "render rows A to B only, to frame_NNNN.rows_A-B_of_H.*"},
    {"--photon-frames", "print LO HI: the frames whose photon maps -f A:B reads"},
    {"--print-defaults", "write a default.cfg with every option to stdout"},
    {"--list-modes", "the render_mode values, one a line"},
};

/* the values of render_mode, from cfg's list of them (cfg.h) */
static void list_modes(FILE *o)
{
    int i, n;
    const cfg_info *t = cfg_table(&n);
    for (i = 0; i < n; i++)
        if (!strcmp(t[i].name, CFG_MODE)) {
            const char *const *v;
            for (v = t[i].names; *v; v++)
                fprintf(o, "%s\n", *v);
        }
}

void args_usage(FILE *o)
{
    const cfg_info *t;
    int i, n;
    char lead[96], help[1024];
    fprintf(o,
            "r %s: photorealistic rendering of 3D Studio (.3ds) animations\n"
            "\n"
            "usage: ./r [options] scene.3ds        render every frame: scene/frame_NNNN.hdr\n"
            "       ./r --info [-f A:B] scene.3ds  print the scene as JSON, render nothing\n"
            "       ./r -p [-f A:B] scene.3ds      OpenGL preview into scene/preview/\n"
            "       ./r -t DIR [--sheet F.jpg]     tone-map DIR/*.hdr and *.exr to JPEG\n"
            "       ./r --join DIR                 join the parts written by --rows\n"
            "\n"
            "options:\n",
            RENDER_VERSION);
    for (i = 0; i < (int)(sizeof option_help / sizeof option_help[0]); i++) {
        snprintf(lead, sizeof lead, "  %-22s", option_help[i][0]);
        wrap(o, lead, 25, option_help[i][1]);
    }
    fprintf(o, "\n.cfg options, with their defaults (default.cfg in the current directory, "
               "then\n<scene>.cfg beside the .3ds file, then --set; thesis sec. 4.2.2):\n");
    t = cfg_table(&n);
    for (i = 0; i < n; i++) {
        size_t len = (size_t)snprintf(help, sizeof help, "%s", t[i].help);
        if (t[i].type == CFG_ENUM) {
            int j;
            for (j = 0; t[i].names[j] && len < sizeof help; j++)
                len += (size_t)snprintf(help + len, sizeof help - len, "%s%s",
                                        j ? ", " : "; one of ", t[i].names[j]);
        }
        snprintf(lead, sizeof lead, "  %-30s %s", t[i].name, t[i].dflt);
        wrap(o, lead, 6, help);
    }
}

static int parse_int(const char *s, long lo, long hi, long *out)
{
    char *end;
    long v;
    errno = 0;
    v = strtol(s, &end, 10);
    if (end == s || *end || errno || v < lo || v > hi)
        return -1;
    *out = v;
    return 0;
}

static int parse_frames(const char *s, int *a, int *b)
{
    char buf[64];
    const char *colon = strchr(s, ':');
    long x, y;
    if (strlen(s) >= sizeof buf)
        return -1;
    /* any int: every loop over frames runs in long long (no f <= last overflow) */
    if (!colon) {
        if (parse_int(s, INT_MIN, INT_MAX, &x))
            return -1;
        *a = *b = (int)x;
        return 0;
    }
    memcpy(buf, s, (size_t)(colon - s));
    buf[colon - s] = 0;
    if (parse_int(buf, INT_MIN, INT_MAX, &x) || parse_int(colon + 1, INT_MIN, INT_MAX, &y) ||
        y < x)
        return -1;
    *a = (int)x;
    *b = (int)y;
    return 0;
}

/* the value v of option a (one of those that take one) into *o: -1, or 2
 * with the error said */
static int value(args_line *o, const char *a, const char *v)
{
    if (!strcmp(a, "-f")) {
        if (parse_frames(v, &o->fa, &o->fb)) {
            say_error("-f %s: expected A:B with integers A <= B", v);
            return 2;
        }
        o->have_frames = 1;
    } else if (!strcmp(a, "--set")) {
        if (o->nsets == ARGS_MAX_SETS) {
            say_error("more than %d --set options", ARGS_MAX_SETS);
            return 2;
        }
        o->sets[o->nsets++] = v;
    } else if (!strcmp(a, "--camera")) {
        o->camera = v;
    } else if (!strcmp(a, "--threads")) {
        if (parse_int(v, 0, 4096, &o->threads)) {
            say_error("--threads %s: expected a number from 0 to 4096", v);
            return 2;
        }
    } else if (!strcmp(a, "--seed")) {
        if (parse_int(v, 0, LONG_MAX, &o->seed)) {
            say_error("--seed %s: expected a non-negative integer", v);
            return 2;
        }
    } else if (!strcmp(a, "--save-photons")) {
        o->save_photons = v;
    } else if (!strcmp(a, "--load-photons")) {
        o->load_photons = v;
    } else if (!strcmp(a, "--reference")) {
        o->reference = v;
    } else if (!strcmp(a, "--stats")) {
        o->stats = v;
    } else if (!strcmp(a, "--time-budget")) {
        char *end;
        o->time_budget = strtod(v, &end);
        if (end == v || *end || !(o->time_budget > 0) || o->time_budget > 1e9) {
            say_error("--time-budget %s: expected seconds > 0", v);
            return 2;
        }
    } else if (!strcmp(a, "--target-error")) {
        char *end;
        o->target_error = strtod(v, &end);
        if (end == v || *end || !(o->target_error > 0) || o->target_error > 1e6) {
            say_error("--target-error %s: expected a relMSE > 0", v);
            return 2;
        }
    } else if (!strcmp(a, "-o")) {
        o->outdir = v;
    } else if (!strcmp(a, "-t")) {
        o->tonemap_dir = v;
    } else if (!strcmp(a, "--sheet")) {
        o->sheet = v;
    } else if (!strcmp(a, "--sheet-every")) {
        char *end;
        o->sheet_every = strtol(v, &end, 10);
        if (end == v || *end || o->sheet_every < 1 || o->sheet_every > 1000000) {
            say_error("--sheet-every %s: expected a whole number of frames, 1 or more", v);
            return 2;
        }
    } else if (!strcmp(a, "--format")) {
        if (strcmp(v, "both") && !format_named(v)) {
            char names[64];
            size_t k = 0;
            int i;
            for (i = 0; i < IMG_FORMAT_COUNT; i++)
                k += (size_t)snprintf(names + k, sizeof names - k, "%s, ", img_formats[i].ext);
            names[k - 2] = 0; /* the last ", " */
            say_error("--format %s: expected %s or both", v, names);
            return 2;
        }
        o->format = v;
    } else if (!strcmp(a, "--rows")) {
        if (parse_frames(v, &o->row_first, &o->row_last) || o->row_first < 0) {
            say_error("--rows %s: expected A:B with integers 0 <= A <= B", v);
            return 2;
        }
        o->rows_given = 1;
    } else if (!strcmp(a, "--join")) {
        o->join_dir = v;
    }
    return -1;
}

int args_parse(int argc, char **argv, args_line *o)
{
    int i;
    memset(o, 0, sizeof *o);
    o->seed = 1;
    for (i = 1; i < argc; i++) {
        const char *a = argv[i];
        if (!strcmp(a, "--help") || !strcmp(a, "-h")) {
            args_usage(stdout);
            return fflush(stdout) || ferror(stdout) ? 1 : 0;
        } else if (!strcmp(a, "--version")) {
            printf("r %s\n", RENDER_VERSION);
            return fflush(stdout) || ferror(stdout) ? 1 : 0;
        } else if (!strcmp(a, "-v") || !strcmp(a, "--verbose")) {
            o->verbose = 1;
        } else if (!strcmp(a, "-q") || !strcmp(a, "--quiet")) {
            o->quiet = 1;
        } else if (!strcmp(a, "--list-modes")) {
            list_modes(stdout);
            return fflush(stdout) || ferror(stdout) ? 1 : 0;
        } else if (!strcmp(a, "--print-defaults")) {
            cfg_write_defaults(stdout);
            return fflush(stdout) || ferror(stdout) ? 1 : 0;
        } else if (!strcmp(a, "--info")) {
            o->info = 1;
        } else if (!strcmp(a, "--no-leave-out")) {
            o->no_leave_out = 1;
        } else if (!strcmp(a, "--photons-only")) {
            o->photons_only = 1;
        } else if (!strcmp(a, "--resume")) {
            o->resume = 1;
        } else if (!strcmp(a, "--error-image")) {
            o->error_image = 1;
        } else if (!strcmp(a, "-p") || !strcmp(a, "--preview")) {
            o->preview = 1;
        } else if (!strcmp(a, "--photon-frames")) {
            o->photon_frames = 1;
        } else if (!strcmp(a, "-f") || !strcmp(a, "--set") || !strcmp(a, "-o") ||
                   !strcmp(a, "--camera") || !strcmp(a, "--threads") || !strcmp(a, "--seed") ||
                   !strcmp(a, "-t") || !strcmp(a, "--reference") || !strcmp(a, "--stats") ||
                   !strcmp(a, "--time-budget") || !strcmp(a, "--target-error") ||
                   !strcmp(a, "--save-photons") || !strcmp(a, "--load-photons") ||
                   !strcmp(a, "--sheet") || !strcmp(a, "--sheet-every") ||
                   !strcmp(a, "--format") || !strcmp(a, "--rows") || !strcmp(a, "--join")) {
            const char *v;
            if (i + 1 >= argc) {
                say_error("option %s needs a value (./r --help)", a);
                return 2;
            }
            v = argv[++i];
            if (!*v && strcmp(a, "--set") && strcmp(a, "--camera")) {
                /* -o "" would write into the root folder ("" + "/frame_0000.hdr") */
                say_error("option %s has an empty value (./r --help)", a);
                return 2;
            }
            if (value(o, a, v) == 2)
                return 2;
        } else if (a[0] == '-' && a[1]) {
            say_error("unknown option '%s' (./r --help lists them)", a);
            return 2;
        } else if (o->scene) {
            say_error("more than one scene given ('%s' and '%s')", o->scene, a);
            return 2;
        } else {
            o->scene = a;
        }
    }
    if (o->verbose && o->quiet) {
        say_error("-v and -q do not go together");
        return 2;
    }
    return -1;
}
