// OBJ and MTL line checks (see obj_validation.h). The grammar accepted here
// is tinyobjloader's, only strict: what passes is read by tinyobjloader the
// way it reads here.
#include <array>
#include "raytracer/io/obj_validation.h"

#include <tiny_obj_loader.h>

#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <initializer_list>
#include <iterator>
#include <limits>
#include <utility>

#include "raytracer/core/error.h"

namespace rt::obj_detail {

namespace fs = std::filesystem;

// ---------------------------------------------------------------------------
// Text shared by the OBJ and MTL checks

[[noreturn]] void fail(const std::string &file, int line, const std::string &reason) {
    throw InputError(file + ":" + std::to_string(line) + ": " + reason);
}

std::string quote(std::string_view s) { return "'" + std::string(s) + "'"; }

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

namespace {

struct SourceLine {
    int number;             // 1-based
    std::string_view text;  // without line ending and comment, in the cleaned text
};

// Splits exactly like tinyobjloader's safeGetline ("\n", "\r\n" or a lone
// "\r" end a line), so line k here is line k there. A '#' that starts a
// token begins a comment; tinyobjloader would read "f 1 2 3 # x" as a broken
// face and "map_Kd a.png # x" as the file "a.png # x". `*cleaned` receives
// what tinyobjloader should parse: every line without its comment, ended by
// "\n"; the lines' views point into it.
std::vector<SourceLine> splitLines(const std::string &text, const std::string &path, std::string *cleaned) {
    std::vector<SourceLine> lines;
    // Each line keeps at most its own length plus one "\n", so the text
    // never reallocates and the views stay valid.
    cleaned->clear();
    cleaned->reserve(text.size() + 1);
    const char *data = text.data();
    // Windows tools may start the file with a UTF-8 byte order mark.
    size_t i = text.compare(0, 3, "\xEF\xBB\xBF") == 0 ? 3 : 0;
    int number = 0;
    while (i < text.size()) {
        ++number;
        size_t remaining = text.size() - i;
        const void *newline = std::memchr(data + i, '\n', remaining);
        size_t end = newline ? size_t(static_cast<const char *>(newline) - data) : text.size();
        if (const void *cr = std::memchr(data + i, '\r', end - i)) end = size_t(static_cast<const char *>(cr) - data);
        std::string_view line(data + i, end - i);
        if (std::memchr(line.data(), '\0', line.size()))
            fail(path, number, "unexpected NUL byte (is this a text file?)");
        for (size_t k = line.find('#'); k != std::string_view::npos; k = line.find('#', k + 1)) {
            if (k == 0 || line[k - 1] == ' ' || line[k - 1] == '\t') {
                line = line.substr(0, k);
                break;
            }
        }
        size_t start = cleaned->size();
        cleaned->append(line);
        cleaned->push_back('\n');
        lines.push_back({number, std::string_view(cleaned->data() + start, line.size())});
        i = end + 1;
        if (end < text.size() && text[end] == '\r' && i < text.size() && text[i] == '\n') ++i;
    }
    return lines;
}

// tinyobjloader separates fields by blanks and tabs only.
// Splits on blanks into `tokens` (cleared first; its capacity is reused
// from line to line).
void tokensOf(std::string_view line, std::vector<std::string_view> &tokens) {
    tokens.clear();
    size_t i = 0;
    while (i < line.size()) {
        while (i < line.size() && (line[i] == ' ' || line[i] == '\t')) ++i;
        size_t start = i;
        while (i < line.size() && line[i] != ' ' && line[i] != '\t') ++i;
        if (i > start) tokens.push_back(line.substr(start, i - start));
    }
}

std::vector<std::string_view> tokensOf(std::string_view line) {
    std::vector<std::string_view> tokens;
    tokensOf(line, tokens);
    return tokens;
}

// The first blank-separated word of a line.
std::string_view firstToken(std::string_view line) {
    size_t i = 0;
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t')) ++i;
    size_t start = i;
    while (i < line.size() && line[i] != ' ' && line[i] != '\t') ++i;
    return line.substr(start, i - start);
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
    // '+'. Beyond double range, long double tells "too big" from "too small".
    const char *first = s.data() + (s[0] == '+' ? 1 : 0), *last = s.data() + s.size();
    double parsed = 0;
    std::errc ec = std::from_chars(first, last, parsed).ec;
    if (ec == std::errc::result_out_of_range) {
        long double wide = 0;
        ec = std::from_chars(first, last, wide).ec;
        parsed = std::abs(wide) > (long double)std::numeric_limits<double>::max() ? HUGE_VAL : double(wide);
    }
    if (ec != std::errc() || std::abs(parsed) > double(std::numeric_limits<tinyobj::real_t>::max()))
        return "the number " + quote(s) + " is out of range";
    *value = parsed;
    return "";
}

// Checks that tokens[first..] are numbers and that their count is one of
// `counts`; stores them in values[] when given (room for tokens.size() - first).
void checkNumbers(const std::vector<std::string_view> &tokens, size_t first, std::initializer_list<size_t> counts,
                  const std::string &path, int line, double *values = nullptr) {
    for (size_t i = first; i < tokens.size(); ++i) {
        double value = 0;
        std::string problem = parseNumber(tokens[i], &value);
        if (!problem.empty()) fail(path, line, std::string(tokens[0]) + ": " + problem);
        if (values) values[i - first] = value;
    }
    size_t found = tokens.size() - first;
    for (size_t count : counts)
        if (found == count) return;
    std::string expected;
    for (size_t count : counts) expected += (expected.empty() ? "" : " or ") + std::to_string(count);
    expected += *std::prev(counts.end()) == 1 ? " number" : " numbers";
    fail(path, line, std::string(tokens[0]) + ": expected " + expected + ", got " + std::to_string(found));
}

// The same, returning the values.
std::vector<double> numbersOf(const std::vector<std::string_view> &tokens, size_t first,
                              std::initializer_list<size_t> counts, const std::string &path, int line) {
    std::vector<double> values(tokens.size() - first);
    checkNumbers(tokens, first, counts, path, line, values.data());
    return values;
}

// ---------------------------------------------------------------------------
// OBJ check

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
    // At most v/vt/vn: a fixed array, no allocation per corner (a big mesh
    // has millions of them).
    std::array<std::string_view, 3> field;
    size_t fieldCount = 0;
    bool tooMany = false;
    size_t start = 0;
    while (true) {
        size_t slash = token.find('/', start);
        std::string_view part = token.substr(start, slash == std::string_view::npos ? std::string_view::npos : slash - start);
        if (fieldCount < field.size()) field[fieldCount++] = part;
        else tooMany = true;
        if (slash == std::string_view::npos) break;
        start = slash + 1;
    }
    struct FieldView {
        const std::array<std::string_view, 3> &field;
        size_t count;
        size_t size() const { return count; }
        std::string_view operator[](size_t i) const { return field[i]; }
    } fields{field, fieldCount};
    bool wellFormed = !tooMany && !fields[0].empty() && !(fields.size() == 2 && fields[1].empty()) &&
                      !(fields.size() == 3 && fields[2].empty());
    if (!wellFormed)
        fail(path, line, keyword + ": expected v, v/vt, v//vn or v/vt/vn, got " + quote(token));

