// What every reader checks before it opens a file a user named (a scene, a
// mesh, an MTL, a texture, a part): that it exists and is a regular file,
// never a device or FIFO (a texture named /dev/zero would be read forever),
// and that the input-file filter allows it. The fuzzing harnesses set a
// filter that refuses every file they did not write themselves.
#pragma once

#include <string>

namespace rt {

// Throws InputError("PATH: reason") unless `path` may be read.
void checkInputFile(const std::string &path);

// `allow` decides for every file checkInputFile sees; nullptr: all files.
using InputFileFilter = bool (*)(const std::string &path);
void setInputFileFilter(InputFileFilter allow);

}  // namespace rt
