// OBJ/MTL loading. tinyobjloader parses; this file decides what the result
// means. Every line is first checked (obj_validation.h), so a bad one is
// reported as FILE:LINE before tinyobjloader sees the text. Its
// triangulation is not used: polygons are ear-clipped (geometry/polygon.h).
#include "raytracer/io/obj_loader.h"

#include <tiny_obj_loader.h>

#include <cmath>
#include <filesystem>
#include <istream>
#include <map>
#include <set>
#include <streambuf>
#include <utility>

#include "raytracer/core/error.h"
#include "raytracer/geometry/polygon.h"
#include "raytracer/io/obj_validation.h"

namespace rt {

namespace fs = std::filesystem;

namespace {

using obj_detail::fail;
using obj_detail::MtlBlock;
using obj_detail::MtlScan;
using obj_detail::ObjScan;
using obj_detail::quote;
using obj_detail::readTextFile;
using obj_detail::resolveAgainst;
using obj_detail::scanMtl;
using obj_detail::scanObj;

// A read-only stream over a string, without copying it (tinyobjloader
// takes its input as std::istream).
class StringViewBuffer : public std::streambuf {
public:
    explicit StringViewBuffer(const std::string &text) {
        char *begin = const_cast<char *>(text.data());  // never written: the buffer only reads
        setg(begin, begin, begin + text.size());
    }
};
// ---------------------------------------------------------------------------
// MTL mapping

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
    out.where = path + ":" + std::to_string(block.line) + ": newmtl " + quote(m.name);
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
        auto line = block.lines.find("map_Kd");
        out.textureWhere = path + ":" + std::to_string(line == block.lines.end() ? block.line : line->second);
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
    StringViewBuffer buffer(scan.text);
    std::istream stream(&buffer);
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
// OBJ loading

ObjMesh loadObj(const std::string &path) { return loadObjFromText(readTextFile(path, "", "mesh"), path); }

ObjMesh loadObjFromText(const std::string &text, const std::string &path) {
    ObjScan scan = scanObj(text, path);

    std::vector<tinyobj::material_t> libraryMaterials;
    std::map<std::string, int> byName;
    ObjMesh mesh;
    std::set<std::string> loadedLibraries;
    for (const ObjScan::Library &library : scan.libraries) {
        if (!loadedLibraries.insert(library.path).second) continue;
        mesh.libraries.push_back(library.path);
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
    StringViewBuffer buffer(scan.text);
    std::istream stream(&buffer);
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
    // Reused from face to face: a big mesh has millions of them.
    std::vector<Vec3> polygon;
    std::vector<std::array<uint32_t, 3>> pieces;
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
            polygon.clear();
            for (size_t k = 0; k < corners; ++k) {
                // The scan checked every index; this guards against a disagreement with tinyobjloader.
                if (idx[k].vertex_index < 0 || size_t(idx[k].vertex_index) >= vertexCount ||
                    idx[k].normal_index >= int(mesh.normals.size()) || idx[k].texcoord_index >= int(mesh.uvs.size()))
                    fail(path, line, "f: index out of range");
                polygon.push_back(mesh.positions[size_t(idx[k].vertex_index)]);
            }
            bool exact = true;
            // A triangle is kept as written even when degenerate: the scene
            // loader skips (and counts) those after the transform.
            if (corners == 3) pieces.assign(1, {0, 1, 2});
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

}  // namespace rt
