// The command line of SCENE_FORMAT.md:
//   raytracer SCENE.json [SAMPLES] [OUTPUT] [--threads N] [--seed S]
//             [--sampler stratified|zsobol] [--noise-threshold E]
//             [--time SECONDS] [--part K/N] [--checkpoint FILE]
//             [--checkpoint-every SECONDS] [--exr-float] [--ascii]
//             [--quiet] [--timings] [--help] [--version]
//   raytracer merge PART.exr... -o OUTPUT [--exr-float] [--ascii] [--quiet]
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "raytracer/image/image.h"
#include "raytracer/render/renderer.h"

namespace rt {

struct CommandLine {
    std::string scenePath;
    int samples = 1;  // with --time and no SAMPLES: 2^20
    std::string outputPath;  // with its extension filled in (see resolveOutput in options.cpp)
    bool outputIsDevice = false;  // a device or pipe (/dev/stdout): written in place, as given
    ImageFormat format = ImageFormat::PPM;
    int threads = 0;
    uint64_t seed = 0;
    SamplerKind sampler = SamplerKind::Automatic;
    double noiseThreshold = 0;     // 0: every pixel takes SAMPLES samples
    double timeBudgetSeconds = 0;  // 0: no time budget
    bool ascii = false;
    bool quiet = false;
    bool timings = false;  // phase times on stderr
    bool help = false;
    bool version = false;

    // Render farms and long renders (docs/scale-out.md).
    int part = 0, parts = 0;          // --part K/N: render part K of N into a partial film
    std::string checkpointPath;       // --checkpoint FILE
    double checkpointSeconds = 60;    // --checkpoint-every SECONDS
    bool exrFloat = false;            // --exr-float: 32-bit float EXR channels instead of half
    bool exrTime = false;             // --exr-time: the render time in the EXR header
    // `raytracer merge PART... -o OUTPUT`: the parts, merged into OUTPUT.
    bool merge = false;
    std::vector<std::string> mergeInputs;
};

// Throws InputError with a one-line reason for a bad command line.
CommandLine parseCommandLine(const std::vector<std::string> &arguments);

const char *usageText();

}  // namespace rt
