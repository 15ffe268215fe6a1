"""Round-trip scenes built with bpy, Cycles settings that match our path
tracer, and the image helpers the round-trip test and the benchmark share.

Every scene uses only what maps exactly onto our renderer (docs/blender.md):
Diffuse BSDF, Emission, Glass BSDF (GGX), Principled metal with GGX (plain
Schlick Fresnel: Specular Tint white), point lights of radius 0, rectangular
area lights out of the camera's view, a uniform world colour, Non-Color or
sRGB image textures on the colour.
"""

import math
import os
import sys

import numpy as np

import bpy

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "..", "tools", "blender"))
from raytracer_export.materials import _write_png  # noqa: E402


# ---------------------------------------------------------------------------
# Scene building

def reset(width, height, nbounces, world=(0.0, 0.0, 0.0)):
    """An empty scene with Cycles set up as close to our renderer as it goes."""
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    scene.render.engine = "CYCLES"
    scene.render.resolution_x, scene.render.resolution_y = width, height
    scene.render.resolution_percentage = 100
    c = scene.cycles
    c.device = "CPU"
    c.use_denoising = False
    c.use_adaptive_sampling = False
    # Cycles counts bounces after the first hit (0 = direct light); our
    # nbounces counts that hit as well.
    c.max_bounces = nbounces - 1
    c.diffuse_bounces = c.glossy_bounces = c.transmission_bounces = nbounces - 1
    c.transparent_max_bounces = nbounces - 1
    c.volume_bounces = 0
    c.sample_clamp_direct = c.sample_clamp_indirect = 0.0
    c.blur_glossy = 0.0
    c.caustics_reflective = c.caustics_refractive = True
    c.light_sampling_threshold = 0.0
    # Our film is a 1-pixel box: each sample counts only in its own pixel.
    c.pixel_filter_type = "BOX"
    c.filter_width = 1.0
    scene.view_settings.view_transform = "Standard"
    scene.view_settings.look = "None"
    scene.render.image_settings.file_format = "OPEN_EXR"
    scene.render.image_settings.color_depth = "32"
    scene.render.image_settings.exr_codec = "ZIP"
    w = bpy.data.worlds.new("World")
    w.use_nodes = True
    w.node_tree.nodes["Background"].inputs["Color"].default_value = (*world, 1.0)
    w.node_tree.nodes["Background"].inputs["Strength"].default_value = 1.0
    scene.world = w
    return scene


def material(name, kind, **p):
    m = bpy.data.materials.new(name)
    m.use_nodes = True
    nt = m.node_tree
    nt.nodes.clear()
    out = nt.nodes.new("ShaderNodeOutputMaterial")
    if kind == "diffuse":
        b = nt.nodes.new("ShaderNodeBsdfDiffuse")
        b.inputs["Color"].default_value = (*p["color"], 1)
        if "image" in p:
            tex = nt.nodes.new("ShaderNodeTexImage")
            tex.image = p["image"]
            nt.links.new(tex.outputs["Color"], b.inputs["Color"])
    elif kind == "emission":
        b = nt.nodes.new("ShaderNodeEmission")
        b.inputs["Color"].default_value = (*p["color"], 1)
        b.inputs["Strength"].default_value = p["strength"]
    elif kind == "glass":
        b = nt.nodes.new("ShaderNodeBsdfGlass")
        b.distribution = "GGX"
        b.inputs["Color"].default_value = (1, 1, 1, 1)
        b.inputs["IOR"].default_value = p.get("ior", 1.5)
        b.inputs["Roughness"].default_value = p.get("roughness", 0.0)
    elif kind == "glossy":
        b = nt.nodes.new("ShaderNodeBsdfAnisotropic")  # "Glossy BSDF" in the UI
        b.distribution = "GGX"
        b.inputs["Color"].default_value = (1, 1, 1, 1)
        b.inputs["Roughness"].default_value = p["roughness"]
    elif kind == "metal":
        # Principled, metallic 1, single-scatter GGX and white Specular Tint:
        # Cycles' F82-tint Fresnel is then plain Schlick, as ours.
        b = nt.nodes.new("ShaderNodeBsdfPrincipled")
        b.distribution = "GGX"
        b.inputs["Base Color"].default_value = (*p["color"], 1)
        b.inputs["Metallic"].default_value = 1.0
        b.inputs["Roughness"].default_value = p["roughness"]
        b.inputs["Specular Tint"].default_value = (1, 1, 1, 1)
    else:
        raise ValueError(kind)
    nt.links.new(b.outputs[0], out.inputs["Surface"])
    return m


