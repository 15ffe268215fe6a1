// Renders that leave one process: farm parts (--part), checkpoints
// (--checkpoint), `raytracer merge`, and the pieces MPI shares with them.
// All of them go through a Film (image/film.h), so however a render is
// split, stopped or resumed its output has the bytes of the one-process
// render.
#pragma once

#include <string>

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

// A render with --part and/or --checkpoint, into `output`. Returns the exit
// status (128 + signal when stopped by SIGINT/SIGTERM after saving).
int renderThroughFilm(const CommandLine &cl, const Scene &scene, const Integrator &integrator,
                      TemporaryOutput &output);

// `raytracer merge`.
int mergeParts(const CommandLine &cl);

// The summary line's "64 spp" part (adaptive: mean and most; timed: passes).
std::string describeSamples(const CommandLine &cl, const RenderStatistics &stats);

}  // namespace rt
