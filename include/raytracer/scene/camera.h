// Look-at camera: pinhole, or thin lens when the aperture is positive.
#pragma once

#include <cstdint>

#include "raytracer/core/ray.h"

namespace rt {

struct CameraDescription {
    int width = 0;
    int height = 0;
    Vec3 position;
    Vec3 lookAt{0, 0, 1};
    Vec3 up{0, 1, 0};
    Float verticalFovDegrees = 45;
    Float aperture = 0;       // lens diameter
    Float focusDistance = -1; // < 0: |lookAt - position|
    Float exposure = 1;
};

class Camera {
public:
    Camera() = default;
    explicit Camera(const CameraDescription &description);

    // Ray through film position (px, py) in pixels (0,0 = top-left corner of
    // the image, (width, height) the bottom-right); `lens` in [0,1)^2 picks
    // the point on the lens (ignored by a pinhole).
    Ray generateRay(Float px, Float py, Vec2 lens = Vec2(Float(0.5), Float(0.5))) const;
    // generateRay(px[i], py[i], lens[i]) into out[i] for each bit i of
    // `active` (below 2^8): the same rays, bit for bit, a pinhole's eight
    // directions computed together where the CPU has AVX2.
    void generateRays(const Float *px, const Float *py, const Vec2 *lens, uint32_t active, Ray *out) const;

    // The pinhole's ray direction through film point (px, py), before
    // normalisation, in double: the exact direction that generateRay rounds.
    void filmDirection(double px, double py, double d[3]) const;
    const Vec3 &position() const { return origin_; }

    int width() const { return width_; }
    int height() const { return height_; }
    const Vec3 &right() const { return right_; }
    const Vec3 &upDirection() const { return up_; }
    const Vec3 &forward() const { return forward_; }
    bool isThinLens() const { return lensRadius_ > 0; }

private:
    int width_ = 0, height_ = 0;
    Vec3 origin_, forward_, right_, up_;
    Float tanHalfFov_ = 1;
    // Film x (y) in pixels to the image-plane coordinate at distance 1:
    // x * filmScaleX_ + filmOffsetX_.
    Float filmScaleX_ = 1, filmOffsetX_ = 0, filmScaleY_ = 1, filmOffsetY_ = 0;
    Float lensRadius_ = 0;
    Float focusDistance_ = 1;
};

}  // namespace rt
