#!/usr/bin/env python3
"""Farm parts, merge and checkpoints against the one-process render.

Usage: split_render.py RAYTRACER SCENE.json

The rule under test (issue 8): however a render is split, stopped or
resumed, the output file has the bytes of the one-process render of the same
scene, spp and seed. Checked for --threads 1 and 2: 16 parts merged in a
shuffled order (PNG and EXR output), and a render SIGKILLed at about 10%,
50% and 90% of its time and resumed. Then every bad case: one line on
stderr, a non-zero exit and no output file.
"""
import os
import random
import shutil
import signal
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from common import expect, same, verdict  # noqa: E402
from forge_film import forge  # noqa: E402

RAYTRACER, SCENE = sys.argv[1], sys.argv[2]
OTHER_SCENE = os.path.join(os.path.dirname(SCENE), "cornell_specular.json")


def run(*args, check=True):
    p = subprocess.run([RAYTRACER, *map(str, args)], capture_output=True, text=True, timeout=300)
    if check and p.returncode != 0:
        raise SystemExit(f"FAIL: raytracer {' '.join(map(str, args))}: exit {p.returncode}: {p.stderr.strip()}")
    return p


def checkpoint_tiles(path):
    """Finished tiles in a checkpoint, from its "raytracer:tiles" header
    attribute ("0-15,17"); None while there is no whole file."""
    try:
        data = open(path, "rb").read()
    except OSError:
        return None
    key = b"raytracer:tiles\0string\0"
    at = data.find(key)
    if at < 0:
        return None
    size = int.from_bytes(data[at + len(key):at + len(key) + 4], "little")
    text = data[at + len(key) + 4:at + len(key) + 4 + size].decode()
    count = 0
    for item in filter(None, text.split(",")):
        first, _, last = item.partition("-")
        count += int(last or first) - int(first) + 1
    return count


def stop_when_saved(proc, path, tiles):
    """Waits until the checkpoint holds `tiles` tiles (or the render ended)."""
    while proc.poll() is None:
        saved = checkpoint_tiles(path)
        if saved is not None and saved >= tiles:
            return
        time.sleep(0.005)


def expect_error(what, args, output, needle):
    """One line on stderr naming the problem, a non-zero exit, no output."""
    if os.path.exists(output):
        os.remove(output)
    p = run(*args, check=False)
    lines = [l for l in p.stderr.splitlines() if l.strip()]
    good = (p.returncode != 0 and len(lines) == 1 and needle in lines[0] and not os.path.exists(output)
            and "internal error" not in p.stderr)
    expect(good, f"{what}: exit {p.returncode}, {lines[:3]}")


