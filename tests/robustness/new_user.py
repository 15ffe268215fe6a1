#!/usr/bin/env python3
"""What a new user ran into (issue 9, item 4), each with the behaviour a
careful user expects.

Usage: new_user.py RAYTRACER REPOSITORY_ROOT
"""
import os
import shutil
import signal
import stat
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "distributed"))
from common import expect, verdict  # noqa: E402

RAYTRACER, ROOT = sys.argv[1], sys.argv[2]
SCENE = os.path.join(ROOT, "jsons", "area_light.json")


def run(*args, stdin=None):
    return subprocess.run([RAYTRACER, *map(str, args)], capture_output=True, text=True, input=stdin, timeout=120)


def lines(text):
    return [l for l in text.splitlines() if l.strip()]


def temporaries(folder):
    return [f for f in os.listdir(folder) if ".tmp-" in f]


SPHERE_SCENE = """{"camera": {"type": "pinhole", "width": 8, "height": 8, "position": [0, 0, 0],
  "lookAt": [0, 0, 1], "upVector": [0, 1, 0], "fov": 45},
 "scene": {"backgroundcolor": [0, 0, 0], "lightsources": [], "shapes": [
   {"type": "sphere", "center": [0, 0, 0], "radius": RADIUS,
    "material": {"diffusecolor": [1, 1, 1]}}]}}"""

