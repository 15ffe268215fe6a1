// Statistical tests of every BSDF of SCENE_FORMAT.md ("pathtracing"):
// sample() against pdf() by chi-square (chi2_test.h), sample weights against
// eval()/pdf(), energy (directional albedo <= 1), reciprocity, the smooth
// limit of the rough dielectric, and a rough-glass white furnace.
#include <gtest/gtest.h>

#include <cstdio>
#include <ostream>
#include <random>
#include <string>
#include <vector>

#include "chi2_test.h"
#include "raytracer/io/scene_loader.h"
#include "raytracer/render/bsdf.h"
#include "raytracer/render/optics.h"
#include "raytracer/render/renderer.h"

namespace rt {
namespace {

// A unit direction at polar angle theta (degrees) from +z, azimuth phi (radians).
Vec3 polar(Float thetaDegrees, Float phi) {
    Float theta = radians(thetaDegrees);
    return {std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi), std::cos(theta)};
}

// One BSDF configuration: wo lies at `theta` degrees from +z; `inside`
// puts the outward normal at -z, so that wo is inside a dielectric.
struct BsdfCase {
    std::string name;
    Material material;
    Color albedo{1};
    Float theta = 30;
    bool inside = false;

    Vec3 wo() const { return polar(theta, Float(0.7)); }
    Vec3 outwardNormal() const { return inside ? Vec3(0, 0, -1) : Vec3(0, 0, 1); }
    SurfaceBsdf bsdf(const Vec3 &w) const {
        return SurfaceBsdf(material, albedo, outwardNormal(), w, dot(w, outwardNormal()) > 0);
    }
    SurfaceBsdf bsdf() const { return bsdf(wo()); }
    // Relative IOR n_wi / n_wo for a wi on the other side than wo (1 if opaque).
    Float etaAcross() const {
        if (!material.isRefractive) return 1;
        return inside ? 1 / material.refractiveIndex : material.refractiveIndex;
    }
};

// gtest prints a parameter through this (and test names show it).
void PrintTo(const BsdfCase &c, std::ostream *os) { *os << c.name; }

std::string label(Float v) {
    char buffer[32];
    std::snprintf(buffer, sizeof buffer, "%g", double(v));
    std::string s = buffer;
    for (char &c : s)
        if (c == '.') c = 'p';
    return s;
}

Material lambert() {
    Material m;
    m.kd = 1;
    m.ks = 0;
    return m;
}

Material metal(Float roughness) {
    Material m;
    m.metallic = 1;
    m.roughness = roughness;
    return m;
}

Material blend(Float roughness) {
    Material m;
    m.kd = Float(0.5);
    m.ks = Float(0.5);
    m.roughness = roughness;
    return m;
}

Material roughGlass(Float roughness, Float ior) {
    Material m;
    m.kd = 0;
    m.isRefractive = true;
    m.refractiveIndex = ior;
    m.roughness = roughness;
    return m;
}

std::vector<BsdfCase> allCases() {
    std::vector<BsdfCase> cases;
    auto add = [&](const std::string &name, const Material &m, const Color &albedo, Float theta, bool inside) {
        cases.push_back({name + "_" + label(theta) + "deg", m, albedo, theta, inside});
    };
    const Color tint(Float(0.9), Float(0.7), Float(0.5));
    for (Float theta : {Float(0), Float(45), Float(85)}) add("lambert", lambert(), tint, theta, false);
    for (Float r : {Float(0.1), Float(0.3), Float(0.6), Float(0.9)})
        for (Float theta : {Float(30), Float(60), Float(85)}) add("metal_r" + label(r), metal(r), tint, theta, false);
    for (Float theta : {Float(0), Float(60), Float(85)}) add("blend_r0p4", blend(Float(0.4)), tint, theta, false);
    for (Float r : {Float(0.1), Float(0.3), Float(0.6)})
        for (Float ior : {Float(1.5), Float(1.33)})
            for (bool inside : {false, true})
                for (Float theta : {Float(20), Float(60), Float(85)}) {
                    Material m = roughGlass(r, ior);
                    m.transmissionFilter = Color(Float(0.9), Float(0.8), Float(0.6));
                    add("glass_r" + label(r) + "_ior" + label(ior) + (inside ? "_inside" : "_outside"), m, Color(1),
                        theta, inside);
                }
    return cases;
}

const std::vector<BsdfCase> &cases() {
    static const std::vector<BsdfCase> list = allCases();
    return list;
}

// The chi-square adapter: sample() must be non-delta here, and its pdf and
// weight are checked against pdf() and eval() / pdf().
chi2::Result runChi2(const SurfaceBsdf &bsdf, const chi2::Options &options) {
    return chi2::test(
        chi2::Frame(),
        [&](Float u0, Float u1, Float u2) -> std::optional<chi2::DirectionSample> {
            BsdfSample s;
            if (!bsdf.sample(u0, u1, u2, &s)) return std::nullopt;
            // A delta sample has no density: report an impossible pdf.
            return chi2::DirectionSample{s.wi, s.delta ? Float(-1) : s.pdf, s.weight};
        },
        [&](const Vec3 &wi) { return double(bsdf.pdf(wi)); }, [&](const Vec3 &wi) { return bsdf.eval(wi); },
        options);
}

chi2::Options chi2Options() {
    chi2::Options o;
    o.testCount = int(cases().size());
    return o;
}

class BsdfSampling : public ::testing::TestWithParam<BsdfCase> {};

TEST_P(BsdfSampling, ChiSquareAgainstPdf) {
    const BsdfCase &c = GetParam();
    SurfaceBsdf bsdf = c.bsdf();
    ASSERT_TRUE(bsdf.hasSmoothLobes());
    EXPECT_EQ(bsdf.hasSmoothTransmission(), c.material.isRefractive);
    chi2::Options options = chi2Options();
    // A rough refraction's sample reports the density of the microfacet
    // normal it drew; pdf() rebuilds that normal from the refracted wi. Near
    // total internal reflection (from inside) 1 - F is steep there and wi
    // has lost digits in float (in double they agree to 3e-12): up to 45
    // samples per million differ by more than 1e-4, the worst by about 1e-2.
    // Up to 1e-4 of them may miss 1e-3, by at most 5e-2; weights keep 1e-3.
    if (c.material.isRefractive && c.inside) options.pdfOutlierFraction = 1e-4;
    chi2::Result r = runChi2(bsdf, options);
    EXPECT_TRUE(r.passed) << c.name << ": " << r.message;
    EXPECT_GT(r.accepted, 0);
}

// Directional albedo: the Monte Carlo mean of the sample weights (with the
// radiance scale 1/eta^2 of a refraction undone, which turns them into
// fractions of energy) is at most 1, up to noise, in every channel.
TEST_P(BsdfSampling, DirectionalAlbedoAtMostOne) {
    BsdfCase c = GetParam();
    c.albedo = Color(1);
    c.material.transmissionFilter = Color(1);
    SurfaceBsdf bsdf = c.bsdf();
    Float eta = c.etaAcross();
    std::mt19937_64 rng(11);
    auto uniform = [&rng]() { return Float(double(rng() >> 40) * 0x1p-24); };
    const int count = 400000;
    double sum = 0, sum2 = 0;
    for (int k = 0; k < count; ++k) {
        BsdfSample s;
        double w = 0;
        if (bsdf.sample(uniform(), uniform(), uniform(), &s)) {
            w = maxComponent(s.weight);
            if (s.wi.z * c.wo().z < 0) w *= eta * eta;  // refracted
        }
        sum += w;
        sum2 += w * w;
    }
    double mean = sum / count, sigma = std::sqrt(std::max(0.0, sum2 / count - mean * mean) / count);
    EXPECT_LE(mean, 1 + 4 * sigma + 1e-4) << c.name << " (sigma " << sigma << ")";
    EXPECT_GT(mean, 0.3) << c.name;
}

INSTANTIATE_TEST_SUITE_P(AllBsdfs, BsdfSampling, ::testing::ValuesIn(cases()),
                         [](const ::testing::TestParamInfo<BsdfCase> &info) { return info.param.name; });

// --- The framework can fail ------------------------------------------------

chi2::Sampler uniformSphere() {
    return [](Float, Float u1, Float u2) -> std::optional<chi2::DirectionSample> {
        Float z = 1 - 2 * u1, r = std::sqrt(std::max(Float(0), 1 - z * z)), phi = 2 * kPi * u2;
        return chi2::DirectionSample{Vec3(r * std::cos(phi), r * std::sin(phi), z), 1 / (4 * kPi), {}};
    };
}

TEST(Chi2Framework, PValuesOfKnownQuantiles) {
    // The 95% quantiles of chi-square with 1, 10 and 100 degrees of freedom.
    EXPECT_NEAR(chi2::chiSquarePValue(3.841459, 1), 0.05, 1e-5);
    EXPECT_NEAR(chi2::chiSquarePValue(18.307038, 10), 0.05, 1e-5);
    EXPECT_NEAR(chi2::chiSquarePValue(124.342113, 100), 0.05, 1e-5);
    EXPECT_NEAR(chi2::chiSquarePValue(2.0, 2), std::exp(-1.0), 1e-9);
    EXPECT_NEAR(chi2::sidakLevel(0.01, 1), 0.01, 1e-12);
    EXPECT_NEAR(chi2::sidakLevel(0.01, 50), 1 - std::pow(0.99, 1.0 / 50), 1e-12);
}

TEST(Chi2Framework, UniformSphereAgainstItsPdf) {
    chi2::Options o;
    o.samples = 200000;
    chi2::Result r = chi2::test(chi2::Frame(), uniformSphere(), [](const Vec3 &) { return 1 / (4 * M_PI); }, {}, o);
    EXPECT_TRUE(r.passed) << r.message;
    EXPECT_NEAR(r.pdfIntegral, 1.0, 1e-6);
}

TEST(Chi2Framework, RejectsASlightlyWrongPdf) {
    chi2::Options o;
    o.samples = 200000;
    // 10% more density toward +z, 10% less toward -z.
    auto wrong = [](const Vec3 &w) { return (1 + 0.1 * w.z) / (4 * M_PI); };
    chi2::Result r = chi2::test(chi2::Frame(), uniformSphere(), wrong, {}, o);
    EXPECT_LT(r.pValue, r.level) << r.message;
    EXPECT_FALSE(r.passed);
    EXPECT_GT(r.pdfMismatches, 0);  // the sampler says 1 / 4 pi
}

TEST(Chi2Framework, RejectsSamplesWherePdfIsZero) {
    chi2::Options o;
    o.samples = 100000;
    auto upperOnly = [](const Vec3 &w) { return w.z > 0 ? 1 / (2 * M_PI) : 0.0; };
    chi2::Result r = chi2::test(chi2::Frame(), uniformSphere(), upperOnly, {}, o);
    EXPECT_FALSE(r.passed);
    EXPECT_GT(r.impossibleSamples, 0) << r.message;
}

TEST(Chi2Framework, RejectsWrongWeights) {
    BsdfCase c{"metal", metal(Float(0.5)), Color(1), 40, false};
    SurfaceBsdf bsdf = c.bsdf();
    chi2::Options o;
    o.samples = 20000;
    chi2::Result r = chi2::test(
        chi2::Frame(),
        [&](Float u0, Float u1, Float u2) -> std::optional<chi2::DirectionSample> {
            BsdfSample s;
            if (!bsdf.sample(u0, u1, u2, &s)) return std::nullopt;
            return chi2::DirectionSample{s.wi, s.pdf, s.weight * Float(1.01)};
        },
        [&](const Vec3 &wi) { return double(bsdf.pdf(wi)); }, [&](const Vec3 &wi) { return bsdf.eval(wi); }, o);
    EXPECT_GT(r.weightMismatches, 0) << r.message;
    EXPECT_FALSE(r.passed);
}

// --- An independent rough dielectric pdf, and wrong Jacobians -------------

// Walter et al. 2007 / Heitz 2018 written out again from the ggx helpers:
// the density of the rough dielectric's sample(), with a switch for two
// classic mistakes.
enum class PdfVariant { Correct, TransmissionWithoutEta2, ReflectionJacobianForTransmission };

double roughDielectricPdf(const BsdfCase &c, const Vec3 &wi, PdfVariant variant) {
    Vec3 n(0, 0, 1);
    Vec3 wo = c.wo();
    Float alpha = std::max(Float(1e-3), c.material.roughness * c.material.roughness);
    Float eta = c.etaAcross();
    Float cosO = wo.z, cosI = wi.z;
    bool reflection = cosI > 0;
    Vec3 h = faceForward(normalize(reflection ? wi + wo : wo + wi * eta), n);
    double cosHO = dot(wo, h), cosHI = dot(wi, h);
    if (cosHO <= 0 || cosHI * cosI <= 0) return 0;
    double F = fresnelDielectric(Float(cosHO), eta);
    double visible = ggx::smithG1(cosO, alpha) * cosHO * ggx::distribution(h.z, alpha) / cosO;
    if (reflection) return F * visible / (4 * cosHI);
    double denominator = cosHO + eta * cosHI;
    switch (variant) {
    case PdfVariant::Correct: return (1 - F) * visible * eta * eta * std::abs(cosHI) / (denominator * denominator);
    case PdfVariant::TransmissionWithoutEta2: return (1 - F) * visible * std::abs(cosHI) / (denominator * denominator);
    case PdfVariant::ReflectionJacobianForTransmission: return (1 - F) * visible / (4 * std::abs(cosHI));
    }
    return 0;
}

TEST(RoughDielectric, PdfMatchesIndependentFormula) {
    std::mt19937_64 rng(5);
    std::uniform_real_distribution<double> u(0, 1);
    for (bool inside : {false, true})
        for (Float r : {Float(0.1), Float(0.3), Float(0.6)}) {
            BsdfCase c{"glass", roughGlass(r, Float(1.5)), Color(1), 50, inside};
            SurfaceBsdf bsdf = c.bsdf();
            for (int k = 0; k < 2000; ++k) {
                Float z = Float(1 - 2 * u(rng)), phi = Float(2 * M_PI * u(rng));
                Float s = std::sqrt(std::max(Float(0), 1 - z * z));
                Vec3 wi(s * std::cos(phi), s * std::sin(phi), z);
                double expected = roughDielectricPdf(c, wi, PdfVariant::Correct);
                EXPECT_NEAR(bsdf.pdf(wi), expected, 1e-3 * expected + 1e-6) << "r " << r << " wi.z " << z;
            }
        }
}

// A sampler whose reported pdf carries a wrong Jacobian must fail the test:
// the density of what it returns is the BSDF's, not the formula's.
TEST(RoughDielectric, Chi2CatchesWrongJacobians) {
    for (PdfVariant variant : {PdfVariant::TransmissionWithoutEta2, PdfVariant::ReflectionJacobianForTransmission}) {
        BsdfCase c{"glass", roughGlass(Float(0.3), Float(1.5)), Color(1), 40, false};
        SurfaceBsdf bsdf = c.bsdf();
        auto pdf = [&](const Vec3 &wi) { return roughDielectricPdf(c, wi, variant); };
        chi2::Options o;
        o.samples = 300000;
        chi2::Result r = chi2::test(
            chi2::Frame(),
            [&](Float u0, Float u1, Float u2) -> std::optional<chi2::DirectionSample> {
                BsdfSample s;
                if (!bsdf.sample(u0, u1, u2, &s)) return std::nullopt;
                return chi2::DirectionSample{s.wi, Float(pdf(s.wi)), {}};
            },
            pdf, {}, o);
        EXPECT_LT(r.pValue, r.level) << int(variant) << ": " << r.message;
        // The correct formula passes the same test.
        auto correct = [&](const Vec3 &wi) { return roughDielectricPdf(c, wi, PdfVariant::Correct); };
        chi2::Result ok = chi2::test(
            chi2::Frame(),
            [&](Float u0, Float u1, Float u2) -> std::optional<chi2::DirectionSample> {
                BsdfSample s;
                if (!bsdf.sample(u0, u1, u2, &s)) return std::nullopt;
                return chi2::DirectionSample{s.wi, Float(correct(s.wi)), {}};
            },
            correct, {}, o);
        EXPECT_TRUE(ok.passed) << ok.message;
    }
}

// --- Reciprocity ------------------------------------------------------------

// f(a -> b) = f(b -> a) for reflection; for a refraction in radiance units
// f(a -> b) (n_b / n_a)^2 = f(b -> a) (Veach 1997, section 5.2).
TEST(BsdfReciprocity, ReflectionAndRefraction) {
    std::vector<BsdfCase> list = {{"lambert", lambert(), Color(Float(0.7)), 0, false},
                                  {"metal", metal(Float(0.4)), Color(Float(0.8)), 0, false},
                                  {"blend", blend(Float(0.5)), Color(Float(0.6)), 0, false}};
    for (bool inside : {false, true})
        for (Float r : {Float(0.2), Float(0.5)}) list.push_back({"glass", roughGlass(r, Float(1.5)), Color(1), 0, inside});
    std::mt19937_64 rng(3);
    std::uniform_real_distribution<double> u(0, 1);
    for (const BsdfCase &c : list) {
        int checked = 0;
        for (int k = 0; k < 4000; ++k) {
            Vec3 a = polar(Float(89 * u(rng)), Float(2 * M_PI * u(rng)));
            Vec3 b = polar(Float(179.9 * u(rng)), Float(2 * M_PI * u(rng)));
            bool across = b.z < 0;
            if (across && !c.material.isRefractive) continue;
            SurfaceBsdf fromA = c.bsdf(a), fromB = c.bsdf(b);
            double fab = fromA.eval(b).y / std::abs(b.z), fba = fromB.eval(a).y / std::abs(a.z);
            // eta of b's side over a's side.
            double scale = across ? double(c.etaAcross()) * c.etaAcross() : 1.0;
            if (!(fab > 1e-3 || fba > 1e-3)) continue;
            ++checked;
            EXPECT_NEAR(fab * scale, fba, 5e-3 * std::max(fab * scale, fba)) << c.name << " inside " << c.inside;
        }
        EXPECT_GT(checked, 100) << c.name;
    }
}

// --- Smooth limit and the smooth cases ---------------------------------------

// As r -> 0 the rough dielectric reflects the Fresnel fraction of the energy
// and refracts the rest, like the smooth one.
TEST(RoughDielectric, SmoothLimitSplitsByFresnel) {
    for (bool inside : {false, true})
        for (Float theta : {Float(0), Float(30), Float(60), Float(80)}) {
            BsdfCase c{"glass", roughGlass(Float(0.005), Float(1.5)), Color(1), theta, inside};
            SurfaceBsdf bsdf = c.bsdf();
            Float eta = c.etaAcross();
            std::mt19937_64 rng(9);
            auto uniform = [&rng]() { return Float(double(rng() >> 40) * 0x1p-24); };
            const int count = 100000;
            double reflected = 0, transmitted = 0;
            for (int k = 0; k < count; ++k) {
                BsdfSample s;
                if (!bsdf.sample(uniform(), uniform(), uniform(), &s)) continue;
                EXPECT_FALSE(s.delta);
                if (s.wi.z > 0)
                    reflected += s.weight.y;
                else
                    transmitted += s.weight.y * eta * eta;
            }
            double F = fresnelDielectric(std::cos(radians(theta)), eta);
            EXPECT_NEAR(reflected / count, F, 0.01) << "theta " << theta << " inside " << inside;
            EXPECT_NEAR(transmitted / count, 1 - F, 0.01) << "theta " << theta << " inside " << inside;
        }
}

// Roughness 0 and an unset roughness keep the smooth (delta) dielectric, and
// so does an index-matched boundary at any roughness.
TEST(RoughDielectric, SmoothCasesStayDelta) {
    Material unset = roughGlass(-1, Float(1.5));
    Material zero = roughGlass(0, Float(1.5));
    Material matched = roughGlass(Float(0.5), 1);
    Material subsurface;
    subsurface.kd = 0;
    subsurface.sigmaS = Color(1);
    for (const Material *m : {&unset, &zero, &matched, &subsurface}) {
        SurfaceBsdf bsdf(*m, Color(1), Vec3(0, 0, 1), polar(30, 0), true);
        EXPECT_FALSE(bsdf.hasSmoothLobes());
        BsdfSample s;
        ASSERT_TRUE(bsdf.sample(Float(0.9), Float(0.3), Float(0.6), &s));
        EXPECT_TRUE(s.delta);
    }
    EXPECT_FALSE(zero.hasRoughBoundary());
    // A rough subsurface boundary is the rough dielectric.
    subsurface.roughness = Float(0.4);
    EXPECT_TRUE(subsurface.hasRoughBoundary());
    EXPECT_TRUE(SurfaceBsdf(subsurface, Color(1), Vec3(0, 0, 1), polar(30, 0), true).hasSmoothLobes());
}

// --- White furnace --------------------------------------------------------------

// Mean radiance over the centre of a glass sphere of roughness r, under a
// uniform white environment, and the brightest such pixel.
struct FurnaceResult {
    double mean = 0, maximum = 0;
};

FurnaceResult glassFurnace(Float roughness, Float ior, int spp) {
    std::string material = R"({"kd": 0, "isrefractive": true, "refractiveindex": )" + std::to_string(ior) +
                           (roughness >= 0 ? R"(, "roughness": )" + std::to_string(roughness) : "") + "}";
    Scene scene = loadSceneFromString(R"({"rendermode": "pathtracing", "nbounces": 64,
      "camera": {"width": 16, "height": 16, "position": [0, 0, -4], "lookAt": [0, 0, 0], "upVector": [0, 1, 0], "fov": 30},
      "scene": {"backgroundcolor": [1, 1, 1], "shapes": [
        {"type": "sphere", "center": [0, 0, 0], "radius": 1, "material": )" + material + "}]}}",
                                      "glass_furnace.json", ".");
    auto integrator = makeIntegrator(scene);
    RenderOptions options;
    options.samplesPerPixel = spp;
    options.threads = 1;
    options.seed = 3;
    RgbImage image = render(scene, *integrator, options, nullptr);
    FurnaceResult result;
    int n = 0;
    // The sphere's silhouette has a radius of ~7.4 pixels: keep a disc of 6.
    for (int y = 0; y < 16; ++y)
        for (int x = 0; x < 16; ++x) {
            double dx = x + 0.5 - 8, dy = y + 0.5 - 8;
            if (dx * dx + dy * dy > 36) continue;
            for (int c = 0; c < 3; ++c) {
                result.mean += image.at(x, y, c);
                result.maximum = std::max(result.maximum, double(image.at(x, y, c)));
                ++n;
            }
        }
    result.mean /= n;
    return result;
}

