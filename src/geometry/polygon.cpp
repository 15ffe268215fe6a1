// Polygon triangulation by ear clipping. OBJ faces need it because
// tinyobjloader's own triangulation splits quads along the shorter diagonal
// even when that diagonal lies outside a concave quad.
#include "raytracer/geometry/polygon.h"

#include <algorithm>
#include <cmath>

namespace rt {

namespace {
struct Point2 {
    double x, y;
};
double orient(const Point2 &a, const Point2 &b, const Point2 &c) {
    return (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
}
}  // namespace

std::vector<std::array<uint32_t, 3>> triangulatePolygon(const std::vector<Vec3> &polygon, bool *exact) {
    if (exact) *exact = true;
    std::vector<std::array<uint32_t, 3>> triangles;
    const size_t n = polygon.size();
    if (n < 3) return triangles;

    // Centred, in double, so a mesh far from the origin keeps its precision.
    double cx = 0, cy = 0, cz = 0;
    for (const Vec3 &p : polygon) cx += p.x, cy += p.y, cz += p.z;
    cx /= double(n), cy /= double(n), cz /= double(n);
    std::vector<std::array<double, 3>> p(n);
    for (size_t i = 0; i < n; ++i) p[i] = {polygon[i].x - cx, polygon[i].y - cy, polygon[i].z - cz};

    // Newell's method: the summed edge cross products are twice the area
    // vector, well defined for concave and slightly non-planar polygons.
    double nx = 0, ny = 0, nz = 0;
    for (size_t i = 0; i < n; ++i) {
        const auto &a = p[i], &b = p[(i + 1) % n];
        nx += a[1] * b[2] - a[2] * b[1];
        ny += a[2] * b[0] - a[0] * b[2];
        nz += a[0] * b[1] - a[1] * b[0];
    }
    double nlen = std::sqrt(nx * nx + ny * ny + nz * nz);
    double extent = 0;
    for (const auto &q : p) extent = std::max({extent, std::abs(q[0]), std::abs(q[1]), std::abs(q[2])});
    if (!(nlen > 1e-12 * extent * extent)) return triangles;  // no area to cover
    double w[3] = {nx / nlen, ny / nlen, nz / nlen};
    // A frame (u, v, w) with u x v = w: the polygon winds counter-clockwise
    // in (u, v), so an ear is a strictly convex corner.
    double a[3] = {0, 0, 0};
    a[std::abs(w[0]) < 0.9 ? 0 : 1] = 1;
    double u[3] = {a[1] * w[2] - a[2] * w[1], a[2] * w[0] - a[0] * w[2], a[0] * w[1] - a[1] * w[0]};
    double ulen = std::sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
    for (double &x : u) x /= ulen;
    double v[3] = {w[1] * u[2] - w[2] * u[1], w[2] * u[0] - w[0] * u[2], w[0] * u[1] - w[1] * u[0]};
    std::vector<Point2> q(n);
    for (size_t i = 0; i < n; ++i)
        q[i] = {p[i][0] * u[0] + p[i][1] * u[1] + p[i][2] * u[2], p[i][0] * v[0] + p[i][1] * v[1] + p[i][2] * v[2]};
    const double eps = 1e-12 * extent * extent;

    std::vector<size_t> prev(n), next(n);
    for (size_t i = 0; i < n; ++i) prev[i] = (i + n - 1) % n, next[i] = (i + 1) % n;
    auto corner = [&](size_t i) { return orient(q[prev[i]], q[i], q[next[i]]); };
    auto same = [&](size_t i, size_t j) { return q[i].x == q[j].x && q[i].y == q[j].y; };
    // No remaining reflex or flat corner may lie inside or on the candidate
    // triangle (a convex one inside would imply a reflex one).
    auto isEar = [&](size_t i) {
        size_t ia = prev[i], ic = next[i];
        for (size_t k = next[ic]; k != ia; k = next[k]) {
            if (corner(k) > eps || same(k, ia) || same(k, i) || same(k, ic)) continue;
            if (orient(q[ia], q[i], q[k]) >= -eps && orient(q[i], q[ic], q[k]) >= -eps && orient(q[ic], q[ia], q[k]) >= -eps)
                return false;
        }
        return true;
    };
    auto removeCorner = [&](size_t i) {
        next[prev[i]] = next[i];
        prev[next[i]] = prev[i];
    };
    auto emit = [&](size_t i) { triangles.push_back({uint32_t(prev[i]), uint32_t(i), uint32_t(next[i])}); };

    size_t remaining = n, current = 0, failures = 0;
    while (remaining > 3) {
        if (corner(current) > eps && isEar(current)) {
            emit(current);
            removeCorner(current);
            --remaining;
            current = next[current];
            failures = 0;
            continue;
        }
        current = next[current];
        if (++failures < remaining) continue;
        // A full lap without an ear. A flat corner covers no area and can go.
        // Otherwise the polygon crosses itself in the plane (a bow tie, or a
        // strongly twisted quad): the most convex corner is clipped regardless
        // of what it covers, so the surface at least has no hole.
        size_t flat = n, best = current;
        for (size_t i = current, k = 0; k < remaining; i = next[i], ++k) {
            double o = corner(i);
            if (std::abs(o) <= eps && flat == n) flat = i;
            if (o > corner(best)) best = i;
        }
        if (flat != n) {
            removeCorner(flat);
            current = next[flat];
        } else {
            if (exact) *exact = false;
            emit(best);
            removeCorner(best);
            current = next[best];
        }
        --remaining;
        failures = 0;
    }
    double last = corner(current);
    if (std::abs(last) > eps) emit(current);
    if (last < -eps && exact) *exact = false;
    return triangles;
}

}  // namespace rt
