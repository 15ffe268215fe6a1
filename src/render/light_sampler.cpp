#include "raytracer/render/light_sampler.h"

#include <algorithm>

namespace rt {

LightSampler::LightSampler(const Scene &scene) : scene_(&scene) {
    std::vector<Float> power;
    for (const Light &light : scene.lights) {
        if (const auto *point = std::get_if<PointLight>(&light)) {
            if (!isBlack(point->intensity)) pointLights_.push_back(*point);
        }
    }
    triangleEmitter_.assign(scene.triangles.size(), -1);
    for (size_t i = 0; i < scene.triangles.size(); ++i) {
        const Material &m = scene.materials[size_t(scene.triangleShading[i].material)];
        if (!m.isEmissive()) continue;
        const TriangleGeometry &t = scene.triangles[i];
        Float area = Float(0.5) * length(cross(t.e1, t.e2));
        Float p = kPi * area * luminance(m.emission);
        if (!(p > 0)) continue;
        triangleEmitter_[i] = int(emitters_.size());
        emitters_.push_back({uint32_t(i), area});
        power.push_back(p);
    }
    Float total = 0;
    for (Float p : power) total += p;
    if (!(total > 0)) {
        emitters_.clear();
        return;
    }
    Float running = 0;
    for (Float p : power) {
        pmf_.push_back(p / total);
        running += p / total;
        cdf_.push_back(running);
    }
    cdf_.back() = 1;
}

bool LightSampler::sampleArea(const Vec3 &p, Float u0, Float u1, Float u2, LightSample *out) const {
    if (cdf_.empty()) return false;
    size_t i = size_t(std::upper_bound(cdf_.begin(), cdf_.end(), u0) - cdf_.begin());
    i = std::min(i, cdf_.size() - 1);
    const Emitter &e = emitters_[i];
    // Uniform point on the triangle (pbrt-v4 A.5.5, square-root mapping).
    const TriangleGeometry &t = scene_->triangles[e.triangle];
    Float su = std::sqrt(u1);
    Float b1 = su * (1 - u2), b2 = su * u2;
    Vec3 q = t.v0 + t.e1 * b1 + t.e2 * b2;
    Vec3 n = t.geometricNormal();
    Vec3 toLight = q - p;
    Float d2 = lengthSquared(toLight);
    if (!(d2 > 0)) return false;
    Vec3 w = toLight / std::sqrt(d2);
    Float cosLight = -dot(w, n);
    // One-sided: emits on the side of its geometric normal.
    if (cosLight <= 0) return false;
    const Material &m = scene_->materials[size_t(scene_->triangleShading[e.triangle].material)];
    out->position = q;
    out->radiance = m.emission;
    out->pdf = pmf_[i] * d2 / (cosLight * e.area);
    return true;
}

Float LightSampler::pdf(uint32_t triangle, const Vec3 &p, const Vec3 &lightPoint) const {
    if (triangle >= triangleEmitter_.size() || triangleEmitter_[triangle] < 0) return 0;
    int i = triangleEmitter_[triangle];
    const TriangleGeometry &t = scene_->triangles[triangle];
    Vec3 toLight = lightPoint - p;
    Float d2 = lengthSquared(toLight);
    Float cosLight = std::abs(dot(toLight / std::sqrt(d2), t.geometricNormal()));
    if (!(cosLight > 0)) return 0;
    return pmf_[size_t(i)] * d2 / (cosLight * emitters_[size_t(i)].area);
}

}  // namespace rt
