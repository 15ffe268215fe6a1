#include "fuzz_support.h"

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include "raytracer/core/error.h"
#include "raytracer/core/input_file.h"

namespace rt_fuzz {

namespace {
std::string gFolder;

bool insidePrivateFolder(const std::string &path) {
    std::error_code ec;
    std::string absolute = std::filesystem::weakly_canonical(path, ec).string();
    return !ec && absolute.rfind(gFolder, 0) == 0;
}

// Warnings are part of what is fuzzed, not output worth reading.
void ignoreWarning(const std::string &) {}
}  // namespace

const std::string &privateFolder() {
    if (gFolder.empty()) {
        const char *base = std::getenv("TMPDIR");
        std::string pattern = std::string(base && *base ? base : "/tmp") + "/rt-fuzz-XXXXXX";
        if (!::mkdtemp(pattern.data())) std::abort();
        gFolder = std::filesystem::weakly_canonical(pattern).string() + "/";
        rt::setInputFileFilter(insidePrivateFolder);
        rt::setWarningSink(ignoreWarning);
        std::atexit([]() {
            std::error_code ec;
            std::filesystem::remove_all(gFolder, ec);
        });
    }
    return gFolder;
}

std::string writeFile(const std::string &name, const uint8_t *data, size_t size) {
    std::string path = privateFolder() + name;
    std::FILE *file = std::fopen(path.c_str(), "wb");
    if (!file) std::abort();
    if (size && std::fwrite(data, 1, size, file) != size) std::abort();
    std::fclose(file);
    return path;
}

}  // namespace rt_fuzz
