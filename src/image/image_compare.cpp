#include "raytracer/image/image_compare.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "raytracer/core/error.h"

namespace rt {

namespace {

void requireSameSize(const RgbImage &test, const RgbImage &reference) {
    if (test.width != reference.width || test.height != reference.height)
        throw InputError("image sizes differ: " + std::to_string(test.width) + "x" + std::to_string(test.height) +
                         " vs reference " + std::to_string(reference.width) + "x" +
                         std::to_string(reference.height));
    size_t expected = size_t(test.width) * size_t(test.height) * 3;
    if (test.pixels.size() != expected || reference.pixels.size() != expected)
        throw std::invalid_argument("compare: image buffer does not match its size");
}

// round(v * 255) in [0, 255]; NaN counts as 0 so that it still compares.
int to8Bit(float v) {
    if (!(v > 0)) return 0;
    if (v >= 1) return 255;
    return int(std::lround(double(v) * 255.0));
}

// The per-channel relative squared error of the convergence test; 0.01 keeps
// dark pixels from dominating (the Mitsuba reference README's definition).
double relativeSquaredError(double test, double reference) {
    double d = test - reference;
    return d * d / (reference * reference + 0.01);
}

// Box average over block x block tiles; tiles at the right and bottom edges
// that are cut short average the pixels they have, so no pixel is dropped.
RgbImage boxAverage(const RgbImage &image, int block) {
    int outWidth = (image.width + block - 1) / block;
    int outHeight = (image.height + block - 1) / block;
    RgbImage out(outWidth, outHeight);
    for (int by = 0; by < outHeight; ++by) {
        for (int bx = 0; bx < outWidth; ++bx) {
            int x1 = std::min(image.width, (bx + 1) * block), y1 = std::min(image.height, (by + 1) * block);
            double sum[3] = {0, 0, 0};
            for (int y = by * block; y < y1; ++y)
                for (int x = bx * block; x < x1; ++x)
                    for (int c = 0; c < 3; ++c) sum[c] += image.at(x, y, c);
            double count = double(x1 - bx * block) * double(y1 - by * block);
            for (int c = 0; c < 3; ++c) out.at(bx, by, c) = float(sum[c] / count);
        }
    }
    return out;
}

double meanRelativeSquaredError(const RgbImage &test, const RgbImage &reference) {
    double sum = 0;
    for (size_t i = 0; i < test.pixels.size(); ++i) sum += relativeSquaredError(test.pixels[i], reference.pixels[i]);
    return test.pixels.empty() ? 0 : sum / double(test.pixels.size());
}

}  // namespace

CourseworkComparison compareCoursework(const RgbImage &test, const RgbImage &reference) {
    requireSameSize(test, reference);
    const int w = test.width, h = test.height;
    std::vector<int> t(test.pixels.size()), r(reference.pixels.size());
    std::transform(test.pixels.begin(), test.pixels.end(), t.begin(), to8Bit);
    std::transform(reference.pixels.begin(), reference.pixels.end(), r.begin(), to8Bit);
    auto index = [w](int x, int y, int c) { return (size_t(y) * size_t(w) + size_t(x)) * 3 + size_t(c); };

    // Tolerances from ../shared/references/coursework/README.md, in 1/255 steps.
    constexpr int kTolerance = 2;
    size_t within = 0, outside = 0;
    int maxError = 0;
    for (int y = 0; y < h; ++y) {
        for (int x = 0; x < w; ++x) {
            bool pixelWithin = true, pixelOutside = false;
            for (int c = 0; c < 3; ++c) {
                int value = t[index(x, y, c)];
                int error = std::abs(value - r[index(x, y, c)]);
                maxError = std::max(maxError, error);
                if (error > kTolerance) pixelWithin = false;
                if (error <= kTolerance) continue;  // inside the range already
                // The 3x3 neighbourhood, clipped at the image border.
                int lo = 255, hi = 0;
                for (int ny = std::max(0, y - 1); ny <= std::min(h - 1, y + 1); ++ny) {
                    for (int nx = std::max(0, x - 1); nx <= std::min(w - 1, x + 1); ++nx) {
                        lo = std::min(lo, r[index(nx, ny, c)]);
                        hi = std::max(hi, r[index(nx, ny, c)]);
                    }
                }
                if (value < lo - kTolerance || value > hi + kTolerance) pixelOutside = true;
            }
            within += pixelWithin;
            outside += pixelOutside;
        }
    }

    CourseworkComparison result;
    size_t total = size_t(w) * size_t(h);
    result.fractionWithinTolerance = total ? double(within) / double(total) : 1.0;
    result.fractionOutsideNeighbourhood = total ? double(outside) / double(total) : 0.0;
    result.maxChannelError = maxError;
    // Integer forms of ">= 99%" and "<= 0.1%" so that the exact limits pass.
    result.pass = within * 100 >= total * 99 && outside * 1000 <= total;
    return result;
}

ConvergenceComparison compareConvergence(const RgbImage &test, const RgbImage &reference, int block) {
    requireSameSize(test, reference);
    if (block < 1) throw std::invalid_argument("compareConvergence: block must be >= 1");

    ConvergenceComparison result;
    result.relMSE = meanRelativeSquaredError(test, reference);
    result.blockRelMSE = block == 1 ? result.relMSE
                                    : meanRelativeSquaredError(boxAverage(test, block), boxAverage(reference, block));

    double testSum[3] = {0, 0, 0}, refSum[3] = {0, 0, 0};
    for (size_t i = 0; i < test.pixels.size(); ++i) {
        testSum[i % 3] += test.pixels[i];
        refSum[i % 3] += reference.pixels[i];
    }
    for (int c = 0; c < 3; ++c) {
        // The pixel counts cancel in mean(test) / mean(ref).
        double error;
        if (refSum[c] != 0) error = std::fabs(testSum[c] / refSum[c] - 1);
        else error = testSum[c] == 0 ? 0 : std::numeric_limits<double>::infinity();
        // max() would drop a NaN; keep it so that a broken image cannot pass.
        if (std::isnan(error) || !(error <= result.meanError)) result.meanError = error;
        if (std::isnan(result.meanError)) break;
    }
    return result;
}

}  // namespace rt
