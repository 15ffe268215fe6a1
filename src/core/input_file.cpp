#include "raytracer/core/input_file.h"

#include <filesystem>

#include "raytracer/core/error.h"

namespace rt {

namespace {
InputFileFilter gFilter = nullptr;
}  // namespace

void setInputFileFilter(InputFileFilter allow) { gFilter = allow; }

void checkInputFile(const std::string &path) {
    namespace fs = std::filesystem;
    if (gFilter && !gFilter(path)) throw InputError(path + ": reading this file is not allowed here");
    std::error_code ec;
    fs::file_status status = fs::status(path, ec);
    if (!fs::exists(status)) throw InputError(path + ": cannot open: no such file");
    if (fs::is_directory(status)) throw InputError(path + ": cannot open: it is a directory");
    if (!fs::is_regular_file(status))
        throw InputError(path + ": is not a regular file (a device, FIFO or socket cannot be read as input)");
}

}  // namespace rt
