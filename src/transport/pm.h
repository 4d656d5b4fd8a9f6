/* pm: the photon map structure (thesis sec. 3.1.5, Algorithms 5 and 6).
 *
 * Contract: photons are gathered with pm_store(), then pm_balance() builds
 * a left-balanced kd-tree stored as a heap (the children of node p are 2p
 * and 2p+1, 1-based, no gaps) in O(n log n); afterwards the map is
 * read-only and pm_locate() may run from many threads.  A photon record is
 * the thesis' 28 bytes: position and power as floats, the incoming
 * direction and the surface normal compressed to 256 x 256 directions; the
 * splitting axes live in their own byte array.
 */
#ifndef PM_H
#define PM_H

#include <signal.h>
#include <stddef.h>
#include <stdint.h>

typedef struct {
    float pos[3];
    float power[3];             /* W */
    unsigned char theta, phi;   /* the direction the photon came from (towards its source) */
    unsigned char ntheta, nphi; /* the normal of the surface it landed on */
} pm_photon;

typedef struct {
    pm_photon *ph;       /* 1-based heap after pm_balance: ph[1..n] */
    unsigned char *axis; /* splitting axis of each node */
    size_t n, cap;
    int balanced;
    float lo[3], hi[3]; /* bounds of the positions */
    double cos_theta[256], sin_theta[256], cos_phi[256], sin_phi[256];
} pm_map;

typedef struct {
    const pm_photon *p;
    float d2; /* squared distance to the query point */
} pm_found;

void pm_init(pm_map *m);
void pm_release(pm_map *m);
/* room for n photons in all (so that a map whose size is known fails at
 * once, not after tracing most of them, and grows without copies); 0, or
 * -1 when out of memory or n * 28 bytes do not fit in a size_t */
int pm_reserve(pm_map *m, size_t n);
/* stores a photon; dir points back towards where it came from, nrm is the
 * surface normal (both unit).  0, or -1 when out of memory (the map is
 * then as it was). */
int pm_store(pm_map *m, const double pos[3], const double power[3], const double dir[3],
             const double nrm[3]);
/* pm_store in two steps, so that threads can make the records of their
 * photons apart and one thread store them in order (photon.c): pm_record
 * makes the record pm_store would store, touching no map, and
 * pm_store_record stores it (0, or -1 as pm_store) */
void pm_record(const double pos[3], const double power[3], const double dir[3],
               const double nrm[3], pm_photon *p);
int pm_store_record(pm_map *m, const pm_photon *p);
/* Algorithm 5 with the left-balanced median (Jensen 2001). 0, or -1 when
 * out of memory. */
int pm_balance(pm_map *m);
/* pm_balance that gives up when *stop becomes non-zero (polled every
 * PM_BALANCE_POLL photons balanced; stop may be NULL): -2, the map then as
 * it was, unbalanced */
#define PM_BALANCE_POLL 65536
int pm_balance_until(pm_map *m, const volatile sig_atomic_t *stop);

/* the compressed directions, decoded */
void pm_direction(const pm_map *m, const pm_photon *p, double d[3]);
void pm_normal(const pm_map *m, const pm_photon *p, double n[3]);

/* Algorithm 6: the (at most) k photons nearest to x with squared distance
 * below max_d2 and, when nrm is not NULL, a stored normal within the cone
 * cos >= min_cos of nrm.  They are written to found[0..k-1] as a max-heap
 * on distance (found[0] the farthest); returns their number.  *r2 gets the
 * largest squared distance among them (0 when none). */
int pm_locate(const pm_map *m, const double x[3], const double *nrm, double min_cos, int k,
              double max_d2, pm_found *found, double *r2);

/* the k a search of m needs scratch for: k, but at most the photons m
 * holds (and at least 1), since no search finds more; a k of 2^31 - 1
 * (estimate_photon_count's largest) then allocates what the map holds */
int pm_k(const pm_map *m, int k);

