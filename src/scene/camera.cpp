#include "raytracer/scene/camera.h"

namespace rt {

Camera::Camera(const CameraDescription &d)
    : width_(d.width), height_(d.height), origin_(d.position) {
    // SCENE_FORMAT.md orientation rule: right = normalize(up x forward),
    // image up = forward x right.
    forward_ = normalize(d.lookAt - d.position);
    right_ = normalize(cross(d.up, forward_));
    up_ = cross(forward_, right_);
    tanHalfFov_ = std::tan(radians(d.verticalFovDegrees) / 2);
    aspect_ = Float(d.width) / Float(d.height);
    pixelToNdcX_ = 2 / Float(d.width);
    pixelToNdcY_ = 2 / Float(d.height);
    lensRadius_ = d.aperture / 2;
    focusDistance_ = d.focusDistance > 0 ? d.focusDistance : length(d.lookAt - d.position);
}

Ray Camera::generateRay(Float px, Float py, Vec2 lens) const {
    Float x = (px * pixelToNdcX_ - 1) * aspect_ * tanHalfFov_;
    Float y = (1 - py * pixelToNdcY_) * tanHalfFov_;
    Vec3 direction = normalize(forward_ + right_ * x + up_ * y);
    if (lensRadius_ <= 0) return {origin_, direction};

    // Thin lens (pbrt-v4 6.2.3): every ray through the lens meets the pinhole
    // ray on the plane of focus, forward . (p - origin) = focusDistance.
    Vec3 focusPoint = origin_ + direction * (focusDistance_ / dot(direction, forward_));
    // Concentric disk mapping (Shirley and Chiu 1997) keeps strata compact.
    Float sx = 2 * lens.x - 1, sy = 2 * lens.y - 1;
    Float r = 0, theta = 0;
    if (sx != 0 || sy != 0) {
        if (std::abs(sx) > std::abs(sy)) {
            r = sx;
            theta = (kPi / 4) * (sy / sx);
        } else {
            r = sy;
            theta = kPi / 2 - (kPi / 4) * (sx / sy);
        }
    }
    Vec3 lensPoint = origin_ + (right_ * std::cos(theta) + up_ * std::sin(theta)) * (r * lensRadius_);
    return {lensPoint, normalize(focusPoint - lensPoint)};
}

}  // namespace rt
