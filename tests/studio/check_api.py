"""`scatree serve`: its security (token, Host, Origin, path traversal: each a 403 that touches
nothing) and its JSON API on a copy of the default scene (graph, set, cook, save), checked against
what the command line says about the same graph.

usage: check_api.py SCATREE SOURCE_DIR SCRATCH
"""
import array as array_mod
import base64
import json
import os
import shutil
import statistics
import subprocess
import sys
import threading
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from studio_server import Server, copy_default_scene  # noqa: E402

scatree, source, scratch = sys.argv[1:4]
scene = os.path.join(scratch, "scene")
graph = copy_default_scene(source, scene)
original = open(graph, "rb").read()
failures = []


def check(condition, message):
    print(("ok   " if condition else "FAIL ") + message)
    if not condition:
        failures.append(message)


def snapshot(folder):
    """Every path under `folder` with its bytes, so a refused request can be shown to touch nothing."""
    state = {}
    for root, folders, files in os.walk(folder):
        for name in folders + files:
            path = os.path.join(root, name)
            state[path] = os.readlink(path) if os.path.islink(path) else (open(path, "rb").read() if os.path.isfile(path) else None)
    return state


# A folder beside the scene's, and links from the scene's folder into it.
outside = os.path.join(scratch, "outside")
os.makedirs(outside, exist_ok=True)
with open(os.path.join(outside, "victim.json"), "w") as f:
    f.write("{}\n")
os.symlink(os.path.join(outside, "victim.json"), os.path.join(scene, "link.json"))
os.symlink(outside, os.path.join(scene, "linked_folder"))