def _finish(obj, mat, smooth=False):
    obj.data.materials.append(mat)
    if smooth:
        for poly in obj.data.polygons:
            poly.use_smooth = True
    return obj


def plane(size, location, rotation, mat, size_y=None):
    bpy.ops.mesh.primitive_plane_add(size=size, location=location, rotation=rotation)
    obj = bpy.context.active_object
    if size_y is not None:
        obj.scale = (1, size_y / size, 1)
    return _finish(obj, mat)


def box(size, location, rotation_z, mat):
    bpy.ops.mesh.primitive_cube_add(size=1.0, location=location, rotation=(0, 0, rotation_z))
    obj = bpy.context.active_object
    obj.scale = size
    return _finish(obj, mat)


def sphere(radius, location, mat, smooth=True, segments=48, rings=24):
    bpy.ops.mesh.primitive_uv_sphere_add(radius=radius, location=location, segments=segments, ring_count=rings)
    return _finish(bpy.context.active_object, mat, smooth)


def camera(location, target, lens=35.0, sensor=36.0):
    cam = bpy.data.cameras.new("Camera")
    cam.lens = lens
    cam.sensor_width = sensor
    obj = bpy.data.objects.new("Camera", cam)
    bpy.context.scene.collection.objects.link(obj)
    obj.location = location
    direction = np.subtract(target, location)
    from mathutils import Vector
    obj.rotation_euler = Vector(direction).to_track_quat("-Z", "Y").to_euler()
    bpy.context.scene.camera = obj
    return obj


def light(kind, location, energy, rotation=(0, 0, 0), color=(1, 1, 1), **props):
    data = bpy.data.lights.new("Light", kind)
    data.energy = energy
    data.color = color
    if kind in ("POINT", "SPOT"):
        data.shadow_soft_size = 0.0
    for k, v in props.items():
        setattr(data, k, v)
    obj = bpy.data.objects.new("Light", data)
    obj.location = location
    obj.rotation_euler = rotation
    bpy.context.scene.collection.objects.link(obj)
    return obj


# Each builder returns nbounces; the scenes are small (64-96 px).

def cornell(res=64):
    nb = 8
    reset(res, res, nb)
    white = material("white", "diffuse", color=(0.73, 0.73, 0.73))
    red = material("red", "diffuse", color=(0.63, 0.065, 0.05))
    green = material("green", "diffuse", color=(0.14, 0.45, 0.091))
    lamp = material("lamp", "emission", color=(1.0, 0.85, 0.6), strength=12.0)
    plane(2, (0, 0, 0), (0, 0, 0), white)                       # floor
    plane(2, (0, 0, 2), (math.pi, 0, 0), white)                 # ceiling, facing down
    plane(2, (0, 1, 1), (math.pi / 2, 0, 0), white)             # back wall
    plane(2, (-1, 0, 1), (0, math.pi / 2, 0), red)              # left
    plane(2, (1, 0, 1), (0, -math.pi / 2, 0), green)            # right
    plane(0.5, (0, 0, 1.998), (math.pi, 0, 0), lamp)            # emitting panel, normal -Z
    box((0.55, 0.55, 1.1), (-0.33, 0.3, 0.55), 0.3, white)
    box((0.55, 0.55, 0.55), (0.35, -0.25, 0.275), -0.3, white)
    camera((0, -3.9, 1.0), (0, 0, 1.0), lens=35.0)
    return nb


def point_diffuse(res=64):
    nb = 4
    reset(int(res * 0.75), res, nb, world=(0.02, 0.03, 0.05))  # portrait, Horizontal sensor fit
    plane(8, (0, 0, 0), (0, 0, 0), material("floor", "diffuse", color=(0.6, 0.6, 0.6)))
    sphere(0.5, (-0.6, 0.2, 0.5), material("orange", "diffuse", color=(0.8, 0.35, 0.1)))
    box((0.7, 0.7, 0.7), (0.7, 0.4, 0.35), 0.5, material("blue", "diffuse", color=(0.15, 0.3, 0.7)))
    light("POINT", (1.0, -1.2, 2.4), 300.0, color=(1.0, 0.95, 0.9))
    cam = camera((0.0, -4.0, 1.6), (0.0, 0.3, 0.4), lens=30.0, sensor=30.0)
    cam.data.sensor_fit = "HORIZONTAL"
    return nb


