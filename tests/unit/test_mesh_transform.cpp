// Mesh transforms (SCENE_FORMAT.md, `mesh` transform keys): the order scale,
// rotate, translate; rotation about any axis; normals by the inverse
// transpose; and mirroring, which must keep triangles facing outward.
#include <gtest/gtest.h>

#include <string>

#include "raytracer/io/obj_loader.h"
#include "obj_test_fixture.h"
#include "test_helpers.h"

using rt::Vec3;
using rt_test::expectVecNear;
using rt_test::geometricNormal;
using rt_test::ObjLoader;

TEST(MeshTransform, RotatingNinetyDegreesAboutYMapsXToMinusZ) {
    rt::MeshTransform t;
    t.rotateAxis = Vec3(0, 1, 0);
    t.rotateDegrees = 90;
    // Counter-clockwise seen from +y: +x -> -z, +z -> +x.
    expectVecNear(t.applyToPoint(Vec3(1, 0, 0)), Vec3(0, 0, -1));
    expectVecNear(t.applyToPoint(Vec3(0, 0, 1)), Vec3(1, 0, 0));
    expectVecNear(t.applyToPoint(Vec3(0, 2, 0)), Vec3(0, 2, 0));
    expectVecNear(t.applyToNormal(Vec3(1, 0, 0)), Vec3(0, 0, -1));
}

TEST(MeshTransform, AnyAxisFollowsTheRightHandRule) {
    // 120 degrees about (1, 1, 1) cycles the axes: x -> y -> z -> x.
    rt::MeshTransform t;
    t.rotateAxis = Vec3(1, 1, 1);
    t.rotateDegrees = 120;
    expectVecNear(t.applyToPoint(Vec3(1, 0, 0)), Vec3(0, 1, 0));
    expectVecNear(t.applyToPoint(Vec3(0, 1, 0)), Vec3(0, 0, 1));
}

TEST(MeshTransform, ScaleThenRotateThenTranslate) {
    rt::MeshTransform t;
    t.scale = Vec3(2, 1, 1);
    t.rotateAxis = Vec3(0, 1, 0);
    t.rotateDegrees = 90;
    t.translate = Vec3(0, 0, 5);
    // (1,0,0) -> scale (2,0,0) -> rotate (0,0,-2) -> translate (0,0,3).
    // Rotating first would give (0,0,4).
    expectVecNear(t.applyToPoint(Vec3(1, 0, 0)), Vec3(0, 0, 3));
    // Uniform scale 3 then translate (1, 2, 3), no rotation.
    rt::MeshTransform u;
    u.scale = Vec3(3);
    u.translate = Vec3(1, 2, 3);
    expectVecNear(u.applyToPoint(Vec3(1, 1, -1)), Vec3(4, 5, 0));
}

TEST(MeshTransform, NormalsUseTheInverseTranspose) {
    // The plane x + y = 1 has normal (1, 1, 0); scaled x2 along x it becomes
    // x/2 + y = 1 with normal (1/2, 1, 0): not the scaled normal (2, 1, 0).
    rt::MeshTransform t;
    t.scale = Vec3(2, 1, 1);
    Vec3 n = t.applyToNormal(Vec3(1, 1, 0));
    expectVecNear(n, normalize(Vec3(0.5f, 1, 0)));
    EXPECT_NEAR(length(n), 1.0, 1e-6);
    // It stays perpendicular to a transformed tangent of the plane.
    Vec3 tangent = t.applyToPoint(Vec3(1, 0, 0)) - t.applyToPoint(Vec3(0, 1, 0));
    EXPECT_NEAR(dot(n, tangent), 0.0, 1e-6);
}

TEST_F(ObjLoader, MirroringFlipsWindingSoNormalsStayOutward) {
    // A tetrahedron wound counter-clockwise seen from outside, with smooth
    // normals pointing out from its centre.
    std::string obj =
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\n"
        "vn -1 -1 -1\nvn 1 0 0\nvn 0 1 0\nvn 0 0 1\n"
        "f 1//1 3//3 2//2\nf 1//1 2//2 4//4\nf 1//1 4//4 3//3\nf 2//2 3//3 4//4\n";
    for (Vec3 scale : {Vec3(1), Vec3(-1, 1, 1), Vec3(-2, -1, 1), Vec3(-1, -1, -3)}) {
        rt::ObjMesh mesh = rt::loadObj(write("tet.obj", obj));
        rt::MeshTransform t;
        t.scale = scale;
        t.rotateAxis = Vec3(1, 2, 3);
        t.rotateDegrees = 40;
        t.translate = Vec3(5, -1, 2);
        rt::transformMesh(&mesh, t);
        Vec3 centre(0);
        for (const Vec3 &p : mesh.positions) centre += p / 4;
        ASSERT_EQ(mesh.triangles.size(), 4u);
        for (const rt::ObjMesh::Triangle &tri : mesh.triangles) {
            Vec3 n = geometricNormal(mesh, tri);
            Vec3 faceCentre = (mesh.positions[tri.position[0]] + mesh.positions[tri.position[1]] +
                               mesh.positions[tri.position[2]]) / 3;
            EXPECT_GT(dot(n, faceCentre - centre), 0) << "scale " << scale.x << " " << scale.y << " " << scale.z;
            // Each corner's normal index still belongs to its position (v k uses vn k).
            for (int k = 0; k < 3; ++k) {
                EXPECT_EQ(tri.normal[k], int(tri.position[k]));
                EXPECT_GT(dot(mesh.normals[size_t(tri.normal[k])], mesh.positions[tri.position[k]] - centre), 0);
            }
        }
    }
}
