#include "raytracer/core/memory.h"

#include <sys/resource.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>

#include "raytracer/core/error.h"

namespace rt {

namespace {

// A limit file holds a byte count, or "max" (cgroup v2) for none.
bool readLimitFile(const char *path, uint64_t *bytes) {
    std::ifstream in(path);
    std::string text;
    if (!(in >> text) || text == "max") return false;
    try {
        size_t used = 0;
        unsigned long long value = std::stoull(text, &used);
        if (used != text.size()) return false;
        *bytes = value;
        return true;
    } catch (const std::exception &) {
        return false;
    }
}

// The process's address space now (VmSize) and its data segment, in bytes.
void currentUsage(uint64_t *virtualBytes, uint64_t *dataBytes) {
    *virtualBytes = *dataBytes = 0;
    std::ifstream statm("/proc/self/statm");
    uint64_t size = 0, resident = 0, shared = 0, text = 0, library = 0, data = 0;
    if (statm >> size >> resident >> shared >> text >> library >> data) {
        const uint64_t page = uint64_t(sysconf(_SC_PAGESIZE));
        *virtualBytes = size * page;
        *dataBytes = data * page;
    }
}

void tighten(MemoryLimit *limit, uint64_t bytes, const std::string &source) {
    if (bytes < limit->bytes) {
        limit->bytes = bytes;
        limit->source = source;
    }
}

}  // namespace

std::string formatBytes(uint64_t bytes) {
    static const char *const units[] = {"KiB", "MiB", "GiB", "TiB"};
    if (bytes < 1024) return std::to_string(bytes) + " bytes";
    double value = double(bytes) / 1024;
    int unit = 0;
    while (value >= 1024 && unit < 3) {
        value /= 1024;
        ++unit;
    }
    char text[32];
    std::snprintf(text, sizeof(text), value < 10 ? "%.1f %s" : "%.0f %s", value, units[unit]);
    return text;
}

MemoryLimit memoryLimit() {
    MemoryLimit limit;
    long pages = sysconf(_SC_PHYS_PAGES), pageSize = sysconf(_SC_PAGESIZE);
    if (pages > 0 && pageSize > 0) {
        uint64_t physical = uint64_t(pages) * uint64_t(pageSize);
        tighten(&limit, physical, "this machine's " + formatBytes(physical) + " of memory");
    }
    uint64_t cgroup = 0;
    if (readLimitFile("/sys/fs/cgroup/memory.max", &cgroup) ||
        readLimitFile("/sys/fs/cgroup/memory/memory.limit_in_bytes", &cgroup))
        tighten(&limit, cgroup, "the " + formatBytes(cgroup) + " memory limit of this process's cgroup");
    uint64_t virtualBytes = 0, dataBytes = 0;
    currentUsage(&virtualBytes, &dataBytes);
    struct rlimit r;
    if (getrlimit(RLIMIT_AS, &r) == 0 && r.rlim_cur != RLIM_INFINITY) {
        uint64_t left = uint64_t(r.rlim_cur) > virtualBytes ? uint64_t(r.rlim_cur) - virtualBytes : 0;
        tighten(&limit, left,
                "the " + formatBytes(left) + " left by the address-space limit (ulimit -v) of " +
                    formatBytes(uint64_t(r.rlim_cur)));
    }
    if (getrlimit(RLIMIT_DATA, &r) == 0 && r.rlim_cur != RLIM_INFINITY) {
        uint64_t left = uint64_t(r.rlim_cur) > dataBytes ? uint64_t(r.rlim_cur) - dataBytes : 0;
        tighten(&limit, left,
                "the " + formatBytes(left) + " left by the data-size limit (ulimit -d) of " +
                    formatBytes(uint64_t(r.rlim_cur)));
    }
    return limit;
}

void checkMemory(const std::string &what, uint64_t bytes) {
    MemoryLimit limit = memoryLimit();
    if (bytes > limit.bytes)
        throw InputError(what + " needs about " + formatBytes(bytes) + " of memory, more than " + limit.source);
}

}  // namespace rt