work = tempfile.mkdtemp(prefix="new-user-")
try:
    os.chdir(work)
    # OUTPUT naming a folder: the scene's name inside it.
    os.mkdir("out")
    for given in ("out/", "out"):
        p = run(SCENE, 1, given, "--quiet")
        expect(p.returncode == 0 and os.path.isfile("out/area_light.ppm") and not os.path.exists("out/.ppm")
               and not os.path.exists("out.ppm"), f"OUTPUT {given!r} writes out/area_light.ppm")
        os.remove("out/area_light.ppm")
    p = run(SCENE, 1, ".", "--quiet")
    expect(p.returncode == 0 and os.path.isfile("area_light.ppm") and not os.path.exists("..ppm"),
           "OUTPUT '.' writes ./area_light.ppm")
    p = run(SCENE, 1, ".png", "--quiet")
    with open("area_light.png", "rb") as f:
        png = f.read(4)
    expect(p.returncode == 0 and png[1:4] == b"PNG" and not os.path.exists(".png.ppm"),
           "OUTPUT '.png' writes area_light.png")

    # A device is written as given, never replaced by a file.
    p = run(SCENE, 1, "/dev/null", "--quiet")
    expect(p.returncode == 0 and stat.S_ISCHR(os.stat("/dev/null").st_mode) and not os.path.exists("/dev/null.ppm"),
           "/dev/null stays the device, no /dev/null.ppm")
    p = subprocess.run([RAYTRACER, SCENE, "1", "/dev/stdout", "--quiet"], capture_output=True, timeout=60)
    expect(p.returncode == 0 and p.stdout[:2] == b"P6", "/dev/stdout gets the PPM")

    # Never overwrite the input.
    shutil.copy(SCENE, "scene.ppm")
    before = open("scene.ppm").read()
    p = run("scene.ppm", 1)
    expect(p.returncode != 0 and open("scene.ppm").read() == before and "scene file itself" in p.stderr,
           f"a scene named scene.ppm is not overwritten ({lines(p.stderr)})")

    # Every catchable terminating signal cleans up; the temporary exists only
    # once the output is being written.
    for name in ("SIGHUP", "SIGQUIT", "SIGPIPE", "SIGUSR1", "SIGINT", "SIGTERM"):
        sig = getattr(signal, name)
        proc = subprocess.Popen([RAYTRACER, SCENE, "4096", "sig.png", "--threads", "1"], stderr=subprocess.PIPE,
                                text=True)
        time.sleep(0.5)
        early = temporaries(".")
        proc.send_signal(sig)
        err = proc.communicate(timeout=30)[1]
        expect(proc.returncode == 128 + sig and not temporaries(".") and not early and not os.path.exists("sig.png")
               and len(lines(err)) == 1, f"{name}: exit {proc.returncode}, no temporary before writing "
                                         f"({early}) or after, {lines(err)}")

    # A sphere too big to intersect in float is refused with its JSON path.
    open("huge.json", "w").write(SPHERE_SCENE.replace("RADIUS", "1e20"))
    p = run("huge.json", 1, "huge.ppm")
    expect(p.returncode != 0 and "scene.shapes[0].radius" in p.stderr and not os.path.exists("huge.ppm"),
           f"radius 1e20 refused: {lines(p.stderr)}")
    open("big.json", "w").write(SPHERE_SCENE.replace("RADIUS", "1e19"))
    p = run("big.json", 1, "big.pfm", "--quiet")
    expect(p.returncode == 0, f"radius 1e19 renders ({lines(p.stderr)})")

    # Duplicate keys warn with line and column.
    open("dup.json", "w").write(open(SCENE).read().replace('"rendermode"', '"rendermode": "phong", "rendermode"', 1)
                                if '"rendermode"' in open(SCENE).read() else
                                open(SCENE).read().replace('{', '{"rendermode": "phong", "rendermode": "phong", ', 1))
    p = run("dup.json", 1, "dup.ppm", "--quiet")
    expect(p.returncode == 0 and 'duplicate key "rendermode"' in p.stderr and "dup.json:2:" in p.stderr,
           f"duplicate key warned: {lines(p.stderr)}")

    # An MTL whose map_Kd is missing names the MTL file and line.
    os.mkdir("mesh")
    open("mesh/quad.obj", "w").write("mtllib quad.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nvt 0 0\nvt 1 0\nvt 1 1\n"
                                     "usemtl Tex\nf 1/1 2/2 3/3\n")
    open("mesh/quad.mtl", "w").write("newmtl Tex\nKd 0.5 0.5 0.5\nmap_Kd missing.png\n")
    mesh_scene = SPHERE_SCENE.replace('{"type": "sphere", "center": [0, 0, 0], "radius": RADIUS,\n'
                                      '    "material": {"diffusecolor": [1, 1, 1]}}',
                                      '{"type": "mesh", "filename": "mesh/quad.obj"}')
    open("mtl.json", "w").write(mesh_scene)
    p = run("mtl.json", 1, "mtl.ppm")
    expect(p.returncode != 0 and "quad.mtl:3" in p.stderr and len(lines(p.stderr)) == 1,
           f"missing map_Kd texture names quad.mtl:3: {lines(p.stderr)}")

    # kd + ks > 1 names the material.
    open("energy.json", "w").write(SPHERE_SCENE.replace("RADIUS", "1").replace(
        '"material": {"diffusecolor": [1, 1, 1]}', '"material": {"kd": 0.8, "ks": 0.5}').replace(
        '{"camera"', '{"rendermode": "pathtracing", "camera"').replace('"position": [0, 0, 0]', '"position": [0, 0, -3]'))
    p = run("energy.json", 1, "energy.ppm", "--quiet")
    expect(p.returncode == 0 and "scene.shapes[0].material" in p.stderr and "kd + ks" in p.stderr,
           f"kd + ks > 1 names the material: {lines(p.stderr)}")

    # ... unless metallic is 1 (a full metal has no diffuse lobe to add).
    open("metal.json", "w").write(open("energy.json").read().replace('"ks": 0.5}', '"ks": 0.5, "metallic": 1}'))
    p = run("metal.json", 1, "metal.ppm", "--quiet")
    expect(p.returncode == 0 and "kd + ks" not in p.stderr, f"metallic 1 with kd + ks > 1: no warning: {lines(p.stderr)}")
    # Our own path-traced scenes create no energy.
    for scene in sorted(f for f in os.listdir(os.path.join(ROOT, "jsons")) if f.startswith("pt_")):
        p = run(os.path.join(ROOT, "jsons", scene), 1, "own.ppm", "--quiet")
        expect(p.returncode == 0 and "kd + ks" not in p.stderr, f"jsons/{scene}: no kd + ks warning: {lines(p.stderr)}")

    # A symlinked scene finds its files beside the real file, then beside the link.
    os.mkdir("real")
    os.mkdir("real/mesh")
    open("real/mesh/tri.obj", "w").write("v 0 0 1\nv 1 0 1\nv 0 1 1\nf 1 2 3\n")
    open("real/scene.json", "w").write(mesh_scene.replace("mesh/quad.obj", "mesh/tri.obj"))
    os.mkdir("links")
    os.symlink(os.path.abspath("real/scene.json"), "links/scene.json")
    p = run("links/scene.json", 1, "linked.ppm", "--quiet")
    expect(p.returncode == 0, f"symlinked scene finds its mesh beside the real file ({lines(p.stderr)})")
    open("real/other.json", "w").write(mesh_scene.replace("mesh/quad.obj", "beside-link.obj"))
    open("links/beside-link.obj", "w").write("v 0 0 1\nv 1 0 1\nv 0 1 1\nf 1 2 3\n")
    os.symlink(os.path.abspath("real/other.json"), "links/other.json")
    p = run("links/other.json", 1, "linked2.ppm", "--quiet")
    expect(p.returncode == 0, f"... and beside the link ({lines(p.stderr)})")

    # A device named as a texture is refused, never read forever.
    open("device.json", "w").write(SPHERE_SCENE.replace("RADIUS", "1").replace(
        '"material": {"diffusecolor": [1, 1, 1]}', '"material": {"texture": "/dev/zero"}'))
    p = run("device.json", 1, "device.ppm")
    expect(p.returncode != 0 and "/dev/zero" in p.stderr and "not a regular file" in p.stderr
           and len(lines(p.stderr)) == 1, f"/dev/zero as a texture: {lines(p.stderr)}")

    # Smaller ones.
    open("array.json", "w").write("[1, 2]")
    p = run("array.json", 1, "a.ppm")
    expect(p.returncode != 0 and "the top level: expected an object" in p.stderr, f"top-level array: {lines(p.stderr)}")
    open("binary.json", "wb").write(bytes([0x89, 0x50, 0x4E, 0x47, 0x0D, 0x0A, 0x1A, 0x0A, 0, 0xFF]))
    p = subprocess.run([RAYTRACER, "binary.json", "1", "b.ppm"], capture_output=True, timeout=30)
    message = p.stderr.decode("latin-1")
    expect(p.returncode != 0 and all(32 <= c < 127 or c == 10 for c in p.stderr) and "binary.json" in message,
           f"binary scene: printable one-line error ({message.strip()})")
    p = run("-", 1, "stdin.ppm", "--quiet", stdin=open(SCENE).read())
    expect(p.returncode == 0 and os.path.isfile("stdin.ppm"), f"'-' reads the scene from stdin ({lines(p.stderr)})")
    open("target.ppm", "w").write("old")
    os.symlink("target.ppm", "link.ppm")
    p = run(SCENE, 1, "link.ppm", "--quiet")
    expect(p.returncode == 0 and os.path.islink("link.ppm") and open("target.ppm", "rb").read(2) == b"P6",
           "writing over a symlinked output keeps the link and replaces its target")
    expect(not temporaries("."), f"no temporaries left: {temporaries('.')}")
finally:
    os.chdir("/")
    shutil.rmtree(work, ignore_errors=True)

verdict()