TEST(RoughDielectric, WhiteFurnaceLosesLittleAndMoreWhenRougher) {
    const int spp = 1024;
    double previousLoss = -1;
    for (Float r : {Float(0), Float(0.1), Float(0.3), Float(0.6)}) {
        FurnaceResult f = glassFurnace(r, Float(1.5), spp);
        double loss = 1 - f.mean;
        std::printf("[ furnace ] rough glass ior 1.5 roughness %.1f: mean %.5f loss %.5f max pixel %.4f\n", double(r),
                    f.mean, loss, f.maximum);
        EXPECT_LE(f.maximum, 1.05) << "roughness " << r;
        EXPECT_GT(loss, -0.003) << "roughness " << r;
        EXPECT_LT(loss, 0.35) << "roughness " << r;
        if (r >= Float(0.3)) {
            EXPECT_GT(loss, previousLoss) << "roughness " << r;
        }
        previousLoss = loss;
    }
}

// A rough boundary around a purely scattering medium (albedo 1): light
// still gets out, less the boundary's microfacet loss, never more than 1.
TEST(RoughDielectric, RoughSubsurfaceBoundaryInFurnace) {
    Scene scene = loadSceneFromString(R"({"rendermode": "pathtracing", "nbounces": 400,
      "camera": {"width": 9, "height": 9, "position": [0, 0, -4], "lookAt": [0, 0, 0], "upVector": [0, 1, 0], "fov": 2},
      "scene": {"backgroundcolor": [1, 1, 1], "shapes": [
        {"type": "sphere", "center": [0, 0, 0], "radius": 1, "material": {"kd": 0, "refractiveindex": 1.5,
          "roughness": 0.3, "sigma_a": 0, "sigma_s": 2, "g": 0.3}}]}})",
                                      "rough_medium.json", ".");
    auto integrator = makeIntegrator(scene);
    RenderOptions options;
    options.samplesPerPixel = 512;
    options.threads = 1;
    RgbImage image = render(scene, *integrator, options, nullptr);
    double mean = 0;
    for (int y = 0; y < 9; ++y)
        for (int x = 0; x < 9; ++x) mean += image.at(x, y, 1) / 81;
    std::printf("[ furnace ] rough (0.3) subsurface boundary, sigma_s 2: mean %.4f\n", mean);
    EXPECT_LE(mean, 1.02);
    EXPECT_GT(mean, 0.7);
}

}  // namespace
}  // namespace rt
