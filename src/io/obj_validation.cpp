// The OBJ line check (see obj_validation.h). The grammar accepted here is
// tinyobjloader's, only strict: what passes is read by tinyobjloader the way
// it reads here.
#include "raytracer/io/obj_validation.h"

#include <array>
#include <cstdlib>
#include <limits>
#include <string>

#include "raytracer/core/error.h"

namespace rt::obj_detail {

namespace fs = std::filesystem;

// ---------------------------------------------------------------------------
// OBJ check

namespace {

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

ObjScan scanObj(const std::string &text, const std::string &path, const ObjLimits &limits) {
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
    uint64_t triangles = 0;
    auto checkCount = [&](size_t count, const char *what, int line) {
        if (count > limits.attributes)
            fail(path, line, std::string("more than ") + std::to_string(limits.attributes) + " " + what +
                                 ", more than the mesh's indices can address");
    };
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
            checkCount(++sofar.v, "vertices", n);
        } else if (keyword == "vn") {
            checkNumbers(tokens, 1, {3}, path, n);
            scan.normalLine.push_back(n);
            checkCount(++sofar.vn, "normals", n);
        } else if (keyword == "vt") {
            checkNumbers(tokens, 1, {1, 2, 3}, path, n);
            scan.uvLine.push_back(n);
            checkCount(++sofar.vt, "texture coordinates", n);
        } else if (keyword == "f") {
            checkElement(tokens, 3, sofar, total, path, n);
            scan.faceLine.push_back(n);
            triangles += tokens.size() - 3;  // a fan of corners - 2
            if (triangles > limits.triangles)
                fail(path, n, "more than " + std::to_string(limits.triangles) +
                                  " triangles, more than the scene's triangle indices can address");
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

}  // namespace rt::obj_detail
