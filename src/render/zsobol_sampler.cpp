#include "raytracer/render/zsobol_sampler.h"

#include <algorithm>

namespace rt {

namespace {

// Bits 0..15 of v moved to the even bits 0..30.
uint64_t spreadToEvenBits(uint32_t v) {
    uint64_t x = v & 0xffffu;
    x = (x | (x << 8)) & 0x00ff00ffULL;
    x = (x | (x << 4)) & 0x0f0f0f0fULL;
    x = (x | (x << 2)) & 0x33333333ULL;
    x = (x | (x << 1)) & 0x55555555ULL;
    return x;
}

int ceilLog2(uint64_t n) {
    int bits = 0;
    while ((uint64_t(1) << bits) < n) ++bits;
    return bits;
}

}  // namespace

ZSobolSampler::ZSobolSampler(int width, int height, int samplesPerPixel, uint64_t seed)
    : log2SamplesPerPixel_(ceilLog2(uint64_t(std::max(samplesPerPixel, 1)))),
      seed_(mix64(seed + 0x5851f42d4c957f2dULL)) {
    int log2Resolution = ceilLog2(uint64_t(std::max({width, height, 2})));
    indexBits_ = 2 * log2Resolution + log2SamplesPerPixel_;
    for (uint32_t d = 0; d < kTabulatedDraws; ++d) {
        uint32_t seeds[3];
        computeSeeds(d, seeds);
        for (uint32_t c = 0; c < 2; ++c) {
            laneScramble_[d * 2 + c] = seeds[0];
            laneShift_[d * 2 + c] = seeds[1 + c];
        }
    }
}

void ZSobolSampler::computeSeeds(uint32_t draw, uint32_t seeds[3]) const {
    uint64_t h = mix64(seed_ ^ (uint64_t(draw) * 0x9e3779b97f4a7c15ULL));
    seeds[0] = uint32_t(h);
    seeds[1] = uint32_t(h >> 32);
    seeds[2] = uint32_t(mix64(h));
}

uint64_t ZSobolSampler::sampleKey(int x, int y, int sample) const {
    uint64_t morton = spreadToEvenBits(uint32_t(x)) | (spreadToEvenBits(uint32_t(y)) << 1);
    uint64_t index = (morton << log2SamplesPerPixel_) | uint64_t(sample);
    if (indexBits_ <= 32) return reverseBits32(uint32_t(index << (32 - indexBits_)));
    return reverseBits64(index << (64 - indexBits_));
}

void ZSobolSampler::drawBatch(uint64_t key, uint32_t firstDraw, Float out[2 * kBatch]) const {
    if (indexBits_ > 32 || firstDraw + kBatch > kTabulatedDraws) {
        for (uint32_t k = 0; k < kBatch; ++k) {
            Vec2 p = get2D(key, firstDraw + k);
            out[2 * k] = p.x;
            out[2 * k + 1] = p.y;
        }
        return;
    }
    // Lane 2k + c is coordinate c of draw firstDraw + k: get2D's 32-bit
    // case with the y-only steps masked on the x lanes, every lane's seeds
    // read side by side from the lane tables.
    const uint32_t *scramble = &laneScramble_[firstDraw * 2];
    const uint32_t *shiftBits = &laneShift_[firstDraw * 2];
    const uint32_t shift = uint32_t(32 - indexBits_);
    // padding()'s shift in 32 bits: nothing is left when indexBits_ is 32.
    const uint32_t paddingShift = uint32_t(std::min(indexBits_, 31));
    const uint32_t paddingMask = indexBits_ < 32 ? ~0u : 0u;
    for (uint32_t lane = 0; lane < 2 * kBatch; ++lane) {
        const uint32_t y = 0u - (lane & 1);
        uint32_t t = laineKarrasPermutation(uint32_t(key), scramble[lane]);
        uint32_t r = t << shift;
        r ^= (r << 1) & (0xaaaaaaaau & y);
        r ^= (r << 2) & (0xccccccccu & y);
        r ^= (r << 4) & (0xf0f0f0f0u & y);
        r ^= (r << 8) & (0xff00ff00u & y);
        r ^= (r << 16) & (0xffff0000u & y);
        uint32_t multiplier = 1 + ((kPaddingMultiplierY - 1) & y);
        uint32_t pad = ((t * multiplier) >> paddingShift) & paddingMask;
        out[lane] = unitFromFraction((r | pad) ^ shiftBits[lane]);
    }
}

}  // namespace rt
