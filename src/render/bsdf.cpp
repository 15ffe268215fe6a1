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

// Walter et al. 2007, eq. 33 with cos^2 = z^2 / |h|^2, tan^2 = (x^2 + y^2) / z^2:
// D = alpha^2 |h|^4 / (pi (alpha^2 z^2 + x^2 + y^2)^2). Near the normal, where
// a sharp lobe lives, 1 - cos^2 would cancel in float; x^2 + y^2 does not.
Float distribution(const Vec3 &h, Float alpha) {
    if (h.z <= 0) return 0;
    Float a2 = alpha * alpha;
    Float length2 = lengthSquared(h);
    Float d = a2 * h.z * h.z + h.x * h.x + h.y * h.y;
    return a2 * length2 * length2 / (kPi * d * d);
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

// A half vector in the local frame (z = normal) for local outgoing direction
// wo, with the density of visible normals of Heitz 2018, "Sampling the GGX
// Distribution of Visible Normals", by way of Dupuy and Benyoub 2023,
// "Sampling Visible GGX Normals with Spherical Caps": in the configuration
// stretched to alpha = 1 the visible normals are the halfway vectors
// between wo and directions uniform over the spherical cap z > -wo.z. One
// square root and one normalisation fewer than Heitz's projected disk.
Vec3 sampleVisibleNormal(const Vec3 &wo, Float alpha, Float u1, Float u2) {
    Vec3 v = normalize(Vec3(alpha * wo.x, alpha * wo.y, wo.z));
    Float phi = 2 * kPi * u1;
    // z uniform in (-v.z, 1]; (1 - z)(1 + z) keeps its digits near z = -1.
    Float zPlusV = (1 - u2) * (1 + v.z);
    Float z = zPlusV - v.z;
    Float sinTheta = std::sqrt(std::max(Float(0), (1 - z) * (1 + z)));
    Vec3 h(sinTheta * std::cos(phi) + v.x, sinTheta * std::sin(phi) + v.y, zPlusV);
    return normalize(Vec3(alpha * h.x, alpha * h.y, std::max(Float(1e-6), h.z)));
}

Color schlick(const Color &f0, Float f90, Float cosine) {
    Float m = clamp(1 - cosine, 0, 1);
    Float m5 = (m * m) * (m * m) * m;
    return f0 + (Color(f90) - f0) * m5;
}

// A sample of a non-delta lobe: its weight f |cos| / pdf, or nothing where
// the pdf vanishes.
bool finishGlossySample(const Vec3 &wi, const Color &f, Float pdf, BsdfSample *out) {
    if (!(pdf > 0)) return false;
    out->wi = wi;
    out->pdf = pdf;
    out->weight = f / pdf;
    out->delta = false;
    return true;
}

}  // namespace

