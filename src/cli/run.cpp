#include "raytracer/cli/run.h"

#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <new>
#include <string>
#include <thread>

#include "raytracer/cli/film_render.h"
#include "raytracer/cli/mpi_render.h"
#include "raytracer/cli/options.h"
#include "raytracer/cli/output_file.h"
#include "raytracer/core/error.h"
#include "raytracer/image/exr.h"
#include "raytracer/image/image.h"
#include "raytracer/io/scene_loader.h"
#include "raytracer/render/renderer.h"

namespace rt {

namespace fs = std::filesystem;

namespace {

double secondsSince(std::chrono::steady_clock::time_point start) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

int render(const CommandLine &cl) {
    auto loadStart = std::chrono::steady_clock::now();
    Scene scene = loadScene(cl.scenePath);
    double loadSeconds = secondsSince(loadStart);
    std::unique_ptr<Integrator> integrator = makeIntegrator(scene);
    checkRenderMemory(cl, scene, cl.parts > 0 || !cl.checkpointPath.empty());
    TemporaryOutput output(cl.outputPath, cl.outputIsDevice);
    if (cl.ascii && cl.format != ImageFormat::PPM) warn("--ascii applies only to .ppm output; ignored");
    if (cl.exrFloat && cl.format != ImageFormat::EXR) warn("--exr-float applies only to .exr output; ignored");
    if (cl.parts > 0 || !cl.checkpointPath.empty()) return renderThroughFilm(cl, scene, *integrator, output);

    RenderOptions options = makeRenderOptions(cl);
    const bool showProgress = attachProgress(cl, &options);
    auto start = std::chrono::steady_clock::now();
    RenderStatistics stats;
    RgbImage radiance;
    Rgb8Image display;
    const bool linear = cl.format == ImageFormat::PFM || cl.format == ImageFormat::EXR;
    if (linear) radiance = rt::render(scene, *integrator, options, &stats);
    else display = rt::renderDisplay(scene, *integrator, options, &stats);
    if (showProgress) std::fprintf(stderr, "\r\033[K");
    auto writeStart = std::chrono::steady_clock::now();

    switch (cl.format) {
    case ImageFormat::PFM: writePFM(output.path(), radiance); break;
    case ImageFormat::PNG: writePNG(output.path(), display); break;
    case ImageFormat::PPM: writePPM(output.path(), display, cl.ascii); break;
    case ImageFormat::EXR:
        writeEXR(output.path(), radiance, cl.exrFloat, exrAttributes(makeFilmIdentity(scene, cl), cl, stats.seconds));
        break;
    }
    output.commit();
    double writeSeconds = secondsSince(writeStart);
    double total = secondsSince(start);
    if (!cl.quiet) {
        std::string bad = ", " + std::to_string(stats.badSamples) + " NaN/Inf samples dropped";
        std::fprintf(stderr, "raytracer: wrote %s: %dx%d, %s, %d threads, %.2f s, %.1f Mrays/s%s\n",
                     cl.outputPath.c_str(), scene.camera.width(), scene.camera.height(),
                     describeSamples(cl, stats).c_str(), stats.threads, total,
                     stats.seconds > 0 ? double(stats.rays) / stats.seconds * 1e-6 : 0.0, bad.c_str());
    }
    if (cl.timings) {
        std::fprintf(stderr,
                     "raytracer: timings: load %.1f ms (of which BVH build %.1f ms), render %.1f ms, "
                     "write %.1f ms\n",
                     1e3 * loadSeconds, 1e3 * scene.buildSeconds(), 1e3 * stats.seconds, 1e3 * writeSeconds);
    }
    return 0;
}

}  // namespace

int runRaytracer(int argc, char **argv) {
    std::vector<std::string> arguments(argv + 1, argv + argc);
    try {
        CommandLine cl = parseCommandLine(arguments);
        if (cl.help) {
            std::fputs(usageText(), stdout);
            return 0;
        }
        if (cl.version) {
            std::printf("raytracer %s\n", RAYTRACER_VERSION);
            return 0;
        }
        if (cl.merge) return mergeParts(cl);
        if (launchedAsMpiRank()) return runMpiRank(cl);
        return render(cl);
    } catch (const InputError &e) {
        // Under mpirun every rank meets the same bad input: rank 0 says it.
        // The others wait a moment, since mpirun ends the job (rank 0 too)
        // as soon as any rank exits with an error.
        if (mpiRankFromEnvironment() == 0) std::fprintf(stderr, "raytracer: %s\n", e.what());
        else std::this_thread::sleep_for(std::chrono::seconds(2));
        return 1;
    } catch (const std::bad_alloc &) {
        std::fprintf(stderr, "raytracer: out of memory\n");
        return 1;
    } catch (const std::exception &e) {
        std::fprintf(stderr, "raytracer: internal error: %s\n", e.what());
        return 2;
    }
}

}  // namespace rt
