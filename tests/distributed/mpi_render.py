#!/usr/bin/env python3
"""MPI renders against the one-process render, on this machine only.

Usage: mpi_render.py RAYTRACER SCENE.json LOOPBACK_SHIM.so

2 and 3 ranks, each with --threads 1 and 2, must write the bytes of the
one-process render (PNG and EXR). A rank killed mid-render ends the job with
a non-zero status and no output file; a bad command line is one error line,
from rank 0 only. Every byte of Open MPI's traffic stays on the loopback
interface (see LOOPBACK below). Exits 77 (skipped) when mpirun is missing or
the raytracer was built without MPI.
"""
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from common import expect, same, verdict  # noqa: E402

RAYTRACER, SCENE, SHIM = sys.argv[1], sys.argv[2], sys.argv[3]

# Shared memory between ranks (vader); the runtime's TCP on lo. Open MPI 4.1
# still binds its runtime listeners to every address, so the shim
# (loopback_only.cpp) turns those binds into 127.0.0.1 and refuses IPv6;
# hwloc's GL plugin would probe X11 displays.
LOOPBACK = {
    "OMPI_MCA_btl": "self,vader",
    "OMPI_MCA_oob_tcp_if_include": "lo",
    "OMPI_MCA_btl_tcp_if_include": "lo",
    "PMIX_MCA_ptl_base_if_include": "lo",
    "HWLOC_COMPONENTS": "-gl",
    "LD_PRELOAD": SHIM,
}
env = dict(os.environ, **LOOPBACK)


def sockets_of(pids):
    """(family, local, remote) of every TCP socket the processes hold."""
    inodes = set()
    for pid in pids:
        try:
            for fd in os.listdir(f"/proc/{pid}/fd"):
                target = os.readlink(f"/proc/{pid}/fd/{fd}")
                if target.startswith("socket:["):
                    inodes.add(target[8:-1])
        except OSError:
            pass
    found = []
    for family in ("tcp", "tcp6"):
        try:
            lines = open(f"/proc/net/{family}").read().splitlines()[1:]
        except OSError:
            continue
        for line in lines:
            fields = line.split()
            if fields[9] in inodes:
                found.append((family, fields[1], fields[2]))
    return found


def on_loopback(address):
    """/proc/net/tcp's "0100007F:1F90" is 127.0.0.1:8080; 00000000 is a listener's (absent) peer."""
    return address.split(":")[0] in ("0100007F", "00000000")
MPIRUN = shutil.which("mpirun")
if not MPIRUN:
    print("skipped: no mpirun (apt-get install openmpi-bin libopenmpi-dev)")
    sys.exit(77)
ROOT_FLAGS = ["--allow-run-as-root"] if os.geteuid() == 0 else []


def mpirun(ranks, *args, timeout=300):
    command = [MPIRUN, *ROOT_FLAGS, "--oversubscribe", "-np", str(ranks), RAYTRACER, *map(str, args)]
    return subprocess.run(command, capture_output=True, text=True, timeout=timeout, env=env)


