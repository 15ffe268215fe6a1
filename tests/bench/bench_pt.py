#!/usr/bin/env python3
"""`make bench-pt`: the path tracer's speed and error against Mitsuba 3.

    python3 tests/bench/bench_pt.py [--build build] [--spp 64] [--threads N]
                                    [--scenes a,b] [--no-mitsuba]
                                    [--mitsuba-samplers independent,stratified,...]

For every scene of tests/references/pathtracing/manifest.json (the Mitsuba
references), at the same spp:

- our renderer once per sampler it offers (`--sampler X`, found in its
  --help; one run with its default sampler when it has no such option):
  render time (the `render` figure of --timings; the wall time of the
  whole process when the binary has no --timings) and relMSE against the
  reference;
- when `import mitsuba` works (and ../shared/tools/mitsuba/to_mitsuba.py is
  there to convert the scene), Mitsuba in this process with each sampler:
  one warm-up render first so its JIT kernels are compiled, then a timed
  render (scene loading excluded), same thread count;
- the ratio of time to equal error, (t x relMSE) Mitsuba / (t x relMSE) ours,
  for Mitsuba's independent sampler (the references' own) and its best one,
  against our best sampler; > 1 means we reach a given error sooner. For an
  unbiased renderer relMSE falls as 1/spp, so t x relMSE does not depend on
  spp. The geometric mean over scenes closes the table.

relMSE = mean over pixels and channels of (a-b)^2 / (b^2 + 0.01), b the
reference, as references/README.md defines it; it includes the reference's
own noise (about 1/128 of a 64 spp render's). Python 3 standard library
only; numpy is used when present, Mitsuba only when importable.
"""

import argparse
import array
import json
import math
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
REFERENCES = os.path.join(ROOT, "tests", "references", "pathtracing")
MITSUBA_TOOLS = os.path.join(ROOT, "..", "shared", "tools", "mitsuba")
LLVM = "/usr/lib/x86_64-linux-gnu/libLLVM-19.so"
# The eight scenes of ../shared/scenes/pathtracing (copied here; the others
# of the manifest are ours): issue 7's geometric-mean target is over these.
SHARED_SCENES = ("cornell_diffuse", "cornell_nbounces2", "cornell_specular", "roughness_sweep",
                 "pointlight_falloff", "emissive_mesh", "thinlens", "furnace")

try:
    import numpy as np
except ImportError:
    np = None


def read_pfm(path):
    """Linear RGB floats, top row first, as a flat list or a numpy array."""
    with open(path, "rb") as f:
        data = f.read()
    tokens, pos = [], 0
    while len(tokens) < 4:
        while data[pos:pos + 1].isspace():
            pos += 1
        start = pos
        while pos < len(data) and not data[pos:pos + 1].isspace():
            pos += 1
        tokens.append(data[start:pos].decode("ascii"))
    pos += 1
    if tokens[0] != "PF":
        raise ValueError(f"{path}: not an RGB PFM")
    w, h, scale = int(tokens[1]), int(tokens[2]), float(tokens[3])
    raw = data[pos:pos + 12 * w * h]
    if np is not None:
        img = np.frombuffer(raw, dtype="<f4" if scale < 0 else ">f4").astype(np.float64)
        return img.reshape(h, w, 3)[::-1]
    values = array.array("f", raw)
    if (scale < 0) != (sys.byteorder == "little"):
        values.byteswap()
    rows = [values[(h - 1 - y) * w * 3:(h - y) * w * 3] for y in range(h)]
    return [v for row in rows for v in row]


def relmse(test, ref):
    if np is not None:
        test = np.asarray(test, dtype=np.float64).reshape(ref.shape)
        return float(np.mean((test - ref) ** 2 / (ref * ref + 1e-2)))
    return sum((a - b) ** 2 / (b * b + 1e-2) for a, b in zip(test, ref)) / len(ref)


# --- our renderer ---------------------------------------------------------------

KNOWN_SAMPLERS = ("zsobol", "sobol", "pmj02bn", "halton", "stratified", "independent", "random",
                  "multijitter", "ldsampler", "orthogonal", "blue-noise", "bluenoise")


def our_samplers(raytracer):
    """The names `--sampler` accepts, from its --help paragraph and from the
    error a wrong name gets: [None] when there is no such option."""
    def run(args):
        try:
            r = subprocess.run([raytracer] + args, capture_output=True, text=True, timeout=30)
            return r.stdout + "\n" + r.stderr
        except (OSError, subprocess.SubprocessError):
            return ""
    lines = run(["--help"]).splitlines()
    for i, line in enumerate(lines):
        if not line.lstrip().startswith("--sampler"):
            continue
        paragraph = [line]
        for more in lines[i + 1:]:
            if more.lstrip().startswith("--"):
                break
            paragraph.append(more)
        # The error for a wrong name lists the right ones; the help text's
        # prose may use "independent" or "random" as plain words.
        for text in (run(["none.json", "1", "--sampler", "?"]), " ".join(paragraph)):
            listed = re.search(r"\b([a-z0-9_-]+(?:\|[a-z0-9_-]+)+)\b", text)
            if listed:
                return list(dict.fromkeys(listed.group(1).split("|")))
            found = [(m.start(), n) for n in KNOWN_SAMPLERS for m in [re.search(r"\b" + n + r"\b", text)] if m]
            if found:
                return [n for _, n in sorted(found)]
        return ["stratified"]
    return [None]


