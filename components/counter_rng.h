/* Counter-based random numbers for the native FMUs: the C twin of components/counter_rng.py.
 *
 * Philox4x64-10 (Salmon, Moraes, Dror & Shaw, SC 2011; Random123's reference algorithm), key =
 * (seed mod 2^64, stream), block b = Philox(counter = (b, 0, 0, 0), key), word i = block(i / 4)[i % 4],
 * u_i = 2 (word_i >> 11) 2^-53 - 1 in [-1, 1). The definitions, the stream numbers and the tests are
 * in counter_rng.py; tests/platform/test_counter_rng.py compiles this header and compares it with numpy's
 * Philox word for word. Plain C99: the 64 x 64 -> 128-bit product uses unsigned __int128 where the compiler
 * has it and 32-bit halves elsewhere (MSVC), with the same result.
 */
#ifndef BIOUUV_COUNTER_RNG_H
#define BIOUUV_COUNTER_RNG_H

#include <stdint.h>

#define BIOUUV_STREAM_JOINT_SENSOR 1u
#define BIOUUV_STREAM_TORQUE_DISTURBANCE 2u

static inline uint64_t biouuv_mulhilo64(uint64_t a, uint64_t b, uint64_t *hi) {
#if defined(__SIZEOF_INT128__) && !defined(BIOUUV_NO_INT128)
    unsigned __int128 p = (unsigned __int128)a * b;
    *hi = (uint64_t)(p >> 64);
    return (uint64_t)p;
#else
    uint64_t a_lo = a & 0xffffffffu, a_hi = a >> 32, b_lo = b & 0xffffffffu, b_hi = b >> 32;
    uint64_t lo_lo = a_lo * b_lo, hi_lo = a_hi * b_lo, lo_hi = a_lo * b_hi, hi_hi = a_hi * b_hi;
    uint64_t cross = (lo_lo >> 32) + (hi_lo & 0xffffffffu) + lo_hi;
    *hi = hi_hi + (hi_lo >> 32) + (cross >> 32);
    return (cross << 32) | (lo_lo & 0xffffffffu);
#endif
}

/* Philox4x64-10: four words out[0..3] of counter ctr[0..3] and key key[0..1]. */
static inline void biouuv_philox4x64_10(const uint64_t ctr[4], const uint64_t key[2], uint64_t out[4]) {
    const uint64_t M0 = UINT64_C(0xD2E7470EE14C6C93), M1 = UINT64_C(0xCA5A826395121157);
    const uint64_t W0 = UINT64_C(0x9E3779B97F4A7C15), W1 = UINT64_C(0xBB67AE8584CAA73B);
    uint64_t c0 = ctr[0], c1 = ctr[1], c2 = ctr[2], c3 = ctr[3], k0 = key[0], k1 = key[1];
    for (int round = 0; round < 10; ++round) {
        uint64_t hi0, hi1;
        uint64_t lo0 = biouuv_mulhilo64(M0, c0, &hi0);
        uint64_t lo1 = biouuv_mulhilo64(M1, c2, &hi1);
        uint64_t n0 = hi1 ^ c1 ^ k0, n1 = lo1, n2 = hi0 ^ c3 ^ k1, n3 = lo0;
        c0 = n0; c1 = n1; c2 = n2; c3 = n3;
        k0 += W0; k1 += W1;
    }
    out[0] = c0; out[1] = c1; out[2] = c2; out[3] = c3;
}

/* u_index in [-1, 1) of (seed, stream). */
static inline double biouuv_unit_uniform(uint64_t seed, uint64_t stream, uint64_t index) {
    const uint64_t ctr[4] = {index / 4u, 0u, 0u, 0u};
    const uint64_t key[2] = {seed, stream};
    uint64_t block[4];
    biouuv_philox4x64_10(ctr, key, block);
    return 2.0 * ((double)(block[index % 4u] >> 11) * 0x1.0p-53) - 1.0;
}

#endif
