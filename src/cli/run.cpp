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

#include "raytracer/cli/options.h"
#include "raytracer/core/error.h"
#include "raytracer/image/image.h"
#include "raytracer/io/scene_loader.h"
#include "raytracer/render/renderer.h"

namespace rt {

namespace fs = std::filesystem;

namespace {

// The temporary output, removed if the process is interrupted so no partial
// file is left behind.
char gTemporaryPath[4096] = {0};

extern "C" void removeTemporaryAndExit(int signal) {
    if (gTemporaryPath[0]) ::unlink(gTemporaryPath);
    ::_exit(128 + signal);
}

// A file beside the output (same folder, so the final rename is atomic).
class TemporaryOutput {
public:
    explicit TemporaryOutput(const std::string &output) : output_(output) {
        fs::path target(output);
        fs::path folder = target.parent_path();
        std::error_code ec;
        if (!folder.empty() && !fs::is_directory(folder, ec))
            throw InputError(output + ": cannot write output: folder \"" + folder.string() + "\" does not exist");
        if (fs::is_directory(target, ec)) throw InputError(output + ": cannot write output: it is a directory");
        std::string pattern = (folder / ("." + target.filename().string() + ".tmp-XXXXXX")).string();
        if (pattern.size() >= sizeof(gTemporaryPath)) throw InputError(output + ": output path is too long");
        std::strcpy(gTemporaryPath, pattern.c_str());
        int fd = ::mkstemp(gTemporaryPath);
        if (fd < 0) {
            gTemporaryPath[0] = 0;
            throw InputError(output + ": cannot write output (" + std::strerror(errno) + ")");
        }
        ::close(fd);
        path_ = gTemporaryPath;
        std::signal(SIGINT, removeTemporaryAndExit);
        std::signal(SIGTERM, removeTemporaryAndExit);
    }
    ~TemporaryOutput() {
        if (!committed_) std::remove(path_.c_str());
        gTemporaryPath[0] = 0;
    }
    const std::string &path() const { return path_; }
    void commit() {
        // mkstemp makes the file 0600; give it the usual permissions.
        mode_t mask = ::umask(0);
        ::umask(mask);
        std::error_code ec;
        fs::permissions(path_, fs::perms(0666 & ~mask), ec);
        if (std::rename(path_.c_str(), output_.c_str()) != 0)
            throw InputError(output_ + ": cannot write output (" + std::strerror(errno) + ")");
        committed_ = true;
    }

private:
    std::string output_;
    std::string path_;
    bool committed_ = false;
};

std::string formatDuration(double seconds) {
    char buffer[32];
    if (seconds < 60) std::snprintf(buffer, sizeof(buffer), "%.1fs", seconds);
    else std::snprintf(buffer, sizeof(buffer), "%dm%02ds", int(seconds) / 60, int(seconds) % 60);
    return buffer;
}

double secondsSince(std::chrono::steady_clock::time_point start) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

// "64 spp"; with adaptive sampling the mean and the most any pixel took;
// with a time budget the spp reached and in how many passes.
std::string describeSamples(const CommandLine &cl, const RenderStatistics &stats) {
    char buffer[160];
    const bool adaptive = cl.noiseThreshold > 0, timed = cl.timeBudgetSeconds > 0;
    if (!adaptive && !timed) {
        std::snprintf(buffer, sizeof(buffer), "%d spp", cl.samples);
    } else if (!adaptive) {
        std::snprintf(buffer, sizeof(buffer), "%d spp in %d passes (time budget %g s)", stats.maxSamplesPerPixel,
                      stats.passes, cl.timeBudgetSeconds);
    } else if (!timed) {
        std::snprintf(buffer, sizeof(buffer), "%.1f spp mean (at most %d, noise threshold %g)",
                      stats.meanSamplesPerPixel, stats.maxSamplesPerPixel, cl.noiseThreshold);
    } else {
        std::snprintf(buffer, sizeof(buffer),
                      "%.1f spp mean, at most %d in %d passes (noise threshold %g, time budget %g s)",
                      stats.meanSamplesPerPixel, stats.maxSamplesPerPixel, stats.passes, cl.noiseThreshold,
                      cl.timeBudgetSeconds);
    }
    return buffer;
}

int render(const CommandLine &cl) {
    auto loadStart = std::chrono::steady_clock::now();
    Scene scene = loadScene(cl.scenePath);
    double loadSeconds = secondsSince(loadStart);
    std::unique_ptr<Integrator> integrator = makeIntegrator(scene);
    TemporaryOutput output(cl.outputPath);
    if (cl.ascii && cl.format != ImageFormat::PPM) warn("--ascii applies only to .ppm output; ignored");

    RenderOptions options;
    options.samplesPerPixel = cl.samples;
    options.threads = cl.threads;
    options.seed = cl.seed;
    options.sampler = cl.sampler;
    options.noiseThreshold = cl.noiseThreshold;
    options.timeBudgetSeconds = cl.timeBudgetSeconds;
    bool showProgress = !cl.quiet && ::isatty(STDERR_FILENO);
    auto start = std::chrono::steady_clock::now();
    if (showProgress) {
        options.progress = [start](double fraction, uint64_t rays) {
            double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
            double eta = fraction > 0 ? elapsed * (1 - fraction) / fraction : 0;
            std::fprintf(stderr, "\r\033[Kraytracer: %5.1f%%  %s elapsed  ETA %s  %.1f Mrays/s", 100 * fraction,
                         formatDuration(elapsed).c_str(), formatDuration(eta).c_str(),
                         elapsed > 0 ? double(rays) / elapsed * 1e-6 : 0.0);
            std::fflush(stderr);
        };
    }
    RenderStatistics stats;
    RgbImage radiance;
    Rgb8Image display;
    if (cl.format == ImageFormat::PFM) radiance = rt::render(scene, *integrator, options, &stats);
    else display = rt::renderDisplay(scene, *integrator, options, &stats);
    if (showProgress) std::fprintf(stderr, "\r\033[K");
    auto writeStart = std::chrono::steady_clock::now();

    switch (cl.format) {
    case ImageFormat::PFM: writePFM(output.path(), radiance); break;
    case ImageFormat::PNG: writePNG(output.path(), display); break;
    case ImageFormat::PPM: writePPM(output.path(), display, cl.ascii); break;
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
        return render(cl);
    } catch (const InputError &e) {
        std::fprintf(stderr, "raytracer: %s\n", e.what());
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
