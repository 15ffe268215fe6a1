// Which SIMD paths the BVH compiles. The vector code runs in float only: a
// double build (RAYTRACER_DOUBLE) or a CPU without the instructions takes the
// scalar path, which gives the same answers.
#pragma once

#if !defined(RAYTRACER_DOUBLE) && defined(__AVX2__) && defined(__FMA__)
#define RT_BVH_AVX2 1
#endif
#if !defined(RAYTRACER_DOUBLE) && defined(__SSE4_1__)
#define RT_BVH_SSE 1
#endif

#if defined(RT_BVH_AVX2) || defined(RT_BVH_SSE)
#include <immintrin.h>
#endif

#include <cstdint>

namespace rt {

inline int countTrailingZeros(uint32_t x) { return __builtin_ctz(x); }
inline int popCount(uint32_t x) { return __builtin_popcount(x); }

#ifdef RT_BVH_SSE
// a * b - c and a * b + c, fused where the CPU has FMA.
inline __m128 mulSub(__m128 a, __m128 b, __m128 c) {
#ifdef __FMA__
    return _mm_fmsub_ps(a, b, c);
#else
    return _mm_sub_ps(_mm_mul_ps(a, b), c);
#endif
}
inline __m128 mulAdd(__m128 a, __m128 b, __m128 c) {
#ifdef __FMA__
    return _mm_fmadd_ps(a, b, c);
#else
    return _mm_add_ps(_mm_mul_ps(a, b), c);
#endif
}
#endif

}  // namespace rt
