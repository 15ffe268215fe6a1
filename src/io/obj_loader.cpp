// OBJ/MTL loading. tinyobjloader parses; this file decides what the result
// means. tinyobjloader is lenient by design (it reads "v 1 abc 2" as
// (1, 0, 2), "f 1 2x 3" as a face, ignores unknown statements and only warns
// about out-of-range indices), so every line is first checked here and a bad
// one is reported as FILE:LINE before tinyobjloader sees the text. Its
// triangulation is not used: it splits quads along the shorter diagonal even
// when that diagonal lies outside a concave quad.
#include "raytracer/io/obj_loader.h"

#include <tiny_obj_loader.h>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <map>
#include <set>
#include <sstream>
#include <string_view>
#include <utility>

#include "raytracer/core/error.h"

namespace rt {

namespace fs = std::filesystem;

namespace {

// ---------------------------------------------------------------------------
// Text shared by the OBJ and MTL checks

struct SourceLine {
    int number;        // 1-based
    std::string text;  // without line ending and comment
};

[[noreturn]] void fail(const std::string &file, int line, const std::string &reason) {
    throw InputError(file + ":" + std::to_string(line) + ": " + reason);
}

std::string quote(std::string_view s) { return "'" + std::string(s) + "'"; }

// `context` names who asked for the file ("" for the OBJ itself, or
// "mesh.obj:3: " for an mtllib line), so a missing MTL points at its mtllib.
std::string readTextFile(const std::string &path, const std::string &context, const std::string &what) {
    std::error_code ec;
    fs::file_status status = fs::status(path, ec);
    std::string prefix = context.empty() ? path + ": " : context;
    std::string subject = context.empty() ? "cannot open " + what : "cannot open " + what + " " + quote(path);
    if (!fs::exists(status)) throw InputError(prefix + subject + ": no such file");
    if (fs::is_directory(status)) throw InputError(prefix + subject + ": it is a directory");
    std::ifstream in(path, std::ios::binary);
    if (!in) throw InputError(prefix + subject + ": " + std::strerror(errno));
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    if (in.bad()) throw InputError(prefix + "error while reading " + what + " " + quote(path));
    return text;
}

// Splits exactly like tinyobjloader's safeGetline ("\n", "\r\n" or a lone
// "\r" end a line), so line k here is line k there. A '#' that starts a
// token begins a comment; tinyobjloader would read "f 1 2 3 # x" as a broken
// face and "map_Kd a.png # x" as the file "a.png # x".
std::vector<SourceLine> splitLines(const std::string &text, const std::string &path) {
    std::vector<SourceLine> lines;
    // Windows tools may start the file with a UTF-8 byte order mark.
    size_t i = text.compare(0, 3, "\xEF\xBB\xBF") == 0 ? 3 : 0;
    int number = 0;
    while (i < text.size()) {
        ++number;
        size_t end = text.find_first_of("\r\n", i);
        if (end == std::string::npos) end = text.size();
        std::string line = text.substr(i, end - i);
        if (line.find('\0') != std::string::npos) fail(path, number, "unexpected NUL byte (is this a text file?)");
        for (size_t k = 0; k < line.size(); ++k) {
            if (line[k] == '#' && (k == 0 || line[k - 1] == ' ' || line[k - 1] == '\t')) {
                line.resize(k);
                break;
            }
        }
        lines.push_back({number, std::move(line)});
        i = end + 1;
        if (end < text.size() && text[end] == '\r' && i < text.size() && text[i] == '\n') ++i;
    }
    return lines;
}

std::string joinLines(const std::vector<SourceLine> &lines) {
    std::string text;
    for (const SourceLine &line : lines) text += line.text + "\n";
    return text;
}

// tinyobjloader separates fields by blanks and tabs only.
std::vector<std::string_view> tokensOf(std::string_view line) {
    std::vector<std::string_view> tokens;
    size_t i = 0;
    while (i < line.size()) {
        while (i < line.size() && (line[i] == ' ' || line[i] == '\t')) ++i;
        size_t start = i;
        while (i < line.size() && line[i] != ' ' && line[i] != '\t') ++i;
        if (i > start) tokens.push_back(line.substr(start, i - start));
    }
    return tokens;
}

bool isDigit(char c) { return c >= '0' && c <= '9'; }

// The decimal grammar tinyobjloader's tryParseDouble reads, and nothing
// more: it would take "1abc" as 1 and "abc" as 0 without a word. Returns
// why `s` is not a usable number, or "" with *value set. tinyobjloader
// stores floats, so values beyond float range are refused (tiny ones
// simply become 0).
std::string parseNumber(std::string_view s, double *value) {
    size_t i = 0;
    if (i < s.size() && (s[i] == '+' || s[i] == '-')) ++i;
    size_t digits = 0;
    while (i < s.size() && isDigit(s[i])) ++i, ++digits;
    if (i < s.size() && s[i] == '.') {
        ++i;
        while (i < s.size() && isDigit(s[i])) ++i, ++digits;
    }
    bool wellFormed = digits > 0;
    if (wellFormed && i < s.size() && (s[i] == 'e' || s[i] == 'E')) {
        ++i;
        if (i < s.size() && (s[i] == '+' || s[i] == '-')) ++i;
        size_t exponentDigits = 0;
        while (i < s.size() && isDigit(s[i])) ++i, ++exponentDigits;
        wellFormed = exponentDigits > 0;
    }
    if (!wellFormed || i != s.size()) return "expected a number, got " + quote(s);
    // from_chars is independent of the locale, unlike strtod; it takes no
    // '+'. long double has the range to tell "too big" from "too small".
    long double wide = 0;
    size_t from = s[0] == '+' ? 1 : 0;
    if (std::from_chars(s.data() + from, s.data() + s.size(), wide).ec != std::errc() ||
        std::abs(wide) > (long double)std::numeric_limits<tinyobj::real_t>::max())
        return "the number " + quote(s) + " is out of range";
    *value = double(wide);
    return "";
}

// Reads tokens[first..] as numbers; their count must be one of `counts`.
std::vector<double> numbersOf(const std::vector<std::string_view> &tokens, size_t first,
                              std::initializer_list<size_t> counts, const std::string &path, int line) {
    std::vector<double> values;
    for (size_t i = first; i < tokens.size(); ++i) {
        double value = 0;
        std::string problem = parseNumber(tokens[i], &value);
        if (!problem.empty()) fail(path, line, std::string(tokens[0]) + ": " + problem);
        values.push_back(value);
    }
    for (size_t count : counts)
        if (values.size() == count) return values;
    std::string expected;
    for (size_t count : counts) expected += (expected.empty() ? "" : " or ") + std::to_string(count);
    expected += *std::prev(counts.end()) == 1 ? " number" : " numbers";
    fail(path, line, std::string(tokens[0]) + ": expected " + expected + ", got " + std::to_string(values.size()));
}

// ---------------------------------------------------------------------------
// OBJ check

struct ObjScan {
    std::string text;                      // what tinyobjloader parses: comments removed
    std::vector<int> vertexLine, normalLine, uvLine, faceLine;  // line of each v, vn, vt, f
    struct Library {
        int line;
        std::string path;  // resolved against the OBJ's folder
    };
    std::vector<Library> libraries;
    struct UseMtl {
        int line;
        std::string name;
    };
    std::vector<UseMtl> usemtls;
    size_t ignoredElements = 0;  // l and p
    int freeFormLine = 0;        // first curve or surface, ignored
};

struct AttributeCounts {
    size_t v = 0, vt = 0, vn = 0;
};

// One corner "v", "v/vt", "v//vn" or "v/vt/vn" of an f, l or p statement.
// Relative (negative) indices count back from what is defined so far, as
// tinyobjloader resolves them; positive ones may point ahead in the file.
struct Corner {
    bool hasUv = false, hasNormal = false;
};

Corner checkCorner(std::string_view token, const AttributeCounts &sofar, const AttributeCounts &total,
                   const std::string &keyword, const std::string &path, int line) {
    std::vector<std::string_view> fields;
    size_t start = 0;
    while (true) {
        size_t slash = token.find('/', start);
        fields.push_back(token.substr(start, slash == std::string_view::npos ? std::string_view::npos : slash - start));
        if (slash == std::string_view::npos) break;
        start = slash + 1;
    }
    bool wellFormed = fields.size() <= 3 && !fields[0].empty() && !(fields.size() == 2 && fields[1].empty()) &&
                      !(fields.size() == 3 && fields[2].empty());
    if (!wellFormed)
        fail(path, line, keyword + ": expected v, v/vt, v//vn or v/vt/vn, got " + quote(token));

    auto checkIndex = [&](std::string_view field, size_t defined, size_t inFile, const std::string &kind,
                          const std::string &kinds) {
        size_t i = (field[0] == '+' || field[0] == '-') ? 1 : 0;
        bool digitsOnly = i < field.size() && field.size() - i <= 10;
        for (size_t k = i; k < field.size() && digitsOnly; ++k) digitsOnly = isDigit(field[k]);
        long long index = digitsOnly ? std::strtoll(std::string(field).c_str(), nullptr, 10) : 0;
        if (!digitsOnly || std::llabs(index) > std::numeric_limits<int>::max())
            fail(path, line, keyword + ": expected an index, got " + quote(field) + " in " + quote(token));
        if (index == 0) fail(path, line, keyword + ": " + kind + " index 0 in " + quote(token) + " (OBJ indices start at 1)");
        if (index > 0 && size_t(index) > inFile)
            fail(path, line, keyword + ": " + kind + " index " + std::to_string(index) + " is out of range (the file has " +
                                 std::to_string(inFile) + " " + (inFile == 1 ? kind : kinds) + ")");
        if (index < 0 && size_t(-index) > defined)
            fail(path, line, keyword + ": relative " + kind + " index " + std::to_string(index) + " reaches before the first " +
                                 kind + " (" + std::to_string(defined) + " defined so far)");
    };
    checkIndex(fields[0], sofar.v, total.v, "vertex", "vertices");
    Corner corner;
    if (fields.size() >= 2 && !fields[1].empty()) {
        checkIndex(fields[1], sofar.vt, total.vt, "texture coordinate", "texture coordinates");
        corner.hasUv = true;
    }
    if (fields.size() == 3) {
        checkIndex(fields[2], sofar.vn, total.vn, "normal", "normals");
        corner.hasNormal = true;
    }
    return corner;
}

void checkElement(const std::vector<std::string_view> &tokens, size_t minCorners, const AttributeCounts &sofar,
                  const AttributeCounts &total, const std::string &path, int line) {
    std::string keyword(tokens[0]);
    size_t corners = tokens.size() - 1;
    if (corners < minCorners)
        fail(path, line, keyword + ": expected at least " + std::to_string(minCorners) + " corners, got " + std::to_string(corners));
    // tinyobjloader keeps a face's corner count in one byte.
    if (corners > 255) fail(path, line, keyword + ": more than 255 corners are not supported");
    Corner first = checkCorner(tokens[1], sofar, total, keyword, path, line);
    for (size_t i = 2; i < tokens.size(); ++i) {
        Corner c = checkCorner(tokens[i], sofar, total, keyword, path, line);
        if (c.hasUv != first.hasUv || c.hasNormal != first.hasNormal)
            fail(path, line, keyword + ": corners mix the forms v, v/vt, v//vn and v/vt/vn");
    }
}

// mtllib names are separated by blanks; a backslash escapes the next
// character (tinyobjloader's rule, so "my\ file.mtl" is one name).
std::vector<std::string> libraryNames(std::string_view rest) {
    std::vector<std::string> names;
    std::string name;
    bool escaped = false;
    for (char c : rest) {
        if (escaped) {
            name += c;
            escaped = false;
        } else if (c == '\\') {
            escaped = true;
        } else if (c == ' ' || c == '\t') {
            if (!name.empty()) names.push_back(name);
            name.clear();
        } else {
            name += c;
        }
    }
    if (!name.empty()) names.push_back(name);
    return names;
}

std::string resolveAgainst(const fs::path &folder, const std::string &name) {
    fs::path p(name);
    if (p.is_absolute() || folder.empty()) return p.lexically_normal().string();
    return (folder / p).lexically_normal().string();
}

ObjScan scanObj(const std::string &text, const std::string &path) {
    std::vector<SourceLine> lines = splitLines(text, path);
    AttributeCounts total;
    for (const SourceLine &line : lines) {
        std::vector<std::string_view> tokens = tokensOf(line.text);
        if (tokens.empty()) continue;
        if (tokens[0] == "v") ++total.v;
        else if (tokens[0] == "vt") ++total.vt;
        else if (tokens[0] == "vn") ++total.vn;
    }

    static const std::set<std::string_view> kIgnored = {
        "o", "g", "s", "mg", "vp", "bevel", "c_interp", "d_interp", "lod", "shadow_obj", "trace_obj",
        "ctech", "stech", "maplib", "usemap", "cstype", "deg", "bmat", "step", "parm", "trim", "hole",
        "scrv", "sp", "end", "con"};
    ObjScan scan;
    AttributeCounts sofar;
    fs::path folder = fs::path(path).parent_path();
    for (const SourceLine &line : lines) {
        std::vector<std::string_view> tokens = tokensOf(line.text);
        if (tokens.empty()) continue;
        std::string_view keyword = tokens[0];
        int n = line.number;
        if (keyword == "v") {
            // x y z, with an optional w or an r g b colour (tinyobjloader's extension).
            numbersOf(tokens, 1, {3, 4, 6}, path, n);
            scan.vertexLine.push_back(n);
            ++sofar.v;
        } else if (keyword == "vn") {
            numbersOf(tokens, 1, {3}, path, n);
            scan.normalLine.push_back(n);
            ++sofar.vn;
        } else if (keyword == "vt") {
            numbersOf(tokens, 1, {1, 2, 3}, path, n);
            scan.uvLine.push_back(n);
            ++sofar.vt;
        } else if (keyword == "f") {
            checkElement(tokens, 3, sofar, total, path, n);
            scan.faceLine.push_back(n);
        } else if (keyword == "l" || keyword == "p") {
            checkElement(tokens, keyword == "l" ? 2 : 1, sofar, total, path, n);
            ++scan.ignoredElements;
        } else if (keyword == "usemtl") {
            if (tokens.size() != 2) fail(path, n, "usemtl: expected one material name");
            scan.usemtls.push_back({n, std::string(tokens[1])});
        } else if (keyword == "mtllib") {
            std::string_view rest = std::string_view(line.text).substr(line.text.find("mtllib") + 6);
            std::vector<std::string> names = libraryNames(rest);
            if (names.empty()) fail(path, n, "mtllib: expected a file name");
            for (const std::string &name : names) scan.libraries.push_back({n, resolveAgainst(folder, name)});
        } else if (kIgnored.count(keyword)) {
            // Names, groups, smoothing and display settings: no effect on the triangles.
        } else if (keyword == "curv" || keyword == "curv2" || keyword == "surf") {
            if (scan.freeFormLine == 0) scan.freeFormLine = n;
        } else {
            fail(path, n, "unknown statement " + quote(keyword));
        }
    }
    scan.text = joinLines(lines);
    return scan;
}

// ---------------------------------------------------------------------------
// MTL check: validates each line and records which keys every newmtl block
// really contains (tinyobjloader fills defaults for the others).

struct MtlBlock {
    int line = 0;
    std::set<std::string> keys;
    // Last values of the colour and extension statements: tinyobjloader
    // reads "Kd 0.5" as (0.5, 0, 0) where the MTL spec means grey, and keeps
    // sigma_a/sigma_s/g only as unparsed text.
    std::map<std::string, std::vector<double>> values;
};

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

struct MtlScan {
    std::string text;
    std::vector<MtlBlock> blocks;  // in the order tinyobjloader stores the materials
};

MtlScan scanMtl(const std::string &text, const std::string &path) {
    std::vector<SourceLine> lines = splitLines(text, path);
    MtlScan scan;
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
    }
    scan.blocks.push_back(current);
    scan.text = joinLines(lines);
    return scan;
}

MtlMaterial toMtlMaterial(const tinyobj::material_t &m, const MtlBlock &block, const fs::path &folder,
                          const std::string &path) {
    auto has = [&](const char *key) { return block.keys.count(key) > 0; };
    auto color = [&](const char *key, const tinyobj::real_t *c) {
        const std::vector<double> &v = block.values.at(key);
        return v.size() == 1 ? Color(Float(c[0])) : Color(Float(c[0]), Float(c[1]), Float(c[2]));
    };
    auto extension = [&](const char *key) {
        const std::vector<double> &v = block.values.at(key);
        return v.size() == 1 ? Color(Float(v[0])) : Color(Float(v[0]), Float(v[1]), Float(v[2]));
    };
    MtlMaterial out;
    out.name = m.name;
    if (has("Kd")) out.diffuseColor = color("Kd", m.diffuse);
    if (has("Ks")) out.specularColor = color("Ks", m.specular);
    if (has("Ns")) out.specularExponent = Float(m.shininess);
    if (has("Ke")) out.emission = color("Ke", m.emission);
    if (has("Ni")) out.refractiveIndex = Float(m.ior);
    // tinyobjloader already applies "d wins, else 1 - Tr".
    if (has("d") || has("Tr")) out.opacity = Float(m.dissolve);
    if (has("illum")) out.isRefractive = m.illum == 4 || m.illum == 6 || m.illum == 7;
    if (has("Tf")) out.transmissionFilter = color("Tf", m.transmittance);
    if (has("Pr")) out.roughness = Float(m.roughness);
    if (has("Pm")) out.metallic = Float(m.metallic);
    if (has("map_Kd")) {
        if (m.diffuse_texname.empty()) fail(path, block.line, "map_Kd of " + quote(m.name) + " names no image file");
        out.texturePath = resolveAgainst(folder, m.diffuse_texname);
    }
    if (has("sigma_a")) out.sigmaA = extension("sigma_a");
    if (has("sigma_s")) out.sigmaS = extension("sigma_s");
    if (has("g")) out.g = Float(block.values.at("g")[0]);
    return out;
}

// Loads one MTL file into tinyobjloader's material list and map (where, as
// in tinyobjloader, the first definition of a name wins) and our MtlMaterials.
void loadLibrary(const std::string &path, const std::string &context, std::vector<tinyobj::material_t> *materials,
                 std::map<std::string, int> *byName, std::vector<MtlMaterial> *out) {
    std::string text = readTextFile(path, context, "material library");
    MtlScan scan = scanMtl(text, path);
    std::istringstream stream(scan.text);
    std::string warning, error;
    size_t first = materials->size();
    tinyobj::LoadMtl(byName, materials, &stream, &warning, &error);
    if (materials->size() - first != scan.blocks.size())
        throw InputError(path + ": internal error: tinyobjloader found " + std::to_string(materials->size() - first) +
                         " materials where " + std::to_string(scan.blocks.size()) + " were expected");
    fs::path folder = fs::path(path).parent_path();
    for (size_t k = 0; k < scan.blocks.size(); ++k) {
        const tinyobj::material_t &m = (*materials)[first + k];
        if (!m.name.empty() && byName->at(m.name) != int(first + k))
            warn(path + ":" + std::to_string(scan.blocks[k].line) + ": material " + quote(m.name) +
                 " is defined again; the first definition is used");
        out->push_back(toMtlMaterial(m, scan.blocks[k], folder, path));
    }
}

// Hands tinyobjloader the materials we loaded and checked before it ran.
// tinyobjloader would otherwise load only the first file of an mtllib line
// that names several, and merely warn about a missing one.
class PreloadedMaterials : public tinyobj::MaterialReader {
public:
    PreloadedMaterials(const std::vector<tinyobj::material_t> &materials, const std::map<std::string, int> &byName)
        : materials_(materials), byName_(byName) {}
    bool operator()(const std::string &, std::vector<tinyobj::material_t> *materials,
                    std::map<std::string, int> *byName, std::string *, std::string *) override {
        if (!handedOver_) {
            *materials = materials_;
            *byName = byName_;
            handedOver_ = true;
        }
        return true;
    }

private:
    const std::vector<tinyobj::material_t> &materials_;
    const std::map<std::string, int> &byName_;
    bool handedOver_ = false;
};

Vec3 vec3At(const std::vector<tinyobj::real_t> &v, size_t i) {
    return Vec3(Float(v[3 * i]), Float(v[3 * i + 1]), Float(v[3 * i + 2]));
}

}  // namespace

