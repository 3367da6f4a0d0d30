"""Smoke test of one scene in scenes/: run it small (--var DETAIL=0.25, one frame, small images)
and check what the scene is for, on the skeleton it wrote (read with plyfile) and the run report.

usage: check_scene.py SCATREE SOURCE_DIR SCRATCH SCENE
"""
import json
import os
import shutil
import subprocess
import sys

import numpy as np
from plyfile import PlyData

scatree, source, scratch, scene = sys.argv[1:5]
out = os.path.join(scratch, scene)
shutil.rmtree(out, ignore_errors=True)
os.makedirs(out)
report_path = os.path.join(out, "report.json")
# A time-lapse is checked part-way through, where the tree is half grown.
frame = {"grow": "30", "wind": "12"}.get(scene, "1")
args = [scatree, "run", os.path.join(source, "scenes", scene + ".json"), "--frame", frame, "--var", "DETAIL=0.25",
        "--var", "OUT=" + out, "--set", "preview.resolution=[96,54]", "--set", "turntable.resolution=[64,36]",
        "--report", report_path, "--quiet"]
result = subprocess.run(args, capture_output=True, text=True)
if result.returncode != 0:
    sys.exit(f"{scene}: scatree exited with {result.returncode}:\n{result.stderr[-3000:]}")

report = json.load(open(report_path))
entries = {e["name"]: e for e in report["nodes"]}
failures = []


def check(condition, message):
    if not condition:
        failures.append(message)
        print(f"FAIL {scene}: {message}")


for name in ("preview", "turntable", "skeleton", "tree_obj"):
    files = entries.get(name, {}).get("output", {}).get("files", [])
    check(files and all(os.path.getsize(f) > 0 for f in files), f"{name} wrote its files: {files}")
mesh = entries["mesh"]["output"]
check(mesh["faces"] > 1000, f"the bark mesh has {mesh['faces']} faces")

# A scene in motion writes a skeleton per frame.
ply_path = entries["skeleton"]["output"]["files"][0]
ply = PlyData.read(ply_path)
v = ply["vertex"]
p = np.stack([v["x"], v["y"], v["z"]], axis=1).astype(float)
parent = np.asarray(v["parent"]).astype(int)
tree_id = np.asarray(v["tree"]).astype(int)
n = len(p)
check(n > 200, f"the skeleton has {n} nodes")
grown = entries["tree"]["output"]
reached = grown["killed"] / max(grown["points"], 1)
lo, hi = p.min(axis=0), p.max(axis=0)
size = hi - lo


def variant(name, *sets):
    """The skeleton of the same scene grown with other parameters: positions, parents."""
    variant_out = out + "-" + name
    shutil.rmtree(variant_out, ignore_errors=True)
    command = [a if not a.startswith("OUT=") else "OUT=" + variant_out for a in args[:-3]]  # without --report and --quiet
    for s in sets:
        command += ["--set", s]
    done = subprocess.run(command + ["--node", "skeleton", "--quiet"], capture_output=True, text=True)
    if done.returncode != 0:
        sys.exit(f"{scene} ({name}): scatree exited with {done.returncode}:\n{done.stderr[-2000:]}")
    q_path = os.path.join(variant_out, "skeleton.ply")
    if not os.path.exists(q_path):
        q_path = os.path.join(variant_out, f"skeleton.{int(frame):04d}.ply")
    q = PlyData.read(q_path)["vertex"]
    return np.stack([q["x"], q["y"], q["z"]], axis=1).astype(float), np.asarray(q["parent"]).astype(int)


def child_counts(parents):
    return np.bincount(parents[parents >= 0], minlength=len(parents))


def ancestor_turns(points, parents, k):
    """Degrees between each segment and the segment k steps up its branch."""
    up = parents.copy()
    for _ in range(k):
        up = np.where(up >= 0, parents[np.maximum(up, 0)], -1)
    ok = (parents >= 0) & (up >= 0) & (parents[np.maximum(up, 0)] >= 0)
    mine = points[ok] - points[parents[ok]]
    ancestor = points[up[ok]] - points[parents[up[ok]]]
    cos = (mine * ancestor).sum(axis=1) / np.maximum(np.linalg.norm(mine, axis=1) * np.linalg.norm(ancestor, axis=1), 1e-12)
    return np.degrees(np.arccos(np.clip(cos, -1, 1)))


if scene != "coral":
    check(reached > 0.5, f"the tree reached its clouds: {reached:.2f} of the points died")

