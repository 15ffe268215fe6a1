#!/usr/bin/env python3
"""Blender -> our renderer round trip, against Cycles (issue 10).

Each scene of scenes.SCENES is built with bpy, saved as a .blend, exported
with tools/blender/export.py (the command a user runs), rendered by us
(pathtracing, PFM) and twice by Cycles (CPU, path tracing, no denoising,
same bounce limit, 1-pixel box filter, seeds 1 and 2). It passes when

  * every channel's image mean is within --max-mean-err (2%) of Cycles', and
  * the 8x8-block relMSE against Cycles seed 1 is at most
    K x (8x8-block relMSE of Cycles seed 2 against seed 1) + FLOOR:
    the two Cycles renders measure how far two unbiased renders at this spp
    lie apart; K (default 3) lets our noise be up to 2K - 1 = 5 times
    Cycles' variance before a bias must be suspected.

    build/blender-venv/bin/python tests/blender/roundtrip.py --build build
Exit status 0 when every scene passes, apart from those in
KNOWN_RENDERER_BUGS (failures of our renderer, reported but not counted). Images (ours | Cycles) are left in
BUILD/blender-test/NAME/.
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

EXPECTED_WARNINGS = (  # what these scenes cannot avoid; anything else fails the test
    "Cycles' area light blocks nothing",
    "sRGB decoded and stored linear",
)
NICE = []  # the commands as run; prefix e.g. ["nice", "-n", "19"] on a shared machine
# Scenes that fail because of our renderer, not the exporter: reported, not
# counted as failures. Remove an entry once the renderer is fixed.
# Scenes our renderer is known to get wrong, with the reason; empty since the
# opacity pass-through double counting it found was fixed.
KNOWN_RENDERER_BUGS = {}


def export(blend, json_path):
    cmd = NICE + [sys.executable, os.path.join(ROOT, "tools", "blender", "export.py"), blend, json_path]
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        raise RuntimeError(f"export failed ({r.returncode}):\n{r.stderr}")
    warnings = [ln for ln in r.stderr.splitlines() if ln.startswith("export: warning:")]
    unexpected = [w for w in warnings if not any(e in w for e in EXPECTED_WARNINGS)]
    return warnings, unexpected


def render_ours(binary, json_path, spp, seed, threads, out):
    cmd = NICE + [binary, json_path, str(spp), out, "--threads", str(threads), "--seed", str(seed), "--quiet"]
    t0 = time.perf_counter()
    r = subprocess.run(cmd, capture_output=True, text=True)
    seconds = time.perf_counter() - t0
    if r.returncode != 0:
        raise RuntimeError(f"raytracer failed: {r.stderr}")
    # The loader's warnings are worth seeing (they are not expected here).
    return scenes.read_pfm(out), seconds, r.stderr.strip()


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--build", default="build", help="build folder: BUILD/raytracer is run, images go below it")
    ap.add_argument("--raytracer", help="another binary to run (default BUILD/raytracer)")
    ap.add_argument("--spp", type=int, default=512, help="samples per pixel, ours and Cycles' (default 512)")
    ap.add_argument("--res", type=int, default=64, help="image height in pixels (default 64)")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--max-mean-err", type=float, default=0.02)
    ap.add_argument("--k", type=float, default=3.0)
    ap.add_argument("--floor", type=float, default=2e-5)
    ap.add_argument("--only", nargs="*", help="scene names (default: all)")
    ap.add_argument("--json", help="write the figures here")
    args = ap.parse_args()

    build = args.build if os.path.isabs(args.build) else os.path.join(ROOT, args.build)
    binary = os.path.abspath(args.raytracer or os.path.join(build, "raytracer"))
    outroot = os.path.join(build, "blender-test")
    names = args.only or list(scenes.SCENES)
    results, failed = [], []
    print(f"{'scene':16} {'mean ours':>24} {'mean Cycles':>24} {'mean err':>8} {'relMSE8':>9} "
          f"{'bound':>9} {'ours s':>7} {'Cyc s':>7}  result")
    for name in names:
        folder = os.path.join(outroot, name)
        os.makedirs(folder, exist_ok=True)
        build = scenes.SCENES[name]
        nb = build(args.res, folder) if name == "textured_plane" else build(args.res)
        blend = os.path.join(folder, name + ".blend")
        with scenes.quiet_stdout():
            bpy.ops.wm.save_as_mainfile(filepath=blend, check_existing=False)
        json_path = os.path.join(folder, name + ".json")
        warnings, unexpected = export(blend, json_path)
        with open(json_path) as f:
            assert json.load(f)["nbounces"] == nb

        c1, t_c = scenes.render_cycles(os.path.join(folder, "cycles_seed1.exr"), args.spp, 1, args.threads)
        c2, _ = scenes.render_cycles(os.path.join(folder, "cycles_seed2.exr"), args.spp, 2, args.threads)
        ours, t_o, log = render_ours(binary, json_path, args.spp, 1, args.threads, os.path.join(folder, "ours.pfm"))
        if ours.shape != c1.shape:
            raise RuntimeError(f"{name}: our image is {ours.shape}, Cycles' {c1.shape}")

        m_o, m_c = ours.mean(axis=(0, 1)), c1.mean(axis=(0, 1))
        mean_err = np.abs(m_o - m_c) / np.maximum(m_c, 1e-6)
        noise = scenes.relmse(c2, c1, 8)
        err = scenes.relmse(ours, c1, 8)
        bound = args.k * noise + args.floor
        ok = bool(mean_err.max() <= args.max_mean_err and err <= bound and not unexpected)
        known = KNOWN_RENDERER_BUGS.get(name)
        verdict = ("ok" if not known else "ok, but listed as a known renderer bug: remove it") if ok else \
                  ("known renderer bug" if known else "FAIL")
        side = np.concatenate([ours, np.ones((ours.shape[0], 2, 3)), c1], axis=1)
        scenes.to_png(side, os.path.join(folder, "ours_vs_cycles.png"))
        fmt = lambda v: "(" + ",".join(f"{x:.4f}" for x in v) + ")"
        print(f"{name:16} {fmt(m_o):>24} {fmt(m_c):>24} {100 * mean_err.max():7.2f}% {err:9.2e} {bound:9.2e} "
              f"{t_o:7.1f} {t_c:7.1f}  {verdict}", flush=True)
        if known and not ok:
            print(f"    {known}")
        for w in unexpected:
            print(f"    unexpected {w}")
        if log:
            print("    raytracer: " + log.replace("\n", "\n    raytracer: "))
        results.append(dict(scene=name, width=ours.shape[1], height=ours.shape[0], spp=args.spp, threads=args.threads,
                            mean_ours=m_o.tolist(), mean_cycles=m_c.tolist(), mean_err=mean_err.tolist(),
                            relmse8=err, relmse8_cycles_seeds=noise, bound=bound, seconds_ours=t_o,
                            seconds_cycles=t_c, warnings=warnings, ok=ok, known_renderer_bug=known))
        if not ok and not known:
            failed.append(name)
    if args.json:
        with open(args.json, "w") as f:
            json.dump(results, f, indent=2)
    known = [r["scene"] for r in results if r["known_renderer_bug"] and not r["ok"]]
    agree = sum(r["ok"] for r in results)
    print(f"{agree}/{len(names)} scenes agree with Cycles"
          + (f"; known renderer bugs: {' '.join(known)}" if known else "")
          + (f"; failed: {' '.join(failed)}" if failed else ""))
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
