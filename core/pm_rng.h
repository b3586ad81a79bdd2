/* pm_rng.h — counter-based random numbers. Every random number is a pure function of
 * (seed, domain, index, dimension): no generator state depends on thread scheduling, so images
 * and photon maps are identical for any thread count, tile order or farm split.
 *
 * A pm_sampler is a cheap value: a 64-bit stream key (hash of seed, domain and index, e.g. the
 * pixel), the sample index inside that stream, and a running dimension counter. Dimensions are
 * drawn in 2D pairs from an Owen-scrambled Sobol (0,2)-sequence (Burley 2020, "Practical
 * hash-based Owen scrambling"), each pair with its own scramble and index shuffle ("padding"),
 * so any prefix of sample indices is well stratified in every pair. */
#ifndef PM_RNG_H
#define PM_RNG_H

#include <stdint.h>

/* Domains separate independent uses of the same seed. */
enum {
    PM_DOMAIN_PIXEL = 1,
    PM_DOMAIN_PHOTON = 2,
    PM_DOMAIN_GATHER = 3,
    PM_DOMAIN_TEST = 4,
    PM_DOMAIN_IMPORTON = 5,
    PM_DOMAIN_PASS = 6,
    PM_DOMAIN_CACHE = 7,
    PM_DOMAIN_CAUSTIC_AIM = 8  /* caustic photons aimed at specular objects */
};

static inline uint64_t pm_mix64(uint64_t z)
{
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
}
static inline uint64_t pm_hash3(uint64_t a, uint64_t b, uint64_t c)
{
    return pm_mix64(a ^ pm_mix64(b + 0x9e3779b97f4a7c15ULL * (c + 1)));
}

typedef struct {
    uint64_t key;     /* stream key: hash of (seed, domain, index) */
    uint32_t index;   /* sample index inside the stream */
    uint32_t dim;     /* next dimension pair to draw */
} pm_sampler;

typedef struct { float u, v; } pm_float2;

static inline pm_sampler pm_sampler_make(uint64_t seed, uint32_t domain, uint64_t stream, uint32_t index)
{
    pm_sampler s;
    s.key = pm_hash3(seed, domain, stream);
    s.index = index;
    s.dim = 0;
    return s;
}
/* A child stream (e.g. the final-gather rays of one shading point), keyed by the parent's
 * key and current dimension so it is independent of every other draw. */
static inline pm_sampler pm_sampler_child(pm_sampler *parent, uint32_t domain, uint32_t index)
{
    pm_sampler s;
    s.key = pm_hash3(parent->key, domain, ((uint64_t)parent->index << 32) | parent->dim++);
    s.index = index;
    s.dim = 0;
    return s;
}

static inline uint32_t pm_reverse_bits32(uint32_t x)
{
    x = ((x >> 1) & 0x55555555u) | ((x & 0x55555555u) << 1);
    x = ((x >> 2) & 0x33333333u) | ((x & 0x33333333u) << 2);
    x = ((x >> 4) & 0x0f0f0f0fu) | ((x & 0x0f0f0f0fu) << 4);
#if defined(__GNUC__) || defined(__clang__)
    return __builtin_bswap32(x); /* the byte order: one instruction instead of two swap steps */
#else
    x = ((x >> 8) & 0x00ff00ffu) | ((x & 0x00ff00ffu) << 8);
    return (x >> 16) | (x << 16);
#endif
}
/* Laine-Karras style hash permutation: each bit depends only on lower bits. */
static inline uint32_t pm_lk_permute(uint32_t x, uint32_t seed)
{
    x += seed;
    x ^= x * 0x6c50b47cu;
    x ^= x * 0xb82f1e52u;
    x ^= x * 0xc7afe638u;
    x ^= x * 0x8d22f6e6u;
    return x;
}
/* Owen scrambling: each bit flipped by a hash of the bits above it. */
static inline uint32_t pm_owen_scramble(uint32_t x, uint32_t seed)
{
    return pm_reverse_bits32(pm_lk_permute(pm_reverse_bits32(x), seed));
}
/* Second Sobol dimension (primitive polynomial x + 1), bit-reversed: its direction numbers
 * v_j = v_(j-1) ^ (v_(j-1) >> 1), v_0 = 2^31, reversed are w_j = w_(j-1) ^ (w_(j-1) << 1),
 * w_0 = 1, whose bit m is C(j, m) mod 2: 1 iff m's bits are a subset of j's (Lucas). So bit m
 * of Σ_j index_j w_j (over GF(2)) is the parity of index's set bits j ⊇ m: the superset
 * transform, five shift-xor steps instead of a loop over the index's bits (test_rng checks
 * it against the direction numbers). */
static inline uint32_t pm_sobol_dim1_reversed(uint32_t index)
{
    uint32_t x = index;
    x ^= (x >> 1) & 0x55555555u;
    x ^= (x >> 2) & 0x33333333u;
    x ^= (x >> 4) & 0x0f0f0f0fu;
    x ^= (x >> 8) & 0x00ff00ffu;
    x ^= (x >> 16) & 0x0000ffffu;
    return x;
}
static inline uint32_t pm_sobol_dim1(uint32_t index) { return pm_reverse_bits32(pm_sobol_dim1_reversed(index)); }
static inline float pm_u32_to_unit(uint32_t x) { return (float)(x >> 8) * (1.0f / 16777216.0f); }

/* The next stratified 2D sample of this stream. */
static inline pm_float2 pm_next2(pm_sampler *s)
{
    uint64_t h = pm_mix64(s->key + 0x632be59bd9b4e019ULL * (uint64_t)(s->dim + 1));
    s->dim++;
    uint32_t i = pm_owen_scramble(s->index, (uint32_t)h);
    /* u = Owen(reverse(i)) and v = Owen(Sobol_1(i)); Owen(x) = reverse(LK(reverse(x))), so the
     * reversals cancel: u = reverse(LK(i)), v = reverse(LK(reverse(Sobol_1(i)))) (the same
     * bits as scrambling the two points, four bit reversals instead of seven) */
    pm_float2 r;
    r.u = pm_u32_to_unit(pm_reverse_bits32(pm_lk_permute(i, (uint32_t)(h >> 32))));
    r.v = pm_u32_to_unit(pm_reverse_bits32(pm_lk_permute(pm_sobol_dim1_reversed(i), (uint32_t)(h >> 16) ^ 0x9e3779b9u)));
    return r;
}
/* The next 1D sample (the first coordinate of a fresh pair, still stratified in the index):
 * pm_next2(s).u without computing the pair's second coordinate. */
static inline float pm_next1(pm_sampler *s)
{
    uint64_t h = pm_mix64(s->key + 0x632be59bd9b4e019ULL * (uint64_t)(s->dim + 1));
    s->dim++;
    uint32_t i = pm_owen_scramble(s->index, (uint32_t)h);
    return pm_u32_to_unit(pm_reverse_bits32(pm_lk_permute(i, (uint32_t)(h >> 32))));
}

/* Plain hash-based uniform number for uses that need no stratification. */
static inline float pm_hash_unit(uint64_t a, uint64_t b, uint64_t c)
{
    return pm_u32_to_unit((uint32_t)(pm_hash3(a, b, c) >> 32));
}

#endif
