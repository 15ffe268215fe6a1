// The physically based material model of SCENE_FORMAT.md ("pathtracing") at
// one surface point: Lambert + GGX microfacet with Schlick Fresnel, a
// perfect mirror part, a smooth or rough (GGX) dielectric, and an opacity
// pass-through.
// Nori's interface: eval / pdf / sample, all in world space.
#pragma once

#include "raytracer/scene/material.h"

namespace rt {

struct BsdfSample {
    Vec3 wi;
    Color weight;    // f * |cos| / pdf (the path throughput factor)
    Float pdf = 0;   // solid-angle pdf (of the chosen lobe times its probability)
    bool delta = false;
    // The opacity pass-through: the path goes straight on and this point is
    // no scattering vertex and no bounce (the next emitter hit is weighed
    // against the light sample of the vertex before, whose shadow ray
    // crossed here).
    bool passThrough = false;
    // eta^2 of a refraction (n_transmitted / n_incident), 1 otherwise. The
    // 1/eta^2 radiance scale in `weight` is undone by it for Russian
    // roulette, so that paths inside glass are not killed more often
    // (pbrt-v4's etaScale, Mitsuba's eta^2 in rr_prob).
    Float etaScale = 1;
};

// GGX (Trowbridge-Reitz) helpers, exposed for tests. Angles are measured
// against the unit normal n; alpha = roughness^2 (floored at 1e-3 as Mitsuba).
namespace ggx {
Float distribution(Float cosThetaH, Float alpha);
// The same of a half vector h in the local frame (z = normal), of any length.
Float distribution(const Vec3 &h, Float alpha);
// Smith masking G1 of the separable form (Walter et al. 2007).
Float smithG1(Float cosTheta, Float alpha);
}  // namespace ggx

class SurfaceBsdf {
public:
    // `shadingNormal` is unit; it is turned to face `wo` (two-sided BSDFs).
    // `entering` tells a dielectric which side of its boundary wo is on
    // (from the outward geometric normal).
    SurfaceBsdf(const Material &material, const Color &albedo, const Vec3 &shadingNormal, const Vec3 &wo,
                bool entering);

    // f(wo, wi) |n . wi| of the non-delta lobes; wi may lie on either side
    // (a rough dielectric transmits).
    Color eval(const Vec3 &wi) const;
    // Solid-angle pdf with which sample() returns wi through a non-delta lobe.
    Float pdf(const Vec3 &wi) const;
    // Both at once, for a light sample: one evaluation instead of two.
    Color evalWithPdf(const Vec3 &wi, Float *pdf) const;
    // u0 picks the lobe, (u1, u2) the direction. False when nothing is sampled.
    bool sample(Float u0, Float u1, Float u2, BsdfSample *out) const;
    // Whether light sampling can help (some non-delta lobe has weight).
    bool hasSmoothLobes() const { return roughProbability_ > 0 || roughDielectricProbability_ > 0; }
    // Whether eval() can be non-zero for wi on the far side of the surface
    // (a rough dielectric): light sampling must not cull those directions.
    bool hasSmoothTransmission() const { return roughDielectricProbability_ > 0; }

private:
    Color evalRough(const Vec3 &wi, Float *pdf) const;
    // Walter et al. 2007 rough dielectric: f |n . wi| and sample()'s pdf.
    Color evalRoughDielectric(const Vec3 &wi, Float *pdf) const;
    bool sampleRoughDielectric(Float u, Float u1, Float u2, BsdfSample *out) const;
    // The visible-normal half vector for (u1, u2), in world space.
    Vec3 sampleHalfVector(Float u1, Float u2) const;
    Vec3 toLocal(const Vec3 &v) const { return {dot(v, t_), dot(v, b_), dot(v, n_)}; }

    const Material *m_;
    Color albedo_;
    Vec3 n_, t_, b_, wo_;
    // n_transmitted / n_incident for light arriving along wo (dielectrics).
    Float eta_ = 1;
    Float alpha_;
    Color f0_;
    Float f90_;
    // Lobe probabilities: pass-through, mirror, smooth dielectric, rough
    // dielectric, rough (diffuse + specular; the split inside the rough part
    // is diffuseShare_).
    Float passProbability_ = 0, mirrorProbability_ = 0, dielectricProbability_ = 0;
    Float roughDielectricProbability_ = 0, roughProbability_ = 0;
    Float diffuseShare_ = 1;
};

}  // namespace rt
