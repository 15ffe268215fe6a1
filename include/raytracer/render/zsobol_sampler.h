// Scrambled Sobol points for every dimension of a path, the pixels in
// Morton (Z) order so that the samples of neighbouring pixels together form
// one low-discrepancy set and the error spreads as blue noise (Ahmed and
// Wonka 2020, "Screen-space blue-noise diffusion of Monte Carlo sampling
// error via hierarchical ordering of pixels"; pbrt-v4's ZSobolSampler).
//
// Only Sobol dimensions 0 and 1 are used. Each draw of the path (a 1D value
// or a 2D pair) shuffles the sample's Morton index by its own hashed nested
// uniform (Owen) scramble (Burley 2020, "Practical Hash-based Owen
// Scrambling", the index shuffle), which decorrelates the draws without a
// table of generator matrices: the samples of a pixel stay one aligned block
// of the sequence, a (0, m, 2)-net, but their order differs from draw to
// draw. The point is then randomised by a digital shift, and its digits past
// the index's are filled from the hash. Everything is a pure function of
// (seed, pixel, sample index, draw number).
//
// Owen-scrambling the values too (a second hash per draw) measured the same
// error on the reference scenes, at several times this cost.
#pragma once

#include <cstdint>

#include "raytracer/core/math.h"
#include "raytracer/render/sampler.h"

namespace rt {

inline uint32_t reverseBits32(uint32_t v) {
    v = __builtin_bswap32(v);
    v = ((v & 0x0f0f0f0fu) << 4) | ((v >> 4) & 0x0f0f0f0fu);
    v = ((v & 0x33333333u) << 2) | ((v >> 2) & 0x33333333u);
    v = ((v & 0x55555555u) << 1) | ((v >> 1) & 0x55555555u);
    return v;
}

inline uint64_t reverseBits64(uint64_t v) {
    return (uint64_t(reverseBits32(uint32_t(v))) << 32) | reverseBits32(uint32_t(v >> 32));
}

// Sobol dimension 1 at index i, bit-reversed (bit k is the point's k-th
// binary digit after the point). Its direction numbers v[j] = v[j-1] ^
// (v[j-1] >> 1) are Pascal's triangle mod 2; by Lucas's theorem C(j, k) is
// odd iff the bits of k are a subset of those of j, so digit k is the XOR of
// index bits j over the supersets j of k: five butterfly steps.
inline uint32_t sobolDimension1Reversed(uint32_t i) {
    i ^= (i >> 1) & 0x55555555u;
    i ^= (i >> 2) & 0x33333333u;
    i ^= (i >> 4) & 0x0f0f0f0fu;
    i ^= (i >> 8) & 0x00ff00ffu;
    i ^= (i >> 16) & 0x0000ffffu;
    return i;
}
// Sobol dimension 1 from dimension 0's point r (the radical inverse of the
// index): in that bit order the supersets become subsets, so digit k is the
// XOR of r's bits over the subsets of k.
inline uint32_t sobolDimension1FromDimension0(uint32_t r) {
    r ^= (r << 1) & 0xaaaaaaaau;
    r ^= (r << 2) & 0xccccccccu;
    r ^= (r << 4) & 0xf0f0f0f0u;
    r ^= (r << 8) & 0xff00ff00u;
    r ^= (r << 16) & 0xffff0000u;
    return r;
}
// Dimension 0 is the radical inverse of i in base 2: bit-reversed, i itself.
inline uint32_t sobolDimension0(uint32_t i) { return reverseBits32(i); }
inline uint32_t sobolDimension1(uint32_t i) { return reverseBits32(sobolDimension1Reversed(i)); }

// A Laine-Karras style permutation: bit k of the result depends only on bits
// 0..k of v, so on a bit-reversed number it flips each digit by a hash of
// the digits before it, which is an Owen (nested uniform) scramble.
// Constants from Vegdahl 2021, "Building a Better LK Hash".
inline uint32_t laineKarrasPermutation(uint32_t v, uint32_t seed) {
    v ^= v * 0x3d20adeau;
    v += seed;
    v *= (seed >> 16) | 1u;
    v ^= v * 0x05526c56u;
    v ^= v * 0x53a22864u;
    return v;
}

// A 32-bit binary fraction as a Float in [0, 1): its first 24 digits for a
// float (exact, so never rounded up to 1), all 32 for a double.
inline Float unitFromFraction(uint32_t fraction) {
    if constexpr (sizeof(Float) == sizeof(float)) return Float(int32_t(fraction >> 8)) * Float(0x1p-24);
    else return Float(fraction) * Float(0x1p-32);
}

// The 64-bit counterpart of laineKarrasPermutation, for keys longer than 32
// bits (constants: SHA-512's first initial values, made even).
inline uint64_t laineKarras64(uint64_t v, uint64_t seed) {
    v ^= v * 0x6a09e667f3bcc908ULL;
    v += seed;
    v *= (seed * 0x9e3779b97f4a7c15ULL) | 1;
    v ^= v * 0xbb67ae8584caa73aULL;
    v ^= v * 0x3c6ef372fe94f82aULL;
    return v;
}

class ZSobolSampler {
public:
    // Draws computed together by drawBatch(): a 2D point each, 16 lanes.
    static constexpr uint32_t kBatch = 8;