def real_forks(points, parents):
    """Forks with at least two children that grow up or out rather than down into the ground (the
    flare's buttress roots leave the trunk downwards)."""
    kids = [[] for _ in range(len(points))]
    for i, q in enumerate(parents):
        if q >= 0:
            kids[q].append(i)
    return [i for i, k in enumerate(kids) if sum(points[c, 1] > points[i, 1] - 1e-9 for c in k) >= 2]


def trunk_path(points, parents, radii):
    """From the root up the thickest child to the first real fork: the trunk's nodes."""
    kids = [[] for _ in range(len(points))]
    for i, q in enumerate(parents):
        if q >= 0:
            kids[q].append(i)
    forks = set(real_forks(points, parents))
    node, path = int(np.where(parents < 0)[0][0]), []
    while True:
        path.append(node)
        up = [c for c in kids[node] if points[c, 1] > points[node, 1] - 1e-9]
        if node in forks or not up:
            return path
        node = max(up, key=lambda c: radii[c])


if scene == "spruce":
    height = hi[1] - lo[1]
    low = p[(p[:, 1] > lo[1] + 0.25 * height) & (p[:, 1] < lo[1] + 0.45 * height)]
    top = p[p[:, 1] > lo[1] + 0.8 * height]
    r_low = np.percentile(np.hypot(low[:, 0], low[:, 2]), 90)
    r_top = np.percentile(np.hypot(top[:, 0], top[:, 2]), 90)
    check(r_low > 1.8 * r_top, f"a cone: wide low ({r_low:.2f}) and narrow at the top ({r_top:.2f})")
elif scene in ("default", "topiary"):
    # The default reads as a grown tree; the topiary is the old ball on a pole (issue 17).
    radii = np.asarray(v["radius"]).astype(float)
    crown_bottom = entries["crown"]["output"]["bounds"]["min"][1]
    forks = real_forks(p, parent)
    lowest = min(p[f, 1] for f in forks)
    trunk = trunk_path(p, parent, radii)
    root = trunk[0]
    taper = radii[root] / radii[trunk[-1]]
    lean = np.degrees(np.arctan2(np.hypot(*(p[trunk[-1]] - p[root])[[0, 2]]), p[trunk[-1], 1] - p[root, 1]))
    feet = (np.abs(p[:, 1] - p[root, 1]) < 1e-6) & (np.hypot(p[:, 0] - p[root, 0], p[:, 2] - p[root, 2]) > 1.3 * radii[root])
    if scene == "default":
        check(lowest < crown_bottom - 0.2, f"branches leave the trunk below the crown: lowest fork at y={lowest:.2f}, crown from {crown_bottom:.2f}")
        check(taper > 1.25, f"the trunk tapers: root {radii[root]:.4f}, {taper:.2f} times its radius at the first fork")
        check(feet.sum() >= 3, f"the base flares: {feet.sum()} buttress feet on the ground")
        check(3 < lean < 30, f"the trunk leans: {lean:.1f} degrees from vertical")
    else:
        check(lowest > crown_bottom - 0.1, f"a bare pole up to the crown: lowest fork at y={lowest:.2f}, crown from {crown_bottom:.2f}")
        check(abs(taper - 1) < 1e-6, f"one radius from the ground to the crown: {taper:.6f}")
        check(feet.sum() == 0, f"no flare: {feet.sum()} feet")
elif scene == "heart":
    crown = p[p[:, 1] > 1.8]
    check(crown[:, 0].min() < -1.0 and crown[:, 0].max() > 1.0, "both lobes of the heart are reached")
    notch = p[(np.abs(p[:, 0]) < 0.15) & (p[:, 1] > 3.5)]
    check(len(notch) < 0.01 * n, f"the notch between the lobes stays empty: {len(notch)} nodes")
elif scene == "teapot":
    check(size[0] > 1.4 * size[2], f"spout and handle make it longer along X than Z: {size[0]:.2f} vs {size[2]:.2f}")
elif scene == "krummholz":
    check(size[1] < 0.3 * max(size[0], size[2]), f"it crawls: {size[1]:.2f} high, {size[0]:.2f} wide")