/* the spatial kernels of thesis sec. 3.6 (cfg.h's KERNEL_* of kernel_type
 * are these, a compile-time check in photon.c),
 * each normalised to integrate to 1 over the disc of radius r: simple
 * 1/(pi r^2) (eq. 3.14), cone 3/(pi r^2) (1 - d/r) (eq. 3.15, Jensen's
 * cone with k = 1, Schjoth's 1/((1 - 2/(3k)) pi r^2)), Gauss with
 * sigma = r/2 divided by its volume on the disc 1 - e^-2, so that it too
 * integrates to 1 (eq. 3.16 as printed integrates to 0.865 and would
 * underestimate), Epanechnikov 2/(pi r^2) (1 - d^2/r^2) (eq. 3.17). */
enum { PM_KERNEL_SIMPLE, PM_KERNEL_CONE, PM_KERNEL_GAUSS, PM_KERNEL_EPANECHNIKOV };
double pm_kernel(int kernel, double d2, double r2);

/* The irradiance estimate at x (eq. 3.8 with a kernel): the k nearest
 * photons of the surface whose normal is within the cone min_cos of n
 * define the radius r by the farthest of them, which is not counted
 * itself: given r the other k-1 lie uniformly in the disc, so
 * sum (k-1 photons) DeltaPhi K(d) has the density's expectation for every
 * kernel (the simple kernel with all k photons overestimates by k/(k-1)).
 * Photons arriving from behind the surface are skipped, and so are those
 * farther than PM_SLAB r from the tangent plane at x (a disc, not a
 * sphere: photons across a thin wall or on a floor below have the same
 * normal and would leak through; a sphere of radius R keeps every photon
 * while r <= R).  scratch holds k
 * entries.  Returns the photons used; E gets W per unit area (times kd/pi
 * it is the reflected radiance of eq. 3.8).  var, when not NULL, gets
 * the estimate's variance per channel, sum (DeltaPhi K(d))^2: the photons
 * as a Poisson process, whose sum of contributions has that variance
 * (within a few per cent of the k-NN estimate's own, test_pm.c). */
#define PM_SLAB 0.5
int pm_irradiance(const pm_map *m, const double x[3], const double n[3], double min_cos, int k,
                  double max_d2, int kernel, pm_found *scratch, double E[3], double *var);

/* pm_irradiance over the part 0 < part <= 1 of the k-nearest disc's area:
 * the photons within sqrt(part) r, the kernel and the slab scaled to that
 * radius (a pass of progressive photon mapping, photon.h); part 1 is
 * pm_irradiance exactly.  Eh, when not NULL, gets the same estimate from
 * the inner half of that disc's area (r^2 / 2; the same photons, the same
 * slab): E - Eh measures the estimate's bias, which grows with the disc
 * (the frame's error estimate, photon.h) */
typedef struct {
    double part; /* 0 < part <= 1 */
    int edge;    /* below */
} pm_disc;
int pm_irradiance_part(const pm_map *m, const double x[3], const double n[3], double min_cos,
                       int k, double max_d2, int kernel, const pm_disc *disc, pm_found *scratch,
                       double E[3], double *var, double Eh[3]);
/* edge: the estimate divided by the kernel's weight on the photons' side
 * of an edge of their surface that the disc reaches past (a wall's foot),
 * found from where the photons end (pm.c's edge_weight; no edge, or edge
 * 0: unchanged); pm_cap_weight(kernel, a) is the kernel's weight beyond a
 * chord at a radii from the centre */
double pm_cap_weight(int kernel, double a);

/* the squared radius of a disc that holds k photons of m at its mean
 * density over the surface of its photons' bounding box (HUGE_VAL when
 * that box has no area): a scale for search radii, so that a search where
 * the map has (almost) no photon of the query's surface ends near it
 * instead of visiting the map (photon.h's search_cap) */
double pm_mean_d2(const pm_map *m, int k);

/* the relative variance var / E^2 of that estimate on a uniform density of
 * equal photons: c / (k - 1) with c = E[K^2] / E[K]^2 over the disc (simple
 * 1, cone 3/2, Gauss (1 - e^-4) / (1 - e^-2)^2, Epanechnikov 4/3); for
 * estimates stored without their variance (precomputed irradiance) */
double pm_relvar_uniform(int kernel, int k);

#endif
