#include "raytracer/cli/options.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <filesystem>

#include "raytracer/core/error.h"

namespace rt {

const char *usageText() {
    return "usage: raytracer SCENE.json [SAMPLES] [OUTPUT] [options]\n"
           "\n"
           "  SAMPLES        camera rays (paths) per pixel, default 1 (through the pixel centre)\n"
           "  OUTPUT         image path; .ppm (default), .png, .pfm or .exr; default: the scene's name\n"
           "\n"
           "options:\n"
           "  --threads N    worker threads (default: all hardware threads)\n"
           "  --seed S       random seed; the image depends only on scene, samples and seed\n"
           "  --sampler K    where the sample points come from: zsobol (scrambled Sobol points for\n"
           "                 every draw of a path, pixels in Morton order; the default in pathtracing\n"
           "                 mode) or stratified (jittered pixel positions, independent random\n"
           "                 numbers; the default otherwise)\n"
           "  --noise-threshold E\n"
           "                 adaptive sampling: a pixel stops (at 16, 32, 48... samples) once the\n"
           "                 estimated relative error of its mean and its neighbours' is below E;\n"
           "                 SAMPLES is then the most a pixel takes (e.g. E = 0.01)\n"
           "  --time SECONDS render whole passes while the next one fits in SECONDS; SAMPLES is the\n"
           "                 most a pixel takes (default with --time: 1048576)\n"
           "  --part K/N     render part K of N (every N-th tile from K) into OUTPUT, a partial film\n"
           "                 (.exr); `raytracer merge` joins the N parts into the final image\n"
           "  --checkpoint FILE\n"
           "                 save finished tiles to FILE (.exr) every --checkpoint-every seconds and\n"
           "                 on Ctrl-C/SIGTERM; run the same command again to resume from it\n"
           "  --checkpoint-every SECONDS  (default 60)\n"
           "  --exr-float    write .exr output as 32-bit float instead of half\n"
           "  --exr-time     also record the render time in the .exr header (renderTime); the file\n"
           "                 then differs from run to run (by default the header holds spp, seed,\n"
           "                 scene and settings only, so the same render gives the same bytes)\n"
           "  --ascii        write PPM as ASCII P3 instead of binary P6\n"
           "  --quiet        no progress or summary on stderr\n"
           "  --timings      also report the milliseconds spent loading, building the BVH, rendering and writing\n"
           "  --help         this text\n"
           "  --version      the version\n"
           "\n"
           "       raytracer merge PART.exr... -o OUTPUT [--exr-float] [--exr-time] [--ascii] [--quiet]\n"
           "\n"
           "  checks that the parts are all the parts of one render and writes OUTPUT (.ppm, .png,\n"
           "  .pfm or .exr), byte for byte the image one process would have written\n";
}

namespace {

long long parseInteger(const std::string &text, const std::string &what, long long lo, long long hi) {
    if (text.empty() || text.find_first_not_of("0123456789") != std::string::npos)
        throw InputError(what + " must be a whole number, got \"" + text + "\"");
    errno = 0;
    char *end = nullptr;
    unsigned long long v = std::strtoull(text.c_str(), &end, 10);
    if (errno == ERANGE || v < (unsigned long long)lo || v > (unsigned long long)hi)
        throw InputError(what + " must be between " + std::to_string(lo) + " and " + std::to_string(hi) +
                         ", got " + text);
    return (long long)v;
}

double parsePositiveNumber(const std::string &text, const std::string &what, bool zeroAllowed) {
    const std::string expected = what + " must be a " + (zeroAllowed ? "number >= 0" : "number > 0");
    errno = 0;
    char *end = nullptr;
    double v = text.empty() ? 0 : std::strtod(text.c_str(), &end);
    if (text.empty() || end != text.c_str() + text.size() || errno == ERANGE || !std::isfinite(v))
        throw InputError(expected + ", got \"" + text + "\"");
    if (v < 0 || (v == 0 && !zeroAllowed)) throw InputError(expected + ", got " + text);
    return v;
}

void parsePart(const std::string &text, CommandLine *cl) {
    const std::string expected = "--part must be K/N with 1 <= K <= N, got \"" + text + "\"";
    size_t slash = text.find('/');
    if (slash == std::string::npos) throw InputError(expected);
    long long k = 0, n = 0;
    try {
        k = parseInteger(text.substr(0, slash), "--part K", 0, 1 << 24);
        n = parseInteger(text.substr(slash + 1), "--part N", 0, 1 << 24);
    } catch (const InputError &) {
        throw InputError(expected);
    }
    if (n < 1 || k < 1 || k > n) throw InputError(expected);
    cl->part = int(k);
    cl->parts = int(n);
}

// `raytracer merge PART... -o OUTPUT [options]`.
CommandLine parseMerge(const std::vector<std::string> &arguments) {
    CommandLine cl;
    cl.merge = true;
    for (size_t i = 1; i < arguments.size(); ++i) {
        const std::string &a = arguments[i];
        if (a == "-o" || a == "--output") {
            if (i + 1 >= arguments.size()) throw InputError("merge: " + a + " needs a value");
            cl.outputPath = arguments[++i];
        } else if (a == "--exr-float") {
            cl.exrFloat = true;
        } else if (a == "--exr-time") {
            cl.exrTime = true;
        } else if (a == "--ascii") {
            cl.ascii = true;
        } else if (a == "--quiet" || a == "-q") {
            cl.quiet = true;
        } else if (a == "--help" || a == "-h") {
            cl.help = true;
        } else if (a.size() > 1 && a[0] == '-') {
            throw InputError("merge: unknown option \"" + a + "\" (see --help)");
        } else {
            cl.mergeInputs.push_back(a);
        }
    }
    if (cl.help) return cl;
    if (cl.mergeInputs.empty()) throw InputError("merge: no part files given (usage: raytracer merge PART.exr... -o OUTPUT)");
    if (cl.outputPath.empty()) throw InputError("merge: no output given (-o OUTPUT)");
    if (!imageFormatFromPath(cl.outputPath, &cl.format))
        throw InputError("merge: output \"" + cl.outputPath + "\": unknown image extension (use .ppm, .png, .pfm or .exr)");
    return cl;
}

// Where OUTPUT (empty: none given) goes. An existing folder, or a path
// ending in '/', gets the scene's name in it; a bare extension (".png") is
// the scene's name with it; a device or pipe (/dev/null, /dev/stdout) is
// written as given. Otherwise the path as given (the caller adds .ppm when
// it has no extension).
std::string resolveOutput(const std::string &given, const std::string &scenePath, bool *isDevice) {
    namespace fs = std::filesystem;
    const std::string stem = scenePath == "-" ? std::string("stdin") : fs::path(scenePath).stem().string();
    *isDevice = false;
    if (given.empty()) return stem;
    std::error_code ec;
    fs::file_status status = fs::status(given, ec);
    if (!ec && fs::exists(status) && !fs::is_regular_file(status) && !fs::is_directory(status)) {
        *isDevice = true;
        return given;
    }
    if (given.back() == '/' || fs::is_directory(status)) return (fs::path(given) / stem).string();
    fs::path p(given);
    const std::string name = p.filename().string();
    ImageFormat format;
    if (name.size() > 1 && name[0] == '.' && name.find('.', 1) == std::string::npos &&
        imageFormatFromPath("x" + name, &format))
        return (p.parent_path() / (stem + name)).string();
    return given;
}

SamplerKind parseSampler(const std::string &text) {
    if (text == "zsobol") return SamplerKind::ZSobol;
    if (text == "stratified") return SamplerKind::Stratified;
    throw InputError("--sampler must be zsobol or stratified, got \"" + text + "\"");
}

}  // namespace

CommandLine parseCommandLine(const std::vector<std::string> &arguments) {
    if (!arguments.empty() && arguments[0] == "merge") return parseMerge(arguments);
    CommandLine cl;
    std::vector<std::string> positional;
    for (size_t i = 0; i < arguments.size(); ++i) {
        const std::string &a = arguments[i];
        auto value = [&](const char *name) -> std::string {
            if (i + 1 >= arguments.size()) throw InputError(std::string(name) + " needs a value");
            return arguments[++i];
        };
        if (a == "--help" || a == "-h") cl.help = true;
        else if (a == "--version") cl.version = true;
        else if (a == "--ascii") cl.ascii = true;
        else if (a == "--quiet" || a == "-q") cl.quiet = true;
        else if (a == "--timings") cl.timings = true;
        else if (a == "--threads") cl.threads = int(parseInteger(value("--threads"), "--threads", 1, 1024));
        else if (a.rfind("--threads=", 0) == 0) cl.threads = int(parseInteger(a.substr(10), "--threads", 1, 1024));
        else if (a == "--seed") cl.seed = uint64_t(parseInteger(value("--seed"), "--seed", 0, (1LL << 62)));
        else if (a.rfind("--seed=", 0) == 0) cl.seed = uint64_t(parseInteger(a.substr(7), "--seed", 0, (1LL << 62)));
        else if (a == "--sampler") cl.sampler = parseSampler(value("--sampler"));
        else if (a.rfind("--sampler=", 0) == 0) cl.sampler = parseSampler(a.substr(10));
        else if (a == "--noise-threshold")
            cl.noiseThreshold = parsePositiveNumber(value("--noise-threshold"), "--noise-threshold", true);
        else if (a.rfind("--noise-threshold=", 0) == 0)
            cl.noiseThreshold = parsePositiveNumber(a.substr(18), "--noise-threshold", true);
        else if (a == "--time") cl.timeBudgetSeconds = parsePositiveNumber(value("--time"), "--time", false);
        else if (a.rfind("--time=", 0) == 0) cl.timeBudgetSeconds = parsePositiveNumber(a.substr(7), "--time", false);
        else if (a == "--part") parsePart(value("--part"), &cl);
        else if (a.rfind("--part=", 0) == 0) parsePart(a.substr(7), &cl);
        else if (a == "--checkpoint") cl.checkpointPath = value("--checkpoint");
        else if (a.rfind("--checkpoint=", 0) == 0) cl.checkpointPath = a.substr(13);
        else if (a == "--checkpoint-every")
            cl.checkpointSeconds = parsePositiveNumber(value("--checkpoint-every"), "--checkpoint-every", false);
        else if (a.rfind("--checkpoint-every=", 0) == 0)
            cl.checkpointSeconds = parsePositiveNumber(a.substr(19), "--checkpoint-every", false);
        else if (a == "--exr-float") cl.exrFloat = true;
        else if (a == "--exr-time") cl.exrTime = true;
        else if (a.size() > 1 && a[0] == '-') throw InputError("unknown option \"" + a + "\" (see --help)");
        else positional.push_back(a);
    }
    if (cl.help || cl.version) return cl;
    if (positional.empty()) throw InputError("no scene file given (see --help)");
    if (positional.size() > 3) throw InputError("too many arguments: \"" + positional[3] + "\" (see --help)");
    cl.scenePath = positional[0];
    if (positional.size() >= 2) cl.samples = int(parseInteger(positional[1], "SAMPLES", 1, 1 << 20));
    else if (cl.timeBudgetSeconds > 0) cl.samples = 1 << 20;
    cl.outputPath = resolveOutput(positional.size() >= 3 ? positional[2] : "", cl.scenePath, &cl.outputIsDevice);
    std::string output = cl.outputPath;
    std::filesystem::path outputPath(output);
    if (cl.outputIsDevice) {
        if (!imageFormatFromPath(output, &cl.format)) cl.format = ImageFormat::PPM;
    } else if (!outputPath.has_extension()) {
        output += ".ppm";
    } else if (!imageFormatFromPath(output, &cl.format)) {
        throw InputError("OUTPUT \"" + output + "\": unknown image extension \"" + outputPath.extension().string() +
                         "\" (use .ppm, .png, .pfm or .exr)");
    }
    if (!cl.outputIsDevice) imageFormatFromPath(output, &cl.format);
    cl.outputPath = output;
    // Never the scene itself (a scene called scene.ppm and no OUTPUT).
    std::error_code ec;
    if (cl.scenePath != "-" && std::filesystem::equivalent(cl.scenePath, output, ec))
        throw InputError("OUTPUT \"" + output + "\" is the scene file itself; give another OUTPUT");
    const bool splitOrResumable = cl.parts > 0 || !cl.checkpointPath.empty();
    if (splitOrResumable && cl.timeBudgetSeconds > 0)
        throw InputError(std::string(cl.parts > 0 ? "--part" : "--checkpoint") +
                         " cannot be used with --time: a time budget makes the image depend on the machine's speed");
    if (!cl.checkpointPath.empty()) {
        // The checkpoint is removed once the output is written: never the same file.
        namespace fs = std::filesystem;
        const fs::path target = fs::weakly_canonical(output, ec);
        for (const std::string &file : {cl.checkpointPath, cl.checkpointPath + ".prev", cl.checkpointPath + ".next"})
            if (fs::weakly_canonical(file, ec) == target || (cl.scenePath != "-" && fs::equivalent(cl.scenePath, file, ec)))
                throw InputError("--checkpoint " + cl.checkpointPath + ": must not be OUTPUT or the scene file");
    }
    if (cl.parts > 0 && cl.format != ImageFormat::EXR)
        throw InputError("with --part, OUTPUT is a partial film and must end in .exr, got \"" + output + "\"");
    return cl;
}

}  // namespace rt
