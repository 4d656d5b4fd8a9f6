/* fuzz_photon: libFuzzer harness of the photon map files (photon.h:
 * photon_load, what --load-photons reads).
 *
 * It knows of the format only that the maps of the seeds (tools/fuzz-all
 * writes them with ./r --save-photons) are frame 0's: the input is written
 * to photons_0000.phm in a private folder and photon_load(path, &maps, 0,
 * mode, &e) is called for both photon modes, RM_MONTE_CARLO_FAST and
 * RM_MONTE_CARLO (the file holds one; the other must be refused).
 *  Failed: the error contract (fuzz.h), the message starting with the path,
 *  and the maps left empty (photon_load frees what it read).
 *  Loaded: no error recorded; for each of the three maps: balanced, the
 *  heap's arrays there when it holds photons, every splitting axis 0..2,
 *  every photon's position finite and within the map's bounds, its power
 *  finite and in [0, PHOTON_POWER_MAX]; has_caustic and has_irradiance as
 *  the maps hold photons, the emitted counts not negative.  Then, at four
 *  points (a photon's position, the centre and a corner of the bounds, a
 *  point outside them), pm_locate() of the 8 nearest photons must find the
 *  distances a brute-force search over all photons finds (what every
 *  estimate of a frame rendered from the file rests on), every photon it
 *  returns one of the map's; pm_locate with a normal cone and
 *  pm_irradiance() must return at most k photons and a finite, not
 *  negative irradiance.  Then photon_release().
 *
 * Build and run: make fuzz; tools/fuzz-all (doc/fuzzing.md).
 */
#define FUZZ_HARNESS "fuzz_photon"

#include <math.h>

#include "fuzz.h"
#include "photon.h"

#define K 8

static int cmp_float(const void *a, const void *b)
{
    float x = *(const float *)a, y = *(const float *)b;
    return x < y ? -1 : x > y;
}

/* the k smallest squared distances from x, as pm_locate computes them */
static int brute_force(const pm_map *m, const double x[3], int k, float *out)
{
    size_t i;
    int n = 0, j;
    for (i = 1; i <= m->n; i++) {
        const pm_photon *p = &m->ph[i];
        double dx = p->pos[0] - x[0], dy = p->pos[1] - x[1], dz = p->pos[2] - x[2];
        float d2 = (float)(dx * dx + dy * dy + dz * dz);
        if (n < k) {
            out[n++] = d2;
            continue;
        }
        for (j = 0; j < n; j++) /* replace the largest if d2 is smaller */
            if (out[j] > d2) {
                int big = 0, l;
                for (l = 1; l < n; l++)
                    if (out[l] > out[big])
                        big = l;
                out[big] = d2;
                break;
            }
    }
    qsort(out, (size_t)n, sizeof *out, cmp_float);
    return n;
}

static int same(float a, float b)
{
    return a == b || fabsf(a - b) <= 1e-6f * fmaxf(fabsf(a), fabsf(b));
}

static void query(const pm_map *m, const char *which, const double x[3])
{
    pm_found found[K];
    float got[K], want[K];
    double r2, nrm[3], E[3], var[3];
    int n, nb, i, k = pm_k(m, K);
    char where[160];
    snprintf(where, sizeof where, "%s map of %zu photons at (%g, %g, %g)", which, m->n, x[0],
             x[1], x[2]);
    n = pm_locate(m, x, NULL, 0, K, 1e300, found, &r2);
    nb = brute_force(m, x, k, want);
    if (n < 0 || n > k)
        fuzz_fail("pm_locate found more than k photons", where);
    for (i = 0; i < n; i++) {
        if (found[i].p < m->ph + 1 || found[i].p > m->ph + m->n)
            fuzz_fail("pm_locate returned a photon outside the map", where);
        if (!(found[i].d2 >= 0) || found[i].d2 > r2)
            fuzz_fail("pm_locate: a distance below 0 or beyond r2", where);
        got[i] = found[i].d2;
    }
    qsort(got, (size_t)n, sizeof *got, cmp_float);
    if (n != nb)
        fuzz_fail("pm_locate found another number of photons than a brute-force search", where);
    for (i = 0; i < n; i++)
        if (!same(got[i], want[i])) {
            char detail[300];
            snprintf(detail, sizeof detail, "%s: neighbour %d at d2 %g, brute force %g", where, i,
                     (double)got[i], (double)want[i]);
            fuzz_fail("pm_locate misses photons a brute-force search finds", detail);
        }
    pm_normal(m, &m->ph[1], nrm);
    n = pm_locate(m, x, nrm, PHOTON_NORMAL_COS, K, 1e300, found, &r2);
    if (n < 0 || n > k)
        fuzz_fail("pm_locate with a normal found more than k photons", where);
    n = pm_irradiance(m, x, nrm, PHOTON_NORMAL_COS, K, 1e300, PM_KERNEL_CONE, found, E, var);
    if (n < 0 || n > k)
        fuzz_fail("pm_irradiance used more than k photons", where);
    for (i = 0; i < 3; i++)
        if (!(isfinite(E[i]) && E[i] >= 0 && isfinite(var[i]) && var[i] >= 0))
            fuzz_fail("pm_irradiance not finite or negative", where);
}

