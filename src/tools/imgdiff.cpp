// imgdiff: compares a rendered image with a reference using the project's two
// image tests (../shared/references/README.md and coursework/README.md).
// Exit status: 0 pass (or no thresholds), 1 fail, 2 bad input.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <limits>
#include <string>
#include <vector>

#include "raytracer/core/error.h"
#include "raytracer/image/image.h"
#include "raytracer/image/image_compare.h"

namespace {

const char *kUsage =
    "usage: imgdiff TEST REF [--coursework] [--block N] [--max-relmse X]\n"
    "               [--max-block-relmse X] [--max-mean-error X] [--diff OUT.png]\n"
    "  default: prints relmse, blockN_relmse and mean_error (a fraction);\n"
    "           with thresholds, PASS or FAIL\n"
    "  --coursework: the 8-bit test for 1-spp binary/phong renders\n"
    "  --diff: writes |TEST - REF| as a heat map, the largest difference white\n"
    "exit status: 0 pass, 1 fail, 2 bad input\n";

struct Options {
    std::string testPath, referencePath, diffPath;
    bool coursework = false;
    int block = 8;
    // Negative = not given.
    double maxRelMSE = -1, maxBlockRelMSE = -1, maxMeanError = -1;
};

// "reason" becomes the one line the user sees on stderr.
struct UsageError {
    std::string reason;
};

double parseNonNegative(const std::string &option, const char *text) {
    char *end = nullptr;
    double value = std::strtod(text, &end);
    if (*text == '\0' || *end != '\0' || !std::isfinite(value) || value < 0)
        throw UsageError{option + " expects a non-negative number, got '" + text + "'"};
    return value;
}

Options parseArguments(int argc, char **argv) {
    Options options;
    int positional = 0;
    bool thresholdGiven = false;
    for (int i = 1; i < argc; ++i) {
        std::string arg = argv[i];
        auto value = [&]() -> const char * {
            if (i + 1 >= argc) throw UsageError{arg + " expects a value"};
            return argv[++i];
        };
        if (arg == "--coursework") {
            options.coursework = true;
        } else if (arg == "--block") {
            const char *text = value();
            char *end = nullptr;
            long block = std::strtol(text, &end, 10);
            if (*text == '\0' || *end != '\0' || block < 1 || block > 4096)
                throw UsageError{"--block expects an integer in [1, 4096], got '" + std::string(text) + "'"};
            options.block = int(block);
        } else if (arg == "--max-relmse") {
            options.maxRelMSE = parseNonNegative(arg, value());
            thresholdGiven = true;
        } else if (arg == "--max-block-relmse") {
            options.maxBlockRelMSE = parseNonNegative(arg, value());
            thresholdGiven = true;
        } else if (arg == "--max-mean-error") {
            options.maxMeanError = parseNonNegative(arg, value());
            thresholdGiven = true;
        } else if (arg == "--diff") {
            options.diffPath = value();
        } else if (arg.size() > 1 && arg[0] == '-') {
            throw UsageError{"unknown option '" + arg + "'"};
        } else if (positional == 0) {
            options.testPath = arg;
            ++positional;
        } else if (positional == 1) {
            options.referencePath = arg;
            ++positional;
        } else {
            throw UsageError{"unexpected argument '" + arg + "'"};
        }
    }
    if (positional != 2) throw UsageError{"expected TEST and REF images (see --help)"};
    if (options.coursework && thresholdGiven)
        throw UsageError{"--max-* thresholds apply to the convergence test, not --coursework"};
    if (!options.diffPath.empty()) {
        rt::ImageFormat format;
        if (!rt::imageFormatFromPath(options.diffPath, &format) || format != rt::ImageFormat::PNG)
            throw UsageError{"--diff expects a .png path, got '" + options.diffPath + "'"};
    }
    return options;
}

// Black -> red -> yellow -> white ("hot" colour map): small differences stay
// visible against black, and the largest one is white.
void writeDiffImage(const std::string &path, const rt::RgbImage &test, const rt::RgbImage &reference) {
    size_t count = size_t(test.width) * size_t(test.height);
    std::vector<float> difference(count, 0.0f);
    float largest = 0;
    for (size_t p = 0; p < count; ++p) {
        for (int c = 0; c < 3; ++c) {
            float d = std::fabs(test.pixels[p * 3 + size_t(c)] - reference.pixels[p * 3 + size_t(c)]);
            if (!std::isfinite(d)) d = std::numeric_limits<float>::max();  // NaN/Inf show as the maximum
            difference[p] = std::max(difference[p], d);
        }
        largest = std::max(largest, difference[p]);
    }
    rt::Rgb8Image out;
    out.width = test.width;
    out.height = test.height;
    out.pixels.resize(count * 3);
    for (size_t p = 0; p < count; ++p) {
        float level = largest > 0 ? 3.0f * difference[p] / largest : 0.0f;
        for (int c = 0; c < 3; ++c) {
            float v = std::min(1.0f, std::max(0.0f, level - float(c)));
            out.pixels[p * 3 + size_t(c)] = uint8_t(std::lround(v * 255.0f));
        }
    }
    rt::writePNG(path, out);
}

int run(const Options &options) {
    rt::RgbImage test = rt::readImage(options.testPath);
    rt::RgbImage reference = rt::readImage(options.referencePath);
    if (test.width != reference.width || test.height != reference.height)
        throw rt::InputError("image sizes differ: " + options.testPath + " is " + std::to_string(test.width) + "x" +
                             std::to_string(test.height) + ", " + options.referencePath + " is " +
                             std::to_string(reference.width) + "x" + std::to_string(reference.height));
    if (!options.diffPath.empty()) writeDiffImage(options.diffPath, test, reference);

    if (options.coursework) {
        rt::CourseworkComparison result = rt::compareCoursework(test, reference);
        std::printf("within2=%.2f%% outside3x3=%.3f%% max_err=%d %s\n", 100 * result.fractionWithinTolerance,
                    100 * result.fractionOutsideNeighbourhood, result.maxChannelError,
                    result.pass ? "PASS" : "FAIL");
        return result.pass ? 0 : 1;
    }

    rt::ConvergenceComparison result = rt::compareConvergence(test, reference, options.block);
    bool anyThreshold = options.maxRelMSE >= 0 || options.maxBlockRelMSE >= 0 || options.maxMeanError >= 0;
    // Written as !(value <= limit) so that a NaN figure fails.
    bool fail = (options.maxRelMSE >= 0 && !(result.relMSE <= options.maxRelMSE)) ||
                (options.maxBlockRelMSE >= 0 && !(result.blockRelMSE <= options.maxBlockRelMSE)) ||
                (options.maxMeanError >= 0 && !(result.meanError <= options.maxMeanError));
    std::printf("relmse=%.6g block%d_relmse=%.6g mean_error=%.6g%s\n", result.relMSE, options.block,
                result.blockRelMSE, result.meanError, anyThreshold ? (fail ? " FAIL" : " PASS") : "");
    return fail ? 1 : 0;
}

}  // namespace

int main(int argc, char **argv) {
    for (int i = 1; i < argc; ++i) {
        if (std::string(argv[i]) == "--help" || std::string(argv[i]) == "-h") {
            std::fputs(kUsage, stdout);
            return 0;
        }
    }
    try {
        return run(parseArguments(argc, argv));
    } catch (const UsageError &e) {
        std::fprintf(stderr, "imgdiff: %s\n", e.reason.c_str());
    } catch (const std::exception &e) {
        std::fprintf(stderr, "imgdiff: %s\n", e.what());
    }
    return 2;
}
