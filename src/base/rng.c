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

/* ---- the sampler ---------------------------------------------------------- */

/* the bits of a byte reversed: reverse32 as four independent lookups
 * rather than five dependent mask-and-shift steps (the sampler reverses
 * three times per 2D point) */
static const unsigned char rev8[256] = {
#define R2(n) n, n + 2 * 64, n + 1 * 64, n + 3 * 64
#define R4(n) R2(n), R2(n + 2 * 16), R2(n + 1 * 16), R2(n + 3 * 16)
#define R6(n) R4(n), R4(n + 2 * 4), R4(n + 1 * 4), R4(n + 3 * 4)
    R6(0), R6(2), R6(1), R6(3)
#undef R2
#undef R4
#undef R6
};

static inline uint32_t reverse32(uint32_t x)
{
    return (uint32_t)rev8[x & 255] << 24 | (uint32_t)rev8[x >> 8 & 255] << 16 |
           (uint32_t)rev8[x >> 16 & 255] << 8 | rev8[x >> 24];
}

/* a hash in which each bit depends only on the bits below it: on the
 * reversed bits of a fraction, a nested uniform (Owen) scramble (Laine and
 * Karras 2011; the constants of Burley's and Vegdahl's improved version) */
static uint32_t laine_karras(uint32_t x, uint32_t seed)
{
    x ^= x * 0x3d20adeau;
    x += seed;
    x *= (seed >> 16) | 1u;
    x ^= x * 0x05526c56u;
    x ^= x * 0x53a22864u;
    return x;
}

/* the scrambling seeds of one dimension of the pixel: a 64-bit hash of the
 * pixel's key and the dimension's number (the finaliser of Stafford's
 * mix13, as in splitmix64), split into its halves, and one more round for
 * a third seed: two multiplications per seed where mixing three 32-bit
 * hashes took six */
static uint64_t dim_hash(uint64_t key, uint32_t dim)
{
    uint64_t z = key ^ ((uint64_t)dim + 1) * 0x9E3779B97F4A7C15ull;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

/* The second Sobol dimension of i (its matrix is Pascal's, mod 2: input
 * bit k reaches bit m of the bit-reversed output where m's bits are a
 * subset of k's), returned bit-reversed: in five shifts, not a loop over
 * the bits (a shuffled index has all 32 of them) */
static uint32_t sobol1_reversed(uint32_t i)
{
    i ^= (i & 0xaaaaaaaau) >> 1;
    i ^= (i & 0xccccccccu) >> 2;
    i ^= (i & 0xf0f0f0f0u) >> 4;
    i ^= (i & 0xff00ff00u) >> 8;
    return i ^ ((i & 0xffff0000u) >> 16);
}

void sampler_start(sampler *s, int kind, uint64_t seed, uint64_t frame, uint64_t pixel,
                   uint64_t pass)
{
    s->sobol = kind == SAMPLER_SOBOL;
    if (!s->sobol) { /* the stream only where it is drawn from */
        s->r = rng_seed(seed, frame, pixel, pass);
        s->key = 0;
        s->index = s->rindex = 0;
        return;
    }
    s->r.state = 0;
    s->r.inc = 1;
    s->key = splitmix64(splitmix64(splitmix64(seed ^ 0x50B01ull) ^ frame) ^ pixel);
    sampler_branch(s, (uint32_t)pass);
}

void sampler_branch(sampler *s, uint32_t index)
{
    if (!s->sobol)
        return;
    s->index = index;
    /* the index's bits reversed once per sample: every dimension's shuffle
     * (an Owen scramble of the index) starts from them */
    s->rindex = reverse32(index);
}

#define U32 (1.0 / 4294967296.0)

/* dimension h's shuffle of the sample's index: its own order of the
 * sequence (Burley's nested uniform scramble of the index) */
static uint32_t shuffled(const sampler *s, uint32_t h)
{
    return reverse32(laine_karras(s->rindex, h));
}

double sampler_1d(sampler *s, int dim)
{
    uint64_t z;
    if (!s->sobol)
        return rng_uniform(&s->r);
    z = dim_hash(s->key, (uint32_t)dim);
    /* the van der Corput point of index i is reverse32(i); its Owen
     * scramble reverse32(laine_karras(i)) */
    return reverse32(laine_karras(shuffled(s, (uint32_t)z), (uint32_t)(z >> 32))) * U32;
}

void sampler_2d(sampler *s, int dim, double *u1, double *u2)
{
    uint64_t z, z2;
    uint32_t i;
    if (!s->sobol) {
        *u1 = rng_uniform(&s->r);
        *u2 = rng_uniform(&s->r);
        return;
    }
    z = dim_hash(s->key, (uint32_t)dim ^ 0x80000000u);
    z2 = (z ^ (z >> 29)) * 0xBF58476D1CE4E5B9ull; /* the third seed */
    i = shuffled(s, (uint32_t)z);
    *u1 = reverse32(laine_karras(i, (uint32_t)(z >> 32))) * U32;
    *u2 = reverse32(laine_karras(sobol1_reversed(i), (uint32_t)(z2 >> 32))) * U32;
}
