#!/usr/bin/env python3
"""Scale-out figures of issue 8, all in one run on this machine.

  python3 tests/bench/bench_scale.py --build build [--spp 1024] [--repeat 3]

1. MPI: 2 ranks x 1 thread against 1 rank x 1 thread (the plain process and
   `mpirun -np 1`), on a path-traced scene of several seconds; speed-up and
   parallel efficiency.
2. Checkpoint overhead: the same render with --checkpoint at the default
   interval (60 s) and at 2 s, against none; 2 threads.
3. Farm parts: 16 parts rendered one after the other plus the merge, against
   the one-process render (the cost of splitting: scene loads and BVH
   builds per part).
Every output is compared byte for byte with the one-process render. Open MPI
is kept on the loopback interface as in tests/distributed/mpi_render.py.
"""
import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
parser = argparse.ArgumentParser()
parser.add_argument("--build", default="build")
parser.add_argument("--scene", default=os.path.join(ROOT, "tests/references/pathtracing/cornell_diffuse.json"))
parser.add_argument("--spp", type=int, default=1024)
parser.add_argument("--repeat", type=int, default=3)
args = parser.parse_args()
build = os.path.abspath(args.build)
RAYTRACER = os.path.join(build, "raytracer")
SHIM = os.path.join(build, "tests", "libloopback_only.so")
env = dict(os.environ, OMPI_MCA_btl="self,vader", OMPI_MCA_oob_tcp_if_include="lo",
           OMPI_MCA_btl_tcp_if_include="lo", HWLOC_COMPONENTS="-gl")
if os.path.exists(SHIM):
    env["LD_PRELOAD"] = SHIM
MPIRUN = shutil.which("mpirun")
ROOT_FLAGS = ["--allow-run-as-root"] if os.geteuid() == 0 else []


def timed(command):
    start = time.monotonic()
    p = subprocess.run(command, capture_output=True, text=True, env=env)
    seconds = time.monotonic() - start
    if p.returncode != 0:
        sys.exit(f"bench_scale: {' '.join(command)} failed: {p.stderr.strip()}")
    return seconds


def best(command):
    return min(timed(command) for _ in range(args.repeat))


def same(a, b):
    return open(a, "rb").read() == open(b, "rb").read()


work = tempfile.mkdtemp(prefix="bench-scale-")
os.chdir(work)
scene, spp = args.scene, str(args.spp)
print(f"scene {os.path.basename(scene)}, {spp} spp, best of {args.repeat}, {os.cpu_count()} hardware threads")

one = best([RAYTRACER, scene, spp, "one.png", "--threads", "1", "--quiet"])
print(f"1 process x 1 thread:            {one:7.2f} s")
if MPIRUN:
    mpi = [MPIRUN, *ROOT_FLAGS, "--oversubscribe", "-np"]
    mpi1 = best(mpi + ["1", RAYTRACER, scene, spp, "mpi1.png", "--threads", "1", "--quiet"])
    mpi2 = best(mpi + ["2", RAYTRACER, scene, spp, "mpi2.png", "--threads", "1", "--quiet"])
    print(f"mpirun -np 1, 1 thread:          {mpi1:7.2f} s")
    print(f"mpirun -np 2, 1 thread each:     {mpi2:7.2f} s   speed-up {one / mpi2:.2f}x over 1 process, "
          f"{mpi1 / mpi2:.2f}x over 1 rank (efficiency {one / mpi2 / 2:.0%}); "
          f"bytes {'identical' if same('one.png', 'mpi2.png') and same('one.png', 'mpi1.png') else 'DIFFER'}")
else:
    print("mpirun not found: MPI figures skipped")

two = best([RAYTRACER, scene, spp, "two.png", "--threads", "2", "--quiet"])
default_cp = best([RAYTRACER, scene, spp, "cp60.png", "--threads", "2", "--quiet", "--checkpoint", "cp60.exr"])
often_cp = best([RAYTRACER, scene, spp, "cp2.png", "--threads", "2", "--quiet", "--checkpoint", "cp2.exr",
                 "--checkpoint-every", "2"])
print(f"1 process x 2 threads:           {two:7.2f} s")
print(f"  --checkpoint (every 60 s):     {default_cp:7.2f} s   overhead {default_cp / two - 1:+.1%}")
print(f"  --checkpoint-every 2:          {often_cp:7.2f} s   overhead {often_cp / two - 1:+.1%}; bytes "
      f"{'identical' if same('two.png', 'cp60.png') and same('two.png', 'cp2.png') else 'DIFFER'}")

start = time.monotonic()
for k in range(1, 17):
    timed([RAYTRACER, scene, spp, f"part{k}.exr", "--part", f"{k}/16", "--threads", "2", "--quiet"])
merge_start = time.monotonic()
timed([RAYTRACER, "merge", *[f"part{k}.exr" for k in range(1, 17)], "-o", "merged.png", "--quiet"])
end = time.monotonic()
print(f"16 parts one after another:      {merge_start - start:7.2f} s   (+{(merge_start - start) / two - 1:.1%} "
      f"over one process), merge {1e3 * (end - merge_start):.0f} ms; bytes "
      f"{'identical' if same('two.png', 'merged.png') else 'DIFFER'}")
os.chdir("/")
shutil.rmtree(work, ignore_errors=True)
