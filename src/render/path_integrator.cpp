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

// Russian roulette after the first few bounces: the path survives with
// probability q and is reweighted by 1/q, which never changes the expected
// value. etaScale is the product of eta^2 over the refractions so far: it
// undoes their 1/eta^2 radiance scale, which says nothing about how much the
// path can still carry. Returns false when the path ends.
inline bool survivesRoulette(int depth, Color &throughput, Float etaScale, Float u) {
    if (depth + 1 < kRussianRouletteDepth) return true;
    Float q = std::min(maxComponent(throughput) * etaScale, Float(0.95));
    if (u >= q) return false;
    throughput = throughput / q;
    return true;
}

// Henyey-Greenstein phase function sampled about the travel direction d
// (pbrt-v4 11.3.1): returns a direction with pdf = phase, so weight 1.
Vec3 sampleHenyeyGreenstein(const Vec3 &d, Float g, Float u1, Float u2) {
    Float cosTheta;
    if (std::abs(g) < Float(1e-3)) {
        cosTheta = 1 - 2 * u1;
    } else {
        Float s = (1 - g * g) / (1 - g + 2 * g * u1);
        cosTheta = clamp((1 + g * g - s * s) / (2 * g), -1, 1);
    }
    Float sinTheta = std::sqrt(std::max(Float(0), 1 - cosTheta * cosTheta));
    Float phi = 2 * kPi * u2;
    Vec3 t, b;
    coordinateSystem(d, &t, &b);
    return normalize(t * (sinTheta * std::cos(phi)) + b * (sinTheta * std::sin(phi)) + d * cosTheta);
}

Float average(const Color &c) { return (c.x + c.y + c.z) / 3; }

// The medium a ray leaving a surface of m along w travels in: m's own into a
// subsurface material (its geometric normal points out), none out of one,
// and through any other surface the one the path was in.
const Material *mediumAlong(const Material *current, const Material &m, const SurfaceInteraction &si,
                            const Vec3 &w) {
    if (!m.hasSubsurface()) return current;
    return dot(w, si.geometricNormal) < 0 ? &m : nullptr;
}

}  // namespace

PathIntegrator::PathIntegrator(const Scene &scene) : lights_(std::make_unique<LightSampler>(scene)) {}
PathIntegrator::~PathIntegrator() = default;

Color PathIntegrator::radiance(const Scene &scene, const Ray &cameraRay, SampleContext &context) const {
    return trace(scene, cameraRay, context, nullptr, false);
}

void PathIntegrator::radianceBatch(const Scene &scene, const Ray *cameraRays, uint32_t active,
                                   SampleContext *contexts, Color *out) const {
    Hit hits[kRayBatch];
    uint32_t hitMask = scene.intersectBatch(cameraRays, kUnlimitedBatch, active, hits);
    for (uint32_t m = active; m; m &= m - 1) {
        int i = countTrailingZeros(m);
        out[i] = trace(scene, cameraRays[i], contexts[i], &hits[i], hitMask >> i & 1);
    }
}