def area_diffuse(res=64):
    nb = 4
    reset(res, int(res * 0.75), nb)  # landscape: the sensor width spans x
    plane(8, (0, 0, 0), (0, 0, 0), material("floor", "diffuse", color=(0.7, 0.7, 0.7)))
    plane(8, (0, 2, 2), (math.pi / 2, 0, 0), material("wall", "diffuse", color=(0.5, 0.6, 0.5)))
    sphere(0.45, (-0.7, 0.3, 0.45), material("pink", "diffuse", color=(0.8, 0.3, 0.5)))
    box((0.6, 0.6, 0.9), (0.6, 0.5, 0.45), 0.4, material("sand", "diffuse", color=(0.8, 0.7, 0.45)))
    # A rectangle tilted towards the scene, above and behind the camera's view.
    light("AREA", (1.5, -1.5, 3.0), 400.0, rotation=(math.radians(35), 0, math.radians(30)),
          shape="RECTANGLE", size=1.2, size_y=0.6)
    camera((0.0, -4.5, 1.2), (0.0, 0.3, 0.6), lens=40.0)
    return nb


def glass_sphere(res=64):
    nb = 10
    reset(res, res, nb, world=(0.05, 0.05, 0.06))
    plane(8, (0, 0, 0), (0, 0, 0), material("floor", "diffuse", color=(0.7, 0.7, 0.7)))
    plane(8, (0, 2, 2), (math.pi / 2, 0, 0), material("wall", "diffuse", color=(0.3, 0.45, 0.6)))
    sphere(0.6, (0, 0, 0.6), material("glass", "glass", ior=1.5), segments=64, rings=32)
    light("AREA", (0.8, -0.6, 3.0), 300.0, rotation=(math.radians(15), math.radians(10), 0), shape="SQUARE", size=1.0)
    camera((0.0, -3.6, 1.5), (0.0, 0.0, 0.6), lens=40.0)
    return nb


def rough_metal(res=64):
    nb = 6
    reset(res, res, nb, world=(0.25, 0.25, 0.28))
    plane(8, (0, 0, 0), (0, 0, 0), material("floor", "diffuse", color=(0.5, 0.5, 0.5)))
    sphere(0.6, (-0.15, 0, 0.6), material("gold", "metal", color=(1.0, 0.71, 0.29), roughness=0.35), segments=64, rings=32)
    sphere(0.3, (0.8, -0.4, 0.3), material("steel", "metal", color=(0.9, 0.9, 0.9), roughness=0.6))
    light("AREA", (-1.5, -1.0, 2.5), 250.0, rotation=(math.radians(30), math.radians(-30), 0), shape="SQUARE", size=0.8)
    camera((0.0, -3.5, 1.3), (0.1, 0.0, 0.45), lens=45.0)
    return nb


