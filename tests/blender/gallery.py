#!/usr/bin/env python3
"""Renders scenes.gallery() with Cycles and, exported, with us; writes
docs/images/blender_gallery.png (ours left, Cycles right, x --exposure, sRGB, clamped).

    build/blender-venv/bin/python tests/blender/gallery.py --build build --res 160 --spp 1024
"""

import argparse
import os
import subprocess
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", ".."))
sys.path.insert(0, HERE)

import bpy  # noqa: E402
import scenes  # noqa: E402


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--build", default="build")
    ap.add_argument("--raytracer")
    ap.add_argument("--res", type=int, default=160)
    ap.add_argument("--spp", type=int, default=1024)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--exposure", type=float, default=2.0, help="display scale of both images (default 2)")
    ap.add_argument("--out", default=os.path.join(ROOT, "docs", "images", "blender_gallery.png"))
    args = ap.parse_args()
    build = args.build if os.path.isabs(args.build) else os.path.join(ROOT, args.build)
    binary = args.raytracer or os.path.join(build, "raytracer")
    folder = os.path.join(build, "blender-gallery")
    os.makedirs(folder, exist_ok=True)
    with scenes.quiet_stdout():
        scenes.gallery(args.res, folder)
        blend = os.path.join(folder, "gallery.blend")
        bpy.ops.wm.save_as_mainfile(filepath=blend, check_existing=False)
    json_path = os.path.join(folder, "gallery.json")
    subprocess.run([sys.executable, os.path.join(ROOT, "tools", "blender", "export.py"), blend,
                    json_path], check=True)
    cyc, t_c = scenes.render_cycles(os.path.join(folder, "cycles.exr"), args.spp, 1, args.threads)
    subprocess.run([binary, json_path, str(args.spp), os.path.join(folder, "ours.pfm"),
                    "--threads", str(args.threads), "--quiet"], check=True)
    ours = scenes.read_pfm(os.path.join(folder, "ours.pfm"))
    print(f"means ours {ours.mean(axis=(0, 1)).round(4)} Cycles {cyc.mean(axis=(0, 1)).round(4)}; "
          f"8x8 relMSE {scenes.relmse(ours, cyc, 8):.2e}")
    gap = np.ones((ours.shape[0], 4, 3))
    scenes.to_png(np.concatenate([ours * args.exposure, gap, cyc * args.exposure], axis=1), args.out)
    print(args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
