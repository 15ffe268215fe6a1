#!/usr/bin/env python3
"""Writes the five path-tracing reference scenes that are ours (not from
../shared) into pathtracing/, and the meshes two of them use:

    python3 tests/references/make_scenes.py

emissive_spheres.json     Cornell-like room lit only by three emissive spheres
many_lights.json          living room: 48 emissive spheres on a string, a bulb
                          in an open lampshade (lampshade.obj), one small
                          arealight
lamp_room.json            stand-in for the coursework's final scene (its
                          LightSampling_test.json is not here): a bulb of 80
                          emissive triangles in a diffuse shade
                          (desk_lamp.obj/.mtl) on a table, three arealights
rough_glass.json          rough dielectric spheres (roughness 0.1, 0.3, 0.6)
rough_glass_furnace.json  one rough glass sphere (roughness 0.5) in a white
                          furnace, nbounces 64

Deterministic: running it again writes the same bytes. Every material spells
out all base keys plus roughness, metallic and emission, as the shared scenes
do, so no scene depends on a default. The references were rendered from these
files by make_references.sh; change a scene and its reference must be made
again.
"""

import json
import math
import os

HERE = os.path.dirname(os.path.abspath(__file__))
OUT = os.path.join(HERE, "pathtracing")


def material(color, emission=(0, 0, 0), refractive=False, ior=1.0, roughness=0.5, kd=1.0):
    return {
        "ks": 0.0,
        "kd": 0.0 if refractive else kd,
        "specularexponent": 20,
        "diffusecolor": [float(c) for c in color],
        "specularcolor": [0, 0, 0],
        "isreflective": False,
        "reflectivity": 0.0,
        "isrefractive": refractive,
        "refractiveindex": ior,
        "roughness": roughness,
        "metallic": 0.0,
        "emission": [float(e) for e in emission],
    }


def r6(v):
    return [round(float(x), 6) for x in v]


def quad(a, b, c, d, mat):
    """Two triangles a-b-c, a-c-d: the normal is (b-a) x (c-a)."""
    return [{"type": "triangle", "v0": r6(a), "v1": r6(b), "v2": r6(c), "material": mat},
            {"type": "triangle", "v0": r6(a), "v1": r6(c), "v2": r6(d), "material": mat}]


def sphere(center, radius, mat):
    return {"type": "sphere", "center": r6(center), "radius": radius, "material": mat}


def upright_cylinder(x, y, z, radius, height, mat):
    """A cylinder about +y centred at (x, y, z); height is its half-height."""
    return {"type": "cylinder", "center": [x, y, z], "axis": [0, 1, 0], "radius": radius, "height": height,
            "material": mat}


def camera(width, height, position, look_at, fov):
    return {"type": "pinhole", "width": width, "height": height, "position": position,
            "lookAt": look_at, "upVector": [0, 1, 0], "fov": fov, "exposure": 1}


def scene(nbounces, cam, shapes, lights=(), background=(0, 0, 0)):
    return {"nbounces": nbounces, "rendermode": "pathtracing", "camera": cam,
            "scene": {"backgroundcolor": list(background), "ambientlight": [0, 0, 0],
                      "lightsources": list(lights), "shapes": shapes}}


def write_json(name, data):
    with open(os.path.join(OUT, name), "w") as f:
        json.dump(data, f, indent=2)
        f.write("\n")


def room(x0, x1, y0, y1, z0, z1, floor, ceiling, back, left, right):
    """Floor, ceiling, back wall (z1), left (x0) and right (x1) walls, every
    normal pointing into the room, the front (z0) open."""
    s = []
    s += quad((x0, y0, z1), (x1, y0, z1), (x1, y0, z0), (x0, y0, z0), floor)     # normal +y
    s += quad((x0, y1, z0), (x1, y1, z0), (x1, y1, z1), (x0, y1, z1), ceiling)   # -y
    s += quad((x0, y1, z1), (x1, y1, z1), (x1, y0, z1), (x0, y0, z1), back)      # -z
    s += quad((x0, y0, z0), (x0, y1, z0), (x0, y1, z1), (x0, y0, z1), left)      # +x
    s += quad((x1, y0, z0), (x1, y0, z1), (x1, y1, z1), (x1, y1, z0), right)     # -x
    return s


