#include "raytracer/cli/film_render.h"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstring>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <thread>

#include "raytracer/core/error.h"
#include "raytracer/core/memory.h"

namespace rt {

namespace fs = std::filesystem;

namespace {

double secondsSince(std::chrono::steady_clock::time_point start) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

// FILE, and FILE.prev: the checkpoint before it, kept until the new one is
// whole, for a FILE damaged after its rename (a disk, not a kill).
std::string previousCheckpoint(const std::string &path) { return path + ".prev"; }
std::string nextCheckpointFile(const std::string &path) { return path + ".next"; }

}  // namespace

bool loadCheckpoint(const std::string &path, const FilmIdentity &identity, FilmFile *out) {
    std::error_code ec;
    std::string firstError;
    for (const std::string &candidate : {path, previousCheckpoint(path)}) {
        if (!fs::exists(candidate, ec)) continue;
        try {
            FilmFile file = readFilmFile(candidate);
            if (file.kind != FilmFile::Kind::Checkpoint)
                throw InputError(candidate + ": is a farm part, not a checkpoint");
            std::string difference = file.identity.difference(identity);
            if (!difference.empty())
                throw InputError(candidate + ": checkpoint of another render (" + difference +
                                 "); delete it or choose another --checkpoint file");
            if (!firstError.empty()) {
                // The damaged one goes, so the next save cannot make it the
                // "previous" one in place of this good one.
                fs::remove(path, ec);
                warn(firstError + "; resuming from the previous checkpoint " + candidate + " (the damaged one is removed)");
            }
            *out = std::move(file);
            return true;
        } catch (const InputError &e) {
            if (!firstError.empty()) throw InputError(firstError + ", and " + e.what());
            firstError = e.what();
        }
    }
    if (!firstError.empty()) throw InputError(firstError + "; delete it to start the render over");
    return false;
}

// Writes the checkpoint: FILE.next whole and on disk first; FILE becomes
// FILE.prev through a hard link (so FILE never goes missing), then FILE.next
// is renamed over FILE. A kill at any moment leaves a whole FILE.
void saveCheckpoint(const std::string &path, const FilmFile &file) {
    const std::string next = nextCheckpointFile(path), previous = previousCheckpoint(path);
    writeFilmFile(next, file);
    const std::string link = previous + ".link";
    ::unlink(link.c_str());
    if (::link(path.c_str(), link.c_str()) == 0) std::rename(link.c_str(), previous.c_str());
    if (std::rename(next.c_str(), path.c_str()) != 0)
        throw InputError(path + ": cannot write checkpoint (" + std::strerror(errno) + ")");
}

void removeCheckpoint(const std::string &path) {
    std::error_code ec;
    for (const std::string &p : {path, previousCheckpoint(path), nextCheckpointFile(path), previousCheckpoint(path) + ".link"})
        fs::remove(p, ec);
}

CheckpointSaver::CheckpointSaver(const std::string &path, double seconds, const std::atomic<bool> *stop,
                                 std::function<FilmFile()> snapshot)
    : thread_([this, path, seconds, stop, snapshot]() {
          auto last = std::chrono::steady_clock::now();
          std::unique_lock<std::mutex> lock(mutex_);
          std::string error;
          for (;;) {
              auto due = last + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                    std::chrono::duration<double>(seconds));
              // Wakes every 50 ms too: a signal handler cannot notify.
              wake_.wait_until(lock, std::min(due, std::chrono::steady_clock::now() + std::chrono::milliseconds(50)));
              if (finished_ || (stop && stop->load())) return;
              if (std::chrono::steady_clock::now() < due) continue;
              lock.unlock();
              try {
                  saveCheckpoint(path, snapshot());
              } catch (const InputError &e) {
                  if (error.empty()) warn(std::string(e.what()) + "; the render goes on without checkpoints");
                  error = e.what();
              }
              last = std::chrono::steady_clock::now();
              lock.lock();
          }
      }) {}