    // For an image of width x height pixels with at most samplesPerPixel
    // samples each.
    ZSobolSampler(int width, int height, int samplesPerPixel, uint64_t seed);

    // Sample `sample` of pixel (x, y): its index in the image's Morton-
    // ordered sequence, bit-reversed (the most significant digit at bit 0)
    // as the scramble wants it. The draws of the sample hash it.
    uint64_t sampleKey(int x, int y, int sample) const;

    // Draw number `draw` of the sample with that key: a 2D point, or as a 1D
    // value the point's x.
    Vec2 get2D(uint64_t key, uint32_t draw) const {
        uint32_t seeds[3];
        seedsOf(draw, seeds);
        uint32_t x, y;
        if (indexBits_ <= 32) {
            // The scrambled index, bit-reversed: its radical inverse (Sobol
            // dimension 0) once shifted to the top.
            uint32_t t = laineKarrasPermutation(uint32_t(key), seeds[0]);
            uint32_t r = t << (32 - indexBits_);
            x = (r | padding(t, 1)) ^ seeds[1];
            y = (sobolDimension1FromDimension0(r) | padding(t, kPaddingMultiplierY)) ^ seeds[2];
        } else {
            uint64_t t = laineKarras64(key, (uint64_t(seeds[1]) << 32) | seeds[0]);
            uint32_t r = uint32_t(t >> (indexBits_ - 32));
            // Keys 2^32 apart share their Sobol point but not its shift.
            uint64_t high = mix64(t & ((uint64_t(1) << (indexBits_ - 32)) - 1));
            x = r ^ seeds[1] ^ uint32_t(high);
            y = sobolDimension1FromDimension0(r) ^ seeds[2] ^ uint32_t(high >> 32);
        }
        return {unitFromFraction(x), unitFromFraction(y)};
    }
    Float get1D(uint64_t key, uint32_t draw) const { return get2D(key, draw).x; }

    // Draws firstDraw .. firstDraw + kBatch - 1 at once, as get2D gives
    // them: x of draw firstDraw + k in out[2k], y in out[2k + 1]. The lanes
    // run the same instructions, so the compiler vectorises them.
    void drawBatch(uint64_t key, uint32_t firstDraw, Float out[2 * kBatch]) const;

private:
    static constexpr uint32_t kPaddingMultiplierY = 0x9e3779b9u;

    // The digits past the index's: the top bits of (the hash times an odd
    // multiplier), one multiplier per coordinate.
    uint32_t padding(uint32_t t, uint32_t multiplier) const {
        return uint32_t(uint64_t(t * multiplier) >> indexBits_);
    }
    // The index scramble's seed and the two coordinates' digital shifts.
    void seedsOf(uint32_t draw, uint32_t seeds[3]) const {
        if (draw < kTabulatedDraws) {
            seeds[0] = laneScramble_[draw * 2];
            seeds[1] = laneShift_[draw * 2];
            seeds[2] = laneShift_[draw * 2 + 1];
        } else {
            computeSeeds(draw, seeds);
        }
    }
    void computeSeeds(uint32_t draw, uint32_t seeds[3]) const;

    static constexpr uint32_t kTabulatedDraws = 256;
    // computeSeeds() of the first draws per coordinate, as drawBatch()'s
    // lanes read them side by side: each draw's index scramble twice, and
    // its x and its y shift.
    alignas(64) uint32_t laneScramble_[kTabulatedDraws * 2];
    alignas(64) uint32_t laneShift_[kTabulatedDraws * 2];
    int log2SamplesPerPixel_;
    int indexBits_;  // digits of a Morton index
    uint64_t seed_;
};

}  // namespace rt