def emissive_spheres():
    white = material((0.75, 0.75, 0.75))
    shapes = room(-1, 1, 0, 2, -1, 1, white, white, white,
                  material((0.75, 0.12, 0.1)), material((0.12, 0.7, 0.15)))
    shapes.append(sphere((-0.42, 0.35, 0.35), 0.35, material((0.3, 0.45, 0.8))))
    shapes.append(upright_cylinder(0.45, 0.25, -0.1, 0.25, 0.25, material((0.85, 0.75, 0.3))))
    # The lights: a warm one high up, a cool one low in the corner, a tiny
    # bright one resting on the cylinder (near-field lighting of its top).
    shapes.append(sphere((0.0, 1.6, 0.1), 0.12, material((0.5, 0.5, 0.5), (14, 11, 7))))
    shapes.append(sphere((-0.7, 0.12, -0.45), 0.1, material((0.5, 0.5, 0.5), (4, 6, 12))))
    shapes.append(sphere((0.45, 0.56, -0.1), 0.06, material((0.5, 0.5, 0.5), (30, 26, 20))))
    return scene(8, camera(128, 128, [0, 1, -3.4], [0, 1, 0], 40), shapes)


LAMP_BOTTOM_RADIUS, LAMP_TOP_RADIUS, LAMP_HEIGHT, LAMP_SEGMENTS = 0.22, 0.13, 0.26, 32


def lampshade_obj():
    """An open truncated cone about +y (no caps), base at y = 0, quads wound
    counter-clockwise seen from outside; no vn (flat faces)."""
    lines = ["# lampshade.obj (written by tests/references/make_scenes.py): an open",
             f"# truncated cone, radius {LAMP_BOTTOM_RADIUS} at y = 0 and {LAMP_TOP_RADIUS} at y = {LAMP_HEIGHT},",
             f"# {LAMP_SEGMENTS} flat quads, no caps, no normals, no MTL (the JSON gives the material)"]
    n = LAMP_SEGMENTS
    for y, r in ((0.0, LAMP_BOTTOM_RADIUS), (LAMP_HEIGHT, LAMP_TOP_RADIUS)):
        for i in range(n):
            a = 2 * math.pi * i / n
            lines.append("v %.6f %.6f %.6f" % (r * math.cos(a), y, r * math.sin(a)))
    for i in range(n):
        j = (i + 1) % n
        # bottom i, j and top i, j (1-based); CCW from outside: b_i, t_i, t_j, b_j
        lines.append("f %d %d %d %d" % (i + 1, n + i + 1, n + j + 1, j + 1))
    with open(os.path.join(OUT, "lampshade.obj"), "w") as f:
        f.write("\n".join(lines) + "\n")


def many_lights():
    floor = material((0.55, 0.42, 0.3))
    wall = material((0.7, 0.68, 0.62))
    shapes = room(-2.5, 2.5, 0, 2.5, -2.5, 2, floor, material((0.8, 0.8, 0.8)), wall,
                  material((0.5, 0.6, 0.7)), wall)
    # A string of 48 small warm lights sagging across the back wall.
    for i in range(48):
        t = i / 47
        x = -2.2 + 4.4 * t
        y = 2.15 - 0.45 * (1 - (2 * t - 1) ** 2)
        colour = (18, 12, 5) if i % 2 == 0 else (14, 14, 12)
        shapes.append(sphere((x, y, 1.9), 0.02, material((0.8, 0.8, 0.8), colour)))
    # Floor lamp on the left: base disc, pole, open shade with a bulb inside.
    lamp_x, lamp_z = -1.5, 1.1
    dark = material((0.15, 0.15, 0.15))
    shapes.append(upright_cylinder(lamp_x, 0.02, lamp_z, 0.18, 0.02, dark))
    shapes.append(upright_cylinder(lamp_x, 0.7, lamp_z, 0.015, 0.66, dark))
    shapes.append({"type": "mesh", "filename": "lampshade.obj",
                   "transform": {"scale": 1, "translate": [lamp_x, 1.3, lamp_z]},
                   "material": material((0.85, 0.8, 0.65))})
    shapes.append(sphere((lamp_x, 1.42, lamp_z), 0.05, material((0.8, 0.8, 0.8), (160, 130, 90))))
    # Furniture: a low table (cylinder) with a ball on it, a big ball by the wall.
    shapes.append(upright_cylinder(0.3, 0.22, 0.4, 0.5, 0.22, material((0.45, 0.3, 0.2))))
    shapes.append(sphere((0.4, 0.59, 0.35), 0.15, material((0.8, 0.2, 0.15))))
    shapes.append(sphere((1.6, 0.45, 1.3), 0.45, material((0.2, 0.45, 0.3))))
    # One small ceiling panel shining down (u x v = -y).
    lights = [{"type": "arealight", "position": [0.8, 2.49, -0.5], "u": [0.15, 0, 0],
               "v": [0, 0, 0.15], "intensity": [25, 25, 25]}]
    return scene(6, camera(160, 120, [0.2, 1.3, -2.3], [0, 1.0, 1.0], 60), shapes, lights)


