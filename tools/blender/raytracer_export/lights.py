"""Blender lights and world -> our lightsources and backgroundcolor.

Power units, measured against Cycles 4.5 (tools/blender/measure_units.py
renders each case and prints the ratio; docs/blender.md has the figures):

  point, spot  P watts     -> radiant intensity I = P / (4 pi)  W/sr
  area         P watts     -> radiance L = P / (pi A), A the light's area
                              (a one-sided Lambertian emitter of power P)
  sun          S W/m^2     -> irradiance S on a surface facing it
  emission     strength s  -> radiance s (x colour), our `emission`/Ke

each times the light's colour (and blackbody colour when enabled) and
2^exposure.
"""

import math

from .convert import rounded, to_ours


def light_color(light):
    c = list(light.color)
    if getattr(light, "use_temperature", False):
        t = light.temperature_color
        c = [c[i] * t[i] for i in range(3)]
    gain = light.energy * 2.0 ** getattr(light, "exposure", 0.0)
    return [x * gain for x in c]


def export_light(obj, matrix, report, scene_radius, scene_centre):
    """Returns a list of our light dicts (empty when the light is dropped)."""
    light = obj.data
    where = f"light {obj.name!r}"
    power = light_color(light)  # colour x watts
    if max(power) <= 0:
        return []
    for factor in ("diffuse_factor", "specular_factor", "transmission_factor"):
        if abs(getattr(light, factor, 1.0) - 1) > 1e-6:
            report.warn(where, f"{factor} {getattr(light, factor):g} ignored (1 used)")
    if not light.use_shadow:
        report.warn(where, "'cast shadow' off ignored: our lights always cast shadows")
    position = matrix.translation
    basis = matrix.to_3x3()

    if light.type in ("POINT", "SPOT"):
        intensity = [p / (4 * math.pi) for p in power]
        if light.type == "SPOT":
            report.warn(where, f"spot light exported as a point light: its {math.degrees(light.spot_size):.4g} deg "
                        "cone and blend are dropped (it lights every direction)")
        if light.shadow_soft_size > 0:
            report.warn(where, f"radius {light.shadow_soft_size:g} m ignored: a point light with hard shadows "
                        "(set Radius 0 in Blender to match)")
        return [{"type": "pointlight", "position": rounded(to_ours(position)), "intensity": rounded(intensity)}]

    if light.type == "AREA":
        sx = light.size * basis.col[0].length
        sy = (light.size_y if light.shape in ("RECTANGLE", "ELLIPSE") else light.size) * basis.col[1].length
        area = sx * sy
        if light.shape in ("DISK", "ELLIPSE"):
            # Same power and aspect: a rectangle of the ellipse's area.
            area = math.pi * sx * sy / 4
            k = math.sqrt(math.pi) / 2
            report.warn(where, f"{light.shape.lower()} area light approximated by a rectangle of equal area "
                        f"({sx * k:.4g} x {sy * k:.4g})")
            sx, sy = sx * k, sy * k
        if area <= 0:
            report.warn(where, "zero-size area light dropped")
            return []
        if getattr(light, "normalize", True):
            radiance = [p / (math.pi * area) for p in power]
        else:
            radiance = [p / math.pi for p in power]  # power per unit area
        if light.spread < math.pi - 1e-4:
            report.warn(where, f"spread {math.degrees(light.spread):.4g} deg ignored: a Lambertian emitter (180 deg)")
        if getattr(light.cycles, "is_portal", False):
            report.warn(where, "portal dropped")
            return []
        # Our arealight is an opaque one-sided rectangle with a black back:
        # it shows to the camera and hides what lies behind it from other
        # points (the sky, most visibly). Cycles' lights block nothing.
        hidden = " (and hides it from the camera)" if getattr(obj, "visible_camera", False) is False else ""
        report.warn(where, "ours is an opaque rectangle, emitting in front, black behind, visible to every ray; "
                    f"Cycles' area light blocks nothing{hidden}")
        # Half edges along the light's local X and Y. Blender emits towards
        # local -Z; with the mirroring axis change, to_ours(X) x to_ours(Y)
        # = -to_ours(X x Y) = to_ours(-Z): u x v already faces the emitting side.
        u = basis.col[0].normalized() * (sx / 2)
        v = basis.col[1].normalized() * (sy / 2)
        return [{"type": "arealight", "position": rounded(to_ours(position)), "u": rounded(to_ours(u)),
                 "v": rounded(to_ours(v)), "intensity": rounded(radiance)}]

    if light.type == "SUN":
        # No directional light in our renderer: a point light far away along
        # the sun's direction, bright enough to give irradiance S at the scene
        # centre. Over the scene the irradiance then varies by up to
        # ((D + R)/D)^2 - 1 = 0.2% with D = 1000 R.
        distance = 1000.0 * max(scene_radius, 1.0)
        towards_sun = basis.col[2].normalized()  # sun light travels along local -Z
        place = scene_centre + towards_sun * distance
        report.warn(where, f"sun approximated by a point light {distance:.4g} m away (irradiance within 0.2% "
                    f"over the scene); its {math.degrees(light.angle):.3g} deg angle (soft shadows) dropped")
        return [{"type": "pointlight", "position": rounded(to_ours(place), 9),
                 "intensity": rounded([p * distance * distance for p in power], 9)}]

    report.warn(where, f"light type {light.type} not supported; dropped")
    return []


def export_world(scene, report):
    """A uniform world colour x strength -> backgroundcolor."""
    world = scene.world
    if world is None:
        return [0.0, 0.0, 0.0]
    where = f"world {world.name!r}"
    if not world.use_nodes or world.node_tree is None:
        return rounded(list(world.color))
    tree = world.node_tree
    outputs = [n for n in tree.nodes if n.type == "OUTPUT_WORLD" and n.is_active_output] or \
              [n for n in tree.nodes if n.type == "OUTPUT_WORLD"]
    if not outputs or not outputs[0].inputs["Surface"].is_linked:
        return [0.0, 0.0, 0.0]
    if outputs[0].inputs["Volume"].is_linked:
        report.warn(where, "world volume ignored")
    node = outputs[0].inputs["Surface"].links[0].from_node
    if node.type != "BACKGROUND":
        report.warn(where, f"world shader {node.bl_idname} not a Background node: black background")
        return [0.0, 0.0, 0.0]
    color_in, strength_in = node.inputs["Color"], node.inputs["Strength"]
    color = list(color_in.default_value)[:3]
    strength = strength_in.default_value
    if color_in.is_linked:
        report.warn(where, f"world colour is a node tree ({color_in.links[0].from_node.bl_idname}); replaced by "
                    f"the uniform colour {rounded(color, 3)} of the unlinked socket")
    if strength_in.is_linked:
        report.warn(where, "world strength is a node tree; its socket value used")
    return rounded([c * strength for c in color])