CheckpointSaver::~CheckpointSaver() {
    {
        std::lock_guard<std::mutex> lock(mutex_);
        finished_ = true;
    }
    wake_.notify_all();
    thread_.join();
}

namespace {

std::string formatDuration(double seconds) {
    char buffer[32];
    if (seconds < 60) std::snprintf(buffer, sizeof(buffer), "%.1fs", seconds);
    else std::snprintf(buffer, sizeof(buffer), "%dm%02ds", int(seconds) / 60, int(seconds) % 60);
    return buffer;
}

// The raytracer's version and what else decides a pixel's bits: Float's
// precision, the compiler, and whether this CPU has FMA (glibc picks FMA
// versions of exp, log, pow and sin at run time, whose last bits differ).
// Parts from machines that differ here do not merge.
std::string buildFingerprint() {
    std::string fingerprint = std::string(RAYTRACER_VERSION) + " (" + (sizeof(Float) == 8 ? "double" : "float");
#if defined(__clang__)
    fingerprint += ", clang " + std::string(__clang_version__);
#elif defined(__GNUC__)
    fingerprint += ", gcc " + std::string(__VERSION__);
#endif
#if defined(__x86_64__) || defined(__i386__)
    if (__builtin_cpu_supports("fma")) fingerprint += ", fma";
#endif
    return fingerprint + ")";
}

}  // namespace

bool attachProgress(const CommandLine &cl, RenderOptions *options) {
    if (cl.quiet || !::isatty(STDERR_FILENO)) return false;
    const auto start = std::chrono::steady_clock::now();
    options->progress = [start](double fraction, uint64_t rays) {
        double elapsed = secondsSince(start);
        double eta = fraction > 0 ? elapsed * (1 - fraction) / fraction : 0;
        std::fprintf(stderr, "\r\033[Kraytracer: %5.1f%%  %s elapsed  ETA %s  %.1f Mrays/s", 100 * fraction,
                     formatDuration(elapsed).c_str(), formatDuration(eta).c_str(),
                     elapsed > 0 ? double(rays) / elapsed * 1e-6 : 0.0);
        std::fflush(stderr);
    };
    return true;
}

FilmIdentity makeFilmIdentity(const Scene &scene, const CommandLine &cl) {
    FilmIdentity identity;
    identity.sceneName = fs::path(cl.scenePath).filename().string();
    uint64_t hash = fnv1a64("raytracer scene", 15);
    for (const std::string &file : scene.sourceFiles) {
        std::ifstream in(file, std::ios::binary);
        std::vector<char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
        uint64_t size = bytes.size();
        hash = fnv1a64(&size, sizeof(size), hash);
        hash = fnv1a64(bytes.data(), bytes.size(), hash);
    }
    identity.sceneHash = hex64(hash);
    SamplerKind sampler = cl.sampler;
    if (sampler == SamplerKind::Automatic)
        sampler = scene.settings.mode == RenderMode::PathTracing ? SamplerKind::ZSobol : SamplerKind::Stratified;
    char settings[256];
    std::snprintf(settings, sizeof(settings), "spp=%d seed=%llu sampler=%s noise-threshold=%.17g size=%dx%d tile=%d",
                  cl.samples, static_cast<unsigned long long>(cl.seed),
                  sampler == SamplerKind::ZSobol ? "zsobol" : "stratified", cl.noiseThreshold, scene.camera.width(),
                  scene.camera.height(), RenderOptions().tileSize);
    identity.settings = settings;
    identity.version = buildFingerprint();
    return identity;
}

FilmDisplay makeFilmDisplay(const Scene &scene, const Integrator &integrator) {
    FilmDisplay display;
    display.exposure = double(scene.settings.exposure);
    display.gamma = double(scene.settings.gamma);
    display.toneMapping = int(scene.settings.toneMapping);
    display.srgb = scene.settings.srgb;
    display.toneMapped = integrator.toneMapped();
    return display;
}

