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

#endif
