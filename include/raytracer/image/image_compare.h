// The two image tests the project uses (see ../shared/references/*/README.md).
#pragma once

#include "raytracer/image/image.h"

namespace rt {

// 8-bit test for binary/phong renders at 1 spp: >= 99% of pixels within
// 2/255 in every channel, and <= 0.1% of pixels outside the reference's
// 3x3-neighbourhood range [min - 2/255, max + 2/255] in any channel.
struct CourseworkComparison {
    double fractionWithinTolerance = 0;   // in [0, 1]
    double fractionOutsideNeighbourhood = 0;
    int maxChannelError = 0;              // in 1/255 steps
    bool pass = false;
};
// Images must have equal size (throws InputError otherwise). Values are
// rounded to 8 bits (round(v * 255)) before comparing.
CourseworkComparison compareCoursework(const RgbImage &test, const RgbImage &reference);

// Convergence test for path-traced renders against a high-spp reference.
struct ConvergenceComparison {
    double relMSE = 0;       // mean over pixels and channels of (a-b)^2 / (b^2 + 0.01)
    double blockRelMSE = 0;  // the same after box-averaging both over block x block pixels
    double meanError = 0;    // max over channels of |mean(test) / mean(ref) - 1|
};
ConvergenceComparison compareConvergence(const RgbImage &test, const RgbImage &reference,
                                         int block = 8);

}  // namespace rt