RenderOptions makeRenderOptions(const CommandLine &cl) {
    RenderOptions options;
    options.samplesPerPixel = cl.samples;
    options.threads = cl.threads;
    options.seed = cl.seed;
    options.sampler = cl.sampler;
    options.noiseThreshold = cl.noiseThreshold;
    options.timeBudgetSeconds = cl.timeBudgetSeconds;
    return options;
}

void checkRenderMemory(const CommandLine &cl, const Scene &scene, bool holdsFilm) {
    const uint64_t pixels = uint64_t(scene.camera.width()) * uint64_t(scene.camera.height());
    // Bytes per pixel of what the output needs at the end: the image and
    // its encoding (PFM and EXR keep float RGB and build the file in memory;
    // stb's PNG encoder filters and compresses a copy of the 8-bit image).
    uint64_t perPixel = 0;
    const char *format = "";
    switch (cl.format) {
    case ImageFormat::PPM: perPixel = 3, format = ".ppm"; break;
    case ImageFormat::PNG: perPixel = 3 + 3 + 3, format = ".png"; break;
    case ImageFormat::PFM: perPixel = 12 + 12, format = ".pfm"; break;
    case ImageFormat::EXR: perPixel = 12 + (cl.exrFloat ? 12 : 6), format = ".exr"; break;
    }
    // A film: mean RGB and a sample count per pixel, and as much again for
    // the partial file or checkpoint written from it.
    if (holdsFilm) perPixel += 2 * (12 + 4);
    // A time budget keeps every pixel's accumulators from pass to pass.
    if (cl.timeBudgetSeconds > 0) perPixel += renderAccumulatorBytesPerPixel();
    checkMemory(cl.scenePath + ": camera: a " + std::to_string(scene.camera.width()) + "x" +
                    std::to_string(scene.camera.height()) + " image rendered to " + format,
                pixels * perPixel);
}

