#!/usr/bin/env python3
"""Blender scene -> raytracer scene (JSON + OBJ/MTL + textures).

Command line (any Python with the `bpy` module, e.g. `pip install bpy==4.5.3`,
or Blender itself):

    python3 tools/blender/export.py scene.blend out/scene.json
    blender -b scene.blend --python tools/blender/export.py -- out/scene.json

Then `build/raytracer out/scene.json 256 out/scene.png`. Every setting that
could not be mapped exactly is printed on stderr, one line each. Exit status
0 on success, 1 when the export is refused, 2 on a bad command line.

As an add-on this file delegates to the package beside it
(raytracer_export/), which is the add-on proper: File > Export > Raytracer
scene (.json). See docs/blender.md.
"""

import os
import sys

sys.path.insert(0, os.path.dirname(os.path.realpath(__file__)))

from raytracer_export import bl_info, register, unregister  # noqa: E402,F401  (add-on entry points)


def main(argv):
    import bpy
    from raytracer_export.convert import ExportError
    from raytracer_export.scene import export_scene

    if "--" in argv:  # blender -b file.blend --python export.py -- out.json
        args = argv[argv.index("--") + 1:]
        blend = None
    else:
        args = argv[1:]
        blend = args.pop(0) if len(args) == 2 else None
    if len(args) != 1 or args[0] in ("-h", "--help") or (blend and not blend.endswith(".blend")):
        print(__doc__.strip(), file=sys.stderr)
        return 2
    if blend:
        if not os.path.isfile(blend):
            print(f"export: {blend}: no such file", file=sys.stderr)
            return 1
        bpy.ops.wm.open_mainfile(filepath=os.path.abspath(blend))
    try:
        report = export_scene(bpy.context, args[0])
    except (ExportError, ValueError, OSError) as e:
        print(f"export: error: {e}", file=sys.stderr)
        return 1
    for line in report.warnings:
        print(f"export: warning: {line}", file=sys.stderr)
    for line in report.infos:
        print(f"export: {line}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