    auto checkIndex = [&](std::string_view field, size_t defined, size_t inFile, const char *kind,
                          const char *kinds) {
        size_t i = (field[0] == '+' || field[0] == '-') ? 1 : 0;
        bool digitsOnly = i < field.size() && field.size() - i <= 10;
        long long index = 0;
        for (size_t k = i; k < field.size() && digitsOnly; ++k) {
            digitsOnly = isDigit(field[k]);
            index = index * 10 + (field[k] - '0');
        }
        if (!digitsOnly) index = 0;
        if (field[0] == '-') index = -index;
        if (!digitsOnly || std::llabs(index) > std::numeric_limits<int>::max())
            fail(path, line, keyword + ": expected an index, got " + quote(field) + " in " + quote(token));
        if (index == 0) fail(path, line, keyword + ": " + kind + " index 0 in " + quote(token) + " (OBJ indices start at 1)");
        if (index > 0 && size_t(index) > inFile)
            fail(path, line, keyword + ": " + kind + " index " + std::to_string(index) + " is out of range (the file has " +
                                 std::to_string(inFile) + " " + std::string(inFile == 1 ? kind : kinds) + ")");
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

}  // namespace

std::string resolveAgainst(const fs::path &folder, const std::string &name) {
    fs::path p(name);
    if (p.is_absolute() || folder.empty()) return p.lexically_normal().string();
    return (folder / p).lexically_normal().string();
}

ObjScan scanObj(const std::string &text, const std::string &path) {
    ObjScan scan;
    std::vector<SourceLine> lines = splitLines(text, path, &scan.text);
    AttributeCounts total;
    for (const SourceLine &line : lines) {
        std::string_view keyword = firstToken(line.text);
        if (keyword == "v") ++total.v;
        else if (keyword == "vt") ++total.vt;
        else if (keyword == "vn") ++total.vn;
    }

    static const std::set<std::string_view> kIgnored = {
        "o", "g", "s", "mg", "vp", "bevel", "c_interp", "d_interp", "lod", "shadow_obj", "trace_obj",
        "ctech", "stech", "maplib", "usemap", "cstype", "deg", "bmat", "step", "parm", "trim", "hole",
        "scrv", "sp", "end", "con"};
    AttributeCounts sofar;
    fs::path folder = fs::path(path).parent_path();
    std::vector<std::string_view> tokens;
    for (const SourceLine &line : lines) {
        tokensOf(line.text, tokens);
        if (tokens.empty()) continue;
        std::string_view keyword = tokens[0];
        int n = line.number;
        if (keyword == "v") {
            // x y z, with an optional w or an r g b colour (tinyobjloader's extension).
            checkNumbers(tokens, 1, {3, 4, 6}, path, n);
            scan.vertexLine.push_back(n);
            ++sofar.v;
        } else if (keyword == "vn") {
            checkNumbers(tokens, 1, {3}, path, n);
            scan.normalLine.push_back(n);
            ++sofar.vn;
        } else if (keyword == "vt") {
            checkNumbers(tokens, 1, {1, 2, 3}, path, n);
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
            std::string_view rest = line.text.substr(line.text.find("mtllib") + 6);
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
    return scan;
}

// ---------------------------------------------------------------------------
// MTL check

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
    }
    scan.blocks.push_back(current);
    return scan;
}

}  // namespace rt::obj_detail
