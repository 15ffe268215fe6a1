#include "raytracer/render/sampler.h"

#include "raytracer/render/zsobol_sampler.h"

namespace rt {

int exactSquareRoot(int n) {
    int r = int(std::lround(std::sqrt(double(n))));
    return r * r == n ? r : 0;
}

namespace {
Float radicalInverseBase2(uint32_t i) {
    i = (i << 16) | (i >> 16);
    i = ((i & 0x00ff00ffu) << 8) | ((i & 0xff00ff00u) >> 8);
    i = ((i & 0x0f0f0f0fu) << 4) | ((i & 0xf0f0f0f0u) >> 4);
    i = ((i & 0x33333333u) << 2) | ((i & 0xccccccccu) >> 2);
    i = ((i & 0x55555555u) << 1) | ((i & 0xaaaaaaaau) >> 1);
    return Float(i) * Float(0x1p-32);
}
Float wrapUnit(Float x) {
    x -= std::floor(x);
    return x >= 1 ? 0 : x;
}
}  // namespace

PixelSamplePattern::PixelSamplePattern(int count)
    : count_(std::max(count, 1)), gridSize_(exactSquareRoot(count_)),
      inverseGridSize_(gridSize_ ? Float(1) / Float(gridSize_) : 0), inverseCount_(Float(1) / Float(count_)) {}

Vec2 PixelSamplePattern::position(int index, uint64_t pixelHash, Rng &rng) const {
    const int count = count_;
    if (count <= 1) return {Float(0.5), Float(0.5)};
    if (gridSize_) {
        Float jx = rng.uniform(), jy = rng.uniform();
        // Row and column without an integer division (index < 2^20, so the
        // float quotient never rounds across an integer).
        Float row = std::floor((Float(index) + Float(0.5)) * inverseGridSize_);
        Float column = Float(index) - row * Float(gridSize_);
        return {(column + jx) * inverseGridSize_, (row + jy) * inverseGridSize_};
    }
    Float shift = Float(pixelHash >> 40) * Float(0x1p-24);
    Float jy = rng.uniform();
    Float jx = rng.uniform() * inverseCount_;
    Float x = wrapUnit(radicalInverseBase2(uint32_t(index)) + shift + jx);
    return {x, (Float(index) + jy) * inverseCount_};
}

Vec2 PixelSamplePattern::progressivePosition(int index, uint64_t pixelHash) {
    uint32_t shiftX = uint32_t(pixelHash), shiftY = uint32_t(pixelHash >> 32);
    // Adding the shift modulo 2^32 is the rotation modulo 1 in fixed point.
    return {unitFromFraction(sobolDimension0(uint32_t(index)) + shiftX),
            unitFromFraction(sobolDimension1(uint32_t(index)) + shiftY)};
}

}  // namespace rt