Color PathIntegrator::trace(const Scene &scene, const Ray &cameraRay, SampleContext &context, const Hit *first,
                            bool firstFound) const {
    const int maxBounces = scene.settings.maxBounces;
    const bool blackBackground = isBlack(scene.settings.background);
    Color result(0), throughput(1);
    Float etaScale = 1;
    Ray ray = cameraRay;
    // The previous surface vertex, for the MIS weight of an emitter that
    // its BSDF sample hits: its pdf, point and light-choice normal.
    bool lastWasDelta = true;
    Float lastPdf = 0;
    Vec3 lastPoint, lastNormal;

    // The homogeneous medium the path is travelling through (inside a
    // subsurface material), or none.
    const Material *medium = nullptr;

    // depth counts the bounces so far: scattering at surfaces and in media,
    // not the straight passes through a surface of opacity < 1, which next-
    // event estimation crosses too (scene.transmittance()). Were they
    // bounces, a light sample through such a surface at the last bounce
    // would be MIS-weighted against BSDF paths that nbounces cuts short.
    int depth = 0, passes = 0;
    for (bool camera = true;; camera = false) {
        ++context.rays;
        Hit hit;
        bool found;
        if (camera && first) {
            hit = *first;
            found = firstFound;
        } else {
            found = scene.intersect(ray, kInfinity, &hit);
        }
        if (medium) {
            // Volumetric random walk: free flight by one channel's sigma_t,
            // chosen uniformly; the pdf is the average over channels
            // (single-scattering-albedo-agnostic spectral MIS, as in pbrt-v4's
            // hero-wavelength approach but over RGB).
            Color sigmaT = medium->sigmaA + medium->sigmaS;
            Vec2 uFlight = context.get2D();
            int channel = std::min(int(uFlight.x * 3), 2);
            Float flight = sigmaT[channel] > 0 ? -std::log(1 - uFlight.y) / sigmaT[channel] : kInfinity;
            Float boundary = found ? hit.t : kInfinity;
            if (flight < boundary) {
                Color transmittance = exp(-sigmaT * flight);
                Float pdf = average(sigmaT * transmittance);
                throughput *= medium->sigmaS * transmittance / pdf;
                if (depth >= maxBounces || !(pdf > 0)) break;
                Vec3 p = ray.at(flight);
                Vec2 uPhase = context.get2D();
                ray = Ray{p, sampleHenyeyGreenstein(ray.d, medium->g, uPhase.x, uPhase.y)};
                lastWasDelta = true;  // no light sampling inside the medium
                if (!survivesRoulette(depth, throughput, etaScale, context.get1D())) break;
                ++depth;
                continue;
            }
            if (!found) break;  // a medium without a closed boundary
            Color transmittance = exp(-sigmaT * boundary);
            throughput *= transmittance / average(transmittance);
        }
        if (!found) {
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
            if (!lastWasDelta) {
                Float lightPdf = lights_->pdf(lastPoint, lastNormal, hit.primitive, si.p, si.geometricNormal);
                weight = powerHeuristic(lastPdf, lightPdf);
            }
            result += throughput * le * weight;
        }
        // nbounces counts the bounces after the camera ray: at depth d a
        // light sample or a BSDF sample makes a path of d + 2 segments.
        // Past the last bounce only a pass-through goes on, toward what
        // the last vertex's light sample saw through this surface.
        const bool pastLastBounce = depth >= maxBounces;
        if (pastLastBounce && !(m.opacity < 1)) break;

        Vec3 wo = -ray.d;
        bool entering = dot(ray.d, si.geometricNormal) < 0;
        SurfaceBsdf bsdf(m, scene.surfaceColor(si), si.shadingNormal, wo, entering);

        // Every surface vertex draws the same dimensions in the same order,
        // used or not, so that each decision keeps its own well-spread
        // dimensions in a low-discrepancy sampler. A scene without lights
        // (lit by its background) draws none for them.
        const bool hasLights = !lights_->empty();
        Float uLight = hasLights ? context.get1D() : 0;
        Vec2 uLightPoint = hasLights ? context.get2D() : Vec2(0, 0);
        Float uLobe = context.get1D();
        Vec2 uDirection = context.get2D();
        Float uRoulette = context.get1D();
        // The light BVH weighs lights by the cosine at this point, unless
        // light may arrive from behind the surface too.
        bool transmits = m.isRefractive || m.hasSubsurface() || m.opacity < 1;
        Vec3 lightChoiceNormal = transmits ? Vec3(0) : si.shadingNormal;

        // Next-event estimation: one light chosen by the light BVH, one
        // point on it, combined with BSDF sampling by MIS.
        if (!pastLastBounce && bsdf.hasSmoothLobes() && !lights_->empty()) {
            LightSample ls;
            if (lights_->sample(si.p, lightChoiceNormal, uLight, uLightPoint, &ls)) {
                Float bsdfPdf;
                Color f = bsdf.evalWithPdf(ls.wi, &bsdfPdf);
                if (!isBlack(f)) {
                    Vec3 start = si.shadowRayOrigin(ls.wi);
                    Vec3 span = ls.position - start;
                    Float spanLength = length(span);
                    ++context.rays;
                    // The light crosses from its start the medium a path
                    // along ls.wi would be in.
                    Color visible = scene.transmittance(Ray{start, span / spanLength},
                                                        shadowReach(ls, spanLength), true,
                                                        mediumAlong(medium, m, si, ls.wi));
                    if (!isBlack(visible)) {
                        Float weight = ls.delta ? 1 : powerHeuristic(ls.pdf, bsdfPdf);
                        result += throughput * f * visible * ls.radiance * (weight / ls.pdf);
                    }
                }
            }
        }

        BsdfSample bs;
        if (!bsdf.sample(uLobe, uDirection.x, uDirection.y, &bs)) break;
        if (pastLastBounce && !bs.passThrough) break;
        throughput *= bs.weight;
        etaScale *= bs.etaScale;
        if (isBlack(throughput)) break;
        // Crossing into a subsurface material starts a medium walk;
        // leaving it (or reflecting off it from outside) ends one.
        medium = mediumAlong(medium, m, si, bs.wi);
        // A pass-through keeps the last scattering vertex: its light sample
        // already reached an emitter behind this surface through
        // transmittance(), so an emitter this ray hits is MIS-weighted
        // against that sample, not taken whole.
        if (!bs.passThrough) {
            lastWasDelta = bs.delta;
            lastPdf = bs.pdf;
            lastPoint = si.p;
            lastNormal = lightChoiceNormal;
        }
        ray = Ray{si.spawnOrigin(bs.wi), bs.wi};

        // A pass is no bounce, and no roulette either: choosing it with
        // probability 1 - opacity already plays that part.
        if (bs.passThrough) {
            if (++passes > Scene::kMaxTransparentCrossings) break;
            continue;
        }
        if (!survivesRoulette(depth, throughput, etaScale, uRoulette)) break;
        ++depth;
        // Past the last bounce the ray adds only what it meets on an emitter
        // (straight through any pass-through surface, or a medium, along the
        // same line) or the background: where neither can be, exactly
        // nothing, and the ray is not traced (cornell_nbounces2: one ray
        // in five).
        if (depth >= maxBounces && blackBackground && !lights_->mayMeetEmitter(ray)) break;
    }
    return result;
}

}  // namespace rt