// ---------------------------------------------------------------------------

ObjMesh loadObj(const std::string &path) {
    std::string text = readTextFile(path, "", "mesh");
    ObjScan scan = scanObj(text, path);

    std::vector<tinyobj::material_t> libraryMaterials;
    std::map<std::string, int> byName;
    ObjMesh mesh;
    std::set<std::string> loadedLibraries;
    for (const ObjScan::Library &library : scan.libraries) {
        if (!loadedLibraries.insert(library.path).second) continue;
        loadLibrary(library.path, path + ":" + std::to_string(library.line) + ": ", &libraryMaterials, &byName, &mesh.materials);
    }
    // tinyobjloader looks names up when it meets usemtl, so one before the
    // first mtllib finds nothing; its faces get the JSON material.
    int firstLibraryLine = scan.libraries.empty() ? 0 : scan.libraries.front().line;
    std::set<std::string> warnedNames;  // once per name: exporters repeat "usemtl None" per group
    for (const ObjScan::UseMtl &use : scan.usemtls) {
        bool missing = !byName.count(use.name);
        if (!(missing || use.line < firstLibraryLine) || !warnedNames.insert(use.name).second) continue;
        std::string where = path + ":" + std::to_string(use.line) + ": usemtl " + quote(use.name);
        if (missing) warn(where + ": no such material in the mtllib files; the mesh's JSON material is used");
        else if (use.line < firstLibraryLine) warn(where + " comes before mtllib; the mesh's JSON material is used");
    }

    tinyobj::attrib_t attrib;
    std::vector<tinyobj::shape_t> shapes;
    std::vector<tinyobj::material_t> materials;
    std::string warning, error;
    PreloadedMaterials reader(libraryMaterials, byName);
    std::istringstream stream(scan.text);
    if (!tinyobj::LoadObj(&attrib, &shapes, &materials, &warning, &error, &stream, &reader,
                          /*triangulate=*/false, /*default_vcols_fallback=*/false))
        throw InputError(path + ": " + (error.empty() ? "tinyobjloader failed" : error));

    size_t vertexCount = attrib.vertices.size() / 3;
    if (vertexCount != scan.vertexLine.size() || attrib.normals.size() / 3 != scan.normalLine.size() ||
        attrib.texcoords.size() / 2 != scan.uvLine.size())
        throw InputError(path + ": internal error: tinyobjloader read a different number of vertices than expected");
    for (size_t i = 0; i < vertexCount; ++i) {
        mesh.positions.push_back(vec3At(attrib.vertices, i));
        if (!isFinite(mesh.positions.back())) fail(path, scan.vertexLine[i], "v: the value is out of range");
    }
    // Stored unit length; a zero normal cannot shade, so faces using one
    // fall back to flat shading.
    std::vector<bool> usableNormal;
    int firstZeroNormalLine = 0;
    for (size_t i = 0; i < attrib.normals.size() / 3; ++i) {
        Vec3 n = vec3At(attrib.normals, i);
        if (!isFinite(n)) fail(path, scan.normalLine[i], "vn: the value is out of range");
        bool usable = lengthSquared(n) > 0 && std::isfinite(lengthSquared(n));
        if (!usable && firstZeroNormalLine == 0) firstZeroNormalLine = scan.normalLine[i];
        usableNormal.push_back(usable);
        mesh.normals.push_back(usable ? normalize(n) : Vec3(0, 0, 1));
    }
    for (size_t i = 0; i < attrib.texcoords.size() / 2; ++i) {
        Vec2 uv(Float(attrib.texcoords[2 * i]), Float(attrib.texcoords[2 * i + 1]));
        if (!std::isfinite(uv.x) || !std::isfinite(uv.y)) fail(path, scan.uvLine[i], "vt: the value is out of range");
        mesh.uvs.push_back(uv);
    }

    size_t face = 0;
    size_t degenerateFaces = 0, approximateFaces = 0;
    int firstDegenerateLine = 0, firstApproximateLine = 0;
    for (const tinyobj::shape_t &shape : shapes) {
        const tinyobj::mesh_t &m = shape.mesh;
        size_t offset = 0;
        for (size_t f = 0; f < m.num_face_vertices.size(); ++f, ++face) {
            size_t corners = m.num_face_vertices[f];
            int line = face < scan.faceLine.size() ? scan.faceLine[face] : 0;
            if (offset + corners > m.indices.size() || face >= scan.faceLine.size())
                throw InputError(path + ": internal error: tinyobjloader returned inconsistent faces");
            const tinyobj::index_t *idx = &m.indices[offset];
            offset += corners;
            std::vector<Vec3> polygon;
            for (size_t k = 0; k < corners; ++k) {
                // The scan checked every index; this guards against a disagreement with tinyobjloader.
                if (idx[k].vertex_index < 0 || size_t(idx[k].vertex_index) >= vertexCount ||
                    idx[k].normal_index >= int(mesh.normals.size()) || idx[k].texcoord_index >= int(mesh.uvs.size()))
                    fail(path, line, "f: index out of range");
                polygon.push_back(mesh.positions[size_t(idx[k].vertex_index)]);
            }
            std::vector<std::array<uint32_t, 3>> pieces;
            bool exact = true;
            // A triangle is kept as written even when degenerate: the scene
            // loader skips (and counts) those after the transform.
            if (corners == 3) pieces.push_back({0, 1, 2});
            else pieces = triangulatePolygon(polygon, &exact);
            if (pieces.empty() && degenerateFaces++ == 0) firstDegenerateLine = line;
            if (!exact && approximateFaces++ == 0) firstApproximateLine = line;
            int material = m.material_ids[f];
            if (material < -1 || material >= int(mesh.materials.size()))
                throw InputError(path + ": internal error: material index out of range");
            for (const std::array<uint32_t, 3> &piece : pieces) {
                ObjMesh::Triangle t;
                bool smooth = true;
                for (int c = 0; c < 3; ++c) {
                    const tinyobj::index_t &corner = idx[piece[size_t(c)]];
                    t.position[c] = uint32_t(corner.vertex_index);
                    t.normal[c] = corner.normal_index;
                    t.uv[c] = corner.texcoord_index;
                    if (corner.normal_index < 0 || !usableNormal[size_t(corner.normal_index)]) smooth = false;
                }
                if (!smooth) t.normal[0] = t.normal[1] = t.normal[2] = -1;
                t.material = material;
                mesh.triangles.push_back(t);
            }
        }
    }
    if (face != scan.faceLine.size())
        throw InputError(path + ": internal error: tinyobjloader returned " + std::to_string(face) + " faces, expected " +
                         std::to_string(scan.faceLine.size()));

    if (firstZeroNormalLine)
        warn(path + ":" + std::to_string(firstZeroNormalLine) + ": zero-length vn; faces using it are shaded flat");
    if (degenerateFaces)
        warn(path + ":" + std::to_string(firstDegenerateLine) + ": " + std::to_string(degenerateFaces) +
             " polygon(s) of zero area skipped (first here)");
    if (approximateFaces)
        warn(path + ":" + std::to_string(firstApproximateLine) + ": " + std::to_string(approximateFaces) +
             " self-intersecting or strongly non-planar polygon(s) triangulated approximately (first here)");
    if (scan.ignoredElements) warn(path + ": " + std::to_string(scan.ignoredElements) + " line/point element(s) ignored");
    if (scan.freeFormLine) warn(path + ":" + std::to_string(scan.freeFormLine) + ": free-form curves and surfaces are ignored");
    if (mesh.triangles.empty()) warn(path + ": the mesh has no faces");
    return mesh;
}

