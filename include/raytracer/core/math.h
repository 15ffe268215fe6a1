// Small fixed-size vector math used everywhere: Float, Vec2, Vec3 (also used
// as an RGB colour), and the few helpers a renderer needs.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>

namespace rt {

#ifdef RAYTRACER_DOUBLE
using Float = double;
#else
using Float = float;
#endif

constexpr Float kPi = Float(3.14159265358979323846);
constexpr Float kInvPi = Float(0.31830988618379067154);
constexpr Float kInfinity = std::numeric_limits<Float>::infinity();

// The next float toward +inf / -inf: std::nextafter(v, +-inf) without the
// library call (pbrt-v4's NextFloatUp/Down). Builds round millions of box
// coordinates outward with them.
inline float nextFloatUp(float v) {
    if (std::isinf(v) && v > 0) return v;
    if (v == 0.0f) v = 0.0f;  // -0 steps up like +0
    uint32_t bits;
    std::memcpy(&bits, &v, sizeof bits);
    bits = v >= 0 ? bits + 1 : bits - 1;
    std::memcpy(&v, &bits, sizeof bits);
    return v;
}
// The double build's (Float = double) hit tests step their limits too.
inline double nextFloatUp(double v) { return std::nextafter(v, std::numeric_limits<double>::infinity()); }
inline float nextFloatDown(float v) {
    if (std::isinf(v) && v < 0) return v;
    if (v == 0.0f) v = -0.0f;  // +0 steps down like -0
    uint32_t bits;
    std::memcpy(&bits, &v, sizeof bits);
    bits = v > 0 ? bits - 1 : bits + 1;
    std::memcpy(&v, &bits, sizeof bits);
    return v;
}

inline Float radians(Float degrees) { return degrees * (kPi / Float(180)); }
inline Float clamp(Float v, Float lo, Float hi) { return std::min(std::max(v, lo), hi); }
inline Float lerp(Float t, Float a, Float b) { return a + t * (b - a); }

struct Vec2 {
    Float x = 0, y = 0;
    constexpr Vec2() = default;
    constexpr Vec2(Float x_, Float y_) : x(x_), y(y_) {}
    Vec2 operator+(const Vec2 &o) const { return {x + o.x, y + o.y}; }
    Vec2 operator-(const Vec2 &o) const { return {x - o.x, y - o.y}; }
    Vec2 operator*(Float s) const { return {x * s, y * s}; }
};

struct Vec3 {
    Float x = 0, y = 0, z = 0;

    constexpr Vec3() = default;
    constexpr explicit Vec3(Float v) : x(v), y(v), z(v) {}
    constexpr Vec3(Float x_, Float y_, Float z_) : x(x_), y(y_), z(z_) {}

    Float operator[](int i) const { return i == 0 ? x : (i == 1 ? y : z); }
    Float &operator[](int i) { return i == 0 ? x : (i == 1 ? y : z); }

    Vec3 operator-() const { return {-x, -y, -z}; }
    Vec3 operator+(const Vec3 &o) const { return {x + o.x, y + o.y, z + o.z}; }
    Vec3 operator-(const Vec3 &o) const { return {x - o.x, y - o.y, z - o.z}; }
    // Component-wise product: colour times colour, or per-axis scale.
    Vec3 operator*(const Vec3 &o) const { return {x * o.x, y * o.y, z * o.z}; }
    Vec3 operator/(const Vec3 &o) const { return {x / o.x, y / o.y, z / o.z}; }
    Vec3 operator*(Float s) const { return {x * s, y * s, z * s}; }
    Vec3 operator/(Float s) const { Float inv = Float(1) / s; return {x * inv, y * inv, z * inv}; }
    Vec3 &operator+=(const Vec3 &o) { x += o.x; y += o.y; z += o.z; return *this; }
    Vec3 &operator-=(const Vec3 &o) { x -= o.x; y -= o.y; z -= o.z; return *this; }
    Vec3 &operator*=(const Vec3 &o) { x *= o.x; y *= o.y; z *= o.z; return *this; }
    Vec3 &operator*=(Float s) { x *= s; y *= s; z *= s; return *this; }
    bool operator==(const Vec3 &o) const { return x == o.x && y == o.y && z == o.z; }
    bool operator!=(const Vec3 &o) const { return !(*this == o); }
};

// RGB radiance or reflectance; the same arithmetic as a vector.
using Color = Vec3;

inline Vec3 operator*(Float s, const Vec3 &v) { return v * s; }
inline Float dot(const Vec3 &a, const Vec3 &b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
inline Vec3 cross(const Vec3 &a, const Vec3 &b) {
    return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
inline Float lengthSquared(const Vec3 &v) { return dot(v, v); }
inline Float length(const Vec3 &v) { return std::sqrt(dot(v, v)); }

// 1 / sqrt(x), correctly rounded steps only: the same bits on every CPU
// (the hardware estimate, rsqrtss, differs between Intel and AMD, and one
// Newton step keeps part of that difference in the last bit).
inline float inverseSqrt(float x) { return 1.0f / std::sqrt(x); }
inline double inverseSqrt(double x) { return 1.0 / std::sqrt(x); }

inline Vec3 normalize(const Vec3 &v) { return v * inverseSqrt(dot(v, v)); }
inline Vec3 min(const Vec3 &a, const Vec3 &b) {
    return {std::min(a.x, b.x), std::min(a.y, b.y), std::min(a.z, b.z)};
}
inline Vec3 max(const Vec3 &a, const Vec3 &b) {
    return {std::max(a.x, b.x), std::max(a.y, b.y), std::max(a.z, b.z)};
}
inline Vec3 abs(const Vec3 &v) { return {std::abs(v.x), std::abs(v.y), std::abs(v.z)}; }
inline Vec3 exp(const Vec3 &v) { return {std::exp(v.x), std::exp(v.y), std::exp(v.z)}; }
inline Float maxComponent(const Vec3 &v) { return std::max(v.x, std::max(v.y, v.z)); }
inline Float minComponent(const Vec3 &v) { return std::min(v.x, std::min(v.y, v.z)); }
inline bool isFinite(const Vec3 &v) {
    return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}
inline bool isBlack(const Color &c) { return c.x == 0 && c.y == 0 && c.z == 0; }
inline Float luminance(const Color &c) {
    return Float(0.2126) * c.x + Float(0.7152) * c.y + Float(0.0722) * c.z;
}
// Returns v flipped, if needed, to lie in the hemisphere of `reference`.
inline Vec3 faceForward(const Vec3 &v, const Vec3 &reference) {
    return dot(v, reference) < 0 ? -v : v;
}

// An orthonormal basis around a unit vector n.
// Duff et al. 2017, "Building an Orthonormal Basis, Revisited".
inline void coordinateSystem(const Vec3 &n, Vec3 *t, Vec3 *b) {
    Float sign = std::copysign(Float(1), n.z);
    Float a = Float(-1) / (sign + n.z);
    Float bb = n.x * n.y * a;
    *t = Vec3(1 + sign * n.x * n.x * a, sign * bb, -sign * n.x);
    *b = Vec3(bb, sign + n.y * n.y * a, -n.y);
}

}  // namespace rt
