// The render-ready scene: geometry, materials, lights, camera and settings.
// The loader fills it, build() makes the BVH, and rendering only reads it.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "raytracer/accel/bvh.h"
#include "raytracer/core/ray.h"
#include "raytracer/geometry/cylinder.h"
#include "raytracer/geometry/hit.h"
#include "raytracer/geometry/sphere.h"
#include "raytracer/geometry/triangle.h"
#include "raytracer/scene/camera.h"
#include "raytracer/scene/light.h"
#include "raytracer/scene/material.h"
#include "raytracer/scene/texture.h"

namespace rt {

enum class RenderMode { Binary, Phong, PathTracing };
enum class ToneMapping { Linear, Reinhard, Exponential, Aces };

struct RenderSettings {
    RenderMode mode = RenderMode::Phong;
    int maxBounces = 8;
    Color background{0};
    Color ambient{0};
    Float exposure = 1;
    ToneMapping toneMapping = ToneMapping::Linear;
    Float gamma = 1;        // used when !srgb
    bool srgb = false;      // gamma "srgb"
};

// A primitive id packs its kind into the top two bits and the index into
// that kind's array below them.
enum class PrimitiveKind : uint32_t { Triangle = 0, Sphere = 1, Cylinder = 2 };
constexpr uint32_t kPrimitiveIndexBits = 30;
constexpr uint32_t kPrimitiveIndexMask = (1u << kPrimitiveIndexBits) - 1;
inline uint32_t makePrimitiveId(PrimitiveKind kind, uint32_t index) {
    return (uint32_t(kind) << kPrimitiveIndexBits) | index;
}
inline PrimitiveKind primitiveKind(uint32_t id) { return PrimitiveKind(id >> kPrimitiveIndexBits); }
inline uint32_t primitiveIndex(uint32_t id) { return id & kPrimitiveIndexMask; }

// Shading data of the closest hit, computed once per hit.
struct SurfaceInteraction {
    Vec3 p;
    Vec3 geometricNormal;  // outward (spheres, cylinders) or by winding (triangles)
    Vec3 shadingNormal;    // unit; interpolated for smooth meshes, same side as geometricNormal
    Vec3 shadowOrigin;     // p, or on smooth meshes p lifted toward geometricNormal
    // The magnitude whose rounding p carries (offsetRayOrigin): |p| on a
    // triangle, |centre| + radius (+ half height) on a sphere or cylinder,
    // whose points come from the centre, however near the origin they lie.
    Float offsetScale = 0;
    int material = 0;
    // Which primitive and where on it, for the texture coordinates, which
    // are computed only when a texture needs them (textureCoordinates).
    uint32_t primitive = 0;
    Float b1 = 0, b2 = 0;

    // Where a shadow ray toward `direction` starts, just off the surface:
    // from shadowOrigin on the side geometricNormal points to, from p on
    // the other, where the lifted point lies behind the surface and the ray
    // would hit it (a smooth sphere seen and lit from inside came out black).
    Vec3 shadowRayOrigin(const Vec3 &direction) const {
        return offsetRayOrigin(dot(direction, geometricNormal) < 0 ? p : shadowOrigin, geometricNormal, direction,
                               offsetScale);
    }
    // Where any other ray toward `direction` starts: p, just off the surface.
    Vec3 spawnOrigin(const Vec3 &direction) const {
        return offsetRayOrigin(p, geometricNormal, direction, offsetScale);
    }
};

class Scene {
public:
    RenderSettings settings;
    Camera camera;
    std::vector<Material> materials;
    std::vector<Texture> textures;
    // Every file the scene was read from (the JSON, OBJ and MTL files,
    // textures), in the order read: what a partial film or checkpoint hashes
    // to tell whether it belongs to this scene.
    std::vector<std::string> sourceFiles;
    std::vector<Light> lights;
    std::vector<Sphere> spheres;
    std::vector<Cylinder> cylinders;
    std::vector<TriangleGeometry> triangles;
    std::vector<TriangleShading> triangleShading;

    // Makes the BVH over every primitive. Call once, after loading.
    void build();

    // Closest hit with 0 < t < tMax.
    bool intersect(const Ray &ray, Float tMax, Hit *hit) const;
    // Any hit with 0 < t < tMax (shadow rays).
    bool occluded(const Ray &ray, Float tMax) const;
    // Up to kRayBatch coherent rays at once (see Bvh::intersectBatch): the
    // mask of rays among `active` that hit (hits[i] filled) or are blocked.
    uint32_t intersectBatch(const Ray *rays, const Float *tMax, uint32_t active, Hit *hits) const;
    uint32_t occludedBatch(const Ray *rays, const Float *tMax, uint32_t active) const;
    // Whether any material has opacity < 1 (shadow rays then need
    // transmittance(), not occluded()).
    bool hasTranslucent() const { return hasTranslucent_; }
    // Fraction of light that reaches distance tMax along the ray, through
    // surfaces with opacity < 1 (tinted by transmissionfilter); 0 if an
    // opaque surface is in the way, or past kMaxTransparentCrossings. With
    // `media`, the stretches inside a subsurface material (entered through
    // its surface along the ray, or from the start inside `startMedium`: a
    // ray leaving a point of its surface inward) also absorb and scatter
    // away exp(-(sigma_a + sigma_s) d), as the path tracer's random walk
    // does.
    Color transmittance(const Ray &ray, Float tMax, bool media = false,
                        const Material *startMedium = nullptr) const;
    // The most surfaces of opacity < 1 one shadow ray crosses, and one path
    // passes straight through.
    static constexpr int kMaxTransparentCrossings = 1024;

    SurfaceInteraction interaction(const Ray &ray, const Hit &hit) const;
    // (u, v) of SCENE_FORMAT.md "Texture coordinates" at the hit.
    Vec2 textureCoordinates(const SurfaceInteraction &si) const;
    // The texture-or-diffuse colour C of the spec at this point.
    Color surfaceColor(const SurfaceInteraction &si) const;

    size_t primitiveCount() const { return primitiveCount_; }
    const Bvh &bvh() const { return bvh_; }
    // Whether nothing reaches into the convex cone of the points p with
    // dot(normals[i], p - apex) >= 0 (Bvh::coneMissesAll), each sphere and
    // cylinder tested by its bounding sphere rather than its box: a
    // sphere's box reaches far past it into the corners around it.
    bool coneMissesAll(const double apex[3], const double (*normals)[3], int planes) const;
    // Wall time build() took (reported by --timings).
    double buildSeconds() const { return buildSeconds_; }

private:
    // One primitive, whatever its kind; the BVH calls it for spheres and
    // cylinders (triangles it tests itself, four at a time).
    bool intersectPrimitive(uint32_t id, const Ray &ray, Float tMax, Hit *hit) const;
    int primitiveMaterial(uint32_t id) const;

    Bvh bvh_;
    size_t primitiveCount_ = 0;
    bool hasTranslucent_ = false;
    double buildSeconds_ = 0;
};

}  // namespace rt