def run_ours(raytracer, scene, spp, sampler, threads, seed, out, timings):
    """Seconds of rendering: the `render` figure of --timings when the binary
    has it (loading and writing excluded, as for Mitsuba), else the wall time
    of the whole process."""
    cmd = [raytracer, scene, str(spp), out, "--quiet", "--seed", str(seed)] + (["--timings"] if timings else [])
    if threads:
        cmd += ["--threads", str(threads)]
    if sampler:
        cmd += ["--sampler", sampler]
    start = time.perf_counter()
    result = subprocess.run(cmd, capture_output=True, text=True)
    seconds = time.perf_counter() - start
    if result.returncode != 0:
        raise RuntimeError(" ".join(cmd) + ": " + (result.stderr.strip().splitlines() or ["failed"])[-1])
    rendering = re.search(r"\brender ([0-9.]+) ms", result.stderr)
    return float(rendering.group(1)) / 1000 if rendering else seconds


# --- Mitsuba ------------------------------------------------------------------

class Mitsuba:
    """Renders our scenes through ../shared/tools/mitsuba/to_mitsuba.py, imported
    as a module (its build() converts, its render() averages passes)."""

    def __init__(self, threads):
        if "DRJIT_LIBLLVM_PATH" not in os.environ and os.path.exists(LLVM):
            os.environ["DRJIT_LIBLLVM_PATH"] = LLVM
        import mitsuba as mi
        import drjit as dr
        sys.path.insert(0, os.path.abspath(MITSUBA_TOOLS))
        import to_mitsuba
        self.mi, self.tm = mi, to_mitsuba
        self.variant = to_mitsuba.pick_variant(mi, None)
        mi.set_log_level(mi.LogLevel.Warn)
        if threads:
            dr.set_thread_count(threads)
        self.threads = dr.thread_count()
        self.version = mi.__version__

    def time(self, scene_path, spp, sampler, seed, repeat=1):
        """(seconds of the fastest of `repeat` timed renders, image) after one
        warm-up render."""
        d, converter = self.tm.build(self.mi, scene_path)
        d["sensor"]["sampler"]["type"] = sampler
        d["sensor"]["sampler"]["sample_count"] = spp   # ldsampler warns about 1 otherwise
        try:
            scene = self.mi.load_dict(d)
        finally:  # the converter's rewritten OBJ files, read by now
            shutil.rmtree(converter.tmpdir, ignore_errors=True)
        self.tm.render(self.mi, scene, spp, seed + 1, progress=False)     # compiles the kernels
        best, img = float("inf"), None
        for _ in range(max(repeat, 1)):
            start = time.perf_counter()
            img = self.tm.render(self.mi, scene, spp, seed, progress=False)
            best = min(best, time.perf_counter() - start)
        return best, img


def load_mitsuba(threads, wanted):
    if not wanted:
        return None, "not asked for (--no-mitsuba)"
    if not os.path.exists(os.path.join(MITSUBA_TOOLS, "to_mitsuba.py")):
        return None, f"{os.path.normpath(MITSUBA_TOOLS)}/to_mitsuba.py not present"
    try:
        return Mitsuba(threads), None
    except Exception as e:  # ImportError, no usable variant, ...
        return None, f"not usable ({type(e).__name__}: {e})"


# --- the table ------------------------------------------------------------------

def geomean(values):
    values = [v for v in values if v > 0 and math.isfinite(v)]
    return math.exp(sum(math.log(v) for v in values) / len(values)) if values else float("nan")


