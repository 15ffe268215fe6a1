#include "raytracer/core/error.h"
#include "raytracer/render/integrator.h"

namespace rt {

Color BinaryIntegrator::radiance(const Scene &scene, const Ray &cameraRay, SampleContext &context) const {
    ++context.rays;
    Hit hit;
    return scene.intersect(cameraRay, kInfinity, &hit) ? Color(1, 0, 0) : Color(0);
}

std::unique_ptr<Integrator> makeIntegrator(RenderMode mode) {
    switch (mode) {
    case RenderMode::Binary: return std::make_unique<BinaryIntegrator>();
    case RenderMode::Phong: return std::make_unique<PhongIntegrator>();
    case RenderMode::PathTracing: break;
    }
    throw InputError("rendermode \"pathtracing\" is not implemented in this version (use \"binary\" or \"phong\")");
}

}  // namespace rt
