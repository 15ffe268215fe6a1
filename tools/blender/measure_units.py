#!/usr/bin/env python3
"""Measures how Cycles turns Blender's light units into radiometric ones.

Each case renders, with Cycles, a white Lambertian plane (albedo 1) seen
head-on by a tiny orthographic camera, with direct light only (max_bounces
0), and converts the pixel's radiance back to the quantity our scene file
takes: the pixel radiance L of a Lambertian plane of albedo 1 is E / pi, E
the irradiance; a point source of intensity I at height h gives E = I / h^2;
a small area light of radiance Le and area A at height h gives E = Le A / h^2
(to (size/h)^2 = 0.06%). The ratio to the rule that tools/blender/ uses is
printed: 1.000 means the rule holds.

    build/blender-venv/bin/python tools/blender/measure_units.py [SPP]
"""

import math
import os
import sys
import tempfile

import numpy as np

import bpy

SPP = int(sys.argv[1]) if len(sys.argv) > 1 else 256
H = 2.0  # light height above the plane


def reset():
    bpy.ops.wm.read_factory_settings(use_empty=True)
    s = bpy.context.scene
    s.render.engine = "CYCLES"
    c = s.cycles
    c.device, c.samples, c.use_denoising, c.use_adaptive_sampling = "CPU", SPP, False, False
    c.max_bounces = 0  # direct light only
    c.sample_clamp_direct = c.sample_clamp_indirect = 0
    c.light_sampling_threshold = 0
    c.pixel_filter_type = "BOX"
    s.render.resolution_x = s.render.resolution_y = 8
    s.render.image_settings.file_format = "OPEN_EXR"
    s.render.image_settings.color_depth = "32"
    w = bpy.data.worlds.new("w")
    w.use_nodes = True
    w.node_tree.nodes["Background"].inputs[0].default_value = (0, 0, 0, 1)
    s.world = w
    me = bpy.data.meshes.new("plane")
    me.from_pydata([(-50, -50, 0), (50, -50, 0), (50, 50, 0), (-50, 50, 0)], [], [(0, 1, 2, 3)])
    obj = bpy.data.objects.new("plane", me)
    s.collection.objects.link(obj)
    cam = bpy.data.cameras.new("cam")
    cam.type, cam.ortho_scale = "ORTHO", 0.01
    cam_obj = bpy.data.objects.new("cam", cam)
    cam_obj.location = (0, 0, 1)
    s.collection.objects.link(cam_obj)
    s.camera = cam_obj
    return s, me


def shader(me, kind, strength=1.0):
    m = bpy.data.materials.new(kind)
    m.use_nodes = True
    nt = m.node_tree
    nt.nodes.clear()
    out = nt.nodes.new("ShaderNodeOutputMaterial")
    if kind == "diffuse":
        b = nt.nodes.new("ShaderNodeBsdfDiffuse")
        b.inputs["Color"].default_value = (1, 1, 1, 1)
    else:
        b = nt.nodes.new("ShaderNodeEmission")
        b.inputs["Strength"].default_value = strength
    nt.links.new(b.outputs[0], out.inputs["Surface"])
    me.materials.append(m)


def light(s, kind, energy, **props):
    data = bpy.data.lights.new("l", kind)
    data.energy = energy
    for k, v in props.items():
        setattr(data, k, v)
    obj = bpy.data.objects.new("l", data)
    obj.location = (0, 0, H)
    s.collection.objects.link(obj)


def pixel(s):
    path = os.path.join(tempfile.mkdtemp(), "m.exr")
    s.render.filepath = path
    bpy.ops.render.render(write_still=True)
    img = bpy.data.images.load(path)
    buf = np.empty(len(img.pixels), dtype=np.float32)
    img.pixels.foreach_get(buf)
    return float(buf.reshape(-1, 4)[:, :3].mean())


def main():
    rows = []
    for kind in ("POINT", "SPOT"):
        s, me = reset()
        shader(me, "diffuse")
        light(s, kind, 100.0, shadow_soft_size=0.0)
        intensity = math.pi * pixel(s) * H * H
        rows.append((f"{kind.lower()} 100 W -> intensity I = P/(4 pi)", intensity / (100 / (4 * math.pi))))
    a = 0.05
    s, me = reset()
    shader(me, "diffuse")
    light(s, "AREA", 10.0, shape="SQUARE", size=a)
    radiance = math.pi * pixel(s) * H * H / (a * a)
    rows.append(("area 10 W, 5 cm square -> radiance L = P/(pi A)", radiance / (10 / (math.pi * a * a))))
    s, me = reset()
    shader(me, "diffuse")
    light(s, "SUN", 3.0, angle=0.0)
    rows.append(("sun 3 W/m^2 -> irradiance E = S", math.pi * pixel(s) / 3.0))
    s, me = reset()
    shader(me, "emission", 2.5)
    rows.append(("emission strength 2.5 -> radiance 2.5", pixel(s) / 2.5))
    print(f"Cycles {bpy.app.version_string}, {SPP} spp; measured / rule:")
    for label, ratio in rows:
        print(f"  {label:52} {ratio:.4f}")
    return 0 if all(abs(r - 1) < 0.01 for _, r in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
