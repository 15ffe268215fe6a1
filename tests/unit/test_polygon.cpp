// Polygon triangulation (geometry/polygon.h): concave faces read from OBJ
// files, and triangulatePolygon on random star polygons, collinear corners
// and twisted quads. Expected areas and windings are computed by hand.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "raytracer/geometry/polygon.h"
#include "raytracer/io/obj_loader.h"
#include "obj_test_fixture.h"

using rt::Float;
using rt::Vec3;
using rt_test::geometricNormal;
using rt_test::ObjLoader;

namespace {

struct P2 {
    double x, y;
};
double signedArea(const std::vector<P2> &polygon) {
    double twice = 0;
    for (size_t i = 0; i < polygon.size(); ++i) {
        const P2 &a = polygon[i], &b = polygon[(i + 1) % polygon.size()];
        twice += a.x * b.y - b.x * a.y;
    }
    return twice / 2;
}
// Crossing-number test; the sample points used below never lie on an edge.
bool inside(const std::vector<P2> &polygon, P2 p) {
    bool in = false;
    for (size_t i = 0, j = polygon.size() - 1; i < polygon.size(); j = i++) {
        const P2 &a = polygon[i], &b = polygon[j];
        if ((a.y > p.y) != (b.y > p.y) && p.x < (b.x - a.x) * (p.y - a.y) / (b.y - a.y) + a.x) in = !in;
    }
    return in;
}

// The plane z = 0 tilted about the x axis: (x, y) -> (x, 0.6 y, 0.8 y), so
// the triangulation has to find the plane itself. Its normal for a
// counter-clockwise polygon is (0, -0.8, 0.6).
const Vec3 kTiltedNormal(0, Float(-0.8), Float(0.6));
std::string tiltedPolygonObj(const std::vector<P2> &polygon) {
    std::string obj;
    for (const P2 &p : polygon)
        obj += "v " + std::to_string(p.x) + " " + std::to_string(0.6 * p.y) + " " + std::to_string(0.8 * p.y) + "\n";
    obj += "f";
    for (size_t i = 1; i <= polygon.size(); ++i) obj += " " + std::to_string(i);
    return obj + "\n";
}

// Each triangle of a triangulated polygon must wind like it, lie inside it
// (checked at points near its corners and centre), and together cover its area.
void expectTriangulationOf(const std::vector<P2> &polygon, const rt::ObjMesh &mesh) {
    ASSERT_EQ(mesh.triangles.size(), polygon.size() - 2);
    double total = 0;
    for (const rt::ObjMesh::Triangle &t : mesh.triangles) {
        std::vector<P2> tri = {polygon[t.position[0]], polygon[t.position[1]], polygon[t.position[2]]};
        double area = signedArea(tri);
        EXPECT_GT(area, 0) << "triangle " << t.position[0] << " " << t.position[1] << " " << t.position[2];
        EXPECT_GT(dot(geometricNormal(mesh, t), kTiltedNormal), 0);
        total += area;
        P2 centre{(tri[0].x + tri[1].x + tri[2].x) / 3, (tri[0].y + tri[1].y + tri[2].y) / 3};
        EXPECT_TRUE(inside(polygon, centre));
        for (const P2 &corner : tri)
            EXPECT_TRUE(inside(polygon, {0.9 * corner.x + 0.1 * centre.x, 0.9 * corner.y + 0.1 * centre.y}));
    }
    EXPECT_NEAR(total, signedArea(polygon), 1e-5);
}

}  // namespace

// --- faces of OBJ files -----------------------------------------------------

TEST_F(ObjLoader, ConcaveLShapeIsEarClipped) {
    // Area 2 x 1 + 1 x 2 = 4; the reflex corner is (1, 1).
    std::vector<P2> polygon = {{0, 0}, {2, 0}, {2, 1}, {1, 1}, {1, 3}, {0, 3}};
    rt::ObjMesh mesh = rt::loadObj(write("l.obj", tiltedPolygonObj(polygon)));
    EXPECT_NEAR(signedArea(polygon), 4.0, 1e-12);
    expectTriangulationOf(polygon, mesh);
}

TEST_F(ObjLoader, ConcaveDartQuadUsesTheInsideDiagonal) {
    // Area 5. The reflex corner (0, 0) must be joined to (0, -5); the shorter
    // diagonal (1, 0.5)-(-1, 0.5) lies outside (tinyobjloader would take it).
    std::vector<P2> polygon = {{0, -5}, {1, 0.5}, {0, 0}, {-1, 0.5}};
    rt::ObjMesh mesh = rt::loadObj(write("dart.obj", tiltedPolygonObj(polygon)));
    EXPECT_NEAR(signedArea(polygon), 5.0, 1e-12);
    expectTriangulationOf(polygon, mesh);
}