def desk_lamp_obj():
    """desk_lamp.obj and .mtl: a shade (the lampshade's open truncated cone,
    1.2 times larger) and in it a bulb, an icosahedron subdivided once (80
    flat faces on a sphere of radius 0.06 at y = 0.14), every face counter-
    clockwise seen from outside, so the bulb emits outward. One file with
    two materials, as the coursework's CompleteScene.obj is made."""
    t = (1 + math.sqrt(5)) / 2
    corners = [(-1, t, 0), (1, t, 0), (-1, -t, 0), (1, -t, 0), (0, -1, t), (0, 1, t), (0, -1, -t),
               (0, 1, -t), (t, 0, -1), (t, 0, 1), (-t, 0, -1), (-t, 0, 1)]
    faces = [(0, 11, 5), (0, 5, 1), (0, 1, 7), (0, 7, 10), (0, 10, 11), (1, 5, 9), (5, 11, 4),
             (11, 10, 2), (10, 7, 6), (7, 1, 8), (3, 9, 4), (3, 4, 2), (3, 2, 6), (3, 6, 8), (3, 8, 9),
             (4, 9, 5), (2, 4, 11), (6, 2, 10), (8, 6, 7), (9, 8, 1)]
    sphere_points = [tuple(c / math.sqrt(1 + t * t) for c in v) for v in corners]
    midpoints = {}

    def midpoint(a, b):
        key = (min(a, b), max(a, b))
        if key not in midpoints:
            m = [(sphere_points[a][k] + sphere_points[b][k]) / 2 for k in range(3)]
            length = math.sqrt(sum(c * c for c in m))
            sphere_points.append(tuple(c / length for c in m))
            midpoints[key] = len(sphere_points) - 1
        return midpoints[key]

    bulb = []
    for a, b, c in faces:
        ab, bc, ca = midpoint(a, b), midpoint(b, c), midpoint(c, a)
        bulb += [(a, ab, ca), (b, bc, ab), (c, ca, bc), (ab, bc, ca)]
    scale, n = 1.2, LAMP_SEGMENTS
    lines = ["# desk_lamp.obj (written by tests/references/make_scenes.py): an open shade",
             f"# (radius {LAMP_BOTTOM_RADIUS * scale:g} at y = 0, {LAMP_TOP_RADIUS * scale:g} at y = {LAMP_HEIGHT * scale:g}, "
             f"{n} quads) and a bulb of 80",
             "# emissive faces inside it; no normals (flat faces)",
             "mtllib desk_lamp.mtl", "o shade"]
    for y, r in ((0.0, LAMP_BOTTOM_RADIUS), (LAMP_HEIGHT, LAMP_TOP_RADIUS)):
        for i in range(n):
            a = 2 * math.pi * i / n
            lines.append("v %.6f %.6f %.6f" % (scale * r * math.cos(a), scale * y, scale * r * math.sin(a)))
    lines.append("usemtl shade")
    for i in range(n):
        j = (i + 1) % n
        lines.append("f %d %d %d %d" % (i + 1, n + i + 1, n + j + 1, j + 1))
    lines.append("o bulb")
    lines += ["v %.6f %.6f %.6f" % (0.06 * x, 0.14 + 0.06 * y, 0.06 * z) for x, y, z in sphere_points]
    lines.append("usemtl glow")
    lines += ["f %d %d %d" % (2 * n + a + 1, 2 * n + b + 1, 2 * n + c + 1) for a, b, c in bulb]
    with open(os.path.join(OUT, "desk_lamp.obj"), "w") as f:
        f.write("\n".join(lines) + "\n")
    with open(os.path.join(OUT, "desk_lamp.mtl"), "w") as f:
        f.write("# desk_lamp.mtl (written by tests/references/make_scenes.py): Ke makes glow an\n"
                "# area light, one-sided, on the side of each face's counter-clockwise normal\n"
                "newmtl shade\nKd 0.9 0.85 0.7\nKs 0 0 0\nillum 1\n\n"
                "newmtl glow\nKd 0.8 0.8 0.8\nKs 0 0 0\nKe 60 48 32\nillum 1\n")


