#!/usr/bin/env python3
"""How cost grows with the work (issue 18, item 5): attraction clouds of 2k, 50k and 1M points in a
unit ball (D 0.01, d_k 0.02, d_i 0.1, the hero tree's settings) through growth, tubes, mesh and USD
export. Each stage is its own `scatree run --node ...` through one cache, so its time and peak RSS
are its own (a later stage reads the earlier ones from the cache). The mesh is decimated to at most
--decimate faces (10M: a hero asset's budget; the 1M cloud's full mesh has well over 100M faces) and
checked with check_mesh (bench_mesh_check). Prints a Markdown table: stage, wall time, peak RSS,
output size; a stage that fails (a budget refusal, memory) says why.

  build/venv/bin/python tests/bench/scale/bench_scale.py build/scatree WORK [--sizes 2000,50000,1000000]
"""
import argparse
import json
import os
import resource
import shutil
import subprocess
import sys
import time

parser = argparse.ArgumentParser()
parser.add_argument("scatree")
parser.add_argument("work")
parser.add_argument("--sizes", default="2000,50000,1000000")
parser.add_argument("--max-voxels", default="20000000000")
parser.add_argument("--decimate", type=int, default=10000000, help="convert_vdb's decimate_faces (0 for none)")
parser.add_argument("--mesh-check", default=None, help="bench_mesh_check, to check each mesh (default: beside scatree)")
args = parser.parse_args()


def graph(points):
    # Points fill the unit ball above the root; the stages are the rop nodes.
    return {
        "format": "scatree-graph/1",
        "nodes": {
            "ball": {"type": "sphere", "params": {"center": [0, 1.2, 0], "radius": 1.0, "voxel_size": 0.02}},
            "cloud": {"type": "scatter", "inputs": ["ball"], "params": {"count": points, "seed": 1}},
            "tree": {"type": "sca_grow", "inputs": ["cloud"],
                     "params": {"segment_length": 0.01, "kill_distance": 0.02, "influence_radius": 0.1, "trunk": True,
                                "max_iterations": 100000}},
            "radii": {"type": "pipe_radii", "inputs": ["tree"], "params": {"tip_radius": 0.002}},
            "tubes": {"type": "vdb_from_skeleton", "inputs": ["radii"]},
            "mesh": {"type": "convert_vdb", "inputs": {"volume": "tubes", "skeleton": "radii"}, "params": {"adaptivity": 0.2, "decimate_faces": args.decimate}},
            "growth": {"type": "rop_skeleton", "inputs": ["radii"], "params": {"path": "$OUT/skeleton.ply"}},
            "level_set": {"type": "rop_vdb", "inputs": ["tubes"], "params": {"path": "$OUT/tubes.vdb"}},
            "mesh_ply": {"type": "rop_geometry", "inputs": ["mesh"], "params": {"path": "$OUT/tree.ply"}},
            "usd": {"type": "rop_usd", "inputs": {"mesh": "mesh", "skeleton": "radii"}, "params": {"path": "$OUT/tree.usda"}},
        },
    }


STAGES = [("growth", "growth", "skeleton.ply"), ("tubes", "level_set", "tubes.vdb"), ("mesh", "mesh_ply", "tree.ply"),
          ("USD", "usd", "tree.usda")]


def run_stage(folder, node):
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.monotonic()
    done = subprocess.run(["/usr/bin/time", "-f", "%M", args.scatree, "run", os.path.join(folder, "g.json"), "--node", node,
                           "--cache", os.path.join(folder, "cache"), "--var", "OUT=" + os.path.join(folder, "out"),
                           "--max-voxels", args.max_voxels, "--max-points", "20000000", "--max-nodes", "20000000", "--quiet",
                           "--report", os.path.join(folder, node + ".json")], capture_output=True, text=True)
    wall = time.monotonic() - start
    rss_kb = int(done.stderr.strip().splitlines()[-1]) if done.stderr.strip().splitlines()[-1].isdigit() else 0
    error = None if done.returncode == 0 else done.stderr.strip().splitlines()[-2 if rss_kb else -1][:160]
    return wall, rss_kb / 1024.0, error


mesh_check = args.mesh_check or os.path.join(os.path.dirname(os.path.abspath(args.scatree)), "tests", "bench_mesh_check")
print("| points | stage | time | peak RSS | output | notes |")
print("|---|---|---|---|---|---|")
for size in [int(s) for s in args.sizes.split(",")]:
    folder = os.path.join(args.work, str(size))
    shutil.rmtree(folder, ignore_errors=True)
    os.makedirs(folder)
    json.dump(graph(size), open(os.path.join(folder, "g.json"), "w"), indent=1)
    for stage, node, output in STAGES:
        wall, rss, error = run_stage(folder, node)
        path = os.path.join(folder, "out", output)
        size_mb = os.path.getsize(path) / 1e6 if os.path.exists(path) and not error else 0
        note = ""
        if not error:
            report = json.load(open(os.path.join(folder, node + ".json")))
            by_name = {e["name"]: e["output"] for e in report["nodes"]}
            if stage == "growth":
                note = f"{by_name['tree'].get('nodes')} nodes"
            elif stage == "tubes":
                note = f"{by_name['tubes'].get('active_voxels', '?')} active voxels"
            elif stage == "mesh":
                cook = next(e["seconds"] for e in report["nodes"] if e["name"] == "mesh")
                note = f"{by_name['mesh'].get('faces'):,} faces; convert_vdb {cook:.1f} s"
                check = subprocess.run([mesh_check, path], capture_output=True, text=True)
                if check.returncode == 0:
                    c = json.loads(check.stdout)
                    note += "; " + ("closed, manifold" if c["closed_manifold"] else "NOT closed and manifold") + \
                        f", {c['components']} piece{'s' if c['components'] != 1 else ''}"
                else:
                    note += "; check failed: " + check.stderr.strip()[:80]
        else:
            note = "failed: " + error
        print(f"| {size:,} | {stage} | {wall:.1f} s | {rss:,.0f} MB | {size_mb:,.1f} MB | {note} |", flush=True)
        if error:
            break
