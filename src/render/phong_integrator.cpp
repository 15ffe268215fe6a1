#include "raytracer/render/integrator.h"

#include <new>

#include "raytracer/core/uninitialized.h"
#include "raytracer/render/optics.h"

namespace rt {

Color PhongIntegrator::radiance(const Scene &scene, const Ray &cameraRay, SampleContext &context) const {
    return trace(scene, cameraRay, 0, context);
}

namespace {

// I * (kd C max(N.L, 0) + ks specularcolor max(N.H, 0)^n): the coursework
// term, with the specular part deliberately not gated by N.L.
// x^n, exact repeated squaring for whole exponents (the common case, and
// much cheaper than powf), powf otherwise.
inline Float specularPower(Float x, Float n) {
    if (x <= 0) return 0;
    if (n == std::floor(n) && n < 1024) {
        unsigned e = unsigned(n);
        Float result = 1;
        while (e) {
            if (e & 1) result *= x;
            x *= x;
            e >>= 1;
        }
        return result;
    }
    return std::pow(x, n);
}

inline Color blinnPhong(const Material &m, const Color &albedo, const Vec3 &n, const Vec3 &view, const Vec3 &toLight,
                        const Color &intensity) {
    Vec3 h = view + toLight;
    Float h2 = lengthSquared(h);
    Float specular = 0;
    if (h2 > 0 && m.ks > 0) specular = specularPower(dot(n, h) * inverseSqrt(h2), m.specularExponent);
    Color diffuse = albedo * (m.kd * std::max(dot(n, toLight), Float(0)));
    return intensity * (diffuse + m.specularColor * (m.ks * specular));
}

}  // namespace

// No shadow ray where the light adds nothing anyway: behind the surface and
// outside the highlight.
bool PhongIntegrator::shadowQuery(const Shading &s, const Vec3 &lightPosition, const Color &intensity, Ray *shadow,
                                  Float *tMax, Color *unshadowed) {
    const SurfaceInteraction &si = s.si;
    Vec3 toLight = lightPosition - si.p;
    Float distance2 = lengthSquared(toLight);
    if (!(distance2 > 0)) return false;
    toLight = toLight * inverseSqrt(distance2);
    *unshadowed = blinnPhong(*s.material, s.albedo, s.n, s.view, toLight, intensity);
    if (isBlack(*unshadowed)) return false;
    Vec3 shadowStart = si.shadowRayOrigin(toLight);
    Vec3 toLightFromStart = lightPosition - shadowStart;
    Float inverseShadowDistance = inverseSqrt(lengthSquared(toLightFromStart));
    Float shadowDistance = lengthSquared(toLightFromStart) * inverseShadowDistance;
    *shadow = Ray{shadowStart, toLightFromStart * inverseShadowDistance};
    // Anything strictly between the point and the light blocks it; short of
    // the light by 0.01% of the way and by more than the rounding of its
    // point (an arealight's own triangles are in the scene: see shadowReach).
    *tMax = std::min(shadowDistance * (1 - Float(1e-4)),
                     shadowDistance - Float(4e-6) * maxComponent(abs(lightPosition)));
    return true;
}

PhongIntegrator::Shading PhongIntegrator::shadingAt(const Scene &scene, const Ray &ray, const Hit &hit) const {
    Shading s;
    s.si = scene.interaction(ray, hit);
    s.material = &scene.materials[size_t(s.si.material)];
    s.view = -ray.d;
    // Shade with the normal facing the viewer.
    s.n = faceForward(s.si.shadingNormal, s.view);
    s.albedo = scene.surfaceColor(s.si);
    return s;
}

Color PhongIntegrator::lightContribution(const Scene &scene, const Shading &s, const Light &light,
                                         SampleContext &context) const {
    auto shade = [&](const Vec3 &lightPosition, const Color &intensity) -> Color {
        Ray shadow;
        Float tMax;
        Color unshadowed;
        if (!shadowQuery(s, lightPosition, intensity, &shadow, &tMax, &unshadowed)) return Color(0);
        ++context.rays;
        Color visible = scene.transmittance(shadow, tMax);
        // Blocked adds nothing, even where the unshadowed term overflowed (0 * inf).
        if (isBlack(visible)) return Color(0);
        return visible * unshadowed;
    };
    if (const auto *point = std::get_if<PointLight>(&light)) return shade(point->position, point->intensity);
    const AreaLight &area = std::get<AreaLight>(light);
    // One-sided: a point behind the emitting side receives nothing.
    if (dot(s.si.p - area.position, area.normal()) <= 0) return Color(0);
    int columns, rows;
    areaLightGrid(area.samples, &columns, &rows);
    Color areaSum(0);
    for (int i = 0; i < area.samples; ++i) {
        Float u = (Float(i % columns) + context.rng().uniform()) / Float(columns);
        Float v = (Float(i / columns) + context.rng().uniform()) / Float(rows);
        areaSum += shade(area.pointAt(u, v), area.intensity);
    }
    return areaSum / Float(area.samples);
}

Color PhongIntegrator::trace(const Scene &scene, const Ray &ray, int depth, SampleContext &context) const {
    ++context.rays;
    Hit hit;
    if (!scene.intersect(ray, kInfinity, &hit)) return scene.settings.background;
    Shading s = shadingAt(scene, ray, hit);
    Color direct(0);
    for (const Light &light : scene.lights) direct += lightContribution(scene, s, light, context);
    return finish(scene, ray, s, direct, depth, context);
}

namespace {

// The ambient, emitted and directly lit part of a hit's colour.
inline Color localColor(const Scene &scene, const Material &m, const Color &albedo, const Color &direct) {
    Color local = albedo * scene.settings.ambient * m.kd + m.emission;
    local += direct;
    return local;
}

// A mirror's colour: its own part and what it reflects.
inline Color mirrorColor(const Color &local, const Color &reflected, Float reflectivity) {
    return local * (1 - reflectivity) + reflected * reflectivity;
}

// The ray leaving hit point si in `direction`.
inline Ray spawnRay(const SurfaceInteraction &si, const Vec3 &direction) {
    return Ray{si.spawnOrigin(direction), direction};
}

// Mirror bounces traced together, at most this deep (deeper ones go on one
// ray at a time).
constexpr int kMaxBatchedBounces = 16;

}  // namespace

void PhongIntegrator::radianceBatch(const Scene &scene, const Ray *cameraRays, uint32_t active,
                                    SampleContext *contexts, Color *out) const {
    if (scene.hasTranslucent()) {
        Integrator::radianceBatch(scene, cameraRays, active, contexts, out);
        return;
    }
    // The rays of the block go on together while they meet plain mirrors:
    // at depth d the lanes of `alive` trace current[i]. A lane that meets
    // anything else (or nothing) gets its colour there, value[d][i]; a mirror
    // keeps its own part and reflectivity for the way back, where each level
    // is folded into the one above as finish() does.
    const int deepest = std::min(scene.settings.maxBounces, kMaxBatchedBounces);
    UninitializedArray<Ray, kRayBatch> rays[2];
    UninitializedArray<Color[kRayBatch], kMaxBatchedBounces + 1> value;
    UninitializedArray<Color[kRayBatch], kMaxBatchedBounces> mirrorLocal;
    Float reflectivity[kMaxBatchedBounces][kRayBatch];
    uint32_t mirrors[kMaxBatchedBounces + 1] = {};
    const Ray *current = cameraRays;
    uint32_t alive = active;
    int depth = 0;
    for (;; ++depth) {
        Hit hits[kRayBatch];
        uint32_t hitMask = scene.intersectBatch(current, kUnlimitedBatch, alive, hits);
        // Built only for the rays that hit (a whole array would be zeroed first).
        UninitializedArray<Shading, kRayBatch> shading;
        UninitializedArray<Color, kRayBatch> direct;
        for (uint32_t m = alive; m; m &= m - 1) {
            int i = countTrailingZeros(m);
            ++contexts[i].rays;
            if (hitMask >> i & 1) {
                ::new (&shading[i]) Shading(shadingAt(scene, current[i], hits[i]));
                direct[i] = Color(0);
            } else {
                value[depth][i] = scene.settings.background;
            }
        }
        directLight(scene, shading.data(), hitMask, contexts, direct.data());
        Ray *next = rays[depth & 1].data();
        uint32_t continuing = 0;
        for (uint32_t m = hitMask; m; m &= m - 1) {
            int i = countTrailingZeros(m);
            const Shading &s = shading[i];
            const Material &material = *s.material;
            const bool plain = !material.isRefractive && !(material.opacity < 1);
            if (plain && !material.isReflective) {
                value[depth][i] = localColor(scene, material, s.albedo, direct[i]);  // what finish() gives
            } else if (plain && depth < deepest) {
                mirrorLocal[depth][i] = localColor(scene, material, s.albedo, direct[i]);
                reflectivity[depth][i] = material.reflectivity;
                next[i] = spawnRay(s.si, reflect(current[i].d, s.n));
                continuing |= 1u << i;
            } else {
                value[depth][i] = finish(scene, current[i], s, direct[i], depth, contexts[i]);
            }
        }
        mirrors[depth] = continuing;
        if (!continuing) break;
        current = next;
        alive = continuing;
    }
    for (int d = depth - 1; d >= 0; --d) {
        for (uint32_t m = mirrors[d]; m; m &= m - 1) {
            int i = countTrailingZeros(m);
            value[d][i] = mirrorColor(mirrorLocal[d][i], value[d + 1][i], reflectivity[d][i]);
        }
    }
    for (uint32_t m = active; m; m &= m - 1) {
        int i = countTrailingZeros(m);
        out[i] = value[0][i];
    }
}

void PhongIntegrator::directLight(const Scene &scene, const Shading *shading, uint32_t lanes,
                                  SampleContext *contexts, Color *direct) const {
    // Light by light, in the order trace() takes them, so every sum is the same.
    for (const Light &light : scene.lights) {
        const auto *point = std::get_if<PointLight>(&light);
        if (!point) {
            for (uint32_t m = lanes; m; m &= m - 1) {
                int i = countTrailingZeros(m);
                direct[i] += lightContribution(scene, shading[i], light, contexts[i]);
            }
            continue;
        }
        UninitializedArray<Ray, kRayBatch> shadows;
        Float tMax[kRayBatch];
        UninitializedArray<Color, kRayBatch> unshadowed;
        uint32_t queries = 0;
        for (uint32_t m = lanes; m; m &= m - 1) {
            int i = countTrailingZeros(m);
            if (shadowQuery(shading[i], point->position, point->intensity, &shadows[i], &tMax[i], &unshadowed[i])) {
                queries |= 1u << i;
                ++contexts[i].rays;
            }
        }
        uint32_t lit = queries & ~scene.occludedBatch(shadows.data(), tMax, queries);
        for (uint32_t m = lit; m; m &= m - 1) {
            int i = countTrailingZeros(m);
            direct[i] += unshadowed[i];
        }
    }
}

Color PhongIntegrator::finish(const Scene &scene, const Ray &ray, const Shading &s, const Color &direct, int depth,
                              SampleContext &context) const {
    const SurfaceInteraction &si = s.si;
    const Material &m = *s.material;
    const Vec3 &view = s.view, &n = s.n;
    const int maxBounces = scene.settings.maxBounces;
    Color local = localColor(scene, m, s.albedo, direct);
    auto spawn = [&](const Vec3 &direction) { return spawnRay(si, direction); };
    // A secondary ray of depth d is traced only while d <= nbounces.
    const bool canBounce = depth + 1 <= maxBounces;

    Color result;
    if (m.isRefractive) {
        // Entering or leaving from D against the outward geometric normal.
        bool entering = dot(ray.d, si.geometricNormal) < 0;
        Float eta = entering ? m.refractiveIndex : 1 / m.refractiveIndex;
        Vec3 facing = faceForward(si.shadingNormal, view);
        Float fresnel = fresnelDielectric(dot(view, facing), eta);
        Color reflected(0), refracted(0);
        Vec3 transmittedDir;
        bool transmits = fresnel < 1 && refract(ray.d, facing, eta, &transmittedDir);
        if (!transmits) fresnel = 1;  // total internal reflection: all reflected, once
        if (canBounce) {
            reflected = trace(scene, spawn(reflect(ray.d, facing)), depth + 1, context);
            if (transmits) refracted = trace(scene, spawn(transmittedDir), depth + 1, context);
        }
        result = local + reflected * fresnel + m.transmissionFilter * refracted * (1 - fresnel);
    } else if (m.isReflective) {
        Color reflected(0);
        if (canBounce) reflected = trace(scene, spawn(reflect(ray.d, n)), depth + 1, context);
        result = mirrorColor(local, reflected, m.reflectivity);
    } else {
        result = local;
    }

    if (m.opacity < 1) {
        // The (1 - o) fraction continues straight through; it counts as a
        // bounce so stacks of transparent surfaces stay bounded.
        Color through(0);
        if (canBounce) through = trace(scene, spawn(ray.d), depth + 1, context);
        result = result * m.opacity + m.transmissionFilter * through * (1 - m.opacity);
    }
    return result;
}

}  // namespace rt