SurfaceBsdf::SurfaceBsdf(const Material &material, const Color &albedo, const Vec3 &shadingNormal, const Vec3 &wo,
                         bool entering)
    : m_(&material), albedo_(albedo), wo_(wo) {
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
        eta_ = entering ? material.refractiveIndex : 1 / material.refractiveIndex;
        // An index-matched boundary (eta = 1) refracts straight through
        // whatever its roughness: the smooth case is then exact.
        if (material.hasRoughBoundary() && eta_ != 1)
            roughDielectricProbability_ = opacity;
        else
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
        Float d = ggx::distribution(toLocal(wi + wo_), alpha_);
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

Color SurfaceBsdf::evalRoughDielectric(const Vec3 &wi, Float *pdf) const {
    *pdf = 0;
    Float cosO = dot(n_, wo_), cosI = dot(n_, wi);
    if (cosO <= 0 || cosI == 0) return Color(0);
    bool reflection = cosI > 0;
    // Walter et al. 2007, eqs. 13 and 16: the half vector of a reflection,
    // and the generalised one of a refraction, turned to the normal's side.
    Vec3 h = reflection ? wi + wo_ : wo_ + wi * eta_;
    Float h2 = lengthSquared(h);
    if (!(h2 > 0)) return Color(0);
    h = faceForward(h, n_);
    Float d = ggx::distribution(toLocal(h), alpha_);
    h = h / std::sqrt(h2);
    Float cosHO = dot(wo_, h), cosHI = dot(wi, h);
    // A microfacet is seen from one side only (Walter et al. 2007, the chi+
    // of eq. 23): wo and wi must lie on the sides their cosines say.
    if (cosHO <= 0 || cosHI * cosI <= 0) return Color(0);
    Float g1o = ggx::smithG1(cosO, alpha_);
    Float g = g1o * ggx::smithG1(cosI, alpha_);
    Float fresnel = fresnelDielectric(cosHO, eta_);
    // Heitz 2018, eq. 2: density of visible normals D_wo(h) = G1(wo) (wo.h) D(h) / (n.wo).
    Float pdfHalf = g1o * cosHO * d / cosO;
    Float weight = roughDielectricProbability_;
    if (reflection) {
        // Walter et al. 2007, eq. 14: |dh/dwi| = 1 / (4 |wi.h|).
        *pdf = weight * fresnel * pdfHalf / (4 * cosHI);
        // Walter et al. 2007, eq. 20: f_r = F G D / (4 |n.wi| |n.wo|), times |n.wi|.
        return Color(weight * fresnel * d * g / (4 * cosO));
    }
    Float denominator = cosHO + eta_ * cosHI;
    Float denominator2 = denominator * denominator;
    // Walter et al. 2007, eq. 17: |dh/dwi| = eta^2 |wi.h| / (wo.h + eta wi.h)^2.
    *pdf = weight * (1 - fresnel) * pdfHalf * eta_ * eta_ * std::abs(cosHI) / denominator2;
    // Walter et al. 2007, eq. 21, times |n.wi| and the radiance scale 1/eta^2
    // (Veach 1997, section 5.2; Mitsuba's roughdielectric in radiance mode).
    Float f = (1 - fresnel) * d * g * cosHO * std::abs(cosHI) / (cosO * denominator2);
    return m_->transmissionFilter * (weight * f);
}

Color SurfaceBsdf::eval(const Vec3 &wi) const {
    Float unused;
    if (roughDielectricProbability_ > 0) return evalRoughDielectric(wi, &unused);
    return evalRough(wi, &unused);
}

Color SurfaceBsdf::evalWithPdf(const Vec3 &wi, Float *pdf) const {
    if (roughDielectricProbability_ > 0) return evalRoughDielectric(wi, pdf);
    return evalRough(wi, pdf);
}

Float SurfaceBsdf::pdf(const Vec3 &wi) const {
    Float p;
    if (roughDielectricProbability_ > 0)
        evalRoughDielectric(wi, &p);
    else
        evalRough(wi, &p);
    return p;
}

Vec3 SurfaceBsdf::sampleHalfVector(Float u1, Float u2) const {
    Vec3 h = sampleVisibleNormal(toLocal(wo_), alpha_, u1, u2);
    return t_ * h.x + b_ * h.y + n_ * h.z;
}

bool SurfaceBsdf::sampleRoughDielectric(Float u, Float u1, Float u2, BsdfSample *out) const {
    Float cosO = dot(n_, wo_);
    if (cosO <= 0) return false;
    Vec3 hLocal = sampleVisibleNormal(toLocal(wo_), alpha_, u1, u2);
    Vec3 h = t_ * hLocal.x + b_ * hLocal.y + n_ * hLocal.z;
    Float cosHO = dot(wo_, h);
    if (cosHO <= 0) return false;
    // Reflect or refract about the microfacet with its Fresnel probability
    // (Walter et al. 2007, section 5.3); F = 1 under total internal reflection.
    Float fresnel = fresnelDielectric(cosHO, eta_);
    Vec3 wi;
    bool reflection = u < fresnel;
    if (reflection)
        wi = reflect(-wo_, h);
    else if (!refract(-wo_, h, eta_, &wi))
        return false;
    // A microfacet reflection below the surface (or a refraction above it)
    // carries no energy (G1(wi) = 0): reject it, so that the density of the
    // directions returned is exactly pdf().
    Float cosI = dot(n_, wi);
    if ((cosI > 0) != reflection || cosI == 0) return false;
    Float cosHI = dot(wi, h);
    // evalRoughDielectric()'s pdf and value at wi, from the sampled half
    // vector rather than one rebuilt from wi: f |cos| / pdf reduces to
    // G1(wi) (Heitz 2018, eq. 19), over eta^2 and filtered for a refraction.
    Float g1o = ggx::smithG1(cosO, alpha_), g1i = ggx::smithG1(cosI, alpha_);
    Float pdfHalf = g1o * cosHO * ggx::distribution(hLocal, alpha_) / cosO;
    Float weight = roughDielectricProbability_;
    if (reflection) {
        out->pdf = weight * fresnel * pdfHalf / (4 * cosHI);
        out->weight = Color(g1i);
    } else {
        Float denominator = cosHO + eta_ * cosHI;
        out->pdf = weight * (1 - fresnel) * pdfHalf * eta_ * eta_ * std::abs(cosHI) / (denominator * denominator);
        out->weight = m_->transmissionFilter * (g1i / (eta_ * eta_));
        out->etaScale = eta_ * eta_;
    }
    if (!(out->pdf > 0) || !std::isfinite(out->pdf)) return false;
    out->wi = wi;
    out->delta = false;
    return true;
}

bool SurfaceBsdf::sample(Float u0, Float u1, Float u2, BsdfSample *out) const {
    const Material &m = *m_;
    // Opacity: the path goes straight on, tinted (Mitsuba blendbsdf + null).
    if (u0 < passProbability_) {
        out->wi = -wo_;
        out->weight = m.transmissionFilter;
        out->pdf = passProbability_;
        out->delta = true;
        out->passThrough = true;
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
        Float eta = eta_;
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
            out->etaScale = eta * eta;
        }
        out->delta = true;
        return true;
    }
    u0 -= dielectricProbability_;
    if (u0 < roughDielectricProbability_)
        return sampleRoughDielectric(std::min(u0 / roughDielectricProbability_, Float(1)), u1, u2, out);
    u0 -= roughDielectricProbability_;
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
        wi = reflect(-wo_, sampleHalfVector(u1, u2));
    }
    Float p;
    Color f = evalRough(wi, &p);
    return finishGlossySample(wi, f, p, out);
}

}  // namespace rt
