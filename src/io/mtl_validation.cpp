// The MTL line check (see obj_validation.h): every statement validated, and
// which keys each newmtl block really sets recorded, since tinyobjloader
// fills defaults for the others.
#include "raytracer/io/obj_validation.h"

#include <cctype>
#include <cstdlib>
#include <limits>
#include <string>

#include "raytracer/core/error.h"

namespace rt::obj_detail {

namespace {

const std::set<std::string_view> kColorKeys = {"Ka", "Kd", "Ks", "Ke", "Kt", "Tf", "sigma_a", "sigma_s"};
const std::set<std::string_view> kScalarKeys = {"Ns", "Ni", "d", "Tr", "Pr", "Pm", "Ps", "Pc", "Pcr", "aniso", "anisor", "sharpness", "g"};
const std::set<std::string_view> kTextureKeys = {"map_Ka", "map_Kd", "map_Ks", "map_Ns", "map_d", "map_Tr", "map_bump", "map_Bump",
                                                 "bump", "disp", "map_disp", "map_Disp", "decal", "refl", "norm", "map_Pr",
                                                 "map_Pm", "map_Ps", "map_Ke"};

void checkMtlRange(std::string_view key, const std::vector<double> &v, const std::string &path, int line) {
    auto outside = [&](double lo, double hi) {
        for (double x : v)
            if (x < lo || x > hi) return true;
        return false;
    };
    std::string k(key);
    if (kColorKeys.count(key) && outside(0, std::numeric_limits<double>::max()))
        fail(path, line, k + ": values must not be negative");
    if ((key == "d" || key == "Tr" || key == "Pr" || key == "Pm") && outside(0, 1))
        fail(path, line, k + ": expected a value in [0, 1]");
    if (key == "Ni" && !(v[0] > 0)) fail(path, line, "Ni: the refractive index must be positive");
    if (key == "Ns" && v[0] < 0) fail(path, line, "Ns: the exponent must not be negative");
    if (key == "g" && !(v[0] > -1 && v[0] < 1)) fail(path, line, "g: expected a value in (-1, 1)");
}

}  // namespace

MtlScan scanMtl(const std::string &text, const std::string &path) {
    MtlScan scan;
    std::vector<SourceLine> lines = splitLines(text, path, &scan.text);
    MtlBlock current;
    bool named = false;
    std::set<std::string> warned;
    for (const SourceLine &line : lines) {
        std::vector<std::string_view> tokens = tokensOf(line.text);
        if (tokens.empty()) continue;
        std::string key(tokens[0]);
        int n = line.number;
        if (key == "newmtl") {
            if (tokens.size() < 2) fail(path, n, "newmtl: expected a material name");
            // tinyobjloader keeps the block before the first newmtl only when
            // it is the only one; it never has a name, so nothing can use it.
            if (named) scan.blocks.push_back(current);
            current = MtlBlock();
            current.line = n;
            named = true;
            continue;
        }
        if (kColorKeys.count(key)) {
            if (tokens.size() >= 2 && (tokens[1] == "spectral" || tokens[1] == "xyz"))
                fail(path, n, key + ": " + std::string(tokens[1]) + " colours are not supported; give r g b");
            std::vector<double> v = numbersOf(tokens, 1, {1, 3}, path, n);
            checkMtlRange(key, v, path, n);
            // tinyobjloader reads Kt as Tf; the later one wins.
            current.values[key == "Kt" ? "Tf" : key] = v;
        } else if (kScalarKeys.count(key)) {
            std::vector<double> v = numbersOf(tokens, 1, {1}, path, n);
            checkMtlRange(key, v, path, n);
            current.values[key] = v;
        } else if (key == "illum") {
            // tinyobjloader reads it with atoi: "1e1" would be 1.
            bool digits = tokens.size() == 2 && tokens[1].size() <= 2;
            for (size_t i = 0; digits && i < tokens[1].size(); ++i) digits = isDigit(tokens[1][i]);
            if (!digits || std::atoi(std::string(tokens[1]).c_str()) > 10)
                fail(path, n, "illum: expected an integer from 0 to 10" +
                                  (tokens.size() >= 2 ? ", got " + quote(tokens[1]) : std::string()));
        } else if (kTextureKeys.count(key)) {
            if (tokens.size() < 2) fail(path, n, key + ": expected a file name");
        } else {
            // Exporters add their own keywords, so an unknown one only warns;
            // a line that does not even start with a word is damage.
            if (!std::isalpha(static_cast<unsigned char>(key[0])))
                fail(path, n, "not an MTL statement: " + quote(line.text));
            if (warned.insert(key).second) warn(path + ":" + std::to_string(n) + ": unknown MTL statement " + quote(key) + " ignored");
            continue;
        }
        if (!named) {
            warn(path + ":" + std::to_string(n) + ": " + quote(key) + " before the first newmtl is ignored");
            continue;
        }
        current.keys.insert(key == "Kt" ? "Tf" : key);
        current.lines[key] = n;
    }
    scan.blocks.push_back(current);
    return scan;
}

}  // namespace rt::obj_detail
