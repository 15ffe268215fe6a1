#!/usr/bin/env python3
"""Writes the four path-tracing reference scenes that are ours (not from
../shared) into pathtracing/, and the lampshade mesh one of them uses:

    python3 tests/references/make_scenes.py

emissive_spheres.json     Cornell-like room lit only by three emissive spheres
many_lights.json          living room: 48 emissive spheres on a string, a bulb
                          in an open lampshade (lampshade.obj), one small
                          arealight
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
    shapes.append({"type": "cylinder", "center": [0.45, 0.25, -0.1], "axis": [0, 1, 0],
                   "radius": 0.25, "height": 0.25, "material": material((0.85, 0.75, 0.3))})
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
    shapes.append({"type": "cylinder", "center": [lamp_x, 0.02, lamp_z], "axis": [0, 1, 0],
                   "radius": 0.18, "height": 0.02, "material": dark})
    shapes.append({"type": "cylinder", "center": [lamp_x, 0.7, lamp_z], "axis": [0, 1, 0],
                   "radius": 0.015, "height": 0.66, "material": dark})
    shapes.append({"type": "mesh", "filename": "lampshade.obj",
                   "transform": {"scale": 1, "translate": [lamp_x, 1.3, lamp_z]},
                   "material": material((0.85, 0.8, 0.65))})
    shapes.append(sphere((lamp_x, 1.42, lamp_z), 0.05, material((0.8, 0.8, 0.8), (160, 130, 90))))
    # Furniture: a low table (cylinder) with a ball on it, a big ball by the wall.
    shapes.append({"type": "cylinder", "center": [0.3, 0.22, 0.4], "axis": [0, 1, 0],
                   "radius": 0.5, "height": 0.22, "material": material((0.45, 0.3, 0.2))})
    shapes.append(sphere((0.4, 0.59, 0.35), 0.15, material((0.8, 0.2, 0.15))))
    shapes.append(sphere((1.6, 0.45, 1.3), 0.45, material((0.2, 0.45, 0.3))))
    # One small ceiling panel shining down (u x v = -y).
    lights = [{"type": "arealight", "position": [0.8, 2.49, -0.5], "u": [0.15, 0, 0],
               "v": [0, 0, 0.15], "intensity": [25, 25, 25]}]
    return scene(6, camera(160, 120, [0.2, 1.3, -2.3], [0, 1.0, 1.0], 60), shapes, lights)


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
    write_json("rough_glass.json", rough_glass())
    write_json("rough_glass_furnace.json", rough_glass_furnace())


if __name__ == "__main__":
    main()
