/* tde: the file extending the 3DS format (.3de, thesis sec. 4.2.1).
 *
 * Contract: tde_load() reads area lights
 *     lom <Material Name> <R> <G> <B> <Intensity>
 * (the name is everything between "lom " and the four trailing numbers)
 * and material blocks
 *     mat <MaterialName>
 *     kd R G B | ks R G B | kt R G B | kr R G B | ri n | ns n
 * where each coefficient line is optional.  A name may be quoted
 * ("Gold " keeps its trailing space; a quoted name may hold '#'; there are
 * no escapes); `quoted` says so, for the matching against the scene's
 * names (scene_build: an unquoted name also matches a material whose name
 * differs only by leading or trailing spaces, when just one does).  '#'
 * starts a comment.  Bad lines are errors naming the file and line; the
 * entries keep their line numbers so that later checks (a material the
 * scene lacks) can name them.
 */
#ifndef TDE_H
#define TDE_H

#include <stddef.h>

#include "err.h"

#define TDE_NAME_MAX 64
/* the largest 'lom' exitance, R x intensity etc. (W per unit area): more
 * is an error naming the line (scene.h's SCENE_EMIT_MAX) */
#define TDE_EXITANCE_MAX 1e30

enum { TDE_KD = 1, TDE_KS = 2, TDE_KT = 4, TDE_KR = 8, TDE_RI = 16, TDE_NS = 32 };

typedef struct {
    char material[TDE_NAME_MAX];
    double rgb[3], intensity; /* radiant exitance M = rgb * intensity */
    int line;
    int quoted; /* the name was given in quotes */
} tde_light;

typedef struct {
    char material[TDE_NAME_MAX];
    unsigned set; /* TDE_* bits of the lines given */
    double kd[3], ks[3], kt[3], kr[3], ri, ns;
    int line;
    int quoted; /* the name was given in quotes */
} tde_material;

typedef struct {
    char path[256];
    tde_light *lights;
    int nlights;
    tde_material *mats;
    int nmats;
} tde_file;

/* Returns 0 when read, 1 when the file does not exist (*out = NULL), -1 on
 * error. */
int tde_load(const char *path, tde_file **out, err_ctx *e);
int tde_parse(const char *text, size_t n, const char *name, tde_file **out, err_ctx *e);
void tde_free(tde_file *f);

#endif