int renderThroughFilm(const CommandLine &cl, const Scene &scene, const Integrator &integrator,
                      TemporaryOutput &output) {
    RenderOptions options = makeRenderOptions(cl);
    const FilmIdentity identity = makeFilmIdentity(scene, cl);
    const FilmDisplay display = makeFilmDisplay(scene, integrator);
    const TileGrid grid(scene.camera.width(), scene.camera.height(), options.tileSize);
    if (cl.parts > grid.tileCount())
        throw InputError("--part " + std::to_string(cl.part) + "/" + std::to_string(cl.parts) + ": the image has only " +
                         std::to_string(grid.tileCount()) + " tiles of " + std::to_string(grid.tileSize()) +
                         " pixels; use at most that many parts");

    // The checkpoint of a part is the checkpoint of that part only.
    FilmFile state;
    state.kind = FilmFile::Kind::Checkpoint;
    state.identity = identity;
    if (cl.parts > 0) state.identity.settings += " part=" + std::to_string(cl.part) + "/" + std::to_string(cl.parts);
    state.display = display;
    state.part = cl.part;
    state.parts = cl.parts;
    state.film = Film(grid);
    const bool checkpointing = !cl.checkpointPath.empty();
    bool resumed = false;
    if (checkpointing) {
        options.cancel = deferStopSignals();
        FilmFile saved;
        if (loadCheckpoint(cl.checkpointPath, state.identity, &saved)) {
            if (saved.film.width() != grid.width() || saved.film.height() != grid.height() ||
                saved.film.grid().tileSize() != grid.tileSize())
                throw InputError(cl.checkpointPath + ": checkpoint of another image size; delete it");
            state.film = std::move(saved.film);
            state.rays = saved.rays;
            state.badSamples = saved.badSamples;
            state.seconds = saved.seconds;
            resumed = true;
        }
    }

    std::vector<int> todo;
    int inScope = 0;
    int64_t scopePixels = 0;
    for (int t = 0; t < grid.tileCount(); ++t) {
        if (cl.parts > 0 && !tileInPart(t, cl.part, cl.parts)) continue;
        ++inScope;
        scopePixels += grid.tile(t).pixelCount();
        if (!state.film.hasTile(t)) todo.push_back(t);
    }
    const int doneBefore = inScope - int(todo.size());
    if (resumed && !cl.quiet)
        std::fprintf(stderr, "raytracer: resuming from %s: %d of %d tiles already rendered\n",
                     cl.checkpointPath.c_str(), doneBefore, inScope);

    std::atomic<size_t> nextIndex{0};
    options.nextTile = [&]() {
        size_t i = nextIndex.fetch_add(1, std::memory_order_relaxed);
        return i < todo.size() ? todo[i] : -1;
    };
    options.tileTotal = inScope;
    options.tilesDoneBefore = doneBefore;

    std::mutex filmMutex;
    const TileSink sink = [&](int index, const TileBounds &, const float *rgb, const uint32_t *samples) {
        std::lock_guard<std::mutex> lock(filmMutex);
        state.film.setTile(index, rgb, samples);
    };
    const auto start = std::chrono::steady_clock::now();
    auto snapshot = [&]() {
        FilmFile copy;
        {
            std::lock_guard<std::mutex> lock(filmMutex);
            copy = state;
        }
        copy.seconds = state.seconds + secondsSince(start);
        return copy;
    };

    std::unique_ptr<CheckpointSaver> saver;
    if (checkpointing)
        saver = std::make_unique<CheckpointSaver>(cl.checkpointPath, cl.checkpointSeconds, options.cancel, snapshot);
    const bool showProgress = attachProgress(cl, &options);
    RenderStatistics stats;
    renderTiles(scene, integrator, options, sink, &stats);
    saver.reset();
    if (showProgress) std::fprintf(stderr, "\r\033[K");
    state.rays += stats.rays;
    state.badSamples += stats.badSamples;
    // The summary counts the checkpoint's samples too.
    stats.meanSamplesPerPixel = double(state.film.totalSamples()) / double(std::max<int64_t>(scopePixels, 1));

    if (checkpointing && options.cancel->load()) {
        FilmFile last = snapshot();
        saveCheckpoint(cl.checkpointPath, last);
        if (!cl.quiet)
            std::fprintf(stderr, "raytracer: stopped by signal %d; %d of %d tiles saved in %s (run the same command to resume)\n",
                         stopSignal(), last.film.finishedTiles(), inScope, cl.checkpointPath.c_str());
        return 128 + stopSignal();
    }

    if (cl.parts > 0) {
        FilmFile part = state;
        part.kind = FilmFile::Kind::Part;
        part.identity = identity;
        part.seconds = state.seconds + secondsSince(start);
        writeFilmFile(output.path(), part);
    } else {
        writeImageFile(output.path(), cl.format, state.film.image(), display, cl,
                       exrAttributes(identity, cl, state.seconds + secondsSince(start)));
    }
    output.commit();
    if (checkpointing) removeCheckpoint(cl.checkpointPath);
    if (!cl.quiet) {
        const double seconds = secondsSince(start);
        std::string what = cl.parts > 0 ? "part " + std::to_string(cl.part) + "/" + std::to_string(cl.parts) + ", " : "";
        std::fprintf(stderr, "raytracer: wrote %s: %s%dx%d, %s, %d tiles%s, %d threads, %.2f s, %.1f Mrays/s, %llu NaN/Inf samples dropped\n",
                     cl.outputPath.c_str(), what.c_str(), grid.width(), grid.height(),
                     describeSamples(cl, stats).c_str(), inScope,
                     resumed ? (" (" + std::to_string(doneBefore) + " from the checkpoint)").c_str() : "",
                     stats.threads, seconds, stats.seconds > 0 ? double(stats.rays) / stats.seconds * 1e-6 : 0.0,
                     static_cast<unsigned long long>(state.badSamples));
    }
    return 0;
}

