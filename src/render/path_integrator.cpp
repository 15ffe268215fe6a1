#include "raytracer/render/bsdf.h"
#include "raytracer/render/integrator.h"
#include "raytracer/render/light_sampler.h"

namespace rt {

namespace {

// Veach 1997, power heuristic with beta = 2.
inline Float powerHeuristic(Float a, Float b) {
    Float a2 = a * a, b2 = b * b;
    return a2 + b2 > 0 ? a2 / (a2 + b2) : 0;
}

// Emitted radiance leaving the surface toward -rayDirection: one-sided, on
// the side of the geometric normal.
inline Color emitted(const Material &m, const SurfaceInteraction &si, const Vec3 &rayDirection) {
    if (!m.isEmissive() || dot(rayDirection, si.geometricNormal) >= 0) return Color(0);
    return m.emission;
}

constexpr int kRussianRouletteDepth = 5;  // Mitsuba's rr_depth

}  // namespace

PathIntegrator::PathIntegrator(const Scene &scene) : lights_(std::make_unique<LightSampler>(scene)) {}
PathIntegrator::~PathIntegrator() = default;

Color PathIntegrator::radiance(const Scene &scene, const Ray &cameraRay, SampleContext &context) const {
    const int maxBounces = scene.settings.maxBounces;
    Rng &rng = context.rng;
    Color result(0), throughput(1);
    Ray ray = cameraRay;
    bool lastWasDelta = true;
    Float lastPdf = 0;
    Vec3 lastPoint;

    for (int depth = 0;; ++depth) {
        ++context.rays;
        Hit hit;
        if (!scene.intersect(ray, kInfinity, &hit)) {
            // Constant environment; it is never light-sampled, so BSDF
            // sampling carries it with full weight.
            result += throughput * scene.settings.background;
            break;
        }
        SurfaceInteraction si = scene.interaction(ray, hit);
        const Material &m = scene.materials[size_t(si.material)];

        Color le = emitted(m, si, ray.d);
        if (!isBlack(le)) {
            Float weight = 1;
            if (!lastWasDelta && primitiveKind(hit.primitive) == PrimitiveKind::Triangle) {
                Float lightPdf = lights_->pdf(primitiveIndex(hit.primitive), lastPoint, si.p);
                weight = powerHeuristic(lastPdf, lightPdf);
            }
            result += throughput * le * weight;
        }
        // nbounces counts the bounces after the camera ray: at depth d a
        // light sample or a BSDF sample makes a path of d + 2 segments.
        if (depth >= maxBounces) break;

        Vec3 wo = -ray.d;
        bool entering = dot(ray.d, si.geometricNormal) < 0;
        SurfaceBsdf bsdf(m, scene.surfaceColor(si), si.shadingNormal, wo, entering);

        // Next-event estimation: every point light, and one point on one
        // emissive triangle combined with BSDF sampling by MIS.
        if (bsdf.hasSmoothLobes() && !lights_->empty()) {
            auto shadowed = [&](const Vec3 &target, const Vec3 &wi) {
                Vec3 start = offsetRayOrigin(si.shadowOrigin, si.geometricNormal, wi);
                Vec3 span = target - start;
                Float spanLength = length(span);
                ++context.rays;
                return scene.transmittance(Ray{start, span / spanLength}, spanLength * (1 - Float(1e-4)));
            };
            for (const PointLight &light : lights_->pointLights()) {
                Vec3 toLight = light.position - si.p;
                Float d2 = lengthSquared(toLight);
                Vec3 wi = toLight / std::sqrt(d2);
                Color f = bsdf.eval(wi);
                if (isBlack(f)) continue;
                Color visible = shadowed(light.position, wi);
                // Radiant intensity I gives irradiance I cos / d^2.
                if (!isBlack(visible)) result += throughput * f * visible * light.intensity / d2;
            }
            LightSample ls;
            Float u0 = rng.uniform(), u1 = rng.uniform(), u2 = rng.uniform();
            if (lights_->sampleArea(si.p, u0, u1, u2, &ls)) {
                Vec3 wi = normalize(ls.position - si.p);
                Color f = bsdf.eval(wi);
                if (!isBlack(f)) {
                    Color visible = shadowed(ls.position, wi);
                    if (!isBlack(visible)) {
                        Float weight = powerHeuristic(ls.pdf, bsdf.pdf(wi));
                        result += throughput * f * visible * ls.radiance * (weight / ls.pdf);
                    }
                }
            }
        }

        BsdfSample bs;
        Float v0 = rng.uniform(), v1 = rng.uniform(), v2 = rng.uniform();
        if (!bsdf.sample(v0, v1, v2, &bs)) break;
        throughput *= bs.weight;
        if (isBlack(throughput)) break;
        lastWasDelta = bs.delta;
        lastPdf = bs.pdf;
        lastPoint = si.p;
        ray = Ray{offsetRayOrigin(si.p, si.geometricNormal, bs.wi), bs.wi};

        // Russian roulette never changes the expected value.
        if (depth + 1 >= kRussianRouletteDepth) {
            Float q = std::min(maxComponent(throughput), Float(0.95));
            if (rng.uniform() >= q) break;
            throughput = throughput / q;
        }
    }
    return result;
}

}  // namespace rt
