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
// made only when path() is first asked for (when the output is written),
// removed by the destructor unless committed, and by any terminating signal
// (the process then exits at once with 128 + signal) unless signals are
// deferred. The constructor checks that the folder exists and is writable.
// A symlinked output is written through: the link stays, its target is
// replaced. A device or pipe (`isDevice`) is written in place.
class TemporaryOutput {
public:
    explicit TemporaryOutput(const std::string &output, bool isDevice = false);
    ~TemporaryOutput();
    TemporaryOutput(const TemporaryOutput &) = delete;
    TemporaryOutput &operator=(const TemporaryOutput &) = delete;
    const std::string &path();
    void commit();

private:
    std::string output_;  // the file finally written (a symlink's target)
    std::string shown_;   // as the user named it, for messages
    std::string path_;
    bool isDevice_ = false;
    bool committed_ = false;
};

// For renders that save their work first: SIGINT, SIGTERM, SIGHUP and the
// other terminating signals then only set the flag returned (and the signal
// number, stopSignal()); the caller saves, removes the temporary output
// (TemporaryOutput's destructor) and exits.
const std::atomic<bool> *deferStopSignals();
int stopSignal();

// The image file of `format` from linear radiance: PPM/PNG through the
// display mapping, PFM as is, EXR half or float with `attributes` in its
// header.
void writeImageFile(const std::string &path, ImageFormat format, const RgbImage &radiance,
                    const FilmDisplay &display, const CommandLine &cl,
                    const std::map<std::string, std::string> &attributes);

// The EXR header attributes of a render: spp, seed, scene name, settings,
// renderer; with --exr-time also renderTime (seconds of rendering), which
// makes the bytes differ from run to run.
std::map<std::string, std::string> exrAttributes(const FilmIdentity &identity, const CommandLine &cl,
                                                 double renderSeconds);

}  // namespace rt
