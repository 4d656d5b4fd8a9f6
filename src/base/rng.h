/* rng: random numbers for Monte Carlo sampling (PCG32, O'Neill 2014).
 *
 * Contract: a generator is a small value owned by one thread; rng_seed()
 * derives its stream from (seed, frame, pixel, pass) by splitmix64 hashing,
 * so that every pixel's samples are the same whatever the thread count or
 * the machine (a farm node renders the same bits as a laptop).
 */
#ifndef RNG_H
#define RNG_H

#include <stdint.h>

typedef struct {
    uint64_t state, inc;
} rng_state;

rng_state rng_seed(uint64_t seed, uint64_t frame, uint64_t pixel, uint64_t pass);
uint32_t rng_u32(rng_state *r);
/* uniform in [0, 1), 53 random bits of the next two draws */
double rng_uniform(rng_state *r);

/* A sampler: the numbers of one sample (a path) of one pixel, by
 * dimension.  SAMPLER_INDEPENDENT: every draw the generator's next (the
 * dimension ignored; the thesis' sampling).  SAMPLER_SOBOL: a padded
 * Owen-scrambled Sobol sequence (Burley 2020, "Practical Hash-based Owen
 * Scrambling"; pbrt-v4's PaddedSobolSampler): sample `index` of the
 * pixel's sequence, each 2D dimension (sampler_2d) the first two Sobol
 * dimensions -- a (0,2)-sequence, stratified in every power-of-two prefix
 * -- with its own index shuffle and scrambles hashed from the pixel's seed
 * and the dimension's number, each 1D one (sampler_1d) the scrambled van
 * der Corput sequence likewise.  Every sample is uniform over the unit
 * square (cube), so any number of them is unbiased; the scrambles take
 * (seed, frame, pixel), not the thread.  Values in [0, 1), 32 bits. */
enum { SAMPLER_SOBOL, SAMPLER_INDEPENDENT }; /* the option sampler (cfg.h) */

typedef struct {
    rng_state r;     /* the independent draws */
    uint64_t key;    /* SAMPLER_SOBOL: the pixel's scrambling key */
    uint32_t index;  /* the sample's number in the pixel (the pass) */
    uint32_t rindex; /* index with its bits reversed */
    int sobol;       /* 1: SAMPLER_SOBOL */
} sampler;

/* sample `pass` of (seed, frame, pixel); for SAMPLER_INDEPENDENT r is
 * rng_seed's stream of the same four (SAMPLER_SOBOL draws from no stream) */
void sampler_start(sampler *s, int kind, uint64_t seed, uint64_t frame, uint64_t pixel,
                   uint64_t pass);
/* the same pixel's sample `index` from here on (a path's branch: its own
 * numbers for the dimensions it draws next); SAMPLER_INDEPENDENT: the
 * stream goes on */
void sampler_branch(sampler *s, uint32_t index);
double sampler_1d(sampler *s, int dim);
void sampler_2d(sampler *s, int dim, double *u1, double *u2);

#endif