elif scene == "weeping":
    # Twig tips hang below the highest point of their path from the root (on an upright tree,
    # tips are the tops of their paths: a droop near 0).
    def droop(points, parents):
        apex = points[:, 1].copy()
        for i in range(len(points)):  # parents come before their children
            if parents[i] >= 0:
                apex[i] = max(apex[parents[i]], points[i, 1])
        tip = child_counts(parents) == 0
        return np.median(apex[tip] - points[tip, 1])
    hang = droop(p, parent)
    check(hang > 0.5, f"branches hang: the median tip is {hang:.2f} below its path's top")
elif scene == "windswept":
    # Against the same tree without the wind: the trunk leans downwind before its first fork.
    def first_fork(points, parents):
        return points[np.where(child_counts(parents) >= 2)[0][0]]
    calm_p, calm_parent = variant("calm", "tree.bias=[0,0,0]")
    fork, calm_fork = first_fork(p, parent), first_fork(calm_p, calm_parent)
    check(fork[0] > calm_fork[0] + 0.2, f"the trunk leans downwind: first fork at x={fork[0]:.2f}, {calm_fork[0]:.2f} without the wind")
elif scene == "cage":
    r = np.linalg.norm(p[p[:, 1] > 1.0] - np.array([0, 2.0, 0]), axis=1)
    check(np.median(r) > 1.15, f"branches run over the sphere: median distance {np.median(r):.2f} from the centre (radius 1.4)")
    check((r < 0.7).mean() < 0.05, f"the inside stays hollow: {(r < 0.7).mean():.3f} of the nodes within 0.7")
elif scene == "squiggly":
    # Against the same tree without the dynamic bias: branches turn more over a few segments.
    calm_p, calm_parent = variant("calm", "tree.dynamic_bias_magnitude=0")
    turns, calm_turns = np.median(ancestor_turns(p, parent, 4)), np.median(ancestor_turns(calm_p, calm_parent, 4))
    check(turns > 1.15 * calm_turns, f"squiggly: segments turn {turns:.1f} degrees over 4 steps, {calm_turns:.1f} without the dynamic bias")
elif scene == "selfgen":
    check(grown["clouds_spawned"] >= 2, f"clouds spawned: {grown['clouds_spawned']}")
    check(hi[1] > 2.4 or max(abs(lo[0]), hi[0], abs(lo[2]), hi[2]) > 1.0, "the tree grew beyond its first cloud")
elif scene == "forest":
    check(entries["tree"]["output"]["trees"] == 5, f"five trees: {entries['tree']['output']['trees']}")
    sizes = np.bincount(tree_id, minlength=5)
    check(sizes.min() > 0.04 * n, f"each tree wins some of the canopy: {sizes.tolist()}")
elif scene == "roots":
    check(hi[1] <= 1e-3, f"everything below ground: highest node at y={hi[1]:.3f}")
    check(lo[1] < -1.0 and size[0] > 1.5, f"the roots spread: depth {lo[1]:.2f}, width {size[0]:.2f}")
elif scene == "grow":
    full = grown["nodes"]
    check(0.2 * full < n < 0.95 * full, f"frame 30 of 48 shows part of the tree: {n} of its {full} nodes")
    widths = np.asarray(v["radius"]).astype(float)
    check(widths[0] == widths.max(), "the root is the thickest node")
    # sca_grow grows once for the whole shot: three frames cook it once, and each frame differs.
    frames_out = out + "-frames"
    shutil.rmtree(frames_out, ignore_errors=True)
    command = [scatree, "run", os.path.join(source, "scenes", "grow.json"), "--frames", "20-22", "--var", "DETAIL=0.25",
               "--var", "OUT=" + frames_out, "--node", "grow", "--report", os.path.join(frames_out, "r.json"), "--quiet"]
    os.makedirs(frames_out)
    done = subprocess.run(command, capture_output=True, text=True)
    check(done.returncode == 0, f"frames 20-22 run: {done.stderr[-500:]}")
    if done.returncode == 0:
        entries3 = json.load(open(os.path.join(frames_out, "r.json")))["nodes"]
        trees = [e for e in entries3 if e["name"] == "tree"]
        grows = [e["output"]["nodes"] for e in entries3 if e["name"] == "grow"]
        check(len(trees) == 1, f"sca_grow cooks once for three frames: {len(trees)} cooks")
        check(len(grows) == 3 and grows[0] < grows[1] < grows[2], f"each frame shows more of the tree: {grows}")
    # The first frame is the root alone, without a leaf: valid data all the way to the renderers.
    first_out = out + "-first"
    shutil.rmtree(first_out, ignore_errors=True)
    command = [a if not a.startswith("OUT=") else "OUT=" + first_out for a in args]
    command[command.index("--frame") + 1] = "1"
    command[command.index("--report") + 1] = os.path.join(first_out, "r.json")
    os.makedirs(first_out)
    done = subprocess.run(command, capture_output=True, text=True)
    check(done.returncode == 0, f"frame 1 (the root alone) runs through every output: {done.stderr[-800:]}")
    if done.returncode == 0:
        first = {e["name"]: e["output"] for e in json.load(open(os.path.join(first_out, "r.json")))["nodes"] if e["frame"] == 1}
        check(first["grow"]["nodes"] == 1 and first["leaves"]["instances"] == 0, f"frame 1: {first['grow']}, {first['leaves']}")
        for name in ("turntable.0001.exr", "preview.0001.png", "tree.0001.usda", "tree.0001.obj"):
            check(os.path.exists(os.path.join(first_out, name)), f"frame 1 writes {name}")
