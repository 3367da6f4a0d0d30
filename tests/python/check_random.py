"""`scatree random`: a batch writes a graph, a preview and an info file per tree and a contact
sheet; a graph run again gives the same preview bytes; the same seed gives the same batch; trees
that stall are redrawn, and the info files say so.

usage: check_random.py SCATREE SCRATCH
"""
import glob
import hashlib
import json
import os
import shutil
import subprocess
import sys

scatree, scratch = sys.argv[1], sys.argv[2]
shutil.rmtree(scratch, ignore_errors=True)
failures = []


def check(condition, message):
    if not condition:
        failures.append(message)
        print("FAIL:", message)


def batch(folder, *extra):
    args = [scatree, "random", "--out", folder, "--resolution", "96", "72", "--detail", "0.5", *extra]
    done = subprocess.run(args, capture_output=True, text=True)
    if done.returncode != 0:
        sys.exit(f"scatree random failed ({done.returncode}):\n{done.stderr[-3000:]}")
    return done


def digest(path):
    with open(path, "rb") as f:
        return hashlib.sha256(f.read()).hexdigest()


# Seed 3 is a batch in which one tree stalls on its first draw (tree_0005).
a = os.path.join(scratch, "a")
batch(a, "--count", "6", "--seed", "3")
names = [f"tree_{i:04d}" for i in range(1, 7)]
for name in names:
    for suffix in (".json", ".png", ".info.json"):
        check(os.path.getsize(os.path.join(a, name + suffix)) > 0, f"{name}{suffix} is written")
    info = json.load(open(os.path.join(a, name + ".info.json")))
    clouds = info["drawn"]["clouds"]
    check(len(clouds) >= 1 and all(c["influence_radius"] > c["kill_distance"] > 0 and c["points"] > 0 for c in clouds),
          f"{name}: each cloud's influence radius, kill distance and point count are drawn")
    check(info["skeleton"]["nodes"] > 100, f"{name}: the tree has {info['skeleton']['nodes']} nodes")
    growth = info["growth"]
    reached = growth["killed"] / growth["points"]
    check(abs(reached - info["reached"]) < 1e-9, f"{name}: reached is killed / points")
    check(reached >= 0.6 or info["stalled"], f"{name}: kept only when it reached its clouds, or marked stalled ({reached:.2f})")
    for redraw in info["redraws"]:
        check(redraw["reached"] < 0.6 and "stalled" in redraw["why"], f"{name}: a redraw is only for a stall: {redraw}")
    graph = json.load(open(os.path.join(a, name + ".json")))
    check(graph["vars"]["SEED"] == info["drawn"]["seed"], f"{name}: the graph names its own seed")
redrawn = [n for n in names if json.load(open(os.path.join(a, n + ".info.json")))["redraws"]]
check(redrawn, "at least one tree of this batch stalled and was redrawn")
sheet = os.path.join(a, "contact.png")
with open(sheet, "rb") as f:
    head = f.read(24)
check(head[:8] == b"\x89PNG\r\n\x1a\n" and int.from_bytes(head[16:20], "big") >= 3 * 96, "the batch's contact sheet")

# A graph alone reproduces its tree: the same preview bytes.
# (The preview only: the graph's turntable would render 24 POV-Ray frames of the full mesh.)
rerun = subprocess.run([scatree, "run", os.path.join(a, "tree_0002.json"), "--node", "preview", "--var", "OUT=" + os.path.join(scratch, "rerun")],
                       capture_output=True, text=True)
check(rerun.returncode == 0, f"the graph runs on its own: {rerun.stderr[-500:]}")
check(digest(os.path.join(scratch, "rerun", "tree_0002.png")) == digest(os.path.join(a, "tree_0002.png")),
      "running tree_0002.json again gives the same preview bytes")

# The same seed draws the same batch; another seed another one.
b = os.path.join(scratch, "b")
batch(b, "--count", "2", "--seed", "3")
for name in names[:2]:
    check(digest(os.path.join(a, name + ".json")) == digest(os.path.join(b, name + ".json")), f"{name}: same seed, same graph")
c = os.path.join(scratch, "c")
batch(c, "--count", "2", "--seed", "4", "--style", "self-generating")
for name in names[:2]:
    graph = json.load(open(os.path.join(c, name + ".json")))
    check(graph["nodes"]["tree"]["params"].get("self_generate") is True, f"{name}: self-generating style")
    check(digest(os.path.join(a, name + ".json")) != digest(os.path.join(c, name + ".json")), f"{name}: another seed, another graph")

if failures:
    sys.exit(f"{len(failures)} failure(s)")
print("random: batch, reproduction, seeds and redraws")