server = Server(scatree, graph)
try:
    # It listens on 127.0.0.1 alone (/proc/net/tcp: local address 0100007F, state 0A = LISTEN).
    listening = [line.split()[1] for line in open("/proc/net/tcp").read().splitlines()[1:]
                 if line.split()[3] == "0A" and int(line.split()[1].split(":")[1], 16) == server.port]
    check(listening == ["0100007F:%04X" % server.port], f"listens on 127.0.0.1 only: {listening}")

    before = snapshot(scratch)
    status, _, _ = server.request("GET", "/api/graph", token=None)
    check(status == 403, f"no token: {status}")
    status, _, _ = server.request("GET", "/", token=None)
    check(status == 403, f"no token, the page: {status}")
    status, _, _ = server.request("GET", "/studio/studio.js", token=None)
    check(status == 403, f"no token, a script: {status}")
    status, _, _ = server.request("GET", "/api/graph", token="0" * 32)
    check(status == 403, f"wrong token in the header: {status}")
    status, _, _ = server.request("GET", "/api/graph?token=" + "f" * 32, token=None)
    check(status == 403, f"wrong token in the query: {status}")
    status, _, _ = server.request("GET", "/api/graph", token=None, headers={"Cookie": f"scatree_token_{server.port}={'a' * 32}"})
    check(status == 403, f"wrong token in the cookie: {status}")
    status, _, _ = server.request("POST", "/api/set", {"node": "tree", "param": "segment_length", "value": 0.09},
                                  headers={"Origin": "http://evil.example"})
    check(status == 403, f"foreign Origin on a set: {status}")
    status, _, _ = server.request("POST", "/api/save", {}, headers={"Origin": f"http://evil.example:{server.port}"})
    check(status == 403, f"foreign Origin on a save: {status}")
    status, _, _ = server.request("GET", "/api/graph", headers={"Origin": "null"})
    check(status == 403, f"Origin null: {status}")
    status, _, _ = server.request("GET", "/api/graph", host=f"evil.example:{server.port}")
    check(status == 403, f"foreign Host (DNS rebinding): {status}")
    status, _, _ = server.request("GET", "/api/graph", host=f"127.0.0.1:{server.port + 1}")
    check(status == 403, f"Host with another port: {status}")
    status, _, _ = server.request("GET", "/api/graph", host="127.0.0.1")
    check(status == 403, f"Host without the port: {status}")

    targets = ["/studio/../../../CMakeLists.txt", "/studio/..%2f..%2f..%2fCMakeLists.txt", "/studio/%2e%2e/%2e%2e/server.cpp",
               "/studio/%2E%2E%2Fserver.cpp", "//etc/passwd", "/studio/%2fetc%2fpasswd", "/studio/..\\server.cpp",
               "/three/../../../../etc/passwd", "/three/build/%2e%2e/%2e%2e/%2e%2e/%2e%2e/etc/passwd"]
    for target in targets:
        status, body, _ = server.request("GET", target)
        check(status == 403 and b"root:" not in (body if isinstance(body, bytes) else b""), f"GET {target}: {status}")
    for path in ["../outside/new.json", os.path.join(outside, "new.json"), "/etc/passwd", "link.json", "linked_folder/new.json",
                 "%2e%2e/new.json", "..%2fnew.json", "$OUT/../../outside/new.json", "meshes/../../outside/new.json",
                 "sub\\..\\..\\new.json", "./default.json", "meshes/crown.obj", "no_such_folder/new.json", ""]:
        status, body, _ = server.request("POST", "/api/save", {"path": path})
        check(status == 403, f"save as {path!r}: {status} {body}")
    check(snapshot(scratch) == before, "the refused requests touched no file")
    check(open(os.path.join(outside, "victim.json")).read() == "{}\n", "the linked file is as it was")
    status, _, _ = server.request("GET", "/studio/studio.js")
    check(status == 200, f"the page's script, with the token: {status}")
    status, _, _ = server.request("GET", "/api/graph", host=f"localhost:{server.port}")
    check(status == 200, f"Host localhost:PORT: {status}")

    # The graph, as in the file.
    status, answer, _ = server.request("GET", "/api/graph")
    names = list(json.loads(original)["nodes"].keys())
    check(status == 200 and [n["name"] for n in answer["nodes"]] == names, f"GET /api/graph lists the scene's nodes: {status}")
    tree = next(n for n in answer["nodes"] if n["name"] == "tree")
    check(tree["params"]["segment_length"] == 0.04 and
          tree["inputs"] == [{"from": json.loads(original)["nodes"]["tree"]["inputs"]["attractors"], "port": "attractors"}],
          f"the tree node's params and wire: {tree}")
    check(any(spec["name"] == "sca_grow" for spec in answer["catalogue"]), "the catalogue comes with it")
    check(answer["display"] == "radii", f"the displayed node is the last skeleton: {answer['display']}")

    # A bad value: a 400 with the CLI's text, and nothing changes.
    cli = subprocess.run([scatree, "check", graph, "--set", "tree.segment_length=-1"], capture_output=True, text=True)
    cli_message = cli.stderr.strip().removeprefix("error: ")
    status, answer, _ = server.request("POST", "/api/set", {"node": "tree", "param": "segment_length", "value": -1})
    check(status == 400 and answer["error"] == cli_message, f"a bad value: {status} {answer} (CLI: {cli_message!r})")
    status, answer, _ = server.request("POST", "/api/set", {"node": "tree", "param": "segment_lenght", "value": 0.05})
    cli = subprocess.run([scatree, "check", graph, "--set", "tree.segment_lenght=0.05"], capture_output=True, text=True)
    check(status == 400 and answer["error"] == cli.stderr.strip().removeprefix("error: "), f"a misspelt parameter: {answer}")
    status, answer, _ = server.request("GET", "/api/graph")
    check(next(n for n in answer["nodes"] if n["name"] == "tree")["params"]["segment_length"] == 0.04, "the bad values were not applied")

    # A cook: the skeleton's arrays, as many nodes as `scatree run --node tree` reports.
    report_path = os.path.join(scratch, "tree_report.json")
    subprocess.run([scatree, "run", graph, "--node", "tree", "--report", report_path, "--quiet"], check=True)
    run_nodes = next(e for e in json.load(open(report_path))["nodes"] if e["name"] == "tree")["output"]["nodes"]
    status, answer, _ = server.request("POST", "/api/cook", {"node": "tree"})
    skeleton = answer.get("skeleton", {}) if status == 200 else {}
    count = skeleton.get("count", -1)

    def array(name, kind):  # a base64 typed array of the answer, as the page reads it
        return array_mod.array(kind, base64.b64decode(skeleton[name]))

    check(status == 200 and count == run_nodes and len(array("positions", "f")) == 3 * count and
          len(array("parent", "i")) == count and len(array("born", "i")) == count and len(array("radius", "f")) == count and
          array("parent", "i")[0] == -1 and all(0 <= p < i for i, p in enumerate(array("parent", "i")) if i > 0),
          f"cook tree: {count} nodes, the CLI {run_nodes}, parents before their children")
    check(answer["entry"]["output"]["nodes"] == run_nodes, "its report entry gives the same count")
    status, answer, _ = server.request("POST", "/api/cook", {"node": "tree"})
    check(status == 200 and all(e["cache"] == "hit" for e in answer["entries"] if e["name"] == "tree"),
          f"cooked again, the tree comes from the cache: {[(e['name'], e['cache']) for e in answer['entries']]}")
    status, answer, _ = server.request("POST", "/api/cook", {"node": "skeleton"})
    check(status == 400 and "writes files" in answer["error"], f"an output node is not cooked: {status} {answer}")

    # Cooks run one at a time. A newer cook request cancels the one running (409, "cancelled") and
    # drops the ones waiting (409); neither is an error at a parameter (400).
    results = {}

    def cook_in_background(key, node):
        results[key] = server.request("POST", "/api/cook", {"node": node})[:2]

    slow = threading.Thread(target=cook_in_background, args=("running", "tubes"))
    slow.start()
    time.sleep(0.3)
    # The older one cooks the slow tubes too (the cancelled cook left them uncached), so it is still
    # running or waiting when the newer one comes in, however fast a cancelled cook stops.
    waiting = [threading.Thread(target=cook_in_background, args=(key, node)) for key, node in (("older", "tubes"), ("newer", "tree"))]
    for thread in waiting:
        thread.start()
        time.sleep(0.1)
    for thread in [slow, *waiting]:
        thread.join()
    running_status, running_body = results["running"]
    check(running_status == 409 and running_body.get("cancelled") is True and running_body.get("superseded") is True,
          f"the running cook is cancelled by a newer one: {running_status} {running_body}")
    print(f"  (the cancelled cook {'stopped part-way' if running_body.get('stopped_early') else 'ran to its end: the engine has no per-cook cancellation'})")
    check(results["older"][0] == 409 and results["older"][1].get("superseded") is True and results["newer"][0] == 200,
          f"of two cooks behind it, the older is dropped and the newer cooks: {results['older'][0]} {results['newer'][0]}")

    # Saved without edits, the file is byte for byte the one read.
    status, answer, _ = server.request("POST", "/api/save", {})
    check(status == 200 and open(graph, "rb").read() == original, f"save without edits is byte-identical: {status} {answer}")

    # A burst of edits, each with its cook, as a slider dragged fast sends them: every superseded
    # cook answers 409, and the last edit's tree is the one served, as the CLI grows it.
    burst = [0.0411, 0.0437, 0.0463, 0.0489, 0.0515]
    results = {}
    threads = []
    for k, value in enumerate(burst):
        status, answer, _ = server.request("POST", "/api/set", {"node": "tree", "param": "segment_length", "value": value})
        check(status == 200, f"burst edit {value}: {status}")
        threads.append(threading.Thread(target=cook_in_background, args=(k, "radii")))
        threads[-1].start()
        time.sleep(0.03)
    for thread in threads:
        thread.join()
    statuses = [results[k][0] for k in range(len(burst))]
    check(all(s in (200, 409) for s in statuses) and statuses[-1] == 200 and
          all(results[k][1].get("superseded") for k in range(len(burst)) if results[k][0] == 409),
          f"a burst of {len(burst)} edits: every cook answers 200 or 409 (superseded), the last 200: {statuses}")
    subprocess.run([scatree, "run", graph, "--node", "radii", "--set", f"tree.segment_length={burst[-1]}", "--report", report_path, "--quiet"],
                   check=True)
    run_nodes = next(e for e in json.load(open(report_path))["nodes"] if e["name"] == "radii")["output"]["nodes"]
    served = results[len(burst) - 1][1]["skeleton"]["count"]
    check(served == run_nodes, f"the burst ends with the last edit's tree: {served} nodes, the CLI {run_nodes}")
    status, _, _ = server.request("POST", "/api/set", {"node": "tree", "param": "segment_length", "value": 0.04})

    # The set → cook round trip of the displayed skeleton, as the page makes it.
    times = []
    for value in [0.05, 0.045, 0.055, 0.05, 0.045]:
        start = time.perf_counter()
        status, _, _ = server.request("POST", "/api/set", {"node": "tree", "param": "segment_length", "value": value})
        status, answer, _ = server.request("POST", "/api/cook", {"node": "radii"})
        times.append(time.perf_counter() - start)
    print(f"set + cook radii round trip: median {statistics.median(times):.3f} s over {len(times)} edits "
          f"(server cook {answer['seconds']:.3f} s, {answer['skeleton']['count']} nodes)")

    # An edit, saved: the file differs in that value alone, and the CLI grows the same tree from it.
    status, answer, _ = server.request("POST", "/api/set", {"node": "tree", "param": "segment_length", "value": 0.05})
    status, cooked, _ = server.request("POST", "/api/cook", {"node": "tree"})
    status, answer, _ = server.request("POST", "/api/save", {"path": "edited.json"})
    edited_path = os.path.join(scene, "edited.json")
    check(status == 200 and os.path.exists(edited_path), f"save as edited.json: {status} {answer}")
    edited = open(edited_path, "rb").read().decode().splitlines()
    before_lines = original.decode().splitlines()
    changed = [(a, b) for a, b in zip(before_lines, edited) if a != b]
    check(len(edited) == len(before_lines) and changed == [('        "segment_length": 0.04,', '        "segment_length": 0.05,')],
          f"the saved file differs in segment_length alone: {changed}")
    subprocess.run([scatree, "run", edited_path, "--node", "tree", "--report", report_path, "--quiet"], check=True)
    run_nodes = next(e for e in json.load(open(report_path))["nodes"] if e["name"] == "tree")["output"]["nodes"]
    check(run_nodes == cooked["skeleton"]["count"], f"scatree run on the saved file: {run_nodes} nodes, served {cooked['skeleton']['count']}")
finally:
    code = server.stop()
    print(server.process.stderr.read()[-2000:], end="")
check(code == 0, f"scatree serve stops on SIGINT with 0: {code}")
check(open(graph, "rb").read() == original, "the served file is as it was")

# Every scene is written back byte for byte when saved without edits.
roundtrip = os.path.join(scratch, "roundtrip")
shutil.rmtree(roundtrip, ignore_errors=True)
shutil.copytree(os.path.join(source, "scenes"), roundtrip)
for name in sorted(f for f in os.listdir(roundtrip) if f.endswith(".json")):
    path = os.path.join(roundtrip, name)
    read = open(path, "rb").read()
    scene_server = Server(scatree, path)
    try:
        status, answer, _ = scene_server.request("POST", "/api/save", {})
    finally:
        scene_server.stop()
    check(status == 200 and open(path, "rb").read() == read, f"scenes/{name} saved without edits is byte-identical: {status}")

if failures:
    sys.exit(f"{len(failures)} failures")
print("all ok")
