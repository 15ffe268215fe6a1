#include "raytracer/render/bsdf.h"

#include "raytracer/render/optics.h"

namespace rt {

namespace ggx {

Float distribution(Float cosThetaH, Float alpha) {
    if (cosThetaH <= 0) return 0;
    Float a2 = alpha * alpha;
    Float c2 = cosThetaH * cosThetaH;
    Float d = c2 * (a2 - 1) + 1;
    return a2 / (kPi * d * d);
}

Float smithG1(Float cosTheta, Float alpha) {
    cosTheta = std::abs(cosTheta);
    if (cosTheta >= 1) return 1;
    if (cosTheta <= 0) return 0;
    Float tan2 = (1 - cosTheta * cosTheta) / (cosTheta * cosTheta);
    // Lambda = (-1 + sqrt(1 + alpha^2 tan^2)) / 2; G1 = 1 / (1 + Lambda).
    return 2 / (1 + std::sqrt(1 + alpha * alpha * tan2));
}

}  // namespace ggx

namespace {

// Heitz 2018, "Sampling the GGX Distribution of Visible Normals": a half
// vector in the local frame (z = normal) for local outgoing direction wo.
Vec3 sampleVisibleNormal(const Vec3 &wo, Float alpha, Float u1, Float u2) {
    Vec3 v = normalize(Vec3(alpha * wo.x, alpha * wo.y, wo.z));
    Float lensq = v.x * v.x + v.y * v.y;
    Vec3 t1 = lensq > 0 ? Vec3(-v.y, v.x, 0) / std::sqrt(lensq) : Vec3(1, 0, 0);
    Vec3 t2 = cross(v, t1);
    Float r = std::sqrt(u1);
    Float phi = 2 * kPi * u2;
    Float p1 = r * std::cos(phi), p2 = r * std::sin(phi);
    Float s = Float(0.5) * (1 + v.z);
    p2 = (1 - s) * std::sqrt(std::max(Float(0), 1 - p1 * p1)) + s * p2;
    Vec3 h = t1 * p1 + t2 * p2 + v * std::sqrt(std::max(Float(0), 1 - p1 * p1 - p2 * p2));
    return normalize(Vec3(alpha * h.x, alpha * h.y, std::max(Float(1e-6), h.z)));
}

Color schlick(const Color &f0, Float f90, Float cosine) {
    Float m = clamp(1 - cosine, 0, 1);
    Float m5 = (m * m) * (m * m) * m;
    return f0 + (Color(f90) - f0) * m5;
}

}  // namespace

SurfaceBsdf::SurfaceBsdf(const Material &material, const Color &albedo, const Vec3 &shadingNormal, const Vec3 &wo,
                         bool entering)
    : m_(&material), albedo_(albedo), wo_(wo), entering_(entering) {
    n_ = faceForward(shadingNormal, wo);
    coordinateSystem(n_, &t_, &b_);
    Float r = material.effectiveRoughness();
    alpha_ = std::max(Float(1e-3), r * r);
    Float metal = material.metallic;
    // F0 = m C + (1 - m) ks specularcolor, F90 = m + (1 - m) ks.
    f0_ = albedo * metal + material.specularColor * ((1 - metal) * material.ks);
    f90_ = metal + (1 - metal) * material.ks;

    Float opacity = material.opacity;
    passProbability_ = 1 - opacity;
    if (material.isRefractive || material.hasSubsurface()) {
        dielectricProbability_ = opacity;
        return;
    }
    Float mirror = material.isReflective ? material.reflectivity : 0;
    mirrorProbability_ = opacity * mirror;
    Float rough = opacity * (1 - mirror);
    // Split the rough part by the lobes' estimated albedos.
    Float diffuseWeight = material.kd * (1 - metal) * luminance(albedo);
    Float cosO = std::max(dot(n_, wo), Float(0));
    Float specularWeight = luminance(schlick(f0_, f90_, cosO));
    if (diffuseWeight + specularWeight > 0 && rough > 0) {
        roughProbability_ = rough;
        diffuseShare_ = diffuseWeight / (diffuseWeight + specularWeight);
    }
}

Color SurfaceBsdf::evalRough(const Vec3 &wi, Float *pdf) const {
    *pdf = 0;
    Float cosI = dot(n_, wi), cosO = dot(n_, wo_);
    if (cosI <= 0 || cosO <= 0 || roughProbability_ <= 0) return Color(0);
    const Material &m = *m_;
    Float roughWeight = m.opacity * (1 - (m.isReflective ? m.reflectivity : 0));
    Color f = albedo_ * (m.kd * (1 - m.metallic) * kInvPi);
    Float pdfDiffuse = cosI * kInvPi;
    Float pdfSpecular = 0;
    if (diffuseShare_ < 1) {
        Vec3 h = normalize(wi + wo_);
        Float cosH = dot(n_, h);
        Float d = ggx::distribution(cosH, alpha_);
        Float g1o = ggx::smithG1(cosO, alpha_);
        Float g = ggx::smithG1(cosI, alpha_) * g1o;
        // Schlick on wi . h (SCENE_FORMAT.md; Mitsuba's principled).
        Color fresnel = schlick(f0_, f90_, dot(wi, h));
        f += fresnel * (d * g / (4 * cosI * cosO));
        // VNDF pdf: G1(wo) max(0, wo.h) D(h) / cosO / (4 wo.h) = G1(wo) D / (4 cosO).
        pdfSpecular = g1o * d / (4 * cosO);
    }
    *pdf = roughProbability_ * (diffuseShare_ * pdfDiffuse + (1 - diffuseShare_) * pdfSpecular);
    return f * (roughWeight * cosI);
}

Color SurfaceBsdf::eval(const Vec3 &wi) const {
    Float unused;
    return evalRough(wi, &unused);
}

Float SurfaceBsdf::pdf(const Vec3 &wi) const {
    Float p;
    evalRough(wi, &p);
    return p;
}

bool SurfaceBsdf::sample(Float u0, Float u1, Float u2, BsdfSample *out) const {
    const Material &m = *m_;
    // Opacity: the path goes straight on, tinted (Mitsuba blendbsdf + null).
    if (u0 < passProbability_) {
        out->wi = -wo_;
        out->weight = m.transmissionFilter;
        out->pdf = passProbability_;
        out->delta = true;
        return true;
    }
    u0 -= passProbability_;
    if (u0 < mirrorProbability_) {
        out->wi = reflect(-wo_, n_);
        out->weight = m.specularColor;
        out->pdf = mirrorProbability_;
        out->delta = true;
        return true;
    }
    u0 -= mirrorProbability_;
    if (u0 < dielectricProbability_) {
        // Smooth dielectric, exact Fresnel (pbrt-v4 9.5.1), ext_ior 1.
        Float eta = entering_ ? m.refractiveIndex : 1 / m.refractiveIndex;
        Float fresnel = fresnelDielectric(dot(wo_, n_), eta);
        Float u = u0 / dielectricProbability_;
        Vec3 transmitted;
        if (u < fresnel || !refract(-wo_, n_, eta, &transmitted)) {
            out->wi = reflect(-wo_, n_);
            out->weight = Color(1);
            out->pdf = dielectricProbability_ * fresnel;
        } else {
            out->wi = transmitted;
            // Radiance is compressed into a smaller solid angle when it
            // enters a denser medium: divide by eta^2 (pbrt-v4 9.5.2).
            out->weight = m.transmissionFilter / (eta * eta);
            out->pdf = dielectricProbability_ * (1 - fresnel);
        }
        out->delta = true;
        return true;
    }
    u0 -= dielectricProbability_;
    if (roughProbability_ <= 0) return false;
    Float u = std::min(u0 / roughProbability_, Float(1));
    Vec3 wi;
    Float cosO = dot(n_, wo_);
    if (cosO <= 0) return false;
    if (u < diffuseShare_) {
        // Cosine-weighted hemisphere (Malley's method).
        Float r = std::sqrt(u1), phi = 2 * kPi * u2;
        Float x = r * std::cos(phi), y = r * std::sin(phi);
        Float z = std::sqrt(std::max(Float(0), 1 - x * x - y * y));
        wi = t_ * x + b_ * y + n_ * z;
    } else {
        Vec3 woLocal(dot(wo_, t_), dot(wo_, b_), cosO);
        Vec3 h = sampleVisibleNormal(woLocal, alpha_, u1, u2);
        Vec3 hWorld = t_ * h.x + b_ * h.y + n_ * h.z;
        wi = reflect(-wo_, hWorld);
    }
    Float p;
    Color f = evalRough(wi, &p);
    if (!(p > 0)) return false;
    out->wi = wi;
    out->pdf = p;
    out->weight = f / p;
    out->delta = false;
    return true;
}

}  // namespace rt
