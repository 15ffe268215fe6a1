"""The whole export: Blender scene -> SCENE.json + SCENE.obj + SCENE.mtl (+ textures)."""

import json
import os
from contextlib import contextmanager

import numpy as np

from .camera import export_camera
from .convert import Report
from .lights import export_light, export_world
from .materials import MaterialExporter
from .meshes import GEOMETRY_TYPES, ObjWriter


@contextmanager
def render_settings(scene, view_layer):
    """Evaluate what the render would: objects and modifiers shown when they
    render, subdivision at render levels. The viewport state is restored."""
    saved = []
    try:
        for coll in [scene.collection] + list(scene.collection.children_recursive):
            if coll.hide_viewport != coll.hide_render:
                saved.append((coll, "hide_viewport", coll.hide_viewport))
                coll.hide_viewport = coll.hide_render
        for obj in scene.objects:
            if obj.hide_viewport != obj.hide_render:
                saved.append((obj, "hide_viewport", obj.hide_viewport))
                obj.hide_viewport = obj.hide_render
            try:
                if obj.hide_get(view_layer=view_layer) and not obj.hide_render:
                    saved.append((obj, "hide_set", True))
                    obj.hide_set(False, view_layer=view_layer)
            except RuntimeError:
                pass  # not in this view layer
            for mod in obj.modifiers:
                if mod.show_viewport != mod.show_render:
                    saved.append((mod, "show_viewport", mod.show_viewport))
                    mod.show_viewport = mod.show_render
                if mod.type in ("SUBSURF", "MULTIRES") and mod.levels != mod.render_levels:
                    saved.append((mod, "levels", mod.levels))
                    mod.levels = mod.render_levels
        view_layer.update()
        yield
    finally:
        for thing, attr, value in reversed(saved):
            if attr == "hide_set":
                thing.hide_set(value, view_layer=view_layer)
            else:
                setattr(thing, attr, value)
        view_layer.update()


def render_settings_json(scene, report):
    out = {"rendermode": "pathtracing"}
    if scene.render.engine != "CYCLES":
        report.warn("render", f"engine {scene.render.engine}: settings read from Cycles' panel")
    c = scene.cycles
    # Cycles' max_bounces counts the bounces after the first hit (0 = direct
    # light only); our nbounces counts the camera ray's hit too (1 = direct light).
    out["nbounces"] = int(c.max_bounces) + 1
    lower = {k: getattr(c, k) for k in ("diffuse_bounces", "glossy_bounces", "transmission_bounces")
             if getattr(c, k) < c.max_bounces}
    if lower:
        report.warn("render", "per-type bounce limits " + ", ".join(f"{k} {v}" for k, v in lower.items()) +
                    f" ignored: one limit, nbounces {out['nbounces']} (Cycles total {c.max_bounces} + 1)")
    if c.transparent_max_bounces < c.max_bounces:
        report.warn("render", f"transparent bounces ({c.transparent_max_bounces}) count against nbounces here")
    if c.sample_clamp_direct > 0 or c.sample_clamp_indirect > 0:
        report.warn("render", f"sample clamping (direct {c.sample_clamp_direct:g}, indirect {c.sample_clamp_indirect:g}) "
                    "not done: our estimate is unbiased (Cycles' clamped one is darker on bright paths)")
    if c.blur_glossy > 0:
        report.warn("render", f"filter glossy {c.blur_glossy:g} not done (unbiased)")
    if not (c.caustics_reflective and c.caustics_refractive):
        report.warn("render", "caustics are always on here")
    if c.light_sampling_threshold > 0:
        report.warn("render", f"light threshold {c.light_sampling_threshold:g} not used (every light is sampled)")
    if c.pixel_filter_type != "BOX" or abs(c.filter_width - 1) > 1e-6:
        report.warn("render", f"pixel filter {c.pixel_filter_type} {c.filter_width:g} px rendered as a 1-pixel box")
    if scene.render.use_motion_blur:
        report.warn("render", "motion blur ignored")
    report.info(f"Cycles was set to {c.samples} samples: pass a sample count on our command line")
    return out


def export_scene(context, json_path, report=None):
    """Writes json_path and, beside it, STEM.obj, STEM.mtl and the textures.
    Returns the Report (warnings: what could not be mapped exactly)."""
    report = report or Report()
    scene = context.scene
    view_layer = context.view_layer
    folder = os.path.dirname(os.path.abspath(json_path))
    os.makedirs(folder, exist_ok=True)
    stem = os.path.splitext(os.path.basename(json_path))[0]

    doc = render_settings_json(scene, report)
    doc["camera"] = export_camera(scene, report)
    materials = MaterialExporter(folder, report)
    writer = ObjWriter(folder, stem, materials, report)
    lights = []
    try:
        with render_settings(scene, view_layer):
            depsgraph = context.evaluated_depsgraph_get()
            for inst in depsgraph.object_instances:
                obj = inst.object
                original = obj.original
                if original.hide_render or (inst.is_instance and inst.parent and inst.parent.original.hide_render):
                    continue
                where = f"object {original.name!r}"
                if obj.type in GEOMETRY_TYPES:
                    if getattr(original, "is_shadow_catcher", False) or getattr(original, "is_holdout", False):
                        report.warn(where, "shadow catcher / holdout exported as a plain object")
                    for flag in ("visible_camera", "visible_diffuse", "visible_glossy", "visible_transmission",
                                 "visible_shadow"):
                        if getattr(original, flag, True) is False:
                            report.warn(where, f"ray visibility {flag} off ignored: visible to every ray")
                    mesh = obj.to_mesh(preserve_all_data_layers=False, depsgraph=depsgraph)
                    if mesh is not None:
                        writer.add(original, inst.matrix_world.copy(), mesh)
                        obj.to_mesh_clear()
                elif obj.type == "LIGHT":
                    lights.append((original, inst.matrix_world.copy()))
                elif obj.type in ("CURVES", "POINTCLOUD", "VOLUME", "GREASEPENCIL", "GPENCIL"):
                    report.warn(where, f"{obj.type.lower()} object not supported; dropped")
    finally:
        writer.close()

    lo, hi = writer.bounds
    if writer.triangles:
        centre = (lo + hi) / 2
        radius = float(np.linalg.norm(hi - lo) / 2)
    else:
        centre, radius = np.zeros(3), 1.0
    from mathutils import Vector
    centre_blender = Vector((centre[0], centre[2], centre[1]))  # ours -> Blender (the swap is its own inverse)
    light_list = []
    for obj, matrix in lights:
        light_list += export_light(obj, matrix, report, radius, centre_blender)
    doc["scene"] = {
        "backgroundcolor": export_world(scene, report),
        "lightsources": light_list,
        "shapes": [{"type": "mesh", "filename": writer.obj_name}] if writer.triangles else [],
    }
    if not writer.triangles:
        report.warn("scene", "no geometry to export")
    with open(json_path, "w", encoding="utf-8") as f:
        json.dump(doc, f, indent=2)
        f.write("\n")
    report.info(f"wrote {json_path}: {writer.triangles} triangles, {len(writer.mtl_entries)} materials, "
                f"{len(light_list)} lights, {len(materials.textures)} textures")
    return report

