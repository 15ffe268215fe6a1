// Wavefront OBJ + MTL through tinyobjloader, mapped onto our Material as
// SCENE_FORMAT.md says. The result is plain arrays; the scene loader turns it
// into render triangles.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "raytracer/core/math.h"
#include "raytracer/geometry/polygon.h"  // triangulatePolygon, used by loadObj
#include "raytracer/scene/material.h"

namespace rt {

// One MTL material. Only the keys the MTL file actually set are present, so
// the JSON `material` of the mesh can fill in the rest (mergeMaterial).
struct MtlMaterial {
    std::string name;
    std::optional<Color> diffuseColor;        // Kd (implies kd = 1)
    std::optional<Color> specularColor;       // Ks (ks = 1 if non-zero)
    std::optional<Float> specularExponent;    // Ns
    std::optional<Color> emission;            // Ke
    std::optional<Float> refractiveIndex;     // Ni
    std::optional<Float> opacity;             // d (or 1 - Tr)
    std::optional<bool> isRefractive;         // illum 4, 6 or 7
    std::optional<Color> transmissionFilter;  // Tf
    std::optional<Float> roughness;           // Pr
    std::optional<Float> metallic;            // Pm
    std::optional<std::string> texturePath;   // map_Kd, resolved against the MTL's folder
    std::string textureWhere;                 // "FILE.mtl:LINE" of the map_Kd, for messages
    std::string where;                        // "FILE.mtl:LINE: newmtl NAME", for messages
    std::optional<Color> sigmaA;              // extension lines
    std::optional<Color> sigmaS;
    std::optional<Float> g;
};

// The JSON material (`base`, already holding defaults for what JSON lacks)
// with every key the MTL set replacing it. `texture` is left for the caller,
// which loads `texturePath` once through its texture cache.
Material mergeMaterial(const MtlMaterial &mtl, const Material &base);

struct ObjMesh {
    std::vector<Vec3> positions;
    std::vector<Vec3> normals;  // may be empty
    std::vector<Vec2> uvs;      // may be empty
    struct Triangle {
        uint32_t position[3];
        int32_t normal[3];  // -1 when the face has no vn: flat shading
        int32_t uv[3];      // -1 when the face has no vt: uv (0, 0)
        int32_t material;   // index into materials, -1 for none (use the JSON one)
    };
    std::vector<Triangle> triangles;
    std::vector<MtlMaterial> materials;
    std::vector<std::string> libraries;  // the MTL files read, in order
};

// Loads an OBJ (and the MTL files it names, relative to the OBJ's folder).
// Polygons are triangulated (concave ones correctly, by ear clipping);
// 3-corner faces are kept as written, even degenerate ones, and polygons of
// zero area give no triangles.
// Throws InputError "FILE:LINE: reason" for a missing/unreadable OBJ or MTL,
// or a malformed line.
ObjMesh loadObj(const std::string &path);
// The same for OBJ text already in memory; `path` names it and places its
// MTL files.
ObjMesh loadObjFromText(const std::string &text, const std::string &path);

// scale, then rotate (right-hand rule about `rotateAxis`, degrees), then
// translate. Normals are transformed by the inverse transpose.
struct MeshTransform {
    Vec3 scale{1};
    Vec3 rotateAxis{0, 1, 0};
    Float rotateDegrees = 0;
    Vec3 translate{0};
    Vec3 applyToPoint(const Vec3 &p) const;
    Vec3 applyToNormal(const Vec3 &n) const;  // returns a unit vector
};

// Applies `transform` to positions and normals. A negative determinant (an
// odd number of negative scale factors) mirrors the mesh, which would turn
// every triangle's winding inside out, so the winding of each triangle is
// flipped back: geometric normals keep pointing outward.
void transformMesh(ObjMesh *mesh, const MeshTransform &transform);

}  // namespace rt
