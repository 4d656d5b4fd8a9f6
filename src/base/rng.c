#include "rng.h"

static uint64_t splitmix64(uint64_t x)
{
    x += 0x9E3779B97F4A7C15ull;
    x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
    x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
    return x ^ (x >> 31);
}

rng_state rng_seed(uint64_t seed, uint64_t frame, uint64_t pixel, uint64_t pass)
{
    rng_state r;
    uint64_t h = splitmix64(splitmix64(splitmix64(splitmix64(seed) ^ frame) ^ pixel) ^ pass);
    r.inc = (splitmix64(h ^ 0x5851F42D4C957F2Dull) << 1) | 1u;
    r.state = 0;
    rng_u32(&r);
    r.state += h;
    rng_u32(&r);
    return r;
}

uint32_t rng_u32(rng_state *r)
{
    uint64_t old = r->state;
    uint32_t xorshifted = (uint32_t)(((old >> 18u) ^ old) >> 27u);
    uint32_t rot = (uint32_t)(old >> 59u);
    r->state = old * 6364136223846793005ull + r->inc;
    return (xorshifted >> rot) | (xorshifted << ((32u - rot) & 31u));
}

double rng_uniform(rng_state *r)
{
    uint64_t a = rng_u32(r) >> 5, b = rng_u32(r) >> 6; /* 27 + 26 bits */
    return (double)(a * 67108864.0 + b) * (1.0 / 9007199254740992.0);
}
