#include "raytracer/scene/scene.h"

#include <chrono>

namespace rt {

void areaLightGrid(int samples, int *columns, int *rows) {
    int n = std::max(samples, 1);
    int c = int(std::lround(std::sqrt(Float(n))));
    c = std::max(c, 1);
    *columns = c;
    *rows = (n + c - 1) / c;
}

void Scene::build() {
    auto start = std::chrono::steady_clock::now();
    std::vector<uint32_t> triangleIds(triangles.size());
    for (size_t i = 0; i < triangles.size(); ++i)
        triangleIds[i] = makePrimitiveId(PrimitiveKind::Triangle, uint32_t(i));
    std::vector<Aabb> otherBounds;
    std::vector<uint32_t> otherIds;
    otherBounds.reserve(spheres.size() + cylinders.size());
    otherIds.reserve(otherBounds.capacity());
    for (size_t i = 0; i < spheres.size(); ++i) {
        otherBounds.push_back(spheres[i].bounds());
        otherIds.push_back(makePrimitiveId(PrimitiveKind::Sphere, uint32_t(i)));
    }
    for (size_t i = 0; i < cylinders.size(); ++i) {
        otherBounds.push_back(cylinders[i].bounds());
        otherIds.push_back(makePrimitiveId(PrimitiveKind::Cylinder, uint32_t(i)));
    }
    bvh_.build(triangles, triangleIds, otherBounds, otherIds);
    primitiveCount_ = triangles.size() + otherBounds.size();

    hasTranslucent_ = false;
    for (const Material &m : materials) hasTranslucent_ |= m.opacity < 1;
    buildSeconds_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

inline bool Scene::intersectPrimitive(uint32_t id, const Ray &ray, Float tMax, Hit *hit) const {
    uint32_t index = primitiveIndex(id);
    switch (primitiveKind(id)) {
    case PrimitiveKind::Triangle:
        return triangles[index].intersect(ray, tMax, &hit->t, &hit->b1, &hit->b2);
    case PrimitiveKind::Sphere:
        return spheres[index].intersect(ray, tMax, &hit->t);
    case PrimitiveKind::Cylinder:
        return cylinders[index].intersect(ray, tMax, &hit->t, &hit->b1);
    }
    return false;
}

bool Scene::intersect(const Ray &ray, Float tMax, Hit *hit) const {
    return bvh_.intersect(ray, tMax, hit, [this](uint32_t id, const Ray &r, Float limit, Hit *candidate) {
        return intersectPrimitive(id, r, limit, candidate);
    });
}

bool Scene::occluded(const Ray &ray, Float tMax) const {
    return bvh_.occluded(ray, tMax, [this](uint32_t id, const Ray &r, Float limit) {
        Hit scratch;
        return intersectPrimitive(id, r, limit, &scratch);
    });
}

uint32_t Scene::intersectBatch(const Ray *rays, const Float *tMax, uint32_t active, Hit *hits) const {
    return bvh_.intersectBatch(rays, tMax, active, hits, [this](uint32_t id, const Ray &r, Float limit, Hit *candidate) {
        return intersectPrimitive(id, r, limit, candidate);
    });
}

uint32_t Scene::occludedBatch(const Ray *rays, const Float *tMax, uint32_t active) const {
    return bvh_.occludedBatch(rays, tMax, active, [this](uint32_t id, const Ray &r, Float limit) {
        Hit scratch;
        return intersectPrimitive(id, r, limit, &scratch);
    });
}

int Scene::primitiveMaterial(uint32_t id) const {
    uint32_t index = primitiveIndex(id);
    switch (primitiveKind(id)) {
    case PrimitiveKind::Triangle: return triangleShading[index].material;
    case PrimitiveKind::Sphere: return spheres[index].material;
    case PrimitiveKind::Cylinder: return cylinders[index].material;
    }
    return 0;
}

Color Scene::transmittance(const Ray &ray, Float tMax, bool media, const Material *startMedium) const {
    if (!media) startMedium = nullptr;
    auto absorbed = [](const Material &m, Float distance) { return exp(-(m.sigmaA + m.sigmaS) * distance); };
    if (!hasTranslucent_) {
        // Every surface is opaque: the light passes only if none is in the
        // way, and then never leaves the medium it started in.
        if (occluded(ray, tMax)) return Color(0);
        return startMedium ? absorbed(*startMedium, tMax) : Color(1);
    }
    // Most shadow rays meet an opaque surface: find that with the early-exit
    // query first, ignoring translucent surfaces.
    auto opaque = [this](uint32_t id) { return materials[size_t(primitiveMaterial(id))].opacity >= 1; };
    bool blocked = bvh_.occluded(
        ray, tMax,
        [&](uint32_t id, const Ray &r, Float limit) {
            Hit scratch;
            return opaque(id) && intersectPrimitive(id, r, limit, &scratch);
        },
        opaque);
    if (blocked) return Color(0);
    // Walk from surface to surface; each partly transparent one passes
    // (1 - opacity) * transmissionfilter of the light.
    Color result(1);
    Ray walk = ray;
    Float remaining = tMax, travelled = 0;
    // The subsurface material the ray went into, and where.
    const Material *medium = startMedium;
    Float entered = 0;
    auto leaveMedium = [&](Float at) {
        if (!medium) return;
        result *= absorbed(*medium, at - entered);
        medium = nullptr;
    };
    for (int crossings = 0; crossings < kMaxTransparentCrossings; ++crossings) {
        Hit hit;
        if (!intersect(walk, remaining, &hit)) {
            leaveMedium(travelled + remaining);
            return result;
        }
        SurfaceInteraction si = interaction(walk, hit);
        const Material &m = materials[size_t(si.material)];
        if (m.opacity >= 1) return Color(0);
        result *= m.transmissionFilter * (1 - m.opacity);
        if (media && m.hasSubsurface()) {
            // The geometric normal points out of the object.
            if (dot(walk.d, si.geometricNormal) < 0) {
                if (!medium) {
                    medium = &m;
                    entered = travelled + hit.t;
                }
            } else if (medium == &m) {
                leaveMedium(travelled + hit.t);
            }
        }
        if (isBlack(result)) return result;
        Vec3 origin = si.spawnOrigin(walk.d);
        Float step = length(origin - walk.o);
        remaining -= step;
        travelled += step;
        if (remaining <= 0) {
            leaveMedium(travelled + remaining);
            return result;
        }
        walk.o = origin;
    }
    return Color(0);
}

bool Scene::coneMissesAll(const double apex[3], const double (*normals)[3], int planes) const {
    return bvh_.coneMissesAll(apex, normals, planes, [&](uint32_t id) {
        uint32_t index = primitiveIndex(id);
        Vec3 centre;
        double radius;
        switch (primitiveKind(id)) {
        case PrimitiveKind::Sphere:
            centre = spheres[index].center;
            radius = double(spheres[index].radius);
            break;
        case PrimitiveKind::Cylinder: {
            const Cylinder &c = cylinders[index];
            centre = c.center;
            radius = std::sqrt(double(c.radius) * double(c.radius) + double(c.halfHeight) * double(c.halfHeight));
            break;
        }
        default: return false;
        }
        // Wholly outside one plane, by more than a millionth of the radius.
        for (int i = 0; i < planes; ++i) {
            const double *n = normals[i];
            double along = n[0] * (double(centre.x) - apex[0]) + n[1] * (double(centre.y) - apex[1]) +
                           n[2] * (double(centre.z) - apex[2]);
            double reach = radius * (1 + 1e-6) * std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
            if (along < -reach) return true;
        }
        return false;
    });
}

SurfaceInteraction Scene::interaction(const Ray &ray, const Hit &hit) const {
    // Built in locals and stored once at the end: the result's memory may
    // alias the scene's as far as the compiler knows, so each field stored
    // early would be read back from memory (a stalled store-to-load
    // forward of three floats) instead of kept in registers.
    Vec3 p = ray.at(hit.t), geometricNormal, shadingNormal, shadowOrigin;
    Float offsetScale = 0;
    int material = 0;
    uint32_t index = primitiveIndex(hit.primitive);
    switch (primitiveKind(hit.primitive)) {
    case PrimitiveKind::Triangle: {
        const TriangleGeometry &g = triangles[index];
        const TriangleShading &s = triangleShading[index];
        Float b0 = 1 - hit.b1 - hit.b2;
        // Barycentric position is more accurate than o + t d far from the origin.
        p = g.v0 + g.e1 * hit.b1 + g.e2 * hit.b2;
        geometricNormal = g.geometricNormal();
        shadingNormal = geometricNormal;
        shadowOrigin = p;
        if (s.hasVertexNormals) {
            Vec3 n = s.normal[0] * b0 + s.normal[1] * hit.b1 + s.normal[2] * hit.b2;
            if (lengthSquared(n) > 0) shadingNormal = faceForward(normalize(n), geometricNormal);
            // Hanika 2021, "Hacking the Shadow Terminator" (Ray Tracing Gems
            // II, ch. 4): start shadow rays from the blend of p projected onto
            // each vertex's tangent plane (only ever pushed outward), so a
            // coarse smooth mesh does not shadow itself in jagged steps.
            const Vec3 vertex[3] = {g.v0, g.v0 + g.e1, g.v0 + g.e2};
            const Float weight[3] = {b0, hit.b1, hit.b2};
            Vec3 curved(0);
            for (int k = 0; k < 3; ++k) {
                Vec3 nk = faceForward(s.normal[k], geometricNormal);
                Float height = std::min(dot(p - vertex[k], nk), Float(0));
                curved += (p - nk * height) * weight[k];
            }
            shadowOrigin = curved;
        }
        material = s.material;
        offsetScale = maxComponent(abs(p));
        break;
    }
    case PrimitiveKind::Sphere: {
        const Sphere &s = spheres[index];
        geometricNormal = s.outwardNormal(p);
        // Re-project onto the surface to remove the error of o + t d.
        p = s.center + geometricNormal * s.radius;
        shadowOrigin = p;
        offsetScale = s.roundingScale();
        shadingNormal = geometricNormal;
        material = s.material;
        break;
    }
    case PrimitiveKind::Cylinder: {
        const Cylinder &c = cylinders[index];
        geometricNormal = c.outwardNormal(p, hit.b1);
        // Onto the surface, as for spheres.
        p = c.onSurface(p, hit.b1);
        shadowOrigin = p;
        offsetScale = c.roundingScale();
        shadingNormal = geometricNormal;
        material = c.material;
        break;
    }
    }
    SurfaceInteraction si;
    si.p = p;
    si.geometricNormal = geometricNormal;
    si.shadingNormal = shadingNormal;
    si.shadowOrigin = shadowOrigin;
    si.offsetScale = offsetScale;
    si.material = material;
    si.primitive = hit.primitive;
    si.b1 = hit.b1;
    si.b2 = hit.b2;
    return si;
}

Vec2 Scene::textureCoordinates(const SurfaceInteraction &si) const {
    uint32_t index = primitiveIndex(si.primitive);
    switch (primitiveKind(si.primitive)) {
    case PrimitiveKind::Triangle: {
        const TriangleShading &s = triangleShading[index];
        return s.uv[0] * (1 - si.b1 - si.b2) + s.uv[1] * si.b1 + s.uv[2] * si.b2;
    }
    case PrimitiveKind::Sphere: return spheres[index].uv(si.p);
    case PrimitiveKind::Cylinder: return cylinders[index].uv(si.p, si.b1);
    }
    return {};
}

Color Scene::surfaceColor(const SurfaceInteraction &si) const {
    const Material &m = materials[size_t(si.material)];
    if (m.texture < 0) return m.diffuseColor;
    Vec2 uv = textureCoordinates(si);
    return textures[size_t(m.texture)].sample(uv.x, uv.y, m.scaleU, m.scaleV);
}

}  // namespace rt
