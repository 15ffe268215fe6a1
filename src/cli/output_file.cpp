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

// Every signal that would end the process (SIGKILL and SIGSTOP cannot be
// caught; SIGSEGV and friends are bugs, not requests).
constexpr int kTerminatingSignals[] = {SIGHUP, SIGINT,  SIGQUIT, SIGPIPE, SIGTERM,   SIGUSR1,
                                       SIGUSR2, SIGALRM, SIGXCPU, SIGXFSZ, SIGVTALRM, SIGPROF};

extern "C" void removeTemporaryAndExit(int signal) {
    if (gTemporaryPath[0]) ::unlink(gTemporaryPath);
    // write() is safe in a signal handler; the message names the signal.
    char message[160] = "raytracer: stopped by signal ";
    size_t n = std::strlen(message);
    if (signal >= 10) message[n++] = char('0' + signal / 10);
    message[n++] = char('0' + signal % 10);
    const char *tail = signal == SIGTERM ? " (SIGTERM: cancelled, or an MPI rank failed); no output written\n"
                                         : "; no output written\n";
    for (const char *t = tail; *t && n + 1 < sizeof(message); ++t) message[n++] = *t;
    (void)!::write(STDERR_FILENO, message, n);
    ::_exit(128 + signal);
}

extern "C" void requestStop(int signal) {
    gStopSignal = signal;
    gStopRequested.store(true);
}

void installHandlers() {
    for (int signal : kTerminatingSignals) std::signal(signal, gDeferSignals ? requestStop : removeTemporaryAndExit);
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

TemporaryOutput::TemporaryOutput(const std::string &output, bool isDevice)
    : output_(output), shown_(output), isDevice_(isDevice) {
    installHandlers();
    if (isDevice_) return;
    std::error_code ec;
    // Write through a symlink: its target is replaced, the link stays.
    if (fs::is_symlink(output, ec)) {
        fs::path target = fs::read_symlink(output, ec);
        if (!ec && target.is_relative()) target = fs::path(output).parent_path() / target;
        if (!ec) output_ = target.lexically_normal().string();
    }
    fs::path targetPath(output_);
    fs::path folder = targetPath.parent_path();
    if (!folder.empty() && !fs::is_directory(folder, ec))
        throw InputError(shown_ + ": cannot write output: folder \"" + folder.string() + "\" does not exist");
    if (fs::is_directory(targetPath, ec)) throw InputError(shown_ + ": cannot write output: it is a directory");
    if (::access(folder.empty() ? "." : folder.c_str(), W_OK) != 0)
        throw InputError(shown_ + ": cannot write output (" + std::strerror(errno) + ")");
    std::string pattern = (folder / ("." + targetPath.filename().string() + ".tmp-XXXXXX")).string();
    if (pattern.size() >= sizeof(gTemporaryPath)) throw InputError(shown_ + ": output path is too long");
}

const std::string &TemporaryOutput::path() {
    if (isDevice_ || !path_.empty()) return isDevice_ ? output_ : path_;
    fs::path targetPath(output_);
    std::string pattern = (targetPath.parent_path() / ("." + targetPath.filename().string() + ".tmp-XXXXXX")).string();
    std::strcpy(gTemporaryPath, pattern.c_str());
    int fd = ::mkstemp(gTemporaryPath);
    if (fd < 0) {
        gTemporaryPath[0] = 0;
        throw InputError(shown_ + ": cannot write output (" + std::strerror(errno) + ")");
    }
    ::close(fd);
    path_ = gTemporaryPath;
    return path_;
}

TemporaryOutput::~TemporaryOutput() {
    if (!committed_ && !path_.empty()) std::remove(path_.c_str());
    gTemporaryPath[0] = 0;
}

void TemporaryOutput::commit() {
    if (isDevice_) {
        committed_ = true;
        return;
    }
    path();
    // mkstemp makes the file 0600; give it the usual permissions.
    mode_t mask = ::umask(0);
    ::umask(mask);
    std::error_code ec;
    fs::permissions(path_, fs::perms(0666 & ~mask), ec);
    if (std::rename(path_.c_str(), output_.c_str()) != 0)
        throw InputError(shown_ + ": cannot write output (" + std::strerror(errno) + ")");
    committed_ = true;
    gTemporaryPath[0] = 0;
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

std::map<std::string, std::string> exrAttributes(const FilmIdentity &identity, const CommandLine &cl,
                                                 double renderSeconds) {
    // No wall-clock time unless asked for: by default the file is byte for
    // byte the same however the render was split, stopped or resumed (the
    // time is on the summary line).
    std::map<std::string, std::string> attributes = {{"spp", settingValue(identity.settings, "spp")},
                                                     {"seed", settingValue(identity.settings, "seed")},
                                                     {"scene", identity.sceneName},
                                                     {"raytracer:settings", identity.settings},
                                                     {"software", "raytracer " + identity.version}};
    if (cl.exrTime) {
        char seconds[32];
        std::snprintf(seconds, sizeof(seconds), "%.3f", renderSeconds);
        attributes["renderTime"] = seconds;
    }
    return attributes;
}

}  // namespace rt
