// Line-by-line checks of OBJ and MTL text, run before tinyobjloader sees it.
// tinyobjloader is lenient by design (it reads "v 1 abc 2" as (1, 0, 2),
// "f 1 2x 3" as a face, ignores unknown statements and only warns about
// out-of-range indices), so every line is checked here and a bad one is
// reported as FILE:LINE. The scans also record what tinyobjloader forgets:
// the line of every element and which keys each MTL block really set.
//
// Internal to the OBJ loader (src/io/obj_loader.cpp), hence obj_detail; the
// public interface is raytracer/io/obj_loader.h.
#pragma once

#include <cstdint>
#include <filesystem>
#include <initializer_list>
#include <map>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include "raytracer/scene/scene.h"

namespace rt::obj_detail {

// Throws InputError "FILE:LINE: reason".
[[noreturn]] void fail(const std::string &file, int line, const std::string &reason);

std::string quote(std::string_view s);

// The whole file. `context` names who asked for it ("" for the OBJ itself,
// or "mesh.obj:3: " for an mtllib line), so a missing MTL points at its
// mtllib; `what` says what the file is ("mesh", "material library").
std::string readTextFile(const std::string &path, const std::string &context, const std::string &what);

// `name` as written in an OBJ or MTL, resolved against that file's folder.
std::string resolveAgainst(const std::filesystem::path &folder, const std::string &name);

// --- text shared by both checks (src/io/obj_text.cpp) ---

struct SourceLine {
    int number;             // 1-based
    std::string_view text;  // without line ending and comment, in the cleaned text
};

// Splits exactly like tinyobjloader's safeGetline ("\n", "\r\n" or a lone
// "\r" end a line), cutting comments; `*cleaned` receives the text
// tinyobjloader should parse, and the lines' views point into it.
std::vector<SourceLine> splitLines(const std::string &text, const std::string &path, std::string *cleaned);

// Blank-separated tokens (tinyobjloader separates by blanks and tabs only);
// the first form reuses the capacity of `tokens` from line to line.
void tokensOf(std::string_view line, std::vector<std::string_view> &tokens);
std::vector<std::string_view> tokensOf(std::string_view line);
std::string_view firstToken(std::string_view line);

inline bool isDigit(char c) { return c >= '0' && c <= '9'; }

// Checks that tokens[first..] are numbers tinyobjloader reads as written
// and that their count is one of `counts` (else fail()s naming the line);
// stores them in values[] when given (room for tokens.size() - first).
void checkNumbers(const std::vector<std::string_view> &tokens, size_t first, std::initializer_list<size_t> counts,
                  const std::string &path, int line, double *values = nullptr);
// The same, returning the values.
std::vector<double> numbersOf(const std::vector<std::string_view> &tokens, size_t first,
                              std::initializer_list<size_t> counts, const std::string &path, int line);

// --- the two checks ---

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

// What one OBJ file may hold: tinyobjloader keeps indices as int, and the
// scene's primitive ids keep kPrimitiveIndexBits for a triangle's index.
struct ObjLimits {
    uint64_t attributes = uint64_t(INT32_MAX);                 // each of v, vt, vn
    uint64_t triangles = uint64_t(kPrimitiveIndexMask) + 1;  // after fan triangulation
};

// Checks every line of an OBJ file (`path` is for messages and mtllib paths).
ObjScan scanObj(const std::string &text, const std::string &path, const ObjLimits &limits = {});

struct MtlBlock {
    int line = 0;
    std::set<std::string> keys;
    std::map<std::string, int> lines;  // the line of each statement (the last, if repeated)
    // Last values of the colour and extension statements: tinyobjloader
    // reads "Kd 0.5" as (0.5, 0, 0) where the MTL spec means grey, and keeps
    // sigma_a/sigma_s/g only as unparsed text.
    std::map<std::string, std::vector<double>> values;
};

struct MtlScan {
    std::string text;
    std::vector<MtlBlock> blocks;  // in the order tinyobjloader stores the materials
};

// Validates each line of an MTL file and records which keys every newmtl
// block really contains (tinyobjloader fills defaults for the others).
MtlScan scanMtl(const std::string &text, const std::string &path);

}  // namespace rt::obj_detail
