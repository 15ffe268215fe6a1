#include "raytracer/cli/output_file.h"

#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>

#include "raytracer/core/error.h"
#include "raytracer/image/exr.h"
#include "raytracer/render/tonemap.h"

namespace rt {

namespace fs = std::filesystem;

namespace {

// The temporary output, removed if the process is interrupted so no partial
// file is left behind.
char gTemporaryPath[4096] = {0};
std::atomic<bool> gStopRequested{false};
volatile std::sig_atomic_t gStopSignal = 0;
bool gDeferSignals = false;

extern "C" void removeTemporaryAndExit(int signal) {
    if (gTemporaryPath[0]) ::unlink(gTemporaryPath);
    // write() is safe in a signal handler; the message names the signal.
    static const char interrupted[] = "raytracer: interrupted (SIGINT); no output written\n";
    static const char terminated[] = "raytracer: terminated (SIGTERM: cancelled, or an MPI rank failed); no output written\n";
    if (signal == SIGINT) (void)!::write(STDERR_FILENO, interrupted, sizeof(interrupted) - 1);
    else (void)!::write(STDERR_FILENO, terminated, sizeof(terminated) - 1);
    ::_exit(128 + signal);
}

extern "C" void requestStop(int signal) {
    gStopSignal = signal;
    gStopRequested.store(true);
}

void installHandlers() {
    auto handler = gDeferSignals ? requestStop : removeTemporaryAndExit;
    std::signal(SIGINT, handler);
    std::signal(SIGTERM, handler);
}

// The value of "key=value" in a settings string, or "".
std::string settingValue(const std::string &settings, const std::string &key) {
    const std::string needle = key + "=";
    size_t at = 0;
    while ((at = settings.find(needle, at)) != std::string::npos) {
        if (at == 0 || settings[at - 1] == ' ') {
            size_t end = settings.find(' ', at);
            return settings.substr(at + needle.size(), end == std::string::npos ? std::string::npos
                                                                                 : end - at - needle.size());
        }
        at += needle.size();
    }
    return "";
}

}  // namespace

TemporaryOutput::TemporaryOutput(const std::string &output) : output_(output) {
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
    installHandlers();
}

TemporaryOutput::~TemporaryOutput() {
    if (!committed_) std::remove(path_.c_str());
    gTemporaryPath[0] = 0;
}

void TemporaryOutput::commit() {
    // mkstemp makes the file 0600; give it the usual permissions.
    mode_t mask = ::umask(0);
    ::umask(mask);
    std::error_code ec;
    fs::permissions(path_, fs::perms(0666 & ~mask), ec);
    if (std::rename(path_.c_str(), output_.c_str()) != 0)
        throw InputError(output_ + ": cannot write output (" + std::strerror(errno) + ")");
    committed_ = true;
}

const std::atomic<bool> *deferStopSignals() {
    gDeferSignals = true;
    installHandlers();
    return &gStopRequested;
}

int stopSignal() { return int(gStopSignal); }

void writeImageFile(const std::string &path, ImageFormat format, const RgbImage &radiance,
                    const FilmDisplay &display, const CommandLine &cl,
                    const std::map<std::string, std::string> &attributes) {
    if (format == ImageFormat::PFM) return writePFM(path, radiance);
    if (format == ImageFormat::EXR) return writeEXR(path, radiance, cl.exrFloat, attributes);
    RenderSettings settings;
    settings.exposure = Float(display.exposure);
    settings.gamma = Float(display.gamma);
    settings.toneMapping = ToneMapping(display.toneMapping);
    settings.srgb = display.srgb;
    Rgb8Image image = toDisplayImage(radiance, settings, display.toneMapped);
    if (format == ImageFormat::PNG) writePNG(path, image);
    else writePPM(path, image, cl.ascii);
}

std::map<std::string, std::string> exrAttributes(const FilmIdentity &identity) {
    // No wall-clock time: the file is byte for byte the same however the
    // render was split, stopped or resumed (the time is on the summary line).
    return {{"spp", settingValue(identity.settings, "spp")},
            {"seed", settingValue(identity.settings, "seed")},
            {"scene", identity.sceneName},
            {"raytracer:settings", identity.settings},
            {"software", "raytracer " + identity.version}};
}

}  // namespace rt
