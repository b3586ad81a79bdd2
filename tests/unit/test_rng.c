/* test_rng.c — core/pm_rng.h's stratified samples against their definitions:
 *   - the second Sobol dimension from its direction numbers (v_0 = 2^31, v_j = v_(j-1) ^
 *     (v_(j-1) >> 1): primitive polynomial x + 1), bit reversal bit by bit, and pm_next2 as
 *     "Owen-scramble the index, take the point (reverse(i), Sobol_1(i)), Owen-scramble each
 *     coordinate" written out step by step: the shortcuts in pm_rng.h (reversals that cancel,
 *     the superset transform for Sobol_1, pm_next1 without the pair's second coordinate) give
 *     the same bits for edge and random indices;
 *   - the net property: for every m <= 12 the first 2^m indices of any stream and dimension
 *     pair put exactly one point in each elementary interval [a 2^-k, (a+1) 2^-k) x
 *     [b 2^-(m-k), (b+1) 2^-(m-k)) (a (0, m, 2)-net in base 2; Owen scrambling keeps it). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include <stdlib.h>
#include <string.h>

#include "pm_rng.h"

static uint32_t ref_reverse(uint32_t x)
{
    uint32_t r = 0;
    for (int b = 0; b < 32; b++)
        if (x & (1u << b)) r |= 1u << (31 - b);
    return r;
}

static uint32_t ref_sobol1(uint32_t index)
{
    uint32_t r = 0, v = 1u << 31;
    for (int j = 0; j < 32; j++, v ^= v >> 1)
        if (index & (1u << j)) r ^= v;
    return r;
}

static uint32_t ref_owen(uint32_t x, uint32_t seed) { return ref_reverse(pm_lk_permute(ref_reverse(x), seed)); }

static pm_float2 ref_next2(pm_sampler *s)
{
    uint64_t h = pm_mix64(s->key + 0x632be59bd9b4e019ULL * (uint64_t)(s->dim + 1));
    s->dim++;
    uint32_t i = ref_owen(s->index, (uint32_t)h);
    pm_float2 r;
    r.u = pm_u32_to_unit(ref_owen(ref_reverse(i), (uint32_t)(h >> 32)));
    r.v = pm_u32_to_unit(ref_owen(ref_sobol1(i), (uint32_t)(h >> 16) ^ 0x9e3779b9u));
    return r;
}

static void test_definitions(void **state)
{
    (void)state;
    uint32_t edge[] = {0u, 1u, 2u, 3u, 0x80000000u, 0x7fffffffu, 0xffffffffu, 0x55555555u, 0xaaaaaaaau, 12345u};
    uint64_t z = 0x1234567;
    for (int t = 0; t < 100000; t++) {
        z = pm_mix64(z + 1);
        uint32_t x = t < (int)(sizeof edge / sizeof edge[0]) ? edge[t] : (uint32_t)(z >> (t & 31));
        assert_int_equal(pm_reverse_bits32(x), ref_reverse(x));
        assert_int_equal(pm_sobol_dim1(x), ref_sobol1(x));
        assert_int_equal(pm_owen_scramble(x, (uint32_t)(z >> 32)), ref_owen(x, (uint32_t)(z >> 32)));
        pm_sampler a = {.key = z, .index = x, .dim = (uint32_t)(t % 7)}, b = a;
        for (int d = 0; d < 3; d++) {
            pm_float2 p = pm_next2(&a), q = ref_next2(&b);
            assert_memory_equal(&p, &q, sizeof p);
        }
        float u1 = pm_next1(&a); /* the first coordinate of the next pair */
        pm_float2 q1 = ref_next2(&b);
        assert_memory_equal(&u1, &q1.u, sizeof u1);
        assert_int_equal(a.dim, b.dim);
    }
}

static void test_net(void **state)
{
    (void)state;
    enum { M = 12, N = 1 << M };
    static unsigned char seen[N];
    for (int stream = 0; stream < 3; stream++)
        for (uint32_t dim = 0; dim < 4; dim += 3)
            for (int m = 1; m <= M; m++) {
                uint32_t n = 1u << m;
                float u[N], v[N];
                for (uint32_t i = 0; i < n; i++) {
                    pm_sampler s = pm_sampler_make(7, PM_DOMAIN_TEST, (uint64_t)stream, i);
                    s.dim = dim;
                    pm_float2 p = pm_next2(&s);
                    u[i] = p.u;
                    v[i] = p.v;
                }
                for (int k = 0; k <= m; k++) { /* 2^k columns x 2^(m-k) rows, one point each */
                    memset(seen, 0, n);
                    for (uint32_t i = 0; i < n; i++) {
                        uint32_t a = (uint32_t)(u[i] * (float)(1u << k)), b = (uint32_t)(v[i] * (float)(1u << (m - k)));
                        seen[(a << (m - k)) | b]++;
                    }
                    for (uint32_t c = 0; c < n; c++) assert_int_equal(seen[c], 1);
                }
            }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_definitions),
        cmocka_unit_test(test_net),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
