// Renders that leave one process: farm parts (--part), checkpoints
// (--checkpoint), `raytracer merge`, and the pieces MPI shares with them.
// All of them go through a Film (image/film.h), so however a render is
// split, stopped or resumed its output has the bytes of the one-process
// render.
#pragma once

#include <atomic>
#include <condition_variable>
#include <functional>
#include <mutex>
#include <string>
#include <thread>

#include "raytracer/cli/options.h"
#include "raytracer/cli/output_file.h"
#include "raytracer/image/film_file.h"
#include "raytracer/render/integrator.h"
#include "raytracer/render/renderer.h"

namespace rt {

// What makes two renders' pixels the same: the contents of every file the
// scene was read from, and every setting that decides a pixel.
FilmIdentity makeFilmIdentity(const Scene &scene, const CommandLine &cl);
FilmDisplay makeFilmDisplay(const Scene &scene, const Integrator &integrator);

// The render options of the command line (threads, seed, sampler...).
RenderOptions makeRenderOptions(const CommandLine &cl);

// The progress line on stderr when it is a terminal and not --quiet;
// returns whether it was attached (the caller then clears the line).
bool attachProgress(const CommandLine &cl, RenderOptions *options);

// Refuses, naming the scene's camera, an image whose buffers for this
// command line (film, accumulators, output encoding) would not fit in
// memoryLimit(); `holdsFilm` for a process that keeps the whole image's
// film (parts, checkpoints, MPI rank 0). Estimates only what must exist.
void checkRenderMemory(const CommandLine &cl, const Scene &scene, bool holdsFilm);

// A render with --part and/or --checkpoint, into `output`. Returns the exit
// status (128 + signal when stopped by SIGINT/SIGTERM after saving).
int renderThroughFilm(const CommandLine &cl, const Scene &scene, const Integrator &integrator,
                      TemporaryOutput &output);

// The checkpoint to resume from: FILE if it is whole, else FILE.prev (with a
// warning); false when neither exists. A checkpoint of another render is an
// error: the user decides what to throw away.
bool loadCheckpoint(const std::string &path, const FilmIdentity &identity, FilmFile *out);
// Writes FILE.next, keeps FILE as FILE.prev (a hard link, so FILE never goes
// missing) and renames FILE.next over FILE: a kill at any moment leaves a
// whole FILE.
void saveCheckpoint(const std::string &path, const FilmFile &file);
void removeCheckpoint(const std::string &path);

// Saves snapshot() to `path` every `seconds` from a thread of its own until
// destroyed or `stop` is set; a failed save warns once and the render goes on.
class CheckpointSaver {
public:
    CheckpointSaver(const std::string &path, double seconds, const std::atomic<bool> *stop,
                    std::function<FilmFile()> snapshot);
    ~CheckpointSaver();

private:
    std::mutex mutex_;
    std::condition_variable wake_;
    bool finished_ = false;
    std::thread thread_;
};

// `raytracer merge`.
int mergeParts(const CommandLine &cl);

// The summary line's "64 spp" part (adaptive: mean and most; timed: passes).
std::string describeSamples(const CommandLine &cl, const RenderStatistics &stats);

}  // namespace rt