int mergeParts(const CommandLine &cl) {
    std::vector<FilmFile> parts;
    std::vector<std::string> paths;
    for (const std::string &path : cl.mergeInputs) {
        FilmFile f = readFilmFile(path);
        if (f.kind != FilmFile::Kind::Part)
            throw InputError(path + ": is a checkpoint, not a part (merge takes the files written with --part)");
        if (!parts.empty()) {
            const FilmFile &first = parts.front();
            std::string difference = f.identity.difference(first.identity);
            if (!difference.empty())
                throw InputError(path + ": part " + std::to_string(f.part) + "/" + std::to_string(f.parts) +
                                 " is from another render than " + paths.front() + " (" + difference + ")");
            if (f.parts != first.parts)
                throw InputError(path + ": part " + std::to_string(f.part) + "/" + std::to_string(f.parts) +
                                 " is from a split into " + std::to_string(f.parts) + " parts, " + paths.front() +
                                 " from one into " + std::to_string(first.parts));
            if (f.film.width() != first.film.width() || f.film.height() != first.film.height() ||
                f.film.grid().tileSize() != first.film.grid().tileSize())
                throw InputError(path + ": corrupted: its image size differs from " + paths.front() + "'s");
        }
        for (size_t i = 0; i < parts.size(); ++i)
            if (parts[i].part == f.part)
                throw InputError(path + ": part " + std::to_string(f.part) + "/" + std::to_string(f.parts) +
                                 " is given twice (also " + paths[i] + ")");
        // A part holds exactly its own tiles.
        for (int t = 0; t < f.film.grid().tileCount(); ++t)
            if (f.film.hasTile(t) != tileInPart(t, f.part, f.parts))
                throw InputError(path + ": part " + std::to_string(f.part) + "/" + std::to_string(f.parts) +
                                 (f.film.hasTile(t) ? " holds a tile of another part" : " is incomplete") +
                                 " (tile " + std::to_string(t) + ")");
        parts.push_back(std::move(f));
        paths.push_back(path);
    }
    const int n = parts.front().parts;
    std::string missing;
    int missingCount = 0;
    for (int k = 1; k <= n; ++k) {
        bool found = false;
        for (const FilmFile &f : parts) found = found || f.part == k;
        if (found) continue;
        if (++missingCount <= 8) missing += (missing.empty() ? "" : ", ") + std::to_string(k) + "/" + std::to_string(n);
    }
    if (missingCount > 0)
        throw InputError("merge: missing part" + std::string(missingCount > 1 ? "s " : " ") + missing +
                         (missingCount > 8 ? " and " + std::to_string(missingCount - 8) + " more" : "") + " of " +
                         parts.front().identity.sceneName + " (" + std::to_string(parts.size()) + " of " +
                         std::to_string(n) + " given)");

    // Part 1's name and display settings, whatever the order given (parts
    // may come from identical scenes under other names).
    std::sort(parts.begin(), parts.end(), [](const FilmFile &a, const FilmFile &b) { return a.part < b.part; });
    Film film(parts.front().film.grid());
    uint64_t rays = 0, bad = 0;
    double seconds = 0;
    for (const FilmFile &f : parts) {
        film.merge(f.film);
        rays += f.rays;
        bad += f.badSamples;
        seconds += f.seconds;
    }
    TemporaryOutput output(cl.outputPath);
    writeImageFile(output.path(), cl.format, film.image(), parts.front().display, cl,
                   exrAttributes(parts.front().identity, cl, seconds));
    output.commit();
    if (!cl.quiet)
        std::fprintf(stderr, "raytracer: merged %d parts of %s into %s: %dx%d, %s, %.1f s of rendering, %llu rays, %llu NaN/Inf samples dropped\n",
                     n, parts.front().identity.sceneName.c_str(), cl.outputPath.c_str(), film.width(), film.height(),
                     parts.front().identity.settings.c_str(), seconds, static_cast<unsigned long long>(rays),
                     static_cast<unsigned long long>(bad));
    return 0;
}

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

}  // namespace rt