Material mergeMaterial(const MtlMaterial &mtl, const Material &base) {
    Material m = base;
    if (mtl.diffuseColor) {
        m.diffuseColor = *mtl.diffuseColor;
        m.kd = 1;
    }
    if (mtl.specularColor) {
        m.specularColor = *mtl.specularColor;
        m.ks = isBlack(*mtl.specularColor) ? Float(0) : Float(1);
    }
    if (mtl.specularExponent) m.specularExponent = *mtl.specularExponent;
    if (mtl.emission) m.emission = *mtl.emission;
    if (mtl.refractiveIndex) m.refractiveIndex = *mtl.refractiveIndex;
    if (mtl.opacity) m.opacity = *mtl.opacity;
    if (mtl.isRefractive) m.isRefractive = *mtl.isRefractive;
    if (mtl.transmissionFilter) m.transmissionFilter = *mtl.transmissionFilter;
    if (mtl.roughness) m.roughness = *mtl.roughness;
    if (mtl.metallic) m.metallic = *mtl.metallic;
    if (mtl.sigmaA) m.sigmaA = *mtl.sigmaA;
    if (mtl.sigmaS) m.sigmaS = *mtl.sigmaS;
    if (mtl.g) m.g = *mtl.g;
    return m;
}

// ---------------------------------------------------------------------------
// Transform