def lamp_room():
    """The coursework's final scene as issue 7 describes it (a lamp of
    emissive triangles inside a scattering shade, three area lights),
    rebuilt: a desk lamp on a round table in a room open at the front."""
    wall = material((0.72, 0.7, 0.66))
    shapes = room(-2, 2, 0, 2.4, -2, 2, material((0.5, 0.36, 0.25)), material((0.8, 0.8, 0.8)), wall,
                  material((0.45, 0.55, 0.65)), wall)
    shapes.append(upright_cylinder(0.2, 0.36, 0.6, 0.7, 0.36, material((0.4, 0.27, 0.18))))
    # The lamp: base, stem, then desk_lamp.obj: the shade (diffuse on both
    # sides, open top and bottom) and inside it the bulb of 80 emissive
    # faces (its MTL gives both materials).
    lamp_x, lamp_z = -0.15, 0.8
    dark = material((0.12, 0.12, 0.12))
    shapes.append(upright_cylinder(lamp_x, 0.735, lamp_z, 0.1, 0.015, dark))
    shapes.append(upright_cylinder(lamp_x, 0.83, lamp_z, 0.012, 0.08, dark))
    shapes.append({"type": "mesh", "filename": "desk_lamp.obj",
                   "transform": {"translate": [lamp_x, 0.86, lamp_z]},
                   "material": material((0.8, 0.8, 0.8))})
    # Things for the light to fall on.
    shapes.append(sphere((0.5, 0.86, 0.45), 0.14, material((0.75, 0.2, 0.15))))
    shapes.append(sphere((-1.2, 0.4, -0.2), 0.4, material((0.25, 0.5, 0.35))))
    # Three area lights: a ceiling panel (u x v = -y), a cool one on the left
    # wall (+x) and a small warm one on the back wall (-z).
    lights = [{"type": "arealight", "position": [0.6, 2.39, -0.3], "u": [0.25, 0, 0],
               "v": [0, 0, 0.25], "intensity": [20, 20, 20]},
              {"type": "arealight", "position": [-1.99, 1.5, 0.4], "u": [0, 0.15, 0],
               "v": [0, 0, 0.3], "intensity": [6, 8, 12]},
              {"type": "arealight", "position": [1.3, 1.6, 1.99], "u": [0, 0.1, 0],
               "v": [0.2, 0, 0], "intensity": [12, 9, 6]}]
    return scene(6, camera(160, 120, [0.3, 1.4, -2.6], [0, 0.9, 0.8], 55), shapes, lights)


def rough_glass():
    shapes = quad((-4, 0, 4), (4, 0, 4), (4, 0, -4), (-4, 0, -4), material((0.6, 0.6, 0.6)))
    # Coloured vertical stripes behind the spheres, so refraction shows.
    colours = [(0.75, 0.15, 0.1), (0.85, 0.8, 0.7), (0.1, 0.3, 0.75), (0.85, 0.8, 0.7),
               (0.15, 0.6, 0.2), (0.85, 0.8, 0.7)]
    for i, c in enumerate(colours):
        x0, x1 = -1.8 + 0.6 * i, -1.2 + 0.6 * i
        shapes += quad((x0, 0, 1.2), (x0, 1.5, 1.2), (x1, 1.5, 1.2), (x1, 0, 1.2), material(c))
    for x, r in ((-1.0, 0.1), (0.0, 0.3), (1.0, 0.6)):
        shapes.append(sphere((x, 0.4, 0.0), 0.4,
                             material((0, 0, 0), refractive=True, ior=1.5, roughness=r)))
    lights = [{"type": "arealight", "position": [0.3, 2.4, -0.8], "u": [0.8, 0, 0],
               "v": [0, 0.15, 0.3], "intensity": [6, 6, 6]}]
    return scene(8, camera(160, 120, [0, 1.0, -3.8], [0, 0.45, 0], 36), shapes, lights,
                 background=(0.05, 0.05, 0.06))


def rough_glass_furnace():
    shapes = [sphere((0, 0, 0), 1.0, material((0, 0, 0), refractive=True, ior=1.5, roughness=0.5))]
    return scene(64, camera(128, 128, [0, 0, -4], [0, 0, 0], 40), shapes, background=(1, 1, 1))


def main():
    os.makedirs(OUT, exist_ok=True)
    write_json("emissive_spheres.json", emissive_spheres())
    lampshade_obj()
    write_json("many_lights.json", many_lights())
    desk_lamp_obj()
    write_json("lamp_room.json", lamp_room())
    write_json("rough_glass.json", rough_glass())
    write_json("rough_glass_furnace.json", rough_glass_furnace())


if __name__ == "__main__":
    main()