def checker_image(folder, name, size, colorspace, cells=8):
    """A colour checker saved as an 8-bit PNG, read by Blender as `colorspace`."""
    y, x = np.mgrid[0:size, 0:size]
    c = ((x * cells // size) + (y * cells // size)) % 2
    img = np.zeros((size, size, 3))
    img[c == 0] = (0.85, 0.75, 0.25)
    img[c == 1] = (0.2, 0.35, 0.75)
    img[: size // 4, : size // 4] = (0.9, 0.1, 0.1)  # marks the top-left of the file
    os.makedirs(os.path.join(folder, "source"), exist_ok=True)
    path = os.path.join(folder, "source", name)
    _write_png(path, img)
    image = bpy.data.images.load(path)
    image.colorspace_settings.name = colorspace
    return image


def textured_plane(res=64, folder="."):
    """Two textured planes: a Non-Color image (copied as it is: exact) and an
    sRGB one (decoded and stored linear by the exporter). Cycles filters an
    8-bit sRGB texture before decoding it, we after, so texel-to-texel edges
    differ when a texel covers a pixel or more: the sRGB texture has 4x the
    texels, as photographs would."""
    nb = 3
    reset(res, res, nb, world=(0.6, 0.6, 0.6))
    data = checker_image(folder, "checker_data.png", 64, "Non-Color")
    srgb = checker_image(folder, "checker_srgb.png", 256, "sRGB")
    # Rotated so that the red corner's place tells a mirrored or flipped image.
    plane(1.2, (-0.9, 0, 0), (0, 0, math.radians(20)), material("data", "diffuse", color=(1, 1, 1), image=data))
    plane(1.2, (0.9, 0, 0), (0, 0, math.radians(-10)), material("srgb", "diffuse", color=(1, 1, 1), image=srgb))
    camera((0.3, -2.6, 2.2), (0.0, 0.0, 0.0), lens=30.0)
    return nb


def depth_of_field(res=64):
    nb = 4
    # A black world: our area light's black back would hide the sky behind
    # it, Cycles' lights hide nothing (docs/blender.md).
    reset(int(res * 1.5), res, nb)
    plane(10, (0, 0, 0), (0, 0, 0), material("floor", "diffuse", color=(0.6, 0.6, 0.6)))
    mats = [material(f"ball{i}", "diffuse", color=c)
            for i, c in enumerate([(0.8, 0.2, 0.2), (0.2, 0.8, 0.2), (0.2, 0.3, 0.9), (0.9, 0.8, 0.2)])]
    balls = [sphere(0.2, (-0.6 + 0.45 * i, -1.2 + 1.0 * i, 0.2), mats[i]) for i in range(4)]
    light("AREA", (0.0, -1.0, 3.0), 500.0, shape="SQUARE", size=1.5)
    cam = camera((0.0, -2.8, 0.6), (0.0, 0.0, 0.2), lens=50.0)
    cam.data.dof.use_dof = True
    cam.data.dof.aperture_fstop = 0.6
    cam.data.dof.focus_object = balls[1]
    return nb


def mixed_nodes(res=64):
    """A portrait frame with a Vertical sensor fit; rough glass, white Glossy
    GGX, Add(Diffuse, Emission) (and a mirrored linked duplicate of it),
    Principled glass."""
    nb = 8
    reset(int(res * 0.75), res, nb, world=(0.0, 0.0, 0.0))
    plane(8, (0, 0, 0), (0, 0, 0), material("floor", "diffuse", color=(0.6, 0.6, 0.6)))
    plane(8, (0, 1.5, 2), (math.pi / 2, 0, 0), material("wall", "diffuse", color=(0.5, 0.4, 0.3)))
    sphere(0.35, (-0.45, 0, 0.35), material("rough glass", "glass", ior=1.5, roughness=0.3), segments=48, rings=24)
    sphere(0.3, (0.45, 0.3, 0.3), material("chrome", "glossy", roughness=0.25))
    glow = material("glow", "diffuse", color=(0.7, 0.7, 0.7))
    nt = glow.node_tree
    add, em = nt.nodes.new("ShaderNodeAddShader"), nt.nodes.new("ShaderNodeEmission")
    em.inputs["Color"].default_value = (1.0, 0.4, 0.1, 1)
    em.inputs["Strength"].default_value = 3.0
    nt.links.new(nt.nodes["Diffuse BSDF"].outputs[0], add.inputs[0])
    nt.links.new(em.outputs[0], add.inputs[1])
    nt.links.new(add.outputs[0], nt.nodes["Material Output"].inputs["Surface"])
    sphere(0.15, (0.1, -0.2, 0.15), glow)
    # A linked duplicate mirrored by a -1 scale: its windings must flip back,
    # or the emitting side would face inwards.
    twin = bpy.context.active_object.copy()
    twin.location = (-0.1, -0.7, 0.15)
    twin.scale = (-1, 1, 1)
    bpy.context.scene.collection.objects.link(twin)
    principled_glass = bpy.data.materials.new("principled glass")
    principled_glass.use_nodes = True
    b = principled_glass.node_tree.nodes["Principled BSDF"]
    b.distribution = "GGX"
    b.inputs["Base Color"].default_value = (1, 1, 1, 1)
    b.inputs["Transmission Weight"].default_value = 1.0
    b.inputs["Roughness"].default_value = 0.0
    b.inputs["IOR"].default_value = 1.45
    sphere(0.2, (0.55, -0.6, 0.2), principled_glass)
    light("AREA", (0.5, -1.5, 2.5), 100.0, rotation=(math.radians(30), 0, math.radians(15)), shape="RECTANGLE",
          size=1.0, size_y=0.5)
    cam = camera((0.0, -3.2, 1.1), (0.0, 0.0, 0.4), lens=30.0)
    cam.data.sensor_fit = "VERTICAL"
    cam.data.sensor_height = 24.0
    return nb


def transparent_veil(res=64, nb=8, light_size=0.6):
    """Mix(Diffuse, Transparent): our opacity. Once failed: our path tracer
    counted an emitter reached through a partly transparent surface twice."""
    reset(res, res, nb)
    # A pass through a transparent surface is no bounce in our path tracer.
    bpy.context.scene.cycles.transparent_max_bounces = max(nb - 1, 8)
    plane(8, (0, 0, 0), (0, 0, 0), material("floor", "diffuse", color=(0.6, 0.6, 0.6)))
    plane(8, (0, 1.5, 2), (math.pi / 2, 0, 0), material("wall", "diffuse", color=(0.5, 0.4, 0.3)))
    veil = material("veil", "diffuse", color=(0.2, 0.5, 0.8))
    nt = veil.node_tree
    mix, clear = nt.nodes.new("ShaderNodeMixShader"), nt.nodes.new("ShaderNodeBsdfTransparent")
    mix.inputs[0].default_value = 0.4  # 40% passes through
    nt.links.new(nt.nodes["Diffuse BSDF"].outputs[0], mix.inputs[1])
    nt.links.new(clear.outputs[0], mix.inputs[2])
    nt.links.new(mix.outputs[0], nt.nodes["Material Output"].inputs["Surface"])
    plane(1.0, (0.0, 0.0, 0.6), (0, 0, math.radians(15)), veil)  # a canopy between the light and the floor
    sphere(0.25, (0.1, 0.1, 0.25), material("ball", "diffuse", color=(0.8, 0.6, 0.2)))
    light("AREA", (0.3, -0.5, 2.5), 100.0 * (light_size / 0.6) ** 2, rotation=(math.radians(10), 0, 0),
          shape="SQUARE", size=light_size)
    camera((0.0, -3.0, 1.4), (0.0, 0.0, 0.35), lens=35.0)
    return nb


def transparent_veil_direct(res=64):
    """The veil with direct light only, under a 3 m light: a pass through the
    veil once counted as a bounce, so the floor's light sample through it
    was weighed against BSDF paths cut short there (too dark)."""
    return transparent_veil(res, nb=1, light_size=3.0)


def many_lights_room(res=64):
    """Bench scene: a room lit by a string of small emissive spheres and a
    bulb inside a lampshade (Cycles' light tree against our light BVH)."""
    nb = 6
    reset(res, res, nb)
    white = material("white", "diffuse", color=(0.7, 0.7, 0.7))
    plane(4, (0, 0, 0), (0, 0, 0), white)
    plane(4, (0, 0, 2.5), (math.pi, 0, 0), white)
    plane(4, (0, 2, 1.25), (math.pi / 2, 0, 0), material("back", "diffuse", color=(0.6, 0.55, 0.5)))
    plane(4, (-2, 0, 1.25), (0, math.pi / 2, 0), material("left", "diffuse", color=(0.5, 0.55, 0.6)))
    plane(4, (2, 0, 1.25), (0, -math.pi / 2, 0), white)
    box((0.9, 0.5, 0.5), (0.6, 0.9, 0.25), 0.2, material("couch", "diffuse", color=(0.3, 0.2, 0.15)))
    colors = [(1, 0.3, 0.2), (0.3, 1, 0.3), (0.3, 0.5, 1), (1, 0.85, 0.3)]
    bulbs = [material(f"bulb{i}", "emission", color=c, strength=40.0) for i, c in enumerate(colors)]
    for i in range(40):  # a sagging string along the back wall
        t = i / 39
        x = -1.8 + 3.6 * t
        z = 2.2 - 0.35 * math.sin(math.pi * t)
        sphere(0.025, (x, 1.9, z), bulbs[i % 4], segments=12, rings=6)
    # Floor lamp: a bulb inside an open cylinder shade.
    sphere(0.06, (-1.2, 0.6, 1.35), material("lamp", "emission", color=(1, 0.9, 0.7), strength=60.0),
           segments=16, rings=8)
    bpy.ops.mesh.primitive_cylinder_add(radius=0.22, depth=0.35, location=(-1.2, 0.6, 1.35), end_fill_type="NOTHING")
    _finish(bpy.context.active_object, material("shade", "diffuse", color=(0.9, 0.85, 0.7)))
    box((0.04, 0.04, 1.2), (-1.2, 0.6, 0.6), 0.0, material("pole", "diffuse", color=(0.2, 0.2, 0.2)))
    camera((0.3, -1.9, 1.3), (-0.2, 1.0, 1.0), lens=22.0)
    return nb


def gallery(res=128, folder="."):
    """The docs' picture: the Cornell box with a glass ball, a gold one and a
    textured back wall (docs/images/blender_gallery.png)."""
    nb = cornell(res)
    image = checker_image(folder, "checker_wall.png", 256, "sRGB")
    back = [o for o in bpy.data.objects if o.type == "MESH" and abs(o.location.y - 1) < 1e-6][0]
    back.data.materials[0] = material("poster", "diffuse", color=(1, 1, 1), image=image)
    for o in [o for o in bpy.data.objects if o.type == "MESH" and o.dimensions.z > 0.5 and o.dimensions.x < 1]:
        if abs(o.location.z - 0.55) < 1e-6:
            bpy.data.objects.remove(o)  # the tall block makes room for the balls
    sphere(0.3, (-0.4, 0.2, 0.3), material("glass", "glass", ior=1.5), segments=64, rings=32)
    sphere(0.22, (0.45, -0.25, 0.77), material("gold", "metal", color=(1.0, 0.71, 0.29), roughness=0.25),
           segments=64, rings=32)
    return nb


SCENES = {
    "cornell": cornell,
    "point_diffuse": point_diffuse,
    "area_diffuse": area_diffuse,
    "glass_sphere": glass_sphere,
    "rough_metal": rough_metal,
    "textured_plane": textured_plane,
    "depth_of_field": depth_of_field,
    "mixed_nodes": mixed_nodes,
    "transparent_veil": transparent_veil,
    "transparent_veil_direct": transparent_veil_direct,
}


# ---------------------------------------------------------------------------
# Rendering with Cycles and reading images

def render_cycles(path, spp, seed, threads):
    """Renders the current scene to a float EXR; returns (image HxWx3 top row first, seconds)."""
    import time
    scene = bpy.context.scene
    scene.cycles.samples = spp
    scene.cycles.seed = seed
    scene.render.threads_mode = "FIXED"
    scene.render.threads = threads
    scene.render.filepath = path
    with quiet_stdout():
        t0 = time.perf_counter()
        bpy.ops.render.render(write_still=True)
        seconds = time.perf_counter() - t0
    return read_exr(path), seconds


class quiet_stdout:
    """Blender's C code prints a line per tile and sample to fd 1: drop them."""

    def __enter__(self):
        sys.stdout.flush()
        self.saved = os.dup(1)
        self.null = os.open(os.devnull, os.O_WRONLY)
        os.dup2(self.null, 1)

    def __exit__(self, *exc):
        sys.stdout.flush()
        os.dup2(self.saved, 1)
        os.close(self.null)
        os.close(self.saved)


def read_exr(path):
    img = bpy.data.images.load(path, check_existing=False)
    w, h = img.size
    buf = np.empty(w * h * 4, dtype=np.float32)
    img.pixels.foreach_get(buf)
    bpy.data.images.remove(img)
    return buf.reshape(h, w, 4)[::-1, :, :3].astype(np.float64)


def read_pfm(path):
    """Our PFM output (3 channels), top row first."""
    with open(path, "rb") as f:
        data = f.read()
    magic, w, h, scale = data.split(maxsplit=4)[:4]
    w, h, scale = int(w), int(h), float(scale)
    n = w * h * 3
    # one whitespace byte ends the header; the floats are the last 4n bytes
    img = np.frombuffer(data[len(data) - 4 * n:], dtype="<f4" if scale < 0 else ">f4").reshape(h, w, 3)
    return img[::-1].astype(np.float64)


def block(img, n):
    h, w = img.shape[:2]
    h2, w2 = h - h % n, w - w % n
    return img[:h2, :w2].reshape(h2 // n, n, w2 // n, n, 3).mean(axis=(1, 3))


def relmse(test, ref, n=1):
    """imgdiff.py's relative MSE, mean((a-b)^2 / (b^2 + 1e-2)), after n x n block averaging."""
    a, b = block(test, n), block(ref, n)
    return float(np.mean((a - b) ** 2 / (b * b + 1e-2)))


def to_png(img, path):
    """Linear radiance -> sRGB 8-bit PNG preview (clamped)."""
    c = np.clip(img, 0, 1)
    c = np.where(c <= 0.0031308, 12.92 * c, 1.055 * c ** (1 / 2.4) - 0.055)
    _write_png(path, c)
