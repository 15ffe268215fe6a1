#!/usr/bin/env python3
"""Ours against Cycles (CPU) at equal samples per pixel (issue 10, item 3).

For each scene (the round-trip scenes and a room lit by many small
emitters), both renderers render at --spp on the same --threads, timed
wall-clock (the fastest of --repeat runs) (ours: the whole process, loading and BVH included; Cycles: the
whole bpy.ops.render.render call, scene sync included), and each image's
relMSE (imgdiff.py's formula, per pixel) is taken against that renderer's
own converged render at --ref-spp (the round trip shows the two converge to
the same image; here only the noise is measured). For an unbiased
estimator relMSE x time is constant, so

    time to equal error, Cycles / ours = (t_Cycles x relMSE_Cycles) / (t_ours x relMSE_ours)

is > 1 when we reach a given error sooner. The reference's own noise
(--ref-spp / --spp times smaller) is subtracted from both relMSEs.

    build/blender-venv/bin/python tests/blender/bench_cycles.py --build build --spp 64 --threads 2
"""

import argparse
import json
import os
import subprocess
import sys
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", ".."))
sys.path.insert(0, HERE)

import bpy  # noqa: E402
import scenes  # noqa: E402

NICE = []  # the commands as run; prefix e.g. ["nice", "-n", "19"] on a shared machine


def ours(binary, json_path, spp, seed, threads, out):
    cmd = NICE + [binary, json_path, str(spp), out, "--threads", str(threads), "--seed", str(seed), "--quiet"]
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True)
    return scenes.read_pfm(out), time.perf_counter() - t0


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--build", default="build", help="build folder: BUILD/raytracer is run, images go below it")
    ap.add_argument("--raytracer", help="another binary to run (default BUILD/raytracer)")
    ap.add_argument("--spp", type=int, default=128)
    ap.add_argument("--ref-spp", type=int, default=2048)
    ap.add_argument("--repeat", type=int, default=3, help="timed runs per renderer; the fastest counts")
    ap.add_argument("--res", type=int, default=96)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--only", nargs="*")
    ap.add_argument("--json")
    args = ap.parse_args()

    build = args.build if os.path.isabs(args.build) else os.path.join(ROOT, args.build)
    binary = os.path.abspath(args.raytracer or os.path.join(build, "raytracer"))
    outroot = os.path.join(build, "blender-bench")
    # The round-trip scenes of issue 10 and the many-emitter room (the extra
    # round-trip scenes, mixed_nodes and transparent_veil, stay out).
    bench = ["cornell", "point_diffuse", "area_diffuse", "glass_sphere", "rough_metal", "textured_plane",
             "depth_of_field"]
    table = {name: scenes.SCENES[name] for name in bench}
    table["many_lights_room"] = scenes.many_lights_room
    names = args.only or list(table)
    rows = []
    print(f"{args.res} px high, {args.spp} spp against {args.ref_spp} spp references, {args.threads} threads")
    print("s: wall seconds at --spp; 1spp: at 1 spp (fixed cost); ratio: Cycles' time to equal error / ours (> 1: we are\n"
          "faster), wall / sampling only (minus the 1-spp time); conv: 8x8 relMSE of our reference against Cycles'")
    print(f"{'scene':16} {'ours s':>7} {'1spp':>5} {'relMSE':>9} {'Cycles s':>8} {'1spp':>5} {'relMSE':>9} {'ratio':>6} {'samp.':>6}   conv")
    for name in names:
        folder = os.path.join(outroot, name)
        os.makedirs(folder, exist_ok=True)
        with scenes.quiet_stdout():
            table[name](args.res, folder) if name == "textured_plane" else table[name](args.res)
            blend = os.path.join(folder, name + ".blend")
            bpy.ops.wm.save_as_mainfile(filepath=blend, check_existing=False)
        json_path = os.path.join(folder, name + ".json")
        subprocess.run(NICE + [sys.executable, os.path.join(ROOT, "tools", "blender", "export.py"), blend, json_path],
                       check=True, capture_output=True)
        ref_o, _ = ours(binary, json_path, args.ref_spp, 7, args.threads, os.path.join(folder, "ours_ref.pfm"))
        ref_c, _ = scenes.render_cycles(os.path.join(folder, "cycles_ref.exr"), args.ref_spp, 7, args.threads)
        # The machine is shared: the fastest of --repeat runs, alternating.
        # A 1-spp render gives each renderer's fixed cost (start-up, loading,
        # BVH; Cycles' scene sync), so the sampling alone can be compared too.
        t_o = t_c = t_o1 = t_c1 = float("inf")
        for _ in range(args.repeat):
            img_o, t = ours(binary, json_path, args.spp, 1, args.threads, os.path.join(folder, "ours.pfm"))
            t_o = min(t_o, t)
            img_c, t = scenes.render_cycles(os.path.join(folder, "cycles.exr"), args.spp, 1, args.threads)
            t_c = min(t_c, t)
            t_o1 = min(t_o1, ours(binary, json_path, 1, 1, args.threads, os.path.join(folder, "ours1.pfm"))[1])
            t_c1 = min(t_c1, scenes.render_cycles(os.path.join(folder, "cycles1.exr"), 1, 1, args.threads)[1])
        # E|X - R|^2 = var(X) + var(R) with var(R) = var(X) spp/ref_spp: remove the reference's part.
        keep = 1.0 / (1.0 + args.spp / args.ref_spp)
        e_o = scenes.relmse(img_o, ref_o) * keep
        e_c = scenes.relmse(img_c, ref_c) * keep
        ratio = (t_c * e_c) / (t_o * e_o)
        # Sampling time only: the 1-spp time is mostly fixed cost.
        s_o, s_c = max(t_o - t_o1, 1e-3), max(t_c - t_c1, 1e-3)
        ratio_sampling = (s_c * e_c) / (s_o * e_o)
        bias = scenes.relmse(ref_o, ref_c, 8)
        print(f"{name:16} {t_o:7.2f} {t_o1:5.2f} {e_o:9.3e} {t_c:8.2f} {t_c1:5.2f} {e_c:9.3e} {ratio:6.2f} {ratio_sampling:6.2f}"
              f"   {bias:.1e}", flush=True)
        side = np.concatenate([img_o, np.ones((img_o.shape[0], 2, 3)), img_c], axis=1)
        scenes.to_png(side, os.path.join(folder, "ours_vs_cycles.png"))
        rows.append(dict(scene=name, width=img_o.shape[1], height=img_o.shape[0], spp=args.spp, ref_spp=args.ref_spp,
                         threads=args.threads, seconds_ours=t_o, seconds_ours_1spp=t_o1, relmse_ours=e_o,
                         seconds_cycles=t_c, seconds_cycles_1spp=t_c1, relmse_cycles=e_c,
                         time_to_equal_error_ratio=ratio, sampling_time_to_equal_error_ratio=ratio_sampling,
                         converged_relmse8=bias))
    if args.json:
        os.makedirs(os.path.dirname(os.path.abspath(args.json)), exist_ok=True)
        with open(args.json, "w") as f:
            json.dump(rows, f, indent=2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