def median(values):
    values = sorted(values)
    n = len(values)
    return (values[(n - 1) // 2] + values[n // 2]) / 2 if n else float("nan")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--build", default="build", help="build folder holding raytracer (default build)")
    ap.add_argument("--spp", type=int, default=64)
    ap.add_argument("--threads", type=int, default=0, help="threads for both renderers (default: all)")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--scenes", default="", help="comma-separated subset of the manifest's scenes")
    ap.add_argument("--samplers", default="", help="our samplers to run (default: all --help lists)")
    ap.add_argument("--mitsuba-samplers", default="independent,stratified,multijitter,ldsampler")
    ap.add_argument("--no-mitsuba", action="store_true")
    ap.add_argument("--repeat", type=int, default=3,
                    help="timed renders per renderer and sampler, same seed; the fastest counts (default 3: "
                         "on a shared machine one render's time moves by 10-20%%)")
    a = ap.parse_args()

    raytracer = os.path.join(a.build if os.path.isabs(a.build) else os.path.join(ROOT, a.build), "raytracer")
    if not os.access(raytracer, os.X_OK):
        print(f"bench-pt: {raytracer} not found; build first", file=sys.stderr)
        return 2
    with open(os.path.join(REFERENCES, "manifest.json")) as f:
        manifest = json.load(f)["scenes"]
    names = [n for n in manifest if os.path.exists(os.path.join(REFERENCES, manifest[n]["reference"]))]
    if a.scenes:
        wanted = a.scenes.split(",")
        unknown = [n for n in wanted if n not in manifest]
        if unknown:
            print(f"bench-pt: not in the manifest: {', '.join(unknown)} (known: {', '.join(manifest)})",
                  file=sys.stderr)
            return 2
        names = [n for n in wanted if n in names]
    samplers = a.samplers.split(",") if a.samplers else our_samplers(raytracer)
    timings = "--timings" in subprocess.run([raytracer, "--help"], capture_output=True, text=True).stdout
    mitsuba, why_not = load_mitsuba(a.threads, not a.no_mitsuba)
    mi_samplers = [s for s in a.mitsuba_samplers.split(",") if s] if mitsuba else []

    threads = a.threads or os.cpu_count()
    print(f"== path tracing: {a.spp} spp, {threads} threads, seed {a.seed}, "
          f"relMSE against tests/references/pathtracing ==")
    print(f"each time: the fastest of {max(a.repeat, 1)} renders")
    print("ours: " + raytracer + ", samplers: " + ", ".join(s or "(default; no --sampler option)" for s in samplers)
          + (" (render time from --timings; loading and writing excluded)" if timings
             else " (wall time of the whole process)"))
    if mitsuba:
        print(f"mitsuba: {mitsuba.version} {mitsuba.variant}, {mitsuba.threads} threads, samplers: "
              + ", ".join(mi_samplers) + " (render time after one warm-up render; loading excluded)")
    else:
        print(f"mitsuba: {why_not}; only our figures")
    print()
    header = f"{'scene':<20} {'renderer':<22} {'seconds':>8} {'relMSE':>10} {'t x relMSE':>11}"
    print(header + ("   time-to-equal-error Mitsuba/ours" if mitsuba else ""))

    ratios_independent, ratios_best, shared_best = [], [], []
    with tempfile.TemporaryDirectory(prefix="bench_pt_") as tmp:
        for name in names:
            entry = manifest[name]
            scene = os.path.join(REFERENCES, entry["scene"])
            ref = read_pfm(os.path.join(REFERENCES, entry["reference"]))
            ours = {}
            for sampler in samplers:
                label = "ours " + (sampler or "default")
                out = os.path.join(tmp, f"{name}_{sampler}.pfm")
                try:
                    seconds = min(run_ours(raytracer, scene, a.spp, sampler, a.threads, a.seed, out, timings)
                                  for _ in range(max(a.repeat, 1)))
                except RuntimeError as e:
                    print(f"{name:<20} {label:<22} failed: {e}")
                    continue
                err = relmse(read_pfm(out), ref)
                ours[sampler] = seconds * err
                print(f"{name:<20} {label:<22} {seconds:8.2f} {err:10.3e} {seconds * err:11.3e}")
            theirs = {}
            for sampler in mi_samplers:
                label = "mitsuba " + sampler
                try:
                    seconds, img = mitsuba.time(scene, a.spp, sampler, a.seed, a.repeat)
                except Exception as e:
                    print(f"{name:<20} {label:<22} failed: {type(e).__name__}: {e}")
                    continue
                err = relmse(img, ref)
                theirs[sampler] = seconds * err
                print(f"{name:<20} {label:<22} {seconds:8.2f} {err:10.3e} {seconds * err:11.3e}")
            if ours and theirs:
                best_ours = min(ours.values())
                line = f"{name:<20} {'ratio (ours: best)':<22}"
                if "independent" in theirs:
                    ratios_independent.append(theirs["independent"] / best_ours)
                    line += f" vs independent {ratios_independent[-1]:6.2f}x"
                best_mi = min(theirs, key=theirs.get)
                ratios_best.append(theirs[best_mi] / best_ours)
                if name in SHARED_SCENES:
                    shared_best.append(ratios_best[-1])
                line += f", vs best ({best_mi}) {ratios_best[-1]:6.2f}x"
                print(line)
            print()
    if ratios_best:
        # The median too: one scene where our estimator is all but noiseless
        # (the diffuse furnace) moves the geometric mean a lot.
        print(f"time-to-equal-error Mitsuba/ours over {len(ratios_best)} scenes (> 1: ours is faster to equal error):")
        print(f"  vs Mitsuba independent:   geometric mean {geomean(ratios_independent):.2f}x, "
              f"median {median(ratios_independent):.2f}x")
        print(f"  vs Mitsuba's best sampler: geometric mean {geomean(ratios_best):.2f}x, "
              f"median {median(ratios_best):.2f}x")
        if shared_best:
            print(f"  vs Mitsuba's best sampler, the {len(shared_best)} scenes of ../shared/scenes/pathtracing: "
                  f"geometric mean {geomean(shared_best):.2f}x")
    return 0


if __name__ == "__main__":
    sys.exit(main())
