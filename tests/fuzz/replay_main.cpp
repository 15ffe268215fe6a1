// A main() for the fuzzing harnesses without libFuzzer: runs every file
// named (or in the folders named) once through LLVMFuzzerTestOneInput, so
// the committed corpora and every crash found become regression tests in
// the ordinary build. A crash or sanitizer report fails the test, and so
// does an input that makes the process's peak resident memory pass
// kMaxResidentBytes: the fuzzer's hangs were mostly gigabytes allocated and
// filled for a header's promise (a timeout there; here, deterministic).
#include <sys/resource.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "fuzz_support.h"

namespace {
constexpr long kMaxResidentBytes = 768L << 20;

long peakResidentBytes() {
    struct rusage usage;
    getrusage(RUSAGE_SELF, &usage);
    return usage.ru_maxrss * 1024L;  // kilobytes on Linux
}
}  // namespace

int main(int argc, char **argv) {
    namespace fs = std::filesystem;
    std::vector<fs::path> inputs;
    for (int i = 1; i < argc; ++i) {
        if (fs::is_directory(argv[i])) {
            for (const auto &entry : fs::recursive_directory_iterator(argv[i]))
                if (entry.is_regular_file()) inputs.push_back(entry.path());
        } else {
            inputs.push_back(argv[i]);
        }
    }
    std::sort(inputs.begin(), inputs.end());
    for (const fs::path &input : inputs) {
        std::ifstream in(input, std::ios::binary);
        std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
        LLVMFuzzerTestOneInput(reinterpret_cast<const uint8_t *>(bytes.data()), bytes.size());
        if (peakResidentBytes() > kMaxResidentBytes) {
            std::fprintf(stderr, "%s: peak resident memory %ld MiB, more than %ld MiB\n", input.c_str(),
                         peakResidentBytes() >> 20, kMaxResidentBytes >> 20);
            return 1;
        }
    }
    std::printf("%zu inputs replayed without a crash\n", inputs.size());
    return inputs.empty() ? 1 : 0;
}
