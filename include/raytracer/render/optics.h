// Reflection, refraction and the exact dielectric Fresnel equations.
#pragma once

#include "raytracer/core/math.h"

namespace rt {

// Mirror direction of incident direction d about unit normal n.
inline Vec3 reflect(const Vec3 &d, const Vec3 &n) { return d - n * (2 * dot(d, n)); }

// Unpolarised Fresnel reflectance of a smooth dielectric boundary
// (pbrt-v4 9.3.2, FrDielectric). cosThetaI = cos of the incident angle
// measured on the side the light arrives from (>= 0); eta = n_transmitted /
// n_incident. Returns 1 under total internal reflection.
inline Float fresnelDielectric(Float cosThetaI, Float eta) {
    cosThetaI = clamp(cosThetaI, 0, 1);
    Float sin2ThetaI = 1 - cosThetaI * cosThetaI;
    Float sin2ThetaT = sin2ThetaI / (eta * eta);
    if (sin2ThetaT >= 1) return 1;
    Float cosThetaT = std::sqrt(std::max(Float(0), 1 - sin2ThetaT));
    Float rParallel = (eta * cosThetaI - cosThetaT) / (eta * cosThetaI + cosThetaT);
    Float rPerpendicular = (cosThetaI - eta * cosThetaT) / (cosThetaI + eta * cosThetaT);
    return (rParallel * rParallel + rPerpendicular * rPerpendicular) / 2;
}

// Snell refraction of unit direction d through a boundary with unit normal n
// facing the incident side (dot(d, n) < 0); eta = n_transmitted / n_incident.
// Returns false under total internal reflection.
inline bool refract(const Vec3 &d, const Vec3 &n, Float eta, Vec3 *transmitted) {
    Float cosThetaI = -dot(d, n);
    Float sin2ThetaT = (1 - cosThetaI * cosThetaI) / (eta * eta);
    if (sin2ThetaT >= 1) return false;
    Float cosThetaT = std::sqrt(1 - sin2ThetaT);
    *transmitted = normalize(d / eta + n * (cosThetaI / eta - cosThetaT));
    return true;
}

}  // namespace rt
