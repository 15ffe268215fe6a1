// How much memory this process may still allocate, for refusing a size that
// cannot fit (a film, a texture) with one clear line before allocating it,
// instead of failing halfway with std::bad_alloc or being killed.
#pragma once

#include <cstdint>
#include <string>

namespace rt {

struct MemoryLimit {
    uint64_t bytes = UINT64_MAX;  // what may still be allocated; UINT64_MAX: no limit found
    std::string source;           // what sets it: "this machine's 23.5 GiB of memory", ...
};

// The tightest of: physical memory, the cgroup's memory limit (v2
// memory.max or v1 memory.limit_in_bytes), and the address-space and data
// limits (ulimit -v, -d) less what the process already uses.
MemoryLimit memoryLimit();

// "3.0 GiB", "512 MiB", "12 KiB", "100 bytes".
std::string formatBytes(uint64_t bytes);

// Throws InputError("<what> needs about N GiB of memory, more than <source>")
// when `bytes` exceeds memoryLimit(). `what` names the file and the thing
// ("scene.json: camera: a 16384x16384 image rendered to .exr").
void checkMemory(const std::string &what, uint64_t bytes);

}  // namespace rt