TEST_F(ObjLoader, ConcaveCombIsEarClipped) {
    // A 5 x 1 bar with three 1 x 2 teeth: area 5 + 3 * 2 = 11.
    std::vector<P2> polygon = {{0, 0}, {5, 0}, {5, 3}, {4, 3}, {4, 1}, {3, 1},
                               {3, 3}, {2, 3}, {2, 1}, {1, 1}, {1, 3}, {0, 3}};
    rt::ObjMesh mesh = rt::loadObj(write("comb.obj", tiltedPolygonObj(polygon)));
    EXPECT_NEAR(signedArea(polygon), 11.0, 1e-12);
    expectTriangulationOf(polygon, mesh);
}

// --- triangulatePolygon -----------------------------------------------------

TEST(TriangulatePolygon, RandomStarPolygonsInRandomPlanes) {
    // Star-shaped polygons (random radius per equally spaced angle) are
    // simple and mostly concave; embedded in random planes.
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> unit(0, 1);
    for (int trial = 0; trial < 200; ++trial) {
        size_t n = 3 + rng() % 40;
        std::vector<P2> flat;
        for (size_t i = 0; i < n; ++i) {
            double angle = 2 * 3.14159265358979 * double(i) / double(n);
            double r = 0.2 + unit(rng);
            flat.push_back({r * std::cos(angle), r * std::sin(angle)});
        }
        Vec3 e1 = normalize(Vec3(Float(unit(rng) - 0.5), Float(unit(rng) - 0.5), Float(unit(rng) - 0.5)));
        Vec3 helper = std::abs(e1.x) < 0.9f ? Vec3(1, 0, 0) : Vec3(0, 1, 0);
        Vec3 e2 = normalize(cross(e1, helper));
        Vec3 origin(Float(100 * unit(rng)), Float(-50 * unit(rng)), 3);
        std::vector<Vec3> polygon;
        for (const P2 &p : flat) polygon.push_back(origin + e1 * Float(p.x) + e2 * Float(p.y));
        bool exact = false;
        std::vector<std::array<uint32_t, 3>> tris = rt::triangulatePolygon(polygon, &exact);
        EXPECT_TRUE(exact);
        ASSERT_EQ(tris.size(), n - 2) << "trial " << trial;
        double total = 0;
        for (const auto &t : tris) {
            std::vector<P2> tri = {flat[t[0]], flat[t[1]], flat[t[2]]};
            double area = signedArea(tri);
            EXPECT_GT(area, 0) << "trial " << trial;
            total += area;
            P2 centre{(tri[0].x + tri[1].x + tri[2].x) / 3, (tri[0].y + tri[1].y + tri[2].y) / 3};
            EXPECT_TRUE(inside(flat, centre)) << "trial " << trial;
        }
        EXPECT_NEAR(total, signedArea(flat), 1e-4 * signedArea(flat)) << "trial " << trial;
    }
}

TEST(TriangulatePolygon, CollinearCornersLeaveNoSlivers) {
    // A 2 x 1 rectangle with an extra corner in the middle of each long side.
    std::vector<Vec3> polygon = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(2, 0, 0), Vec3(2, 1, 0), Vec3(1, 1, 0), Vec3(0, 1, 0)};
    std::vector<std::array<uint32_t, 3>> tris = rt::triangulatePolygon(polygon);
    double total = 0;
    for (const auto &t : tris) {
        Vec3 n = cross(polygon[t[1]] - polygon[t[0]], polygon[t[2]] - polygon[t[0]]);
        EXPECT_GT(n.z, 1e-6);
        total += n.z / 2;
    }
    EXPECT_NEAR(total, 2.0, 1e-6);
}

TEST(TriangulatePolygon, TwistedQuadStillGivesTwoTriangles) {
    // A unit square whose corners go up and down by more than its size:
    // projected on its best-fit plane it crosses itself, so no ear exists,
    // but the surface must not get a hole.
    std::vector<Vec3> twisted = {Vec3(0, 0, 0.7f), Vec3(0, 1, 3), Vec3(1, 1, 0), Vec3(1, 0, 2.3f)};
    bool exact = true;
    std::vector<std::array<uint32_t, 3>> tris = rt::triangulatePolygon(twisted, &exact);
    EXPECT_FALSE(exact);
    EXPECT_EQ(tris.size(), 2u);
    // A convex quad is exact.
    std::vector<Vec3> square = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(1, 1, 0), Vec3(0, 1, 0)};
    EXPECT_EQ(rt::triangulatePolygon(square, &exact).size(), 2u);
    EXPECT_TRUE(exact);
}