static void check_map(const pm_map *m, const char *which)
{
    size_t i;
    int c;
    if (!m->balanced)
        fuzz_fail("a loaded map is not balanced", which);
    if (m->n == 0)
        return;
    if (!m->ph || !m->axis)
        fuzz_fail("a map of photons without its arrays", which);
    for (i = 1; i <= m->n; i++) {
        const pm_photon *p = &m->ph[i];
        if (m->axis[i] > 2)
            fuzz_fail("splitting axis beyond 2", which);
        for (c = 0; c < 3; c++) {
            if (!isfinite(p->pos[c]) || p->pos[c] < m->lo[c] || p->pos[c] > m->hi[c])
                fuzz_fail("photon position not finite or outside the map's bounds", which);
            if (!(isfinite(p->power[c]) && p->power[c] >= 0 && p->power[c] <= PHOTON_POWER_MAX))
                fuzz_fail("photon power not finite or outside [0, PHOTON_POWER_MAX]", which);
        }
    }
    {
        double x[3];
        for (c = 0; c < 3; c++)
            x[c] = m->ph[1].pos[c];
        query(m, which, x);
        for (c = 0; c < 3; c++)
            x[c] = 0.5 * ((double)m->lo[c] + m->hi[c]);
        query(m, which, x);
        for (c = 0; c < 3; c++)
            x[c] = m->hi[c];
        query(m, which, x);
        for (c = 0; c < 3; c++)
            x[c] = m->lo[c] - 0.25 * ((double)m->hi[c] - m->lo[c]) - 1;
        query(m, which, x);
    }
}

static void check_empty(const photon_maps *maps)
{
    if (maps->global.ph || maps->caustic.ph || maps->irradiance.ph || maps->global.n ||
        maps->caustic.n || maps->irradiance.n)
        fuzz_fail("photon_load failed but left photons", NULL);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static const int modes[2] = {RM_MONTE_CARLO_FAST, RM_MONTE_CARLO};
    const char *path = fuzz_write("photons_0000.phm", data, size);
    int i, loaded = 0;
    uint64_t digest = 0;
    /* the file's own settings digest, so that what follows it is read:
     * the digest check itself is one comparison */
    photon_file_digest(data, size, &digest);
    for (i = 0; i < 2; i++) {
        photon_maps maps;
        err_ctx e;
        memset(&maps, 0xA5, sizeof maps); /* photon_load must set what it leaves */
        err_init(&e, fuzz_warning, (void *)path);
        if (photon_load(path, &maps, 0, modes[i], digest, &e) != 0) {
            fuzz_check_failed(&e, path, ": ");
            check_empty(&maps);
            continue;
        }
        fuzz_check_ok(&e);
        if (++loaded > 1)
            fuzz_fail("the maps were read for both photon modes", NULL);
        if (maps.has_caustic != (maps.caustic.n > 0) ||
            maps.has_irradiance != (maps.irradiance.n > 0))
            fuzz_fail("has_caustic or has_irradiance not as the maps hold photons", NULL);
        if (maps.emitted_global < 0 || maps.emitted_caustic < 0)
            fuzz_fail("a negative count of emitted photons", NULL);
        check_map(&maps.global, "global");
        check_map(&maps.caustic, "caustic");
        check_map(&maps.irradiance, "irradiance");
        photon_release(&maps);
    }
    return 0;
}
