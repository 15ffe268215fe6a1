"""Blender add-on: File > Export > Raytracer scene (.json).

Install: zip this folder (raytracer_export/) and pick the zip in
Edit > Preferences > Add-ons > Install from Disk, or run
tools/blender/export.py from the command line (docs/blender.md).
"""

bl_info = {
    "name": "Raytracer scene exporter",
    "author": "raytracer project",
    "version": (1, 0, 0),
    "blender": (4, 2, 0),
    "location": "File > Export > Raytracer scene (.json)",
    "description": "Export the scene (camera, lights, world, meshes as OBJ/MTL) for the raytracer's path tracer",
    "category": "Import-Export",
}

if "bpy" in locals():  # Blender's "Reload Scripts"
    import importlib
    from . import convert, camera, lights, materials, meshes, scene  # noqa: F401
    for _m in (convert, camera, lights, materials, meshes, scene):
        importlib.reload(_m)

import bpy
from bpy.props import StringProperty
from bpy_extras.io_utils import ExportHelper

from .convert import ExportError
from .scene import export_scene


class EXPORT_SCENE_OT_raytracer(bpy.types.Operator, ExportHelper):
    """Export to the raytracer's JSON scene, with the meshes as OBJ/MTL beside it"""
    bl_idname = "export_scene.raytracer"
    bl_label = "Export Raytracer scene"
    bl_options = {"PRESET"}
    filename_ext = ".json"
    filter_glob: StringProperty(default="*.json", options={"HIDDEN"})

    def execute(self, context):
        try:
            report = export_scene(context, self.filepath)
        except ExportError as e:
            self.report({"ERROR"}, str(e))
            return {"CANCELLED"}
        for line in report.warnings:
            self.report({"WARNING"}, line)
        for line in report.infos:
            self.report({"INFO"}, line)
        return {"FINISHED"}


def menu_func_export(self, context):
    self.layout.operator(EXPORT_SCENE_OT_raytracer.bl_idname, text="Raytracer scene (.json)")


def register():
    bpy.utils.register_class(EXPORT_SCENE_OT_raytracer)
    bpy.types.TOPBAR_MT_file_export.append(menu_func_export)


def unregister():
    bpy.types.TOPBAR_MT_file_export.remove(menu_func_export)
    bpy.utils.unregister_class(EXPORT_SCENE_OT_raytracer)
