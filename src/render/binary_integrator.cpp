#include "raytracer/render/integrator.h"

namespace rt {

Color BinaryIntegrator::radiance(const Scene &scene, const Ray &cameraRay, SampleContext &context) const {
    ++context.rays;
    // Hit or miss is all binary mode needs: the early-exit query suffices.
    return scene.occluded(cameraRay, kInfinity) ? Color(1, 0, 0) : Color(0);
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
