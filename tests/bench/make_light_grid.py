#!/usr/bin/env python3
"""Writes the many-lights cost scenes for `make bench`: a diffuse room whose
ceiling is a grid of N small triangles, of which EMISSIVE are emitters (the
same total power whatever their number), so that two scenes with the same
geometry differ only in how many lights the light BVH chooses among.

usage: make_light_grid.py OUT_DIR TRIANGLES EMISSIVE NAME
"""
import math
import os
import sys


def main():
    out_dir, triangles, emissive, name = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), sys.argv[4]
    os.makedirs(out_dir, exist_ok=True)
    cells = math.ceil(math.sqrt(triangles / 2))
    size = 2.0 / cells  # the ceiling spans [-1, 1] x [-1, 1] at y = 1.99
    lines = ["mtllib %s.mtl" % name]
    faces_dark, faces_lit = [], []
    vertex = 0
    count = 0
    # Emitters spread evenly over the grid: every k-th triangle.
    stride = max(1, triangles // max(emissive, 1))
    for j in range(cells):
        for i in range(cells):
            x0, z0 = -1 + i * size, -1 + j * size
            # Each cell: two small triangles a little inside it, facing down.
            for (a, b, c) in (((x0, z0), (x0 + size, z0), (x0, z0 + size)),
                              ((x0 + size, z0 + size), (x0, z0 + size), (x0 + size, z0))):
                if count >= triangles:
                    break
                for (x, z) in (a, b, c):
                    lines.append("v %.6f 1.99 %.6f" % (x, z))
                face = "f %d %d %d" % (vertex + 1, vertex + 2, vertex + 3)
                lit = count % stride == 0 and len(faces_lit) < emissive
                (faces_lit if lit else faces_dark).append(face)
                vertex += 3
                count += 1
    # Wound so that the normal points down into the room.
    lines.append("usemtl dark")
    lines += faces_dark
    lines.append("usemtl lit")
    lines += faces_lit
    with open(os.path.join(out_dir, name + ".obj"), "w") as f:
        f.write("\n".join(lines) + "\n")
    # Total emitted power fixed: radiance scales with 1 / (number of emitters).
    radiance = 20.0 / (max(len(faces_lit), 1) * size * size / 2)
    with open(os.path.join(out_dir, name + ".mtl"), "w") as f:
        f.write("newmtl dark\nKd 0.5 0.5 0.5\n\nnewmtl lit\nKd 0 0 0\nKe %g %g %g\n" % ((radiance,) * 3))
    scene = """{
  "rendermode": "pathtracing", "nbounces": 4,
  "camera": {"width": 96, "height": 96, "position": [0, 1, -3.2], "lookAt": [0, 1, 0],
             "upVector": [0, 1, 0], "fov": 45},
  "scene": {"backgroundcolor": [0, 0, 0], "lightsources": [], "shapes": [
    {"type": "mesh", "filename": "%s.obj"},
    {"type": "triangle", "v0": [-1, 0, -1], "v1": [-1, 0, 1], "v2": [1, 0, 1], "material": {"kd": 1, "ks": 0, "diffusecolor": [0.7, 0.7, 0.7]}},
    {"type": "triangle", "v0": [-1, 0, -1], "v1": [1, 0, 1], "v2": [1, 0, -1], "material": {"kd": 1, "ks": 0, "diffusecolor": [0.7, 0.7, 0.7]}},
    {"type": "sphere", "center": [0.3, 0.4, 0.2], "radius": 0.4, "material": {"kd": 1, "ks": 0, "diffusecolor": [0.6, 0.6, 0.8]}}
  ]}
}
""" % name
    with open(os.path.join(out_dir, name + ".json"), "w") as f:
        f.write(scene)


if __name__ == "__main__":
    main()
