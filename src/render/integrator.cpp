#include "raytracer/render/integrator.h"

namespace rt {

void Integrator::radianceBatch(const Scene &scene, const Ray *cameraRays, uint32_t active, SampleContext *contexts,
                               Color *out) const {
    for (uint32_t m = active; m; m &= m - 1) {
        int i = countTrailingZeros(m);
        out[i] = radiance(scene, cameraRays[i], contexts[i]);
    }
}

std::unique_ptr<Integrator> makeIntegrator(const Scene &scene) {
    switch (scene.settings.mode) {
    case RenderMode::Binary: return std::make_unique<BinaryIntegrator>();
    case RenderMode::Phong: return std::make_unique<PhongIntegrator>();
    case RenderMode::PathTracing: return std::make_unique<PathIntegrator>(scene);
    }
    return std::make_unique<PhongIntegrator>();
}

}  // namespace rt
