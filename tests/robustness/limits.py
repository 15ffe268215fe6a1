#!/usr/bin/env python3
"""Resource limits (issue 9, item 3): input that asks for more than the
machine can give is one line naming the file and what is too big, never an
allocation failure, a stack overflow or a partial file.

Usage: limits.py RAYTRACER [--sanitized]
With --sanitized (ASan/TSan builds, which reserve terabytes of address
space) the cases run under an address-space limit are left out.
"""
import os
import resource
import shutil
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "distributed"))
from common import expect, verdict  # noqa: E402

RAYTRACER = sys.argv[1]
SANITIZED = "--sanitized" in sys.argv[2:]
ADDRESS_SPACE = 1536 << 20  # bytes: enough for a normal render, not for a 16k film


def limited():
    resource.setrlimit(resource.RLIMIT_AS, (ADDRESS_SPACE, resource.RLIM_INFINITY))


def run(*args, limit=False):
    return subprocess.run([RAYTRACER, *map(str, args)], capture_output=True, text=True, timeout=300,
                          preexec_fn=limited if limit else None)


def one_error(p, *needles):
    lines = [l for l in p.stderr.splitlines() if l.strip()]
    return p.returncode != 0 and len(lines) == 1 and all(n in lines[0] for n in needles)


def scene(width, height, texture=None):
    material = '{"diffusecolor": [1, 1, 1]' + (f', "texture": "{texture}"' if texture else "") + "}"
    return ('{"rendermode": "phong", "camera": {"type": "pinhole", "width": %d, "height": %d, '
            '"position": [0, 0, -3], "lookAt": [0, 0, 0], "upVector": [0, 1, 0], "fov": 45}, '
            '"scene": {"backgroundcolor": [0, 0, 0], "lightsources": [{"type": "pointlight", '
            '"position": [0, 2, -3], "intensity": [1, 1, 1]}], "shapes": [{"type": "sphere", '
            '"center": [0, 0, 0], "radius": 1, "material": %s}]}}' % (width, height, material))


work = tempfile.mkdtemp(prefix="limits-")
os.chdir(work)


def write(name, data):
    with open(name, "wb" if isinstance(data, bytes) else "w") as f:
        f.write(data)
    return name


def nothing_written():
    return sorted(f for f in os.listdir(".") if f.endswith((".ppm", ".png", ".exr", ".pfm")) or ".tmp-" in f) == \
        sorted(f for f in os.listdir(".") if f.startswith("tex") and f.endswith(".ppm"))


# JSON nested a million levels deep: refused at the bracket past the limit.
write("deep.json", '{"a": ' * 1000000 + "1" + "}" * 1000000)
p = run("deep.json", 1, "deep.ppm")
expect(one_error(p, "deep.json:1:", "JSON nested more than 1000 levels deep") and nothing_written(),
       "JSON nested 10^6 levels: one line with its position, nothing written")
write("deep_array.json", "[" * 1000000)
p = run("deep_array.json", 1, "deep.ppm")
expect(one_error(p, "deep_array.json:1:1001:", "nested more than 1000 levels") and nothing_written(),
       "10^6 open brackets: refused at column 1001")

# A texture header that promises more pixels than the cap (2^28), before
# anything is allocated for them.
write("tex_huge.ppm", b"P6\n20000 20000\n255\n" + b"\0" * 64)
write("huge_texture.json", scene(8, 8, "tex_huge.ppm"))
p = run("huge_texture.json", 1, "out.ppm")
expect(one_error(p, "tex_huge.ppm", "20000x20000 is too large") and nothing_written(),
       "a 20000x20000 texture header: too large, naming the texture")

if SANITIZED:
    print("skipped: the cases under an address-space limit (sanitized build)")
else:
    # Under the cap, but more than the memory the process may use.
    write("tex_big.ppm", b"P6\n16000 16000\n255\n" + b"\0" * 64)
    write("big_texture.json", scene(8, 8, "tex_big.ppm"))
    p = run("big_texture.json", 1, "out.ppm", limit=True)
    expect(one_error(p, "tex_big.ppm: a 16000x16000 image needs about 2.9 GiB of memory",
                     "address-space limit (ulimit -v)") and nothing_written(),
           "a 16000x16000 texture under a 1.5 GiB limit: names the texture, the size and the limit")

    # A film that cannot fit: refused before rendering, naming the scene's camera.
    write("big_image.json", scene(16384, 16384))
    for output, extra in (("big.exr", []), ("big.png", []), ("big.pfm", []), ("part.exr", ["--part", "1/4"]),
                          ("big.ppm", ["--checkpoint", "big.ckpt.exr"])):
        p = run("big_image.json", 1, output, *extra, limit=True)
        expect(one_error(p, "big_image.json: camera: a 16384x16384 image rendered to", "of memory, more than")
               and nothing_written() and not os.path.exists("big.ckpt.exr"),
               f"a 16384x16384 image to {output} {' '.join(extra)} under a 1.5 GiB limit: refused up front")

    # The same limit leaves ordinary renders alone.
    write("small.json", scene(320, 240))
    p = run("small.json", 4, "small.png", "--quiet", limit=True)
    expect(p.returncode == 0 and os.path.getsize("small.png") > 0, "a 320x240 render under the same limit works")

os.chdir("/")
shutil.rmtree(work)
verdict()
