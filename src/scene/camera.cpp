#include "raytracer/scene/camera.h"

#include "raytracer/accel/simd.h"

namespace rt {

Camera::Camera(const CameraDescription &d)
    : width_(d.width), height_(d.height), origin_(d.position) {
    // SCENE_FORMAT.md orientation rule: right = normalize(up x forward),
    // image up = forward x right.
    forward_ = normalize(d.lookAt - d.position);
    right_ = normalize(cross(d.up, forward_));
    up_ = cross(forward_, right_);
    tanHalfFov_ = std::tan(radians(d.verticalFovDegrees) / 2);
    // x in [-aspect tan, aspect tan] left to right, y in [tan, -tan] top to
    // bottom.
    const Float halfWidth = Float(d.width) / Float(d.height) * tanHalfFov_;
    filmScaleX_ = 2 * halfWidth / Float(d.width);
    filmOffsetX_ = -halfWidth;
    filmScaleY_ = -2 * tanHalfFov_ / Float(d.height);
    filmOffsetY_ = tanHalfFov_;
    lensRadius_ = d.aperture / 2;
    focusDistance_ = d.focusDistance > 0 ? d.focusDistance : length(d.lookAt - d.position);
}

namespace {

// The pinhole direction's operations, spelled out one by one (fused where
// the CPU fuses) for one lane and for eight, so that both round alike.
inline Float mulAdd(Float a, Float b, Float c) {
#ifdef __FMA__
    return std::fma(a, b, c);
#else
    return a * b + c;
#endif
}
// 1 / sqrt(x) in one lane (math.h's inverseSqrt) and in eight alike: a
// correctly rounded square root and division, the same bits on every CPU.
inline Float reciprocalSqrt(Float x) { return inverseSqrt(x); }

#ifdef RT_BVH_AVX2
inline __m256 mulAdd(__m256 a, __m256 b, __m256 c) { return _mm256_fmadd_ps(a, b, c); }
inline __m256 reciprocalSqrt(__m256 x) { return _mm256_div_ps(_mm256_set1_ps(1), _mm256_sqrt_ps(x)); }
#endif
// x in every lane of a V.
template <typename V>
V splat(Float x);
template <>
inline Float splat<Float>(Float x) {
    return x;
}
#ifdef RT_BVH_AVX2
template <>
inline __m256 splat<__m256>(Float x) {
    return _mm256_set1_ps(x);
}
#endif

// The unit direction through image-plane point (x, y) at distance 1.
template <typename V>
void pinholeDirection(const Vec3 &forward, const Vec3 &right, const Vec3 &up, V x, V y, V d[3]) {
    for (int a = 0; a < 3; ++a) d[a] = mulAdd(splat<V>(up[a]), y, mulAdd(splat<V>(right[a]), x, splat<V>(forward[a])));
    V inverseLength = reciprocalSqrt(mulAdd(d[2], d[2], mulAdd(d[1], d[1], d[0] * d[0])));
    for (int a = 0; a < 3; ++a) d[a] = d[a] * inverseLength;
}

}  // namespace

void Camera::generateRays(const Float *px, const Float *py, const Vec2 *lens, uint32_t active, Ray *out) const {
#ifdef RT_BVH_AVX2
    if (lensRadius_ <= 0 && active) {
        alignas(32) Float x[8], y[8], d[3][8];
        __m256 xv, yv;
        if (active == 0xFFu) {
            xv = _mm256_loadu_ps(px);
            yv = _mm256_loadu_ps(py);
        } else {
            for (int i = 0; i < 8; ++i) {
                // Lanes outside `active` hold whatever is there; keep them finite.
                bool on = (active >> i) & 1;
                x[i] = on ? px[i] : 0;
                y[i] = on ? py[i] : 0;
            }
            xv = _mm256_load_ps(x);
            yv = _mm256_load_ps(y);
        }
        __m256 dv[3];
        pinholeDirection(forward_, right_, up_, mulAdd(xv, splat<__m256>(filmScaleX_), splat<__m256>(filmOffsetX_)),
                         mulAdd(yv, splat<__m256>(filmScaleY_), splat<__m256>(filmOffsetY_)), dv);
        for (int a = 0; a < 3; ++a) _mm256_store_ps(d[a], dv[a]);
        for (uint32_t m = active; m; m &= m - 1) {
            int i = countTrailingZeros(m);
            out[i] = {origin_, Vec3(d[0][i], d[1][i], d[2][i])};
        }
        return;
    }
#endif
    for (uint32_t m = active; m; m &= m - 1) {
        int i = countTrailingZeros(m);
        out[i] = generateRay(px[i], py[i], lens[i]);
    }
}

void Camera::filmDirection(double px, double py, double d[3]) const {
    double x = px * double(filmScaleX_) + double(filmOffsetX_);
    double y = py * double(filmScaleY_) + double(filmOffsetY_);
    for (int a = 0; a < 3; ++a) d[a] = double(forward_[a]) + double(right_[a]) * x + double(up_[a]) * y;
}

Ray Camera::generateRay(Float px, Float py, Vec2 lens) const {
    Float d[3];
    pinholeDirection(forward_, right_, up_, mulAdd(px, filmScaleX_, filmOffsetX_),
                     mulAdd(py, filmScaleY_, filmOffsetY_), d);
    Vec3 direction(d[0], d[1], d[2]);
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
