// Random numbers as a pure function of (seed, pixel, sample index), so the
// image never depends on which thread rendered which tile.
#pragma once

#include <cstdint>

#include "raytracer/core/math.h"

namespace rt {

// 64-bit finaliser of SplitMix64 (Steele et al. 2014): a good bit mixer.
inline uint64_t mix64(uint64_t x) {
    x ^= x >> 30;
    x *= 0xbf58476d1ce4e5b9ULL;
    x ^= x >> 27;
    x *= 0x94d049bb133111ebULL;
    x ^= x >> 31;
    return x;
}

// PCG32 (O'Neill 2014), seeded from the hash of its coordinates.
class Rng {
public:
    // A placeholder, to be assigned a seeded generator before use.
    Rng() : state_(0), inc_(1) {}
    Rng(uint64_t seed, uint64_t stream) {
        state_ = 0;
        inc_ = (stream << 1) | 1;
        next();
        state_ += seed;
        next();
    }
    uint32_t next() {
        uint64_t old = state_;
        state_ = old * 6364136223846793005ULL + inc_;
        uint32_t xorshifted = uint32_t(((old >> 18) ^ old) >> 27);
        uint32_t rot = uint32_t(old >> 59);
        return (xorshifted >> rot) | (xorshifted << ((32 - rot) & 31));
    }
    // Uniform in [0, 1).
    Float uniform() {
        return std::min(Float(next()) * Float(0x1p-32), Float(1) - std::numeric_limits<Float>::epsilon() / 2);
    }

private:
    uint64_t state_, inc_;
};

// The per-sample generator the integrators use: stream `sampleIndex` of
// the pixel's seed pixelSeed(seed, pixelIndex).
inline uint64_t pixelSeed(uint64_t seed, uint64_t pixelIndex) { return mix64(seed * 0x9e3779b97f4a7c15ULL + pixelIndex); }
inline Rng sampleRng(uint64_t pixelSeedValue, uint64_t sampleIndex) { return Rng(pixelSeedValue, sampleIndex); }

// Where the samples of one pixel go, in [0,1)^2: the centre for one sample,
// a jittered n x n grid for n*n samples, and for any other count one
// jittered stratum per sample along y with a van der Corput x, rotated per
// pixel (Cranley-Patterson), so every prefix of the samples is well spread.
class PixelSamplePattern {
public:
    explicit PixelSamplePattern(int count);
    Vec2 position(int index, uint64_t pixelHash, Rng &rng) const;
    int count() const { return count_; }
    // For a render whose sample count is not known in advance (adaptive
    // sampling, a time budget), where the prefixes above would cover only
    // part of the pixel: the 2D Sobol sequence, each prefix of 2^k points
    // stratified, shifted per pixel (a Cranley-Patterson rotation).
    static Vec2 progressivePosition(int index, uint64_t pixelHash);
    // Whether position() reads pixelHash (only the rotated sequence does).
    bool usesPixelHash() const { return count_ > 1 && gridSize_ == 0; }

private:
    int count_;
    int gridSize_;  // n for n*n samples, else 0
    Float inverseGridSize_;
    Float inverseCount_;
};

// Square root of n when n is a perfect square, else 0.
int exactSquareRoot(int n);

}  // namespace rt
