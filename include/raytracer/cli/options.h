// The command line of SCENE_FORMAT.md:
//   raytracer SCENE.json [SAMPLES] [OUTPUT] [--threads N] [--seed S]
//             [--sampler stratified|zsobol] [--noise-threshold E]
//             [--time SECONDS] [--ascii] [--quiet] [--timings] [--help]
//             [--version]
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
    std::string outputPath;  // with its extension filled in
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
};

// Throws InputError with a one-line reason for a bad command line.
CommandLine parseCommandLine(const std::vector<std::string> &arguments);

const char *usageText();

}  // namespace rt