namespace {
// Rodrigues' rotation formula: v cos t + (k x v) sin t + k (k . v)(1 - cos t),
// counter-clockwise seen from the tip of the unit axis k.
Vec3 rotate(const Vec3 &v, const Vec3 &axis, Float degrees) {
    Float len = length(axis);
    // The scene loader rejects a zero axis; here it just means no rotation.
    if (degrees == 0 || !(len > 0)) return v;
    Vec3 k = axis / len;
    Float c = std::cos(radians(degrees)), s = std::sin(radians(degrees));
    return v * c + cross(k, v) * s + k * (dot(k, v) * (1 - c));
}
}  // namespace

Vec3 MeshTransform::applyToPoint(const Vec3 &p) const { return rotate(p * scale, rotateAxis, rotateDegrees) + translate; }

// With M = R S, the inverse transpose is R S^-1 (R is orthogonal, S diagonal).
Vec3 MeshTransform::applyToNormal(const Vec3 &n) const { return normalize(rotate(n / scale, rotateAxis, rotateDegrees)); }

void transformMesh(ObjMesh *mesh, const MeshTransform &transform) {
    for (Vec3 &p : mesh->positions) p = transform.applyToPoint(p);
    for (Vec3 &n : mesh->normals) n = transform.applyToNormal(n);
    if (transform.scale.x * transform.scale.y * transform.scale.z < 0) {
        for (ObjMesh::Triangle &t : mesh->triangles) {
            std::swap(t.position[1], t.position[2]);
            std::swap(t.normal[1], t.normal[2]);
            std::swap(t.uv[1], t.uv[2]);
        }
    }
}

