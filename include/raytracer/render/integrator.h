// An integrator turns one camera ray into radiance. One per render mode.
#pragma once

#include <cstdint>
#include <memory>

#include "raytracer/render/sampler.h"
#include "raytracer/scene/scene.h"

namespace rt {

// Per-sample state an integrator may use: its random stream and the count
// of rays cast, for the summary line.
struct SampleContext {
    Rng rng;
    uint64_t rays = 0;
};

class Integrator {
public:
    virtual ~Integrator() = default;
    virtual Color radiance(const Scene &scene, const Ray &cameraRay, SampleContext &context) const = 0;
    // Whether the film applies exposure, tone mapping and gamma (binary
    // mode writes its colours as they are).
    virtual bool toneMapped() const { return true; }
};

// hit = (1, 0, 0), miss = black.
class BinaryIntegrator final : public Integrator {
public:
    Color radiance(const Scene &scene, const Ray &cameraRay, SampleContext &context) const override;
    bool toneMapped() const override { return false; }
};

// Whitted-style Blinn-Phong with shadows, mirrors, Fresnel refraction and
// partial opacity (SCENE_FORMAT.md, "phong").
class PhongIntegrator final : public Integrator {
public:
    Color radiance(const Scene &scene, const Ray &cameraRay, SampleContext &context) const override;

private:
    Color trace(const Scene &scene, const Ray &ray, int depth, SampleContext &context) const;
    Color directLighting(const Scene &scene, const SurfaceInteraction &si, const Vec3 &n, const Vec3 &view,
                         const Color &albedo, const Material &m, SampleContext &context) const;
};

// Unbiased path tracing with next-event estimation and MIS (SCENE_FORMAT.md,
// "pathtracing"); converges to Mitsuba 3's `path` integrator.
class PathIntegrator final : public Integrator {
public:
    explicit PathIntegrator(const Scene &scene);
    ~PathIntegrator() override;
    Color radiance(const Scene &scene, const Ray &cameraRay, SampleContext &context) const override;

private:
    std::unique_ptr<class LightSampler> lights_;
};

// The integrator for the scene's render mode.
std::unique_ptr<Integrator> makeIntegrator(const Scene &scene);

}  // namespace rt
