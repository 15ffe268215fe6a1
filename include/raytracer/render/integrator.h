// An integrator turns one camera ray into radiance. One per render mode.
#pragma once

#include <cstdint>
#include <memory>

#include "raytracer/render/sampler.h"
#include "raytracer/render/zsobol_sampler.h"
#include "raytracer/scene/scene.h"

namespace rt {

// Per-sample state an integrator may use: the sample's point in the path's
// sample space (get1D / get2D), an independent random stream, and the count
// of rays cast, for the summary line.
class SampleContext {
public:
    // Stream `sample` of a pixel's seed, pixelSeed(seed, pixelIndex), hashed
    // once per pixel by a renderer that takes many samples of it.
    struct PixelStream {
        uint64_t pixelSeed, sample;
    };

    SampleContext() = default;
    // Stream `sample` of the pixel's seed pixelSeed(seed, pixelIndex),
    // seeded on first use: Phong with point lights never draws from it.
    // get1D / get2D draw from that stream too.
    SampleContext(uint64_t seed, uint64_t pixelIndex, uint64_t sample)
        : SampleContext(PixelStream{pixelSeed(seed, pixelIndex), sample}) {}
    explicit SampleContext(PixelStream stream) : pixelSeed_(stream.pixelSeed), sample_(stream.sample) {}
    // get1D / get2D are the draws of the sample with key `sobolKey` of a
    // ZSobolSampler (which must outlive the context); rng() is still the
    // independent stream above.
    SampleContext(const ZSobolSampler &sobol, uint64_t sobolKey, PixelStream stream)
        : sobol_(&sobol), sobolKey_(sobolKey), pixelSeed_(stream.pixelSeed), sample_(stream.sample) {}
    explicit SampleContext(const Rng &rng) : rng_(rng), seeded_(true) {}

    Rng &rng() {
        if (!seeded_) {
            rng_ = sampleRng(pixelSeed_, sample_);
            seeded_ = true;
        }
        return rng_;
    }
    // The next dimensions of this sample's point in the path's sample
    // space. The path tracer draws every decision of a path through these,
    // in the same order for every path, so that a stratified or
    // low-discrepancy sampler can spread each dimension well. A 2D draw is
    // one well-spread pair (use it for the two coordinates of one decision).
    Float get1D() { return sobol_ ? nextSobolDraw().x : rng().uniform(); }
    Vec2 get2D() {
        if (sobol_) return nextSobolDraw();
        Float a = rng().uniform();
        return {a, rng().uniform()};
    }
    uint64_t rays = 0;

private:
    // The sampler's draws come ZSobolSampler::kBatch at a time.
    Vec2 nextSobolDraw() {
        if (draw_ >= batchEnd_) {
            sobol_->drawBatch(sobolKey_, draw_, batch_);
            batchEnd_ = draw_ + ZSobolSampler::kBatch;
        }
        uint32_t slot = 2 * (draw_++ + ZSobolSampler::kBatch - batchEnd_);
        return {batch_[slot], batch_[slot + 1]};
    }