work = tempfile.mkdtemp(prefix="split-render-")
try:
    os.chdir(work)
    spp = 16
    for threads in (1, 2):
        t = ["--threads", threads, "--quiet"]
        run(SCENE, spp, "one.png", *t)
        run(SCENE, spp, "one.exr", *t)
        parts = []
        for k in range(1, 17):
            # Each part with the other thread count: who rendered what never matters.
            run(SCENE, spp, f"part{k}.exr", "--part", f"{k}/16", "--threads", 3 - threads, "--quiet")
            parts.append(f"part{k}.exr")
        random.Random(threads).shuffle(parts)
        run("merge", *parts, "-o", "merged.png", "--quiet")
        run("merge", *parts, "-o", "merged.exr", "--quiet")
        expect(same("one.png", "merged.png"), f"threads {threads}: 16 parts merged in any order = one process (PNG)")
        expect(same("one.exr", "merged.exr"), f"threads {threads}: 16 parts merged in any order = one process (EXR)")

        # Killed once 10%, 50%, 90% of the tiles are in the checkpoint, then
        # resumed.
        long_spp = 128
        run(SCENE, long_spp, "whole.png", *t)
        for fraction in (0.1, 0.5, 0.9):
            for f in os.listdir("."):
                if f.startswith("cp.exr"):
                    os.remove(f)
            args = [RAYTRACER, SCENE, long_spp, "resumed.png", "--checkpoint", "cp.exr", "--checkpoint-every", 0.05,
                    *t]
            proc = subprocess.Popen(list(map(str, args)), stderr=subprocess.DEVNULL)
            stop_when_saved(proc, "cp.exr", int(fraction * 64))
            proc.send_signal(signal.SIGKILL)
            proc.wait()
            tiles = checkpoint_tiles("cp.exr")
            had_checkpoint = tiles is not None and tiles < 64
            leftovers = [f for f in os.listdir(".") if ".tmp-" in f and "resumed" in f]
            run(SCENE, long_spp, "resumed.png", "--checkpoint", "cp.exr", *t)
            expect(same("whole.png", "resumed.png") and had_checkpoint,
                   f"threads {threads}: SIGKILL with {tiles} of 64 tiles in the checkpoint (aimed at "
                   f"{int(fraction * 100)}%), resumed = one process")
            expect(not any(f.startswith("cp.exr") for f in os.listdir(".")), "checkpoint removed after the render")
            # A killed process cannot remove its temporary output; the next run
            # must not mind it.
            for f in leftovers:
                os.remove(f)
            os.remove("resumed.png")

    # SIGINT saves a checkpoint and exits 130; the resumed render is the same.
    proc = subprocess.Popen([RAYTRACER, SCENE, "128", "int.png", "--checkpoint", "int.exr", "--quiet",
                             "--checkpoint-every", "0.05"])
    stop_when_saved(proc, "int.exr", 16)
    proc.send_signal(signal.SIGINT)
    expect(proc.wait() == 130 and os.path.exists("int.exr") and not os.path.exists("int.png"),
           "SIGINT: exit 130, checkpoint written, no output")
    run(SCENE, 128, "int.png", "--checkpoint", "int.exr", "--quiet")
    expect(same("whole.png", "int.png"), "SIGINT then resumed = one process")

    # --- bad cases ------------------------------------------------------------
    all_parts = [f"part{k}.exr" for k in range(1, 17)]
    expect_error("missing part", ["merge", *[p for p in all_parts if p != "part7.exr"], "-o", "bad.png"], "bad.png",
                 "missing part 7/16")
    run(OTHER_SCENE, spp, "foreign.exr", "--part", "7/16", "--quiet")
    expect_error("part from another scene", ["merge", *[p for p in all_parts if p != "part7.exr"], "foreign.exr",
                                             "-o", "bad.png"], "bad.png", "foreign.exr")
    run(SCENE, spp * 2, "otherspp.exr", "--part", "7/16", "--quiet")
    expect_error("part with another spp", ["merge", *[p for p in all_parts if p != "part7.exr"], "otherspp.exr",
                                           "-o", "bad.png"], "bad.png", "spp=32")
    run(SCENE, spp, "seed.exr", "--part", "7/16", "--seed", "5", "--quiet")
    expect_error("part with another seed", ["merge", *[p for p in all_parts if p != "part7.exr"], "seed.exr",
                                            "-o", "bad.png"], "bad.png", "seed=5")
    run(SCENE, spp, "of8.exr", "--part", "7/8", "--quiet")
    expect_error("part of another split", ["merge", *all_parts, "of8.exr", "-o", "bad.png"], "bad.png", "of8.exr")
    shutil.copy("part3.exr", "copy3.exr")
    expect_error("duplicate part", ["merge", *all_parts, "copy3.exr", "-o", "bad.png"], "bad.png", "given twice")
    data = open("part5.exr", "rb").read()
    for cut in (len(data) // 2, len(data) - 10, 100):
        open("cut5.exr", "wb").write(data[:cut])
        expect_error(f"part truncated at {cut} bytes",
                     ["merge", *[p for p in all_parts if p != "part5.exr"], "cut5.exr", "-o", "bad.png"], "bad.png",
                     "cut5.exr")
    for at in (len(data) // 3, len(data) // 2, len(data) - 20):
        flipped = bytearray(data)
        flipped[at] ^= 0x40
        open("flip5.exr", "wb").write(bytes(flipped))
        expect_error(f"part with a byte flipped at {at}",
                     ["merge", *[p for p in all_parts if p != "part5.exr"], "flip5.exr", "-o", "bad.png"], "bad.png",
                     "flip5.exr")
    expect_error("merge of nothing", ["merge", "-o", "bad.png"], "bad.png", "no part files")
    expect_error("merge of an image that is not a part", ["merge", "one.exr", "-o", "bad.png"], "bad.png", "one.exr")
    expect_error("--part 0/4", [SCENE, spp, "bad.exr", "--part", "0/4"], "bad.exr", "--part")
    expect_error("--part 5/4", [SCENE, spp, "bad.exr", "--part", "5/4"], "bad.exr", "--part")
    expect_error("--part x/4", [SCENE, spp, "bad.exr", "--part", "x/4"], "bad.exr", "--part")
    expect_error("--part into a PNG", [SCENE, spp, "bad.png", "--part", "1/4"], "bad.png", ".exr")
    expect_error("--part with more parts than tiles", [SCENE, spp, "bad.exr", "--part", "1/65"], "bad.exr", "tiles")

    # A checkpoint of another render, a torn one, a torn one with a whole
    # previous one.
    proc = subprocess.Popen([RAYTRACER, SCENE, "128", "x.png", "--checkpoint", "c.exr", "--quiet",
                             "--checkpoint-every", "0.05"])
    stop_when_saved(proc, "c.exr", 16)
    proc.send_signal(signal.SIGTERM)
    expect(proc.wait() == 143 and os.path.exists("c.exr"), "SIGTERM: exit 143, checkpoint written")
    expect_error("checkpoint of another spp", [SCENE, 64, "x.png", "--checkpoint", "c.exr"], "x.png", "spp=64")
    expect_error("checkpoint of another scene", [OTHER_SCENE, 128, "x.png", "--checkpoint", "c.exr"], "x.png",
                 "another render")
    checkpoint = open("c.exr", "rb").read()
    open("c.exr", "wb").write(checkpoint[: len(checkpoint) // 2])
    if os.path.exists("c.exr.prev"):
        os.remove("c.exr.prev")
    expect_error("truncated checkpoint", [SCENE, 128, "x.png", "--checkpoint", "c.exr"], "x.png", "c.exr")
    open("c.exr.prev", "wb").write(checkpoint)
    p = run(SCENE, 128, "x.png", "--checkpoint", "c.exr", check=False)
    expect(p.returncode == 0 and same("whole.png", "x.png") and "previous checkpoint" in p.stderr,
           "truncated checkpoint with a whole previous one: warns, resumes from it, same bytes")
    expect_error("a part given as a checkpoint", [SCENE, 16, "x2.png", "--checkpoint", "part1.exr"], "x2.png",
                 "part1.exr")
    expect_error("--checkpoint naming OUTPUT", [SCENE, 16, "same.exr", "--checkpoint", "same.exr"], "same.exr",
                 "must not be OUTPUT")

    # A damaged checkpoint is removed once its previous one is used, so a
    # later save cannot demote it to "previous".
    expect(not os.path.exists("c.exr"), "after resuming from c.exr.prev the damaged c.exr is gone")

    # Forged headers with right checksums: refused, never misplaced tiles,
    # a hang or a huge allocation.
    proc = subprocess.Popen([RAYTRACER, SCENE, "128", "y.png", "--checkpoint", "f.exr", "--quiet",
                             "--checkpoint-every", "0.05"])
    stop_when_saved(proc, "f.exr", 8)
    proc.send_signal(signal.SIGTERM)
    proc.wait()
    forge("f.exr", "same-forged.exr")
    p = run(SCENE, 128, "y.png", "--checkpoint", "same-forged.exr", check=False)
    expect(p.returncode == 0 and same("whole.png", "y.png"), "a re-forged but unchanged checkpoint still resumes "
                                                             "(the forging tool is right)")
    for what, lines, needle in (("tile size 32", {8: "32"}, "tile size"),
                                ("tile size 2147483577", {8: "2147483577"}, "tile size"),
                                ("part 1/2147483647", {1: "part", 7: "1/2147483647"}, "part")):
        forge("f.exr", "forged.exr", lines=lines, tiles="0" if "part" in what else None)
        expect_error(f"forged checkpoint ({what})", [SCENE, 128, "z.png", "--checkpoint", "forged.exr"], "z.png",
                     "forged.exr")
        expect_error(f"forged file given to merge ({what})", ["merge", "forged.exr", "-o", "z.png"], "z.png",
                     "forged.exr")

    # The merged image does not depend on the order of the parts, even when
    # a part comes from an identical copy of the scene under another name.
    shutil.copy(SCENE, "renamed.json")
    run("renamed.json", spp, "renamed2.exr", "--part", "2/16", "--quiet")
    order = [p for p in all_parts if p != "part2.exr"]
    run("merge", "renamed2.exr", *order, "-o", "first.exr", "--quiet")
    run("merge", *order, "renamed2.exr", "-o", "last.exr", "--quiet")
    expect(same("first.exr", "last.exr") and same("first.exr", "merged.exr"),
           "merge output independent of the order of the parts (EXR header from part 1)")

    stray = [f for f in os.listdir(".") if ".tmp-" in f]
    expect(not stray, f"no temporary files left: {stray}")
finally:
    os.chdir("/")
    shutil.rmtree(work, ignore_errors=True)

verdict()
