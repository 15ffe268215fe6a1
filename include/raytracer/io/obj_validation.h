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

#include <filesystem>
#include <map>
#include <set>
#include <string>
#include <string_view>
#include <vector>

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

// Checks every line of an OBJ file (`path` is for messages and mtllib paths).
ObjScan scanObj(const std::string &text, const std::string &path);

struct MtlBlock {
    int line = 0;
    std::set<std::string> keys;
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
