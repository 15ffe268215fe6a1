// Pearson's chi-square test of a direction sampler against its density, in
// the manner of pbrt-v4's BSDF tests and Mitsuba 3's ChiSquareTest: sampled
// directions are counted in theta x phi bins of a frame, the density is
// integrated over each bin for the expected counts, bins expecting fewer
// than a handful of samples are pooled, and the statistic's p-value is
// compared with a Sidak-corrected significance level. Along the way every
// sample's reported pdf (and, given an integrand, its weight) is checked
// against pdf(direction) (and integrand / pdf).
//
// Reusable for anything that samples directions: BSDFs (the frame is the
// shading frame) or light sampling seen from a reference point.
#pragma once

#include <algorithm>
#include <cstdint>
#include <functional>
#include <optional>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "raytracer/core/math.h"

namespace rt::chi2 {

// Theta is measured from `n`, phi from `s` toward `t` (right-handed, unit).
struct Frame {
    Vec3 s{1, 0, 0}, t{0, 1, 0}, n{0, 0, 1};
    static Frame around(const Vec3 &normal) {
        Frame f;
        f.n = normal;
        coordinateSystem(normal, &f.s, &f.t);
        return f;
    }
};

struct DirectionSample {
    Vec3 direction;  // unit
    Float pdf = 0;   // solid-angle density the sampler reports
    // The sampler's Monte Carlo weight (integrand / pdf), when it has one.
    std::optional<Color> weight;
};

// sample(u0, u1, u2): a direction, or nothing (a rejected sample).
using Sampler = std::function<std::optional<DirectionSample>(Float u0, Float u1, Float u2)>;
// Solid-angle density of the sampler's directions.
using Density = std::function<double(const Vec3 &direction)>;
// The integrand the weights estimate (f |cos| for a BSDF); may be empty.
using Integrand = std::function<Color(const Vec3 &direction)>;

struct Options {
    // An even theta count puts the horizon of the frame on a bin edge.
    int thetaBins = 20;
    int phiBins = 40;
    int64_t samples = 1000000;
    // pbrt-v4: the chi-square approximation fails for cells expecting < 5.
    double minExpected = 5;
    // Family-wise significance and the number of tests in the family.
    double significance = 0.01;
    int testCount = 1;
    // A sample's pdf and weight against pdf() and eval() / pdf(), relative.
    double pdfTolerance = 1e-3, weightTolerance = 1e-3;
    // The fraction of samples whose pdf may miss pdfTolerance, never by more
    // than pdfOutlierTolerance (float rounding where the pdf is ill-
    // conditioned); 0: none.
    double pdfOutlierFraction = 0, pdfOutlierTolerance = 5e-2;
    uint64_t seed = 1;
};

struct Result {
    bool passed = false;
    double statistic = 0;
    int degreesOfFreedom = 0;
    double pValue = 0;
    double level = 0;        // the Sidak-corrected per-test significance
    double pdfIntegral = 0;  // of the density over the sphere (numerical)
    int64_t accepted = 0;    // samples that returned a direction
    int64_t pdfMismatches = 0, weightMismatches = 0;
    int64_t pdfOutliers = 0;  // past pdfTolerance, within pdfOutlierTolerance
    int64_t impossibleSamples = 0;  // in bins where the density integrates to 0
    std::string message;
};

// Sidak: N independent tests at level 1 - (1 - alpha)^(1/N) reject a true
// hypothesis somewhere with probability alpha.
inline double sidakLevel(double significance, int testCount) {
    return 1 - std::pow(1 - significance, 1.0 / std::max(testCount, 1));
}

// Regularised upper incomplete gamma function Q(a, x) = Gamma(a, x) / Gamma(a):
// the power series of P = 1 - Q for x < a + 1 (Abramowitz & Stegun 6.5.29),
// else Legendre's continued fraction for Q (A&S 6.5.31) evaluated by the
// modified Lentz method (Press et al., Numerical Recipes, section 6.2).
inline double upperIncompleteGammaRatio(double a, double x) {
    if (x <= 0) return 1;
    double logPrefactor = a * std::log(x) - x - std::lgamma(a);
    const double epsilon = 1e-15, tiny = 1e-300;
    if (x < a + 1) {
        double term = 1 / a, sum = term;
        for (int n = 1; n < 100000 && std::abs(term) > std::abs(sum) * epsilon; ++n) {
            term *= x / (a + n);
            sum += term;
        }
        return std::clamp(1 - sum * std::exp(logPrefactor), 0.0, 1.0);
    }
    double b = x + 1 - a, c = 1 / tiny, d = 1 / b, fraction = d;
    for (int n = 1; n < 100000; ++n) {
        double an = -n * (n - a);
        b += 2;
        d = an * d + b;
        if (std::abs(d) < tiny) d = tiny;
        c = b + an / c;
        if (std::abs(c) < tiny) c = tiny;
        d = 1 / d;
        double delta = d * c;
        fraction *= delta;
        if (std::abs(delta - 1) < epsilon) break;
    }
    return std::clamp(std::exp(logPrefactor) * fraction, 0.0, 1.0);
}

// P(X >= statistic) for X chi-square distributed with `dof` degrees of freedom.
inline double chiSquarePValue(double statistic, int dof) {
    return upperIncompleteGammaRatio(0.5 * dof, 0.5 * statistic);
}

namespace detail {

inline Vec3 direction(const Frame &f, double theta, double phi) {
    double sinTheta = std::sin(theta);
    return normalize(f.s * Float(sinTheta * std::cos(phi)) + f.t * Float(sinTheta * std::sin(phi)) +
                     f.n * Float(std::cos(theta)));
}

// Three-point Gauss-Legendre rule on [-1, 1]: exact to degree 5 and never
// evaluates a cell's edges, where a density may jump (the horizon).
constexpr double kNodes[3] = {-0.7745966692414834, 0.0, 0.7745966692414834};
constexpr double kWeights[3] = {5.0 / 9.0, 8.0 / 9.0, 5.0 / 9.0};

struct Cell {
    double theta0, theta1, phi0, phi1;
};

// Integral of pdf(w) sin(theta) dtheta dphi over a cell, 3 x 3 points.
// `mixed` tells whether the density is zero at some of the nodes and the
// cell's (slightly inset) corners but not at all: the cell holds an edge of
// the density's support, which a few nodes cannot place.
inline double gauss(const Frame &f, const Density &pdf, const Cell &c, bool *mixed) {
    double ht = (c.theta1 - c.theta0) / 2, hp = (c.phi1 - c.phi0) / 2;
    double mt = (c.theta0 + c.theta1) / 2, mp = (c.phi0 + c.phi1) / 2;
    double sum = 0;
    int zeros = 0;
    for (int i = 0; i < 3; ++i) {
        double theta = mt + ht * kNodes[i];
        for (int j = 0; j < 3; ++j) {
            double phi = mp + hp * kNodes[j];
            double value = pdf(direction(f, theta, phi));
            zeros += value == 0;
            sum += kWeights[i] * kWeights[j] * value * std::sin(theta);
        }
    }
    const double inset = 1 - 1e-4;
    for (int i = -1; i <= 1; i += 2)
        for (int j = -1; j <= 1; j += 2) zeros += pdf(direction(f, mt + ht * inset * i, mp + hp * inset * j)) == 0;
    *mixed = zeros > 0 && zeros < 13;
    return sum * ht * hp;
}

// Midpoint rule on n x n points: the fallback for the smallest cells that
// still hold an edge of the support, where no polynomial rule does better.
inline double midpoint(const Frame &f, const Density &pdf, const Cell &c, int n) {
    double dt = (c.theta1 - c.theta0) / n, dp = (c.phi1 - c.phi0) / n, sum = 0;
    for (int i = 0; i < n; ++i) {
        double theta = c.theta0 + (i + 0.5) * dt;
        for (int j = 0; j < n; ++j) sum += pdf(direction(f, theta, c.phi0 + (j + 0.5) * dp)) * std::sin(theta);
    }
    return sum * dt * dp;
}

// Adaptive quadrature: a cell is split in four until the children's sum
// agrees with the parent's estimate to `tolerance` (absolute probability,
// or a relative 1e-6: float densities are not smoother than that), at least
// `forced` times (so that a narrow lobe is not missed by every node), at
// most `depth` times; a cell holding an edge of the support is split
// `edgeDepth` times more, its last level by the midpoint rule.
inline double adaptive(const Frame &f, const Density &pdf, const Cell &c, double whole, double tolerance,
                       int depth, int forced, int edgeDepth) {
    double mt = (c.theta0 + c.theta1) / 2, mp = (c.phi0 + c.phi1) / 2;
    Cell children[4] = {{c.theta0, mt, c.phi0, mp}, {c.theta0, mt, mp, c.phi1},
                        {mt, c.theta1, c.phi0, mp}, {mt, c.theta1, mp, c.phi1}};
    double parts[4], sum = 0;
    bool mixed[4], anyMixed = false;
    for (int k = 0; k < 4; ++k) {
        sum += parts[k] = gauss(f, pdf, children[k], &mixed[k]);
        anyMixed = anyMixed || mixed[k];
    }
    bool converged = std::abs(sum - whole) <= std::max(tolerance, 1e-6 * std::abs(sum));
    if (anyMixed && depth + edgeDepth <= 0) {
        double refined = 0;
        for (int k = 0; k < 4; ++k) refined += mixed[k] ? midpoint(f, pdf, children[k], 8) : parts[k];
        return refined;
    }
    bool refine = forced > 0 || (anyMixed && depth + edgeDepth > 0) || (!converged && depth > 0);
    if (!refine) return sum;
    double refined = 0;
    for (int k = 0; k < 4; ++k)
        refined += adaptive(f, pdf, children[k], parts[k], tolerance / 4, depth - 1, forced - 1, edgeDepth);
    return refined;
}

inline double integrateCell(const Frame &f, const Density &pdf, const Cell &c, double tolerance, int forced) {
    bool mixed;
    return adaptive(f, pdf, c, gauss(f, pdf, c, &mixed), tolerance, 8, forced, 1);
}

}  // namespace detail

// Expected fraction of samples in each theta x phi bin (row-major, theta
// first), from adaptive integration of `pdf`. Given the observed counts, a
// bin holding clearly more samples than its integral is integrated again
// with finer forced subdivision: a lobe smaller than the node spacing (a
// small light) is otherwise missed by every node.
inline std::vector<double> integrateBins(const Frame &frame, const Density &pdf, const Options &o,
                                         const std::vector<double> *observed = nullptr) {
    std::vector<double> bins(size_t(o.thetaBins) * size_t(o.phiBins));
    double dTheta = kPi / double(o.thetaBins), dPhi = 2 * kPi / double(o.phiBins);
    double n = double(o.samples);
    // Each bin is integrated to a fraction of a sample: an error of d
    // samples adds about d^2 / expected to the statistic.
    double tolerance = 0.1 / n;
    for (int i = 0; i < o.thetaBins; ++i)
        for (int j = 0; j < o.phiBins; ++j) {
            detail::Cell c{i * dTheta, (i + 1) * dTheta, j * dPhi, (j + 1) * dPhi};
            size_t k = size_t(i) * size_t(o.phiBins) + size_t(j);
            bins[k] = detail::integrateCell(frame, pdf, c, tolerance, 1);
            for (int forced = 3; observed && forced <= 7; forced += 2) {
                double seen = (*observed)[k];
                if (seen <= bins[k] * n + 2 * std::sqrt(seen) + 3) break;
                bins[k] = detail::integrateCell(frame, pdf, c, tolerance, forced);
            }
        }
    return bins;
}

// Runs the test. `integrand` may be empty (then weights are not checked).
inline Result test(const Frame &frame, const Sampler &sample, const Density &pdf, const Integrand &integrand,
                   const Options &o) {
    Result r;
    const size_t binCount = size_t(o.thetaBins) * size_t(o.phiBins);
    std::vector<double> observed(binCount + 1, 0.0);  // the last cell: rejected samples
    std::mt19937_64 rng(o.seed);
    // 24 random bits: exactly representable and < 1 in float.
    auto uniform = [&rng]() { return Float(double(rng() >> 40) * 0x1p-24); };
    std::ostringstream firstMismatch;
    for (int64_t k = 0; k < o.samples; ++k) {
        Float u0 = uniform(), u1 = uniform(), u2 = uniform();
        std::optional<DirectionSample> s = sample(u0, u1, u2);
        if (!s) {
            observed[binCount] += 1;
            continue;
        }
        ++r.accepted;
        Vec3 w = s->direction;
        double expectedPdf = pdf(w);
        double pdfScale = std::max<double>(s->pdf, expectedPdf);
        double pdfError = std::abs(s->pdf - expectedPdf);
        if (!(pdfError <= o.pdfTolerance * pdfScale) && o.pdfOutlierFraction > 0 &&
            pdfError <= o.pdfOutlierTolerance * pdfScale) {
            ++r.pdfOutliers;
        } else if (!(pdfError <= o.pdfTolerance * pdfScale)) {
            if (r.pdfMismatches++ == 0)
                firstMismatch << "sample pdf " << s->pdf << " but pdf(wi) " << expectedPdf << "; ";
        }
        if (s->weight && integrand && expectedPdf > 0) {
            Color expected = integrand(w) / Float(expectedPdf);
            for (int c = 0; c < 3; ++c) {
                double a = (*s->weight)[c], b = expected[c];
                if (!(std::abs(a - b) <= o.weightTolerance * std::max(std::abs(a), std::abs(b)) + 1e-7)) {
                    if (r.weightMismatches++ == 0)
                        firstMismatch << "sample weight " << a << " but integrand/pdf " << b << "; ";
                    break;
                }
            }
        }
        double cosTheta = clamp(dot(w, frame.n), -1, 1);
        double theta = std::acos(cosTheta);
        double phi = std::atan2(double(dot(w, frame.t)), double(dot(w, frame.s)));
        if (phi < 0) phi += 2 * kPi;
        int i = std::min(int(theta / kPi * o.thetaBins), o.thetaBins - 1);
        int j = std::min(int(phi / (2 * kPi) * o.phiBins), o.phiBins - 1);
        observed[size_t(i) * size_t(o.phiBins) + size_t(j)] += 1;
    }

    std::vector<double> expected = integrateBins(frame, pdf, o, &observed);
    for (double &e : expected) {
        r.pdfIntegral += e;
        e *= double(o.samples);
    }
    // The rejected samples are a cell of their own, expecting 1 - integral
    // of the pdf; when that is within the quadrature's error (1e-4, which
    // edges of the support can cost) the cell says nothing and is left out.
    double rejectedExpected = std::max(0.0, 1 - r.pdfIntegral) * double(o.samples);
    if (rejectedExpected >= 1e-4 * double(o.samples)) {
        expected.push_back(rejectedExpected);
    } else {
        observed.pop_back();
    }

    // Pool the cells expecting few samples, smallest first (pbrt-v4).
    std::vector<size_t> order(expected.size());
    for (size_t k = 0; k < order.size(); ++k) order[k] = k;
    std::sort(order.begin(), order.end(), [&](size_t a, size_t b) { return expected[a] < expected[b]; });
    double pooledExpected = 0, pooledObserved = 0;
    int cells = 0;
    for (size_t k : order) {
        if (expected[k] <= 0) {
            r.impossibleSamples += int64_t(observed[k]);
            continue;
        }
        if (expected[k] < o.minExpected) {
            pooledExpected += expected[k];
            pooledObserved += observed[k];
            if (pooledExpected >= o.minExpected) {
                double d = pooledObserved - pooledExpected;
                r.statistic += d * d / pooledExpected;
                ++cells;
                pooledExpected = pooledObserved = 0;
            }
            continue;
        }
        // A left-over pool joins the first (smallest) regular cell.
        double e = expected[k] + pooledExpected, d = observed[k] + pooledObserved - e;
        pooledExpected = pooledObserved = 0;
        r.statistic += d * d / e;
        ++cells;
    }
    r.degreesOfFreedom = std::max(cells - 1, 1);
    r.pValue = chiSquarePValue(r.statistic, r.degreesOfFreedom);
    r.level = sidakLevel(o.significance, o.testCount);

    std::ostringstream message;
    message << "chi2 " << r.statistic << " dof " << r.degreesOfFreedom << " p " << r.pValue << " (level "
            << r.level << "), pdf integral " << r.pdfIntegral << ", accepted " << r.accepted << "/" << o.samples;
    if (r.impossibleSamples > 0) message << "; " << r.impossibleSamples << " samples where pdf integrates to 0";
    if (r.pdfMismatches > 0) message << "; " << r.pdfMismatches << " pdf mismatches";
    if (r.pdfOutliers > 0) message << "; " << r.pdfOutliers << " pdfs within the outlier tolerance";
    if (r.weightMismatches > 0) message << "; " << r.weightMismatches << " weight mismatches";
    if (r.pdfMismatches + r.weightMismatches > 0) message << " (first: " << firstMismatch.str() << ")";
    if (r.pValue < r.level) {
        // The cells that deviate most, to locate the error.
        std::vector<size_t> worst(binCount);
        for (size_t k = 0; k < binCount; ++k) worst[k] = k;
        auto z = [&](size_t k) { return std::abs(observed[k] - expected[k]) / std::sqrt(expected[k] + 1); };
        std::partial_sort(worst.begin(), worst.begin() + std::min<size_t>(5, binCount), worst.end(),
                          [&](size_t a, size_t b) { return z(a) > z(b); });
        message << "; worst bins (theta, phi: observed/expected):";
        for (size_t k = 0; k < std::min<size_t>(5, binCount); ++k)
            message << " (" << worst[k] / size_t(o.phiBins) << ", " << worst[k] % size_t(o.phiBins)
                    << ": " << observed[worst[k]] << "/" << expected[worst[k]] << ")";
    }
    r.message = message.str();
    r.passed = r.pValue >= r.level && r.impossibleSamples == 0 && r.pdfMismatches == 0 && r.weightMismatches == 0 &&
               double(r.pdfOutliers) <= o.pdfOutlierFraction * double(r.accepted);
    return r;
}

}  // namespace rt::chi2