// ---------------------------------------------------------------------------
// Polygon triangulation

namespace {
struct Point2 {
    double x, y;
};
double orient(const Point2 &a, const Point2 &b, const Point2 &c) {
    return (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
}
}  // namespace

std::vector<std::array<uint32_t, 3>> triangulatePolygon(const std::vector<Vec3> &polygon, bool *exact) {
    if (exact) *exact = true;
    std::vector<std::array<uint32_t, 3>> triangles;
    const size_t n = polygon.size();
    if (n < 3) return triangles;

    // Centred, in double, so a mesh far from the origin keeps its precision.
    double cx = 0, cy = 0, cz = 0;
    for (const Vec3 &p : polygon) cx += p.x, cy += p.y, cz += p.z;
    cx /= double(n), cy /= double(n), cz /= double(n);
    std::vector<std::array<double, 3>> p(n);
    for (size_t i = 0; i < n; ++i) p[i] = {polygon[i].x - cx, polygon[i].y - cy, polygon[i].z - cz};

    // Newell's method: the summed edge cross products are twice the area
    // vector, well defined for concave and slightly non-planar polygons.
    double nx = 0, ny = 0, nz = 0;
    for (size_t i = 0; i < n; ++i) {
        const auto &a = p[i], &b = p[(i + 1) % n];
        nx += a[1] * b[2] - a[2] * b[1];
        ny += a[2] * b[0] - a[0] * b[2];
        nz += a[0] * b[1] - a[1] * b[0];
    }
    double nlen = std::sqrt(nx * nx + ny * ny + nz * nz);
    double extent = 0;
    for (const auto &q : p) extent = std::max({extent, std::abs(q[0]), std::abs(q[1]), std::abs(q[2])});
    if (!(nlen > 1e-12 * extent * extent)) return triangles;  // no area to cover
    double w[3] = {nx / nlen, ny / nlen, nz / nlen};
    // A frame (u, v, w) with u x v = w: the polygon winds counter-clockwise
    // in (u, v), so an ear is a strictly convex corner.
    double a[3] = {0, 0, 0};
    a[std::abs(w[0]) < 0.9 ? 0 : 1] = 1;
    double u[3] = {a[1] * w[2] - a[2] * w[1], a[2] * w[0] - a[0] * w[2], a[0] * w[1] - a[1] * w[0]};
    double ulen = std::sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
    for (double &x : u) x /= ulen;
    double v[3] = {w[1] * u[2] - w[2] * u[1], w[2] * u[0] - w[0] * u[2], w[0] * u[1] - w[1] * u[0]};
    std::vector<Point2> q(n);
    for (size_t i = 0; i < n; ++i)
        q[i] = {p[i][0] * u[0] + p[i][1] * u[1] + p[i][2] * u[2], p[i][0] * v[0] + p[i][1] * v[1] + p[i][2] * v[2]};
    const double eps = 1e-12 * extent * extent;

    std::vector<size_t> prev(n), next(n);
    for (size_t i = 0; i < n; ++i) prev[i] = (i + n - 1) % n, next[i] = (i + 1) % n;
    auto corner = [&](size_t i) { return orient(q[prev[i]], q[i], q[next[i]]); };
    auto same = [&](size_t i, size_t j) { return q[i].x == q[j].x && q[i].y == q[j].y; };
    // No remaining reflex or flat corner may lie inside or on the candidate
    // triangle (a convex one inside would imply a reflex one).
    auto isEar = [&](size_t i) {
        size_t ia = prev[i], ic = next[i];
        for (size_t k = next[ic]; k != ia; k = next[k]) {
            if (corner(k) > eps || same(k, ia) || same(k, i) || same(k, ic)) continue;
            if (orient(q[ia], q[i], q[k]) >= -eps && orient(q[i], q[ic], q[k]) >= -eps && orient(q[ic], q[ia], q[k]) >= -eps)
                return false;
        }
        return true;
    };
    auto removeCorner = [&](size_t i) {
        next[prev[i]] = next[i];
        prev[next[i]] = prev[i];
    };
    auto emit = [&](size_t i) { triangles.push_back({uint32_t(prev[i]), uint32_t(i), uint32_t(next[i])}); };

    size_t remaining = n, current = 0, failures = 0;
    while (remaining > 3) {
        if (corner(current) > eps && isEar(current)) {
            emit(current);
            removeCorner(current);
            --remaining;
            current = next[current];
            failures = 0;
            continue;
        }
        current = next[current];
        if (++failures < remaining) continue;
        // A full lap without an ear. A flat corner covers no area and can go.
        // Otherwise the polygon crosses itself in the plane (a bow tie, or a
        // strongly twisted quad): the most convex corner is clipped regardless
        // of what it covers, so the surface at least has no hole.
        size_t flat = n, best = current;
        for (size_t i = current, k = 0; k < remaining; i = next[i], ++k) {
            double o = corner(i);
            if (std::abs(o) <= eps && flat == n) flat = i;
            if (o > corner(best)) best = i;
        }
        if (flat != n) {
            removeCorner(flat);
            current = next[flat];
        } else {
            if (exact) *exact = false;
            emit(best);
            removeCorner(best);
            current = next[best];
        }
        --remaining;
        failures = 0;
    }
    double last = corner(current);
    if (std::abs(last) > eps) emit(current);
    if (last < -eps && exact) *exact = false;
    return triangles;
}

}  // namespace rt
