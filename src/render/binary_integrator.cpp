#include "raytracer/render/integrator.h"

namespace rt {

Color BinaryIntegrator::radiance(const Scene &scene, const Ray &cameraRay, SampleContext &context) const {
    ++context.rays;
    // Hit or miss is all binary mode needs: the early-exit query suffices.
    return scene.occluded(cameraRay, kInfinity) ? Color(1, 0, 0) : Color(0);
}

void BinaryIntegrator::radianceBatch(const Scene &scene, const Ray *cameraRays, uint32_t active,
                                     SampleContext *contexts, Color *out) const {
    uint32_t hit = scene.occludedBatch(cameraRays, kUnlimitedBatch, active);
    for (uint32_t m = active; m; m &= m - 1) {
        int i = countTrailingZeros(m);
        ++contexts[i].rays;
        out[i] = (hit >> i & 1) ? Color(1, 0, 0) : Color(0);
    }
}

}  // namespace rt