elif scene == "wind":
    # Against the rest pose (no wind) at the same frame: the same nodes, the roots still, the
    # tips moved by a breeze's amount, and every segment as long as before.
    rest, rest_parent = variant("rest", "wind.strength=0")
    check(len(rest) == n and np.array_equal(rest_parent, parent), "the wind keeps the skeleton's nodes")
    if len(rest) == n:
        moved = np.linalg.norm(p - rest, axis=1)
        height = hi[1] - lo[1]
        check(moved[parent < 0].max() < 1e-6, f"the roots stay: {moved[parent < 0].max():.2e}")
        check(0.005 * height < moved.max() < 0.3 * height, f"the tips sway by {moved.max():.3f} for a {height:.2f} tree")
        kids = parent >= 0
        length = np.linalg.norm(p[kids] - p[parent[kids]], axis=1)
        rest_length = np.linalg.norm(rest[kids] - rest[parent[kids]], axis=1)
        check(np.abs(length - rest_length).max() < 1e-4, f"segments keep their lengths: {np.abs(length - rest_length).max():.2e}")
        trunk_top = np.argmax(np.where(np.asarray(v["depth"]) <= 5, p[:, 1], -1e9))
        check(moved[trunk_top] < 0.2 * moved.max(), "the trunk barely moves while the twigs do")
elif scene == "willow_layering":
    # Hanging branches reach the ground and root: each new tree's root is on the ground (y = 0),
    # right after the rooted tip that made it (a tip of an older tree, at or under the ground at
    # the same x and z; roots and tips keep their places through skeleton_smooth, the nodes
    # between them do not), and new trees grow up from there.
    layered = grown["layered"]
    check(layered >= 5 and grown["trees"] == 1 + layered, f"branches rooted: {layered} layered trees, {grown['trees']} trees")
    kids = child_counts(parent)
    roots = np.where(parent < 0)[0]
    check(len(roots) == grown["trees"] and roots[0] == 0, f"one root per tree: {len(roots)}")
    under = 0
    for r in roots[1:]:
        tip = r - 1
        under += (p[r, 1] == 0 and tree_id[r] > tree_id[tip] and kids[tip] == 0 and p[tip, 1] <= 0
                  and parent[tip] >= 0 and p[tip, 0] == p[r, 0] and p[tip, 2] == p[r, 2])
    check(under == len(roots) - 1, f"each new root is on the ground under a branch that reached it: {under} of {len(roots) - 1}")
    risen = sum(p[tree_id == t, 1].max() > 0.4 for t in range(1, grown["trees"]))
    check(risen >= 5, f"new trees grow up from the ground: {risen} reach above y = 0.4")
elif scene == "coral":
    holes = np.array([[0.45, 1.4, 0], [-0.45, 1.1, 0.25], [0, 1.7, -0.45]])
    d = np.min(np.linalg.norm(p[:, None, :] - holes[None, :, :], axis=2), axis=1)
    inside = (d < 0.2).mean()
    # The pockets' cores are 3 x (4/3 pi 0.2^3) of a 1.2-radius ball: 1.4% of its volume.
    check(inside < 0.004, f"the repulsion pockets stay clear: {inside:.4f} of the nodes in their cores")
    check(reached > 0.4, f"the coral reached its attraction points: {reached:.2f} of all points died")
else:
    sys.exit(f"no checks for scene {scene}")

if failures:
    sys.exit(f"{scene}: {len(failures)} failure(s)")
print(f"{scene}: ok ({n} nodes, {reached:.2f} reached, {report['seconds']:.1f} s)")
