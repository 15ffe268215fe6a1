#include "raytracer/render/integrator.h"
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

Color PhongIntegrator::directLighting(const Scene &scene, const SurfaceInteraction &si, const Vec3 &n,
                                      const Vec3 &view, const Color &albedo, const Material &m,
                                      SampleContext &context) const {
    Color sum(0);
    auto shade = [&](const Vec3 &lightPosition, const Color &intensity) -> Color {
        Vec3 toLight = lightPosition - si.p;
        Float distance2 = lengthSquared(toLight);
        if (!(distance2 > 0)) return Color(0);
        toLight = toLight * inverseSqrt(distance2);
        // The shadow ray leaves from the (possibly lifted) shadow origin.
        Vec3 shadowStart = offsetRayOrigin(si.shadowOrigin, si.geometricNormal, toLight);
        Vec3 toLightFromStart = lightPosition - shadowStart;
        Float inverseShadowDistance = inverseSqrt(lengthSquared(toLightFromStart));
        Float shadowDistance = lengthSquared(toLightFromStart) * inverseShadowDistance;
        Ray shadow{shadowStart, toLightFromStart * inverseShadowDistance};
        ++context.rays;
        // Anything strictly between the point and the light blocks it.
        Color visible = scene.transmittance(shadow, shadowDistance * (1 - Float(1e-4)));
        if (isBlack(visible)) return Color(0);
        return visible * blinnPhong(m, albedo, n, view, toLight, intensity);
    };

    for (const Light &light : scene.lights) {
        if (const auto *point = std::get_if<PointLight>(&light)) {
            sum += shade(point->position, point->intensity);
            continue;
        }
        const AreaLight &area = std::get<AreaLight>(light);
        // One-sided: a point behind the emitting side receives nothing.
        if (dot(si.p - area.position, area.normal()) <= 0) continue;
        int columns, rows;
        areaLightGrid(area.samples, &columns, &rows);
        Color areaSum(0);
        for (int i = 0; i < area.samples; ++i) {
            Float s = (Float(i % columns) + context.rng.uniform()) / Float(columns);
            Float t = (Float(i / columns) + context.rng.uniform()) / Float(rows);
            areaSum += shade(area.pointAt(s, t), area.intensity);
        }
        sum += areaSum / Float(area.samples);
    }
    return sum;
}

Color PhongIntegrator::trace(const Scene &scene, const Ray &ray, int depth, SampleContext &context) const {
    ++context.rays;
    Hit hit;
    if (!scene.intersect(ray, kInfinity, &hit)) return scene.settings.background;
    SurfaceInteraction si = scene.interaction(ray, hit);
    const Material &m = scene.materials[size_t(si.material)];
    const int maxBounces = scene.settings.maxBounces;

    Vec3 view = -ray.d;
    // Shade with the normal facing the viewer.
    Vec3 n = faceForward(si.shadingNormal, view);
    Color albedo = scene.surfaceColor(si);

    Color local = albedo * scene.settings.ambient * m.kd + m.emission;
    local += directLighting(scene, si, n, view, albedo, m, context);

    auto spawn = [&](const Vec3 &direction) {
        return Ray{offsetRayOrigin(si.p, si.geometricNormal, direction), direction};
    };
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
        result = local * (1 - m.reflectivity) + reflected * m.reflectivity;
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
