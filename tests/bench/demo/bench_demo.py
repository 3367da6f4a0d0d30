"""Issue 13's wall-time targets on this machine: the demo from a cold cache (under 2 minutes) and
warm (under 10 s), and the default scene's frame 1 at 1280x720, preview (15 s) and final (120 s).

Usage: bench_demo.py SCATREE_BINARY SOURCE_DIR WORK_DIR [--runs N] [--frames] [-- EXTRA RUN FLAGS]
The cold demo is tools/demo's run without its set-up and build: `scatree run scenes/default.json`
into an empty cache, N times (default 2). For each run it prints wall seconds, the CPU seconds of
scatree and its POV-Ray children, and the cores they kept busy on average (CPU / wall), with the
load average before it: this machine's clock moves by about 10% from run to run, so compare
cores used, or binaries run in turn. --frames adds the two 1280x720 frames (about 5 minutes).
"""
import os
import pathlib
import resource
import shutil
import subprocess
import sys
import time

args = sys.argv[1:]
extra = []
if "--" in args:
    extra = args[args.index("--") + 1:]
    args = args[:args.index("--")]
binary, source, work = args[0], pathlib.Path(args[1]), pathlib.Path(args[2])
runs = int(args[args.index("--runs") + 1]) if "--runs" in args else 2
scene = source / "scenes" / "default.json"


def timed(label, command):
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    load = os.getloadavg()[0]
    start = time.perf_counter()
    subprocess.run(command, check=True, stdout=subprocess.DEVNULL)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    print(f"{label:<34} {wall:7.1f} s wall {cpu:7.1f} s CPU  {cpu / wall:4.2f} cores  (load before {load:.1f})", flush=True)
    return wall


print(f"machine: {os.cpu_count()} cores; {binary}")
for r in range(runs):
    shutil.rmtree(work, ignore_errors=True)
    work.mkdir(parents=True)
    demo = [binary, "run", str(scene), "--var", f"OUT={work / 'out'}", "--cache", str(work / "cache"), "--quiet"] + extra
    timed(f"demo, cold cache (run {r + 1})", demo)
timed("demo, warm cache", demo)
if "--frames" in args:
    for quality in ("preview", "final"):
        timed(f"frame 1, 1280x720, {quality}",
              [binary, "run", str(scene), "--frame", "1", "--node", "turntable", "--var", f"OUT={work / quality}", "--cache",
               str(work / "cache"), "--set", "turntable.resolution=[1280,720]", "--set", f"turntable.quality={quality}"] + extra)
