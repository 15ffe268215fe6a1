// What the fuzzing harnesses share: a private folder for the files a
// harness writes, and an input-file filter that refuses every other file,
// so no input can make a reader open /dev/zero, /proc or the user's files.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

namespace rt_fuzz {

// The folder (created once, absolute, ends in '/') and the filter: only
// files inside it may be read. Call once per process.
const std::string &privateFolder();

// Writes `size` bytes to privateFolder() + name and returns the path.
std::string writeFile(const std::string &name, const uint8_t *data, size_t size);

}  // namespace rt_fuzz

// libFuzzer's entry point, defined by each harness.
extern "C" int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);
