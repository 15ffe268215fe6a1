#include "raytracer/render/light_sampler.h"

namespace rt {

namespace {

Float power(const Color &c) { return (c.x + c.y + c.z) / 3; }

// An emitter spread over a surface of `area`: one-sided, Lambertian, with
// normals inside the cone (w, cosThetaO); power pi A L (pbrt-v4 12.6.3).
LightBounds surfaceBounds(const Aabb &box, const Vec3 &w, Float cosThetaO, Float area, const Color &radiance) {
    LightBounds b;
    b.bounds = box;
    b.w = w;
    b.cosThetaO = cosThetaO;
    b.cosThetaE = 0;  // cos(pi / 2): emission reaches pi/2 past each normal
    b.phi = kPi * area * power(radiance);
    return b;
}

// Edges this close to perpendicular make a rectangle; other
// parallelograms are sampled as their two triangles.
bool isRectangle(const AreaLight &a) {
    return std::abs(dot(a.u, a.v)) <= Float(1e-5) * length(a.u) * length(a.v);
}

}  // namespace

void LightSampler::add(Kind kind, uint32_t index, const Color &radiance, const LightBounds &bounds) {
    if (!(bounds.phi > 0) || !std::isfinite(bounds.phi)) return;
    emitters_.push_back({kind, index, radiance});
    bounds_.push_back(bounds);
}

LightSampler::LightSampler(const Scene &scene) : scene_(&scene) {
    triangleLight_.assign(scene.triangles.size(), -1);
    sphereLight_.assign(scene.spheres.size(), -1);
    cylinderLight_.assign(scene.cylinders.size(), -1);
    std::vector<bool> claimed(scene.triangles.size(), false);

    for (const Light &light : scene.lights) {
        if (const auto *point = std::get_if<PointLight>(&light)) {
            // All directions (cos thetaO = -1), power 4 pi I.
            LightBounds b;
            b.bounds.extend(point->position);
            b.cosThetaO = -1;
            b.cosThetaE = 0;
            b.phi = 4 * kPi * power(point->intensity);
            points_.push_back(point->position);
            add(Kind::Point, uint32_t(points_.size() - 1), point->intensity, b);
        } else if (const auto *area = std::get_if<AreaLight>(&light)) {
            if (area->firstTriangle < 0 || !isRectangle(*area)) continue;
            size_t first = size_t(area->firstTriangle);
            if (first + 1 >= scene.triangles.size()) continue;
            Rectangle rect{area->pointAt(0, 0), area->u * 2, area->v * 2};
            Aabb box;
            for (Vec3 corner : {area->pointAt(0, 0), area->pointAt(1, 0), area->pointAt(0, 1), area->pointAt(1, 1)})
                box.extend(corner);
            size_t before = emitters_.size();
            rectangles_.push_back(rect);
            add(Kind::Rectangle, uint32_t(rectangles_.size() - 1), area->intensity,
                surfaceBounds(box, rect.normal, 1, rect.area, area->intensity));
            if (emitters_.size() == before) continue;
            for (size_t t : {first, first + 1}) {
                triangleLight_[t] = int32_t(before);
                claimed[t] = true;
            }
        }
    }
    for (size_t i = 0; i < scene.triangles.size(); ++i) {
        const Material &m = scene.materials[size_t(scene.triangleShading[i].material)];
        if (claimed[i] || !m.isEmissive()) continue;
        SampledTriangle t(scene.triangles[i]);
        size_t before = emitters_.size();
        add(Kind::Triangle, uint32_t(triangles_.size()), m.emission,
            surfaceBounds(t.geometry.bounds(), t.normal, 1, t.area, m.emission));
        if (emitters_.size() == before) continue;
        triangles_.push_back(t);
        triangleLight_[i] = int32_t(before);
    }
    for (size_t i = 0; i < scene.spheres.size(); ++i) {
        const Sphere &s = scene.spheres[i];
        const Material &m = scene.materials[size_t(s.material)];
        if (!m.isEmissive()) continue;
        size_t before = emitters_.size();
        add(Kind::Sphere, uint32_t(i), m.emission,
            surfaceBounds(s.bounds(), Vec3(0, 0, 1), -1, 4 * kPi * s.radius * s.radius, m.emission));
        if (emitters_.size() > before) sphereLight_[i] = int32_t(before);
    }
    for (size_t i = 0; i < scene.cylinders.size(); ++i) {
        const Cylinder &c = scene.cylinders[i];
        const Material &m = scene.materials[size_t(c.material)];
        if (!m.isEmissive()) continue;
        Float area = 2 * kPi * c.radius * (2 * c.halfHeight) + 2 * kPi * c.radius * c.radius;
        size_t before = emitters_.size();
        add(Kind::Cylinder, uint32_t(i), m.emission, surfaceBounds(c.bounds(), c.axis, -1, area, m.emission));
        if (emitters_.size() > before) cylinderLight_[i] = int32_t(before);
    }
    for (size_t i = 0; i < scene.triangles.size(); ++i)
        if (scene.materials[size_t(scene.triangleShading[i].material)].isEmissive())
            emitterBox_.extend(scene.triangles[i].bounds());
    for (const Sphere &s : scene.spheres)
        if (scene.materials[size_t(s.material)].isEmissive()) emitterBox_.extend(s.bounds());
    for (const Cylinder &c : scene.cylinders)
        if (scene.materials[size_t(c.material)].isEmissive()) emitterBox_.extend(c.bounds());
    if (!emitterBox_.empty()) {
        // Far more than the rounding of the slab test below, of a hit
        // point and of the bounds (a flat light's box has no thickness).
        Vec3 extent = emitterBox_.diagonal();
        Float size = std::max({extent.x, extent.y, extent.z});
        Float magnitude = maxComponent(max(abs(emitterBox_.lo), abs(emitterBox_.hi)));
        Vec3 margin(Float(1e-3) * size + Float(1e-4) * magnitude + Float(1e-6));
        emitterBox_.lo = emitterBox_.lo - margin;
        emitterBox_.hi = emitterBox_.hi + margin;
    }
    bvh_ = LightBvh(bounds_);
    bounds_.clear();
    bounds_.shrink_to_fit();
}

bool LightSampler::sample(const Vec3 &p, const Vec3 &n, Float uLight, Vec2 uPoint, LightSample *out) const {
    uint32_t light;
    Float pmf;
    if (!bvh_.sample(p, n, uLight, &light, &pmf)) return false;
    const Emitter &e = emitters_[light];
    if (e.kind == Kind::Point) {
        const Vec3 &position = points_[e.index];
        Vec3 toLight = position - p;
        Float d2 = lengthSquared(toLight);
        if (!(d2 > 0)) return false;
        out->position = position;
        out->positionScale = 0;  // nothing to meet at a point light
        out->distance = std::sqrt(d2);
        out->wi = toLight / out->distance;
        // Radiant intensity I gives irradiance I cos / d^2.
        out->radiance = e.radiance / d2;
        out->pdf = pmf;
        out->delta = true;
        return true;
    }
    ShapeSample s;
    bool sampled = false;
    switch (e.kind) {
    case Kind::Triangle: sampled = sampleTriangle(triangles_[e.index], p, uPoint, &s); break;
    case Kind::Rectangle: sampled = sampleRectangle(rectangles_[e.index], p, uPoint, &s); break;
    case Kind::Sphere: sampled = sampleSphere(scene_->spheres[e.index], p, uPoint, &s); break;
    case Kind::Cylinder: sampled = sampleCylinder(scene_->cylinders[e.index], p, uPoint, &s); break;
    case Kind::Point: break;
    }
    if (!sampled) return false;
    out->distance = s.distance;
    out->wi = s.wi;
    // One-sided: light leaves on the side of the normal only.
    if (dot(s.n, out->wi) >= 0) return false;
    out->position = s.p;
    switch (e.kind) {
    case Kind::Sphere: out->positionScale = scene_->spheres[e.index].roundingScale(); break;
    case Kind::Cylinder: out->positionScale = scene_->cylinders[e.index].roundingScale(); break;
    default: out->positionScale = maxComponent(abs(s.p)); break;
    }
    out->radiance = e.radiance;
    out->pdf = pmf * s.pdf;
    out->delta = false;
    return out->pdf > 0 && std::isfinite(out->pdf);
}

bool LightSampler::mayMeetEmitter(const Ray &ray) const {
    if (emitterBox_.empty()) return false;
    // Slabs, from t = 0 on; a NaN anywhere leaves the ray in.
    Float tNear = 0, tFar = kInfinity;
    for (int axis = 0; axis < 3; ++axis) {
        Float o = ray.o[axis], d = ray.d[axis];
        Float lo = emitterBox_.lo[axis], hi = emitterBox_.hi[axis];
        if (d == 0) {
            if (o < lo || o > hi) return false;
            continue;
        }
        Float t0 = (lo - o) / d, t1 = (hi - o) / d;
        if (t0 > t1) std::swap(t0, t1);
        tNear = std::max(tNear, t0);
        tFar = std::min(tFar, t1);
        if (tNear > tFar) return false;
    }
    return true;
}

Float LightSampler::pointPdf(const Emitter &e, const Vec3 &p, const Vec3 &lightPoint, const Vec3 &lightNormal) const {
    switch (e.kind) {
    case Kind::Triangle: return triangleSamplePdf(triangles_[e.index], p, lightPoint);
    case Kind::Rectangle: return rectangleSamplePdf(rectangles_[e.index], p, lightPoint);
    case Kind::Sphere: return sphereSamplePdf(scene_->spheres[e.index], p, lightPoint);
    case Kind::Cylinder: return cylinderSamplePdf(scene_->cylinders[e.index], p, lightPoint, lightNormal);
    case Kind::Point: return 0;
    }
    return 0;
}

Float LightSampler::pdf(const Vec3 &p, const Vec3 &n, uint32_t primitive, const Vec3 &lightPoint,
                        const Vec3 &lightNormal) const {
    uint32_t index = primitiveIndex(primitive);
    const std::vector<int32_t> *table = nullptr;
    switch (primitiveKind(primitive)) {
    case PrimitiveKind::Triangle: table = &triangleLight_; break;
    case PrimitiveKind::Sphere: table = &sphereLight_; break;
    case PrimitiveKind::Cylinder: table = &cylinderLight_; break;
    }
    if (!table || index >= table->size() || (*table)[index] < 0) return 0;
    uint32_t light = uint32_t((*table)[index]);
    Float pmf = bvh_.pmf(p, n, light);
    if (!(pmf > 0)) return 0;
    return pmf * pointPdf(emitters_[light], p, lightPoint, lightNormal);
}

}  // namespace rt
