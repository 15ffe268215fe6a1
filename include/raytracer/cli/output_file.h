// Writing what the program produces without ever leaving a partial file:
// everything goes to a temporary beside the target and is renamed over it
// once whole; an interrupted process removes its temporary.
#pragma once

#include <atomic>
#include <map>
#include <string>

#include "raytracer/cli/options.h"
#include "raytracer/image/film_file.h"
#include "raytracer/image/image.h"

namespace rt {

// A file beside the output (same folder, so the final rename is atomic),
// removed by the destructor unless committed, and by SIGINT/SIGTERM (the
// process then exits at once with 128 + signal) unless signals are deferred.
class TemporaryOutput {
public:
    explicit TemporaryOutput(const std::string &output);
    ~TemporaryOutput();
    TemporaryOutput(const TemporaryOutput &) = delete;
    TemporaryOutput &operator=(const TemporaryOutput &) = delete;
    const std::string &path() const { return path_; }
    void commit();

private:
    std::string output_;
    std::string path_;
    bool committed_ = false;
};

// For renders that save their work first: SIGINT/SIGTERM then only set the
// flag returned (and the signal number, stopSignal()); the caller saves,
// removes the temporary output (TemporaryOutput's destructor) and exits.
const std::atomic<bool> *deferStopSignals();
int stopSignal();

// The image file of `format` from linear radiance: PPM/PNG through the
// display mapping, PFM as is, EXR half or float with `attributes` in its
// header.
void writeImageFile(const std::string &path, ImageFormat format, const RgbImage &radiance,
                    const FilmDisplay &display, const CommandLine &cl,
                    const std::map<std::string, std::string> &attributes);

// The EXR header attributes of a render: spp, seed, scene name, renderer.
std::map<std::string, std::string> exrAttributes(const FilmIdentity &identity);

}  // namespace rt
