#include "raytracer/geometry/shape_sampling.h"

#include <cmath>

namespace rt {

namespace {

constexpr double kPiD = 3.14159265358979323846;

// The spherical triangle runs in double: it subtracts angles near pi and
// would lose most of a float's digits on small or distant triangles.
struct DVec3 {
    double x = 0, y = 0, z = 0;
    DVec3() = default;
    DVec3(double x_, double y_, double z_) : x(x_), y(y_), z(z_) {}
    explicit DVec3(const Vec3 &v) : x(v.x), y(v.y), z(v.z) {}
    DVec3 operator+(const DVec3 &o) const { return {x + o.x, y + o.y, z + o.z}; }
    DVec3 operator-(const DVec3 &o) const { return {x - o.x, y - o.y, z - o.z}; }
    DVec3 operator*(double s) const { return {x * s, y * s, z * s}; }
    DVec3 operator-() const { return {-x, -y, -z}; }
    Vec3 toVec3() const { return Vec3(Float(x), Float(y), Float(z)); }
};
double dot(const DVec3 &a, const DVec3 &b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
DVec3 cross(const DVec3 &a, const DVec3 &b) {
    return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
double length(const DVec3 &v) { return std::sqrt(dot(v, v)); }
DVec3 normalize(const DVec3 &v) {
    double l = length(v);
    return l > 0 ? v * (1 / l) : v;
}
double safeSqrt(double v) { return std::sqrt(std::max(0.0, v)); }

// Solid-angle density of area sampling: d^2 / (|cos| A).
Float areaToSolidAngle(const Vec3 &ref, const Vec3 &point, const Vec3 &normal, Float area) {
    Vec3 w = point - ref;
    Float d2 = lengthSquared(w);
    // cos = |n . w| / d, so d^2 / (cos A) = d^3 / (|n . w| A), divided
    // before the last factor d so as not to overflow before the density.
    Float projected = std::abs(dot(normal, w)) * area;
    return d2 > 0 && projected > 0 ? d2 / projected * std::sqrt(d2) : 0;
}

// The direction from ref toward the sample's point and its distance; false
// when the point is ref itself.
bool finishDirection(const Vec3 &ref, ShapeSample *out) {
    Vec3 toPoint = out->p - ref;
    Float d2 = lengthSquared(toPoint);
    if (!(d2 > 0)) return false;
    out->distance = std::sqrt(d2);
    out->wi = toPoint / out->distance;
    return true;
}

// The density is areaToSolidAngle's, computed as the pdf functions compute
// it (from the unnormalised offset), so that a sample and pdf() of its point
// agree even at grazing angles, where taking it from wi differs by 1e-4.
bool finishAreaSample(const Vec3 &ref, const Vec3 &p, const Vec3 &n, Float area, ShapeSample *out) {
    out->p = p;
    out->n = n;
    out->pdf = areaToSolidAngle(ref, p, n, area);
    return out->pdf > 0 && std::isfinite(out->pdf) && finishDirection(ref, out);
}

// Below sin^2(1.5 degrees) the cone's 1 - cos(theta_max) is taken from its
// Taylor series (pbrt-v4 6.2.4): the direct form cancels catastrophically.
constexpr Float kSmallConeSin2 = Float(0.00068523);

bool insideSphere(const Sphere &s, const Vec3 &ref) {
    return lengthSquared(ref - s.center) <= s.radius * s.radius * Float(1.0001);
}

Float oneMinusCosConeMax(Float sin2ThetaMax) {
    if (sin2ThetaMax < kSmallConeSin2) return sin2ThetaMax / 2;
    return 1 - std::sqrt(std::max(Float(0), 1 - sin2ThetaMax));
}

// A shape whose area is below `limit` times its squared distance is
// sampled by area: across it distance and angle change so little that
// area sampling is as good as the spherical constructions, at a fraction
// of their cost (several inverse trigonometric calls). Measured on the
// Cornell boxes (128x128, 64 spp, Sobol sampler): spherical rectangles
// wherever area > 0.02 d^2 lowered relMSE 16-34% but cost 30-35% more time
// per sample, and from 0.3 d^2 they won on one box and lost on three
// scenes, so rectangles take the spherical path only right beside them
// (area > d^2). Spherical triangles from 0.02 d^2 cost 40% more time on a
// Cornell box lit by two emissive triangles (relMSE 1.47e-3 against
// 1.68e-3 from 0.25 d^2): from 0.25 d^2 time x relMSE is 1.17x better
// there and 1.02x on emissive_mesh (whose render is 18% faster).
constexpr Float kSmallTriangle = Float(0.25);
constexpr Float kSmallRectangle = Float(1);
bool subtendsLittle(const Vec3 &ref, const Vec3 &centroid, Float area, Float limit) {
    return area < limit * lengthSquared(centroid - ref);
}

// Spherical triangles below this solid angle are sampled by area (the
// construction's precision runs out and area sampling is then as good);
// above the upper one (almost a hemisphere) too, as pbrt-v4 does.
constexpr double kMinSphericalTriangle = 1e-4;
constexpr double kMaxSphericalTriangle = 6.2;
constexpr double kMinSphericalRectangle = 1e-3;

// The unit directions from ref to a triangle's corners, in double.
struct TriangleCorners {
    DVec3 a, b, c;
    TriangleCorners(const TriangleGeometry &tri, const Vec3 &ref) {
        DVec3 o(ref), v0(tri.v0);
        a = normalize(v0 - o);
        b = normalize(v0 + DVec3(tri.e1) - o);
        c = normalize(v0 + DVec3(tri.e2) - o);
    }
    // Van Oosterom and Strackee 1983.
    double solidAngle() const {
        double numerator = std::abs(dot(a, cross(b, c)));
        double denominator = 1 + dot(a, b) + dot(b, c) + dot(c, a);
        return 2 * std::atan2(numerator, denominator);
    }
};

// The solid angle of the spherical triangle to sample, or 0 when the
// triangle is sampled by area. sample and pdf decide alike.
double sphericalTriangleToSample(const TriangleCorners &corners) {
    double solidAngle = corners.solidAngle();
    return solidAngle > kMinSphericalTriangle && solidAngle < kMaxSphericalTriangle ? solidAngle : 0;
}

bool triangleSubtendsLittle(const SampledTriangle &tri, const Vec3 &ref) {
    const TriangleGeometry &g = tri.geometry;
    return subtendsLittle(ref, g.v0 + (g.e1 + g.e2) / 3, tri.area, kSmallTriangle);
}

// Urena et al. 2013, section 3: the spherical rectangle of `rect` seen from
// `ref`, in the rectangle's local frame (x along ex, y along ey, the
// rectangle at z = z0 < 0). In float: it is used only for rectangles that
// subtend enough (worthIt, usable) for float's angles to keep their digits.
struct SphericalRectangle {
    Vec3 origin, x, y, z;
    Float x0 = 0, y0 = 0, x1 = 0, y1 = 0, z0 = 0;
    // b0, b1 and k of the paper, k as (cos k, sin k); the solid angle S.
    Float b0 = 0, b1 = 0, cosK = 1, sinK = 0, solidAngle = 0;

    SphericalRectangle(const Rectangle &rect, const Vec3 &ref) : origin(ref), x(rect.x), y(rect.y) {
        z = rect.normal;
        Vec3 d = rect.corner - origin;
        z0 = dot(d, z);
        if (z0 > 0) {
            z = -z;
            z0 = -z0;
        }
        x0 = dot(d, x);
        y0 = dot(d, y);
        x1 = x0 + rect.xLength;
        y1 = y0 + rect.yLength;
        if (!(std::abs(z0) > 0)) return;
        // The planes through the origin and each edge have normals
        // n0 = (0, z0, -y0), n1 = (-z0, 0, x1), n2 = (0, -z0, y1) and
        // n3 = (z0, 0, -x0). The interior angle g_i between neighbours is
        // the argument of (-n_i . n_j, |n_i x n_j|), which in these
        // coordinates is (+-x y, |z0| times the distance to the corner they
        // share) over |n_i| |n_j|; a positive factor leaves the argument
        // alone, so no normal is normalised. Well conditioned where an acos
        // of the dot would not be. Sums of angles are products: k = 2 pi -
        // g2 - g3 is conj(e^{i g2} e^{i g3}), and S = g0 + g1 + g2 + g3 -
        // 2 pi, in (0, 2 pi), is one atan2. In double: the products reach
        // the eighth power of the coordinates.
        struct Complex {
            double re, im;
            Complex operator*(const Complex &o) const { return {re * o.re - im * o.im, re * o.im + im * o.re}; }
        };
        double dx0 = x0, dx1 = x1, dy0 = y0, dy1 = y1, dz0 = z0, z2 = dz0 * dz0, height = std::abs(dz0);
        auto corner = [&](double x, double y) { return height * std::sqrt(x * x + y * y + z2); };
        Complex g0{dy0 * dx1, corner(dx1, dy0)}, g1{-dx1 * dy1, corner(dx1, dy1)};
        Complex g2{dx0 * dy1, corner(dx0, dy1)}, g3{-dx0 * dy0, corner(dx0, dy0)};
        Complex g23 = g2 * g3, all = g0 * g1 * g23;
        double kLength = std::sqrt(g23.re * g23.re + g23.im * g23.im);
        cosK = Float(g23.re / kLength);
        sinK = Float(-g23.im / kLength);
        double angle = std::atan2(all.im, all.re);
        solidAngle = Float(angle < 0 ? angle + 2 * kPiD : angle);
        // n0.z and n2.z of the unit normals.
        b0 = Float(-dy0 / std::sqrt(z2 + dy0 * dy0));
        b1 = Float(dy1 / std::sqrt(z2 + dy1 * dy1));
        if (!(solidAngle > 0) || !std::isfinite(solidAngle) || !(kLength > 0) || !std::isfinite(kLength))
            solidAngle = 0;
    }

    bool usable() const { return solidAngle > Float(kMinSphericalRectangle); }
    // Whether sample and pdf use the spherical rectangle (they decide alike).
    static bool worthIt(const Rectangle &rect, const Vec3 &ref) {
        return !subtendsLittle(ref, rect.corner + (rect.ex + rect.ey) / 2, rect.area, kSmallRectangle);
    }

    // Urena et al. 2013, algorithm 1: the point for (u, v) in [0,1)^2.
    // au = u S + k, its sine and cosine by angle addition.
    Vec3 sample(Float u, Float v) const {
        Float sinUS = std::sin(u * solidAngle), cosUS = std::cos(u * solidAngle);
        Float sinAu = sinUS * cosK + cosUS * sinK, cosAu = cosUS * cosK - sinUS * sinK;
        Float fu = (cosAu * b0 - b1) / (std::abs(sinAu) > Float(1e-30) ? sinAu : Float(1e-30));
        Float cu = clamp(std::copysign(Float(1), fu) / std::sqrt(fu * fu + b0 * b0), -1, 1);
        Float xu = clamp(-(cu * z0) / std::max(std::sqrt(std::max(Float(0), 1 - cu * cu)), Float(1e-30)), x0, x1);
        Float d = std::sqrt(xu * xu + z0 * z0);
        Float h0 = y0 / std::sqrt(d * d + y0 * y0), h1 = y1 / std::sqrt(d * d + y1 * y1);
        Float hv = h0 + v * (h1 - h0), hv2 = hv * hv;
        Float yv = hv2 < 1 - Float(1e-6) ? hv * d / std::sqrt(1 - hv2) : y1;
        yv = clamp(yv, y0, y1);
        return origin + x * xu + y * yv + z * z0;
    }
};

}  // namespace

// --- sphere -----------------------------------------------------------------

bool sampleSphere(const Sphere &s, const Vec3 &ref, Vec2 u, ShapeSample *out) {
    if (insideSphere(s, ref)) {
        // Uniform on the whole sphere (pbrt-v4 A.5.3).
        Float z = 1 - 2 * u.x;
        Float r = std::sqrt(std::max(Float(0), 1 - z * z));
        Float phi = 2 * kPi * u.y;
        Vec3 n(r * std::cos(phi), r * std::sin(phi), z);
        return finishAreaSample(ref, s.center + n * s.radius, n, 4 * kPi * s.radius * s.radius, out);
    }
    Vec3 toCentre = s.center - ref;
    Float dc2 = lengthSquared(toCentre);
    Float dc = std::sqrt(dc2);
    Float sin2ThetaMax = s.radius * s.radius / dc2;
    Float oneMinusCosMax = oneMinusCosConeMax(sin2ThetaMax);
    // A direction uniform in the cone: cos(theta) uniform in [cos(theta_max), 1].
    Float cosTheta, sin2Theta;
    if (sin2ThetaMax < kSmallConeSin2) {
        sin2Theta = sin2ThetaMax * u.x;
        cosTheta = std::sqrt(1 - sin2Theta);
    } else {
        cosTheta = 1 - u.x * oneMinusCosMax;
        sin2Theta = std::max(Float(0), 1 - cosTheta * cosTheta);
    }
    // The direction first, then where it meets the sphere: at distance
    // dc cos(theta) - sqrt(r^2 - dc^2 sin^2(theta)), written with
    // sin^2(theta) / sin^2(theta_max) so that a tiny cone keeps its digits.
    // The point's error, a few ulps of dc, stays far inside the 1e-4 of the
    // span a shadow ray leaves before it. pbrt-v4 6.2.4 takes the point
    // first, by the angle at the centre, which puts three more square roots
    // and a normalisation on the chain of latencies, and the caller then
    // took the direction from the point: the point of a light sample took
    // 70 ns against 58 (after the light choice; hall, 26 spheres).
    Float sinTheta = std::sqrt(sin2Theta);
    Float phi = 2 * kPi * u.y;
    Vec3 w = toCentre / dc, t, b;
    coordinateSystem(w, &t, &b);
    out->wi = w * cosTheta + t * (sinTheta * std::cos(phi)) + b * (sinTheta * std::sin(phi));
    out->distance = dc * cosTheta - s.radius * std::sqrt(std::max(Float(0), 1 - sin2Theta / sin2ThetaMax));
    out->p = ref + out->wi * out->distance;
    out->n = (out->p - s.center) / s.radius;
    out->pdf = 1 / (2 * kPi * oneMinusCosMax);
    return out->distance > 0 && std::isfinite(out->pdf);
}

Float sphereSamplePdf(const Sphere &s, const Vec3 &ref, const Vec3 &point) {
    if (insideSphere(s, ref))
        return areaToSolidAngle(ref, point, s.outwardNormal(point), 4 * kPi * s.radius * s.radius);
    Float sin2ThetaMax = s.radius * s.radius / lengthSquared(ref - s.center);
    return 1 / (2 * kPi * oneMinusCosConeMax(sin2ThetaMax));
}

// --- cylinder ---------------------------------------------------------------

namespace {
Float cylinderArea(const Cylinder &c) {
    return 2 * kPi * c.radius * (2 * c.halfHeight) + 2 * kPi * c.radius * c.radius;
}
}  // namespace

bool sampleCylinder(const Cylinder &c, const Vec3 &ref, Vec2 u, ShapeSample *out) {
    Float body = 2 * kPi * c.radius * (2 * c.halfHeight);
    Float cap = kPi * c.radius * c.radius;
    Float total = body + 2 * cap;
    Vec3 t, b;
    coordinateSystem(c.axis, &t, &b);
    Float phi = 2 * kPi * u.y;
    Vec3 radial = t * std::cos(phi) + b * std::sin(phi);
    Float pick = u.x * total;
    if (pick < body) {
        Float along = (2 * (pick / body) - 1) * c.halfHeight;
        return finishAreaSample(ref, c.center + c.axis * along + radial * c.radius, radial, total, out);
    }
    pick -= body;
    bool top = pick < cap;
    Float s = std::min((top ? pick : pick - cap) / cap, Float(1));
    Vec3 n = top ? c.axis : -c.axis;
    // Uniform on the disc: radius sqrt(s) (pbrt-v4 A.5.1).
    Vec3 p = c.center + n * c.halfHeight + radial * (c.radius * std::sqrt(s));
    return finishAreaSample(ref, p, n, total, out);
}

Float cylinderSamplePdf(const Cylinder &c, const Vec3 &ref, const Vec3 &point, const Vec3 &normal) {
    return areaToSolidAngle(ref, point, normal, cylinderArea(c));
}

// --- triangle ---------------------------------------------------------------

double sphericalTriangleArea(const TriangleGeometry &tri, const Vec3 &ref) {
    return TriangleCorners(tri, ref).solidAngle();
}

SampledTriangle::SampledTriangle(const TriangleGeometry &triangle) : geometry(triangle) {
    Vec3 n = cross(triangle.e1, triangle.e2);
    Float length2 = lengthSquared(n);
    normal = length2 > 0 ? n / std::sqrt(length2) : n;
    area = Float(0.5) * std::sqrt(length2);
}

bool sampleTriangle(const SampledTriangle &tri, const Vec3 &ref, Vec2 u, ShapeSample *out) {
    const Vec3 &n = tri.normal;
    auto byArea = [&] {
        // Uniform on the triangle (pbrt-v4 A.5.5, square-root mapping).
        const TriangleGeometry &g = tri.geometry;
        Float su = std::sqrt(u.x);
        Vec3 p = g.v0 + g.e1 * (su * (1 - u.y)) + g.e2 * (su * u.y);
        return finishAreaSample(ref, p, n, tri.area, out);
    };
    if (triangleSubtendsLittle(tri, ref)) return byArea();
    const TriangleCorners corners(tri.geometry, ref);
    double area = sphericalTriangleToSample(corners);
    if (area == 0) return byArea();
    // Arvo 1995, "Stratified Sampling of Spherical Triangles": vertex A's
    // angle alpha, the area A' = u0 * area cut off along edge AC, the
    // point C' on AC, then a point on the arc from B to C'. The area is the
    // solid angle above (alpha + beta + gamma - pi, computed better), and
    // alpha's sine and cosine come from the two planes' normals.
    const DVec3 &a = corners.a, &b = corners.b, &c = corners.c;
    DVec3 nab = normalize(cross(a, b)), nca = normalize(cross(c, a));
    double cosAlpha = -dot(nab, nca), sinAlpha = length(cross(nab, nca));
    double alpha = std::atan2(sinAlpha, cosAlpha);
    double areaPart = double(u.x) * area;
    double s = std::sin(areaPart - alpha), t = std::cos(areaPart - alpha);
    double uu = t - cosAlpha, vv = s + sinAlpha * dot(a, b);
    double q = ((vv * t - uu * s) * cosAlpha - vv) / ((vv * s + uu * t) * sinAlpha);
    q = std::clamp(q, -1.0, 1.0);
    DVec3 cPrime = a * q + normalize(c - a * dot(c, a)) * safeSqrt(1 - q * q);
    double z = 1 - double(u.y) * (1 - dot(cPrime, b));
    z = std::clamp(z, -1.0, 1.0);
    DVec3 direction = normalize(b * z + normalize(cPrime - b * dot(cPrime, b)) * safeSqrt(1 - z * z));
    // Where that direction meets the triangle's plane.
    DVec3 o(ref), normal(n);
    double denominator = dot(direction, normal);
    if (denominator == 0) return false;
    double distance = dot(DVec3(tri.geometry.v0) - o, normal) / denominator;
    if (!(distance > 0)) return false;
    out->p = (o + direction * distance).toVec3();
    out->n = n;
    out->wi = direction.toVec3();
    out->distance = Float(distance);
    out->pdf = Float(1 / area);
    return std::isfinite(out->pdf);
}

Float triangleSamplePdf(const SampledTriangle &tri, const Vec3 &ref, const Vec3 &point) {
    if (!triangleSubtendsLittle(tri, ref)) {
        double solidAngle = sphericalTriangleToSample(TriangleCorners(tri.geometry, ref));
        if (solidAngle > 0) return Float(1 / solidAngle);
    }
    return areaToSolidAngle(ref, point, tri.normal, tri.area);
}

// --- rectangle --------------------------------------------------------------

Rectangle::Rectangle(const Vec3 &c, const Vec3 &e1, const Vec3 &e2) : corner(c), ex(e1), ey(e2) {
    xLength = length(ex);
    yLength = length(ey);
    x = ex / xLength;
    y = ey / yLength;
    Vec3 n = cross(ex, ey);
    area = length(n);
    normal = n / area;
}

bool sampleRectangle(const Rectangle &rect, const Vec3 &ref, Vec2 u, ShapeSample *out) {
    auto byArea = [&] {
        return finishAreaSample(ref, rect.corner + rect.ex * u.x + rect.ey * u.y, rect.normal, rect.area, out);
    };
    if (!SphericalRectangle::worthIt(rect, ref)) return byArea();
    SphericalRectangle spherical(rect, ref);
    if (!spherical.usable()) return byArea();
    out->p = spherical.sample(u.x, u.y);
    out->n = rect.normal;
    out->pdf = Float(1 / spherical.solidAngle);
    return std::isfinite(out->pdf) && finishDirection(ref, out);
}

Float rectangleSamplePdf(const Rectangle &rect, const Vec3 &ref, const Vec3 &point) {
    if (SphericalRectangle::worthIt(rect, ref)) {
        SphericalRectangle spherical(rect, ref);
        if (spherical.usable()) return Float(1 / spherical.solidAngle);
    }
    return areaToSolidAngle(ref, point, rect.normal, rect.area);
}

}  // namespace rt
