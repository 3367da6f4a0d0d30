"""`scatree random --farm`: 6 trees drawn in 3 chunks by `openjd run` (Draw, then Summary) come out
byte for byte as the same batch drawn locally by one process: graphs, previews, info files (less
their timings), batch.json (less timings) and the contact sheet."""
import filecmp
import glob
import json
import os
import shutil
import subprocess
import sys

scatree, scratch = sys.argv[1], sys.argv[2]
openjd = os.path.join(os.path.dirname(sys.executable), "openjd")
shutil.rmtree(scratch, ignore_errors=True)
os.makedirs(scratch)
failures = []


def check(condition, message):
    if not condition:
        failures.append(message)
        print("FAIL:", message)


def run(args):
    result = subprocess.run(args, capture_output=True, text=True)
    if result.returncode != 0:
        print(result.stdout[-4000:], result.stderr[-4000:])
        sys.exit(f"{os.path.basename(args[0])} {args[1]} failed with exit status {result.returncode}")
    return result


batch = ["--count", "6", "--seed", "11", "--detail", "0.25", "--resolution", "64", "48"]
local = os.path.join(scratch, "local")
run([scatree, "random", *batch, "--out", local])

farm = os.path.join(scratch, "farm")
job = os.path.join(farm, "job.yaml")
out = os.path.join(farm, "batch")
run([scatree, "random", *batch, "--out", out, "--cache", os.path.join(farm, "cache"), "--farm", job, "--chunk", "2"])
check(os.path.exists(job) and not os.path.exists(out), "--farm writes the template and draws nothing")
run([openjd, "check", job])
log = run([openjd, "run", job, "--step", "Summary", "--run-dependencies"]).stdout
chunks = sorted(set(line.split("random trees ")[1].split(" of")[0] for line in log.splitlines() if "random trees " in line))
check(chunks == ["1-2", "3-4", "5-6"], f"Draw ran three tasks of two trees: {chunks}")
check(os.path.exists(os.path.join(farm, "cache")) and os.listdir(os.path.join(farm, "cache")), "the tasks cooked through the shared cache")


def without_timings(value):
    if isinstance(value, dict):
        return {k: without_timings(v) for k, v in value.items() if k not in ("seconds", "node_seconds")}
    if isinstance(value, list):
        return [without_timings(v) for v in value]
    return value


names = sorted(os.path.basename(p) for p in glob.glob(os.path.join(local, "*")))
check(names == sorted(os.path.basename(p) for p in glob.glob(os.path.join(out, "*"))),
      f"the same files: {names} and {sorted(os.listdir(out))}")
check(len([n for n in names if n.endswith(".png") and n.startswith("tree_")]) == 6, f"six previews: {names}")
for name in names:
    a, b = os.path.join(local, name), os.path.join(out, name)
    if not os.path.exists(b):
        continue
    if name.endswith(".info.json") or name == "batch.json":
        check(without_timings(json.load(open(a))) == without_timings(json.load(open(b))), f"{name}: the same, less its timings")
    else:
        check(filecmp.cmp(a, b, shallow=False), f"{name}: the same bytes")

if failures:
    sys.exit(f"{len(failures)} check(s) failed")
print("random --farm: 6 trees in 3 chunks, the same batch as one process")
