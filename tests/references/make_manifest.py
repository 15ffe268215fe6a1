#!/usr/bin/env python3
"""Scores Mitsuba's own low-spp renders against a reference and writes the
scene's entry (scores and pass thresholds) into pathtracing/manifest.json,
the way ../shared/references/README.md made the first eight:

    python3 make_manifest.py --work DIR --spp N [--seed 1000] SCENE...

DIR holds SCENE_{independent,stratified}_{64,256}_s{1,2,3,4}.pfm (written by
make_references.sh); the reference is pathtracing/SCENE.pfm.

Metrics (TEST = the low-spp render, REF = the reference):
  relMSE         mean over pixels and channels of (a-b)^2 / (b^2 + 0.01)
  block-8 relMSE the same after 8x8 box averaging of both images
  mean err       max over channels of |mean(test) / mean(ref) - 1|
Thresholds per spp, each rounded up to two significant figures:
  relmse_max        = 2 x Mitsuba's mean relMSE
  relmse_block8_max = 2 x Mitsuba's mean block-8 relMSE + 1e-4
  mean_ratio_err_max = max(0.01, 5 x Mitsuba's largest mean err)
Needs numpy; not run by the tests.
"""

import argparse
import json
import math
import os
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
PT = os.path.join(HERE, "pathtracing")
SEEDS = (1, 2, 3, 4)

# One PFM reader for this script and make bench-pt (numpy arrays, top row first).
sys.path.insert(0, os.path.join(HERE, "..", "bench"))
from bench_pt import read_pfm  # noqa: E402


def relmse(a, b):
    return float(np.mean((a - b) ** 2 / (b * b + 1e-2)))


def block(img, n):
    h, w, c = img.shape
    return img.reshape(h // n, n, w // n, n, c).mean(axis=(1, 3))


def mean_err(a, b):
    return float(np.max(np.abs(a.reshape(-1, 3).mean(0) / b.reshape(-1, 3).mean(0) - 1)))


def ceil2(x):
    """Round up to two significant figures (0.009333 -> 0.0094)."""
    if x <= 0:
        return 0.0
    e = math.floor(math.log10(x)) - 1
    return float(f"{math.ceil(x / 10 ** e - 1e-9) * 10 ** e:.2g}")


def summary(values):
    return [min(values), sum(values) / len(values), max(values)]


def sphere_pixel_mask(scene):
    """Pixels whose four corner rays all hit the scene's first sphere (for the
    furnace: those pixels see nothing but the sphere)."""
    cam = scene["camera"]
    s = scene["scene"]["shapes"][0]
    w, h = cam["width"], cam["height"]
    pos, tgt, up = (np.array(cam[k], dtype=float) for k in ("position", "lookAt", "upVector"))
    fwd = (tgt - pos) / np.linalg.norm(tgt - pos)
    right = np.cross(up, fwd)
    right /= np.linalg.norm(right)
    up2 = np.cross(fwd, right)
    t = math.tan(math.radians(cam["fov"]) / 2)
    c, r = np.array(s["center"], dtype=float), float(s["radius"])

    def hits(px, py):
        x = (2 * px / w - 1) * t * w / h
        y = (1 - 2 * py / h) * t
        d = fwd + x[..., None] * right + y[..., None] * up2
        d /= np.linalg.norm(d, axis=-1, keepdims=True)
        oc = pos - c
        bq = np.einsum("...i,i->...", d, oc)
        return bq * bq - (oc @ oc - r * r) > 0

    ys, xs = np.mgrid[0:h, 0:w].astype(float)
    return hits(xs, ys) & hits(xs + 1, ys) & hits(xs, ys + 1) & hits(xs + 1, ys + 1)


def entry(name, work, spp, seed):
    ref = read_pfm(os.path.join(PT, name + ".pfm"))
    e = {"scene": name + ".json", "reference": name + ".pfm", "spp": spp, "seed": seed,
         "variant": "llvm_ad_rgb"}
    for n in (64, 256):
        scores = {"relmse": [], "relmse_block8": [], "mean_ratio_err": []}
        for s in SEEDS:
            img = read_pfm(os.path.join(work, f"{name}_independent_{n}_s{s}.pfm"))
            scores["relmse"].append(relmse(img, ref))
            scores["relmse_block8"].append(relmse(block(img, 8), block(ref, 8)))
            scores["mean_ratio_err"].append(mean_err(img, ref))
        m = {k: summary(v) for k, v in scores.items()}
        e[f"mitsuba_{n}spp"] = m
        e[f"thresholds_{n}spp"] = {
            "relmse_max": ceil2(2 * m["relmse"][1]),
            "relmse_block8_max": ceil2(2 * m["relmse_block8"][1] + 1e-4),
            "mean_ratio_err_max": max(0.01, ceil2(5 * m["mean_ratio_err"][2])),
        }
    for n in (64, 256):
        vals = [relmse(read_pfm(os.path.join(work, f"{name}_stratified_{n}_s{s}.pfm")), ref) for s in SEEDS]
        e[f"mitsuba_stratified_{n}spp_relmse_mean"] = sum(vals) / len(vals)
    with open(os.path.join(PT, name + ".json")) as f:
        scene = json.load(f)
    if name.endswith("furnace") and scene["scene"]["shapes"][0]["type"] == "sphere":
        mask = sphere_pixel_mask(scene)
        e["sphere_pixels"] = int(mask.sum())
        e["sphere_mean"] = [float(ref[..., c][mask].mean()) for c in range(3)]
    return e


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--work", required=True)
    ap.add_argument("--spp", type=int, required=True, help="the reference's spp")
    ap.add_argument("--seed", type=int, default=1000, help="the reference's seed")
    ap.add_argument("scenes", nargs="+")
    a = ap.parse_args()
    path = os.path.join(PT, "manifest.json")
    with open(path) as f:
        manifest = json.load(f)
    for name in a.scenes:
        manifest["scenes"][name] = entry(name, a.work, a.spp, a.seed)
        t = manifest["scenes"][name]
        print(f"{name}: 256 spp thresholds {t['thresholds_256spp']}, 64 spp {t['thresholds_64spp']}"
              + (f", sphere mean {t['sphere_mean']}" if "sphere_mean" in t else ""))
    with open(path + ".tmp", "w") as f:
        json.dump(manifest, f, indent=1)
        f.write("\n")
    os.replace(path + ".tmp", path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
