"""The studio's latencies on a copy of the default scene (issue 16's targets):
- a parameter edit of the growth to the new skeleton, request to response (/api/set then
  /api/cook of the displayed node): target <= 0.3 s;
- the Embree preview image (/api/render of rop_preview): target <= 1 s;
- the page load in headless Chromium (DOMContentLoaded, load, and the first skeleton on screen):
  target <= 1 s. Skipped with --no-browser.
Prints medians; asserts nothing.

usage: bench_studio.py SCATREE SOURCE_DIR SCRATCH [--edits N] [--no-browser] [--var NAME=value ...]
"""
import argparse
import os
import statistics
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from studio_server import Server, copy_default_scene  # noqa: E402

parser = argparse.ArgumentParser()
parser.add_argument("scatree")
parser.add_argument("source")
parser.add_argument("scratch")
parser.add_argument("--edits", type=int, default=9)
parser.add_argument("--no-browser", action="store_true")
parser.add_argument("--var", action="append", default=[])
args = parser.parse_args()

graph = copy_default_scene(args.source, os.path.join(args.scratch, "bench_scene"))
extra = [a for v in args.var for a in ("--var", v)]


def timed(server, method, target, body=None):
    start = time.perf_counter()
    status, answer, _ = server.request(method, target, body)
    if status != 200:
        raise RuntimeError(f"{target}: {status} {answer}")
    return time.perf_counter() - start, answer


server = Server(args.scatree, graph, *extra)
try:
    timed(server, "POST", "/api/cook", {"node": "radii"})  # the first cook fills the cache
    sets, cooks, round_trips, server_cooks = [], [], [], []
    for k in range(args.edits):
        value = round(0.035 + 0.001 * k, 4)
        set_seconds, _ = timed(server, "POST", "/api/set", {"node": "tree", "param": "segment_length", "value": value})
        cook_seconds, answer = timed(server, "POST", "/api/cook", {"node": "radii"})
        sets.append(set_seconds)
        cooks.append(cook_seconds)
        round_trips.append(set_seconds + cook_seconds)
        server_cooks.append(answer["seconds"])
    nodes = answer["skeleton"]["count"]
    print(f"edit segment_length -> new skeleton ({nodes} nodes): median "
          f"{statistics.median(round_trips):.3f} s request to response (set {statistics.median(sets):.3f} s, "
          f"cook {statistics.median(cooks):.3f} s, of it in the server {statistics.median(server_cooks):.3f} s) over {args.edits} edits")
    with_points = []
    for k in range(3):
        timed(server, "POST", "/api/set", {"node": "tree", "param": "segment_length", "value": round(0.05 + 0.001 * k, 4)})
        seconds, answer = timed(server, "POST", "/api/cook", {"node": "radii", "points": True})
        with_points.append(seconds)
    print(f"the same with the points layer on ({answer['points']['count']} points, {answer['points']['killed']} killed): "
          f"median cook {statistics.median(with_points):.3f} s")
    renders = []
    for _ in range(3):
        seconds, answer = timed(server, "POST", "/api/render", {"node": "preview"})
        renders.append(seconds)
    print(f"Embree preview {answer['width']}x{answer['height']}: median {statistics.median(renders):.3f} s request to response "
          f"(server {answer['seconds']:.3f} s)")

    if not args.no_browser:
        from selenium.webdriver.common.by import By  # noqa: E402
        from selenium.webdriver.support.ui import WebDriverWait  # noqa: E402
        from studio_browser import chromium, counter  # noqa: E402
        driver = chromium()
        try:
            loads = []
            for _ in range(3):
                start = time.perf_counter()
                driver.get(server.url)
                WebDriverWait(driver, 60, poll_frequency=0.01).until(lambda d: counter(d, "cooks") >= 1)
                first_skeleton = time.perf_counter() - start
                timing = driver.execute_script(
                    "const t = performance.getEntriesByType('navigation')[0]; return [t.domContentLoadedEventEnd, t.loadEventEnd];")
                loads.append((timing[0] / 1000, timing[1] / 1000, first_skeleton))
                assert driver.find_elements(By.CSS_SELECTOR, "#network .node")
            print("page load: " + "; ".join(f"DOMContentLoaded {a:.3f} s, load {b:.3f} s, first skeleton on screen {c:.3f} s"
                                            for a, b, c in loads))
        finally:
            driver.quit()
finally:
    server.stop()