    const ZSobolSampler *sobol_ = nullptr;
    uint64_t sobolKey_ = 0;
    uint32_t draw_ = 0, batchEnd_ = 0;
    Float batch_[2 * ZSobolSampler::kBatch];
    uint64_t pixelSeed_ = 0, sample_ = 0;
    Rng rng_;
    bool seeded_ = false;
};

class Integrator {
public:
    virtual ~Integrator() = default;
    virtual Color radiance(const Scene &scene, const Ray &cameraRay, SampleContext &context) const = 0;
    // The radiance of up to kRayBatch camera rays of neighbouring pixels
    // (ray i when bit i of `active` is set) into out[i]; each result equals
    // what radiance() gives that ray with contexts[i]. This one traces them
    // one by one; integrators override it to trace coherent rays together.
    virtual void radianceBatch(const Scene &scene, const Ray *cameraRays, uint32_t active, SampleContext *contexts,
                               Color *out) const;
    // Whether every camera ray that hits nothing has one radiance, and
    // which: the renderer then skips blocks whose rays provably all miss.
    virtual bool missColor(const Scene &scene, Color *color) const {
        (void)scene;
        (void)color;
        return false;
    }
    // Whether the film applies exposure, tone mapping and gamma (binary
    // mode writes its colours as they are).
    virtual bool toneMapped() const { return true; }
};

// hit = (1, 0, 0), miss = black.
class BinaryIntegrator final : public Integrator {
public:
    Color radiance(const Scene &scene, const Ray &cameraRay, SampleContext &context) const override;
    void radianceBatch(const Scene &scene, const Ray *cameraRays, uint32_t active, SampleContext *contexts,
                       Color *out) const override;
    bool missColor(const Scene &, Color *color) const override {
        *color = Color(0);
        return true;
    }
    bool toneMapped() const override { return false; }
};

// Whitted-style Blinn-Phong with shadows, mirrors, Fresnel refraction and
// partial opacity (SCENE_FORMAT.md, "phong").
class PhongIntegrator final : public Integrator {
public:
    Color radiance(const Scene &scene, const Ray &cameraRay, SampleContext &context) const override;
    // Camera rays and then their shadow rays to each point light go through
    // the BVH together (unless the scene has translucent materials, whose
    // shadows need transmittance()), and so do the rays plain mirrors
    // reflect, bounce after bounce; refracted rays are traced one by one.
    void radianceBatch(const Scene &scene, const Ray *cameraRays, uint32_t active, SampleContext *contexts,
                       Color *out) const override;
    bool missColor(const Scene &scene, Color *color) const override {
        *color = scene.settings.background;
        return true;
    }

private:
    // What shading a hit needs: the surface, its material, the viewer-facing
    // normal, the direction to the viewer and the colour C.
    struct Shading {
        SurfaceInteraction si;
        const Material *material;
        Vec3 n, view;
        Color albedo;
    };

    Color trace(const Scene &scene, const Ray &ray, int depth, SampleContext &context) const;
    Shading shadingAt(const Scene &scene, const Ray &ray, const Hit &hit) const;
    // The shadow ray that decides whether a light at `lightPosition` reaches
    // the shading point, and what the light adds there if it does. False when
    // it would add nothing anyway: then no shadow ray is needed.
    static bool shadowQuery(const Shading &s, const Vec3 &lightPosition, const Color &intensity, Ray *shadow,
                            Float *tMax, Color *unshadowed);
    // What every light adds at the hits of `lanes` (shading[i] for lane i)
    // into direct[i]: the shadow rays to each point light traced together.
    void directLight(const Scene &scene, const Shading *shading, uint32_t lanes, SampleContext *contexts,
                     Color *direct) const;
    // One light's Blinn-Phong contribution, its shadow rays traced here.
    Color lightContribution(const Scene &scene, const Shading &s, const Light &light, SampleContext &context) const;
    // The ambient and emitted part plus `direct`, then mirror reflection,
    // refraction and partial opacity, whose rays are traced recursively.
    Color finish(const Scene &scene, const Ray &ray, const Shading &s, const Color &direct, int depth,
                 SampleContext &context) const;
};

// Unbiased path tracing with next-event estimation and MIS (SCENE_FORMAT.md,
// "pathtracing"); converges to Mitsuba 3's `path` integrator.
class PathIntegrator final : public Integrator {
public:
    explicit PathIntegrator(const Scene &scene);
    ~PathIntegrator() override;
    Color radiance(const Scene &scene, const Ray &cameraRay, SampleContext &context) const override;
    // The block's camera rays go through the BVH together (the same hits
    // as one by one); each path goes on alone from its first hit.
    void radianceBatch(const Scene &scene, const Ray *cameraRays, uint32_t active, SampleContext *contexts,
                       Color *out) const override;
    // A camera ray that meets nothing sees the background and nothing else:
    // every emitter the path tracer knows is a surface (arealights are two
    // emissive triangles, point lights are never seen), and the background
    // is constant.
    bool missColor(const Scene &scene, Color *color) const override {
        *color = scene.settings.background;
        return true;
    }

private:
    // The path from cameraRay; `first` is its hit when already traced
    // (null: trace it here), `firstFound` whether there was one.
    Color trace(const Scene &scene, const Ray &cameraRay, SampleContext &context, const Hit *first,
                bool firstFound) const;
    std::unique_ptr<class LightSampler> lights_;
};

// The integrator for the scene's render mode.
std::unique_ptr<Integrator> makeIntegrator(const Scene &scene);

}  // namespace rt