help_text = subprocess.run([RAYTRACER, "--help"], capture_output=True, text=True).stdout
work = tempfile.mkdtemp(prefix="mpi-render-")
try:
    os.chdir(work)
    probe = mpirun(1, SCENE, 1, "probe.png", "--quiet")
    if "built without MPI" in probe.stderr:
        print("skipped: this raytracer was built without MPI")
        sys.exit(77)
    spp = 32
    for threads in (1, 2):
        subprocess.run([RAYTRACER, SCENE, str(spp), "one.png", "--threads", str(threads), "--quiet"], check=True)
        subprocess.run([RAYTRACER, SCENE, str(spp), "one.exr", "--threads", str(threads), "--quiet"], check=True)
        for ranks in (2, 3):
            for name in ("mpi.png", "mpi.exr"):
                p = mpirun(ranks, SCENE, spp, name, "--threads", threads)
                summary = [l for l in p.stderr.splitlines() if l.startswith("raytracer: wrote")]
                expect(p.returncode == 0 and same(name.replace("mpi", "one"), name) and len(summary) == 1,
                       f"{ranks} ranks x {threads} threads: {name} = one process, one summary line "
                       f"(exit {p.returncode}, {p.stderr.strip()[:200]})")
                os.remove(name)

    # --checkpoint under MPI: stopped by SIGTERM to mpirun, resumed by MPI and,
    # from the same file, by one process: the one-process bytes both times.
    # mpirun passes SIGTERM on odls_base_sigkill_timeout seconds after a
    # SIGCONT, then SIGKILLs at once; the checkpoint is written on the
    # SIGTERM alone (no periodic save within the test's time).
    subprocess.run([RAYTRACER, SCENE, "512", "one512.png", "--quiet"], check=True)
    for resume_with_mpi in (True, False):
        command = [MPIRUN, *ROOT_FLAGS, "--oversubscribe", "-np", "2", RAYTRACER, SCENE, "512", "cp.png",
                   "--threads", "1", "--checkpoint", "cp.exr", "--checkpoint-every", "1000"]
        job = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                               env=dict(env, OMPI_MCA_odls_base_sigkill_timeout="3"))
        time.sleep(0.5)
        job.send_signal(signal.SIGTERM)
        err = job.communicate(timeout=60)[1]
        saved = os.path.exists("cp.exr") and not os.path.exists("cp.png") and "tiles saved in cp.exr" in err
        if resume_with_mpi:
            p = mpirun(2, SCENE, 512, "cp.png", "--threads", "1", "--checkpoint", "cp.exr")
        else:
            p = subprocess.run([RAYTRACER, SCENE, "512", "cp.png", "--checkpoint", "cp.exr"], capture_output=True,
                               text=True)
        expect(saved and p.returncode == 0 and "resuming" in p.stderr and same("one512.png", "cp.png")
               and not os.path.exists("cp.exr"),
               f"MPI --checkpoint: SIGTERM saved it ({saved}), resumed by {'MPI' if resume_with_mpi else 'one process'}"
               f" = one process ({p.stderr.strip()[:160]})")
        os.remove("cp.png")

    # A bad command line: one line, from rank 0 only.
    p = mpirun(3, SCENE, spp, "bad.png", "--part", "1/2")
    lines = [l for l in p.stderr.splitlines() if l.startswith("raytracer:")]
    expect(p.returncode != 0 and len(lines) == 1 and not os.path.exists("bad.png"),
           f"--part under MPI: one error line from rank 0 ({lines})")
    p = mpirun(2, "no-such-scene.json", spp, "bad.png")
    lines = [l for l in p.stderr.splitlines() if l.startswith("raytracer:")]
    expect(p.returncode != 0 and len(lines) == 1 and "no-such-scene.json" in lines[0] and not os.path.exists("bad.png"),
           f"missing scene under MPI: one error line ({lines})")

    # A rank killed mid-render: the job ends, non-zero, with no output file.
    command = [MPIRUN, *ROOT_FLAGS, "--oversubscribe", "-np", "2", RAYTRACER, SCENE, "4096", "killed.png",
               "--threads", "1"]
    job = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    victim = None
    job_pids = {job.pid}
    deadline = time.monotonic() + 20
    while victim is None and time.monotonic() < deadline:
        time.sleep(0.2)
        for pid in os.listdir("/proc"):
            if not pid.isdigit():
                continue
            try:
                with open(f"/proc/{pid}/environ", "rb") as f:
                    environ = f.read().split(b"\0")
                with open(f"/proc/{pid}/cmdline", "rb") as f:
                    cmdline = f.read()
            except OSError:
                continue
            if b"killed.png" in cmdline:
                job_pids.add(int(pid))
                if b"OMPI_COMM_WORLD_RANK=1" in environ:
                    victim = int(pid)
    time.sleep(1.0)
    sockets = sockets_of(job_pids)
    stray = [s for s in sockets if s[0] != "tcp" or not s[1].startswith("0100007F:") or not on_loopback(s[2])]
    expect(sockets and not stray, f"mpirun and ranks: {len(sockets)} TCP sockets, all on 127.0.0.1 (stray: {stray})")
    if victim:
        os.kill(victim, signal.SIGKILL)
    try:
        out, err = job.communicate(timeout=60)
    except subprocess.TimeoutExpired:
        job.kill()
        out, err = job.communicate()
        err = "(hung) " + err
    ours = [l for l in err.splitlines() if l.startswith("raytracer:")]
    expect(victim is not None and job.returncode != 0 and not os.path.exists("killed.png")
           and not [f for f in os.listdir(".") if f.startswith(".killed.png.tmp")],
           f"rank 1 SIGKILLed: job exit {job.returncode}, no output, no temporary; our line: {ours}")
finally:
    os.chdir("/")
    shutil.rmtree(work, ignore_errors=True)

verdict()
