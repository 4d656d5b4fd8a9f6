/* args: the driver's command line (./r --help).
 *
 * Contract: args_parse() reads argv into an args_line and checks each
 * value's form (frames A:B, thread counts, seconds, formats) and the
 * options that exclude each other by themselves (-v, -q); what needs the
 * scene or the .cfg options is the driver's to check.  --help, --version
 * and --print-defaults are answered there.  Errors are one line on stderr
 * (say.h).  Driver-only.
 */
#ifndef ARGS_H
#define ARGS_H

#include <stdio.h>

#define ARGS_MAX_SETS 256

typedef struct {
    const char *scene;               /* the one argument not an option, or NULL */
    const char *sets[ARGS_MAX_SETS]; /* --set key=value, in order */
    int nsets;
    const char *camera, *outdir, *tonemap_dir, *sheet, *format, *join_dir;
    int info, photon_frames, preview, no_leave_out;
    int have_frames, fa, fb; /* -f A:B */
    long threads, seed;
    long sheet_every; /* --sheet-every: the contact sheets' every n-th frame; 0 auto */
    const char *reference, *stats, *load_photons, *save_photons;
    int photons_only;
    double time_budget;
    double target_error; /* --target-error: 0 none */
    int error_image;     /* --error-image */
    int resume;
    int rows_given, row_first, row_last; /* --rows A:B */
    int verbose, quiet;
} args_line;

/* argv into *a; -1 to go on, else the exit status (0 after --help,
 * --version or --print-defaults, 1 when stdout failed, 2 after an error) */
int args_parse(int argc, char **argv, args_line *a);
/* the --help text */
void args_usage(FILE *o);

#endif
