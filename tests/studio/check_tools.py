"""The studio's viewport layers and tools in a real browser (headless Chromium through Selenium,
WebGL by SwiftShader), on the default scene at DETAIL 0.3:
- the attraction points layer: as many points as the scatter made, as many killed as the growth
  reports, and the pixels change when it is shown and when it is coloured by killed and alive;
- the skeleton coloured by radius, and drawn as tubes of its radii; the leaf spots (as many as
  the skeleton carries);
- the crown's gizmo dragged with the mouse: the file_mesh's translate changes on the server and
  the tree re-grows;
- the mesh of the displayed convert_vdb node (as many triangles as its report gives);
- Save as (and a refused path), then the Embree preview of the edited graph, byte for byte the
  PNG that `scatree run` writes from the saved file; a POV-Ray frame;
- Randomize twice, then the first thumbnail opens the first tree again (same parameters, same
  skeleton arrays).
With SCATREE_STUDIO_SCREENSHOT=PATH it saves a screenshot of the page there (docs/studio.png).

usage: check_tools.py SCATREE SOURCE_DIR SCRATCH
"""
import base64
import json
import os
import subprocess
import sys

from selenium.webdriver.common.action_chains import ActionChains
from selenium.webdriver.common.by import By
from selenium.webdriver.support.ui import WebDriverWait

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from studio_browser import CANVAS_PIXELS, chromium, counter  # noqa: E402
from studio_server import Server, copy_default_scene  # noqa: E402

scatree, source, scratch = sys.argv[1:4]
screenshot = os.environ.get("SCATREE_STUDIO_SCREENSHOT")
scene = os.path.join(scratch, "tools_scene")
graph = copy_default_scene(source, scene)
failures = []


def check(condition, message):
    print(("ok   " if condition else "FAIL ") + message)
    if not condition:
        failures.append(message)


def entry(answer, name):
    return next((e for e in answer["entries"] if e["name"] == name), None)


LAST_COOK = "return window.studio.state.lastCook"
COUNTS = "return window.studio.viewport.counts"
# The displayed skeleton as the page holds it, and the graph's parameters, for comparing trees.
TREE_STATE = """
const s = window.studio.state;
return JSON.stringify({skeleton: s.lastCook.skeleton, params: s.graph.nodes.map((n) => [n.name, n.type, n.params])});
"""

server = Server(scatree, graph, "--var", "DETAIL=0.3")
driver = None
try:
    driver = chromium()
    wait = WebDriverWait(driver, 240, poll_frequency=0.05)
    driver.get(server.url)
    wait.until(lambda d: counter(d, "cooks") >= 1)
    lit, base_hash, _, _ = driver.execute_script(CANVAS_PIXELS)
    check(driver.execute_script(COUNTS)["points"] == 0, "the points layer is off at first, and empty")

    # Attraction points: shown, they come with a cook (a cache hit) and change the pixels; by
    # killed/alive they change again.
    cooks = counter(driver, "cooks")
    driver.find_element(By.CSS_SELECTOR, '#layers input[data-layer="points"]').click()
    wait.until(lambda d: counter(d, "cooks") > cooks)
    answer = driver.execute_script(LAST_COOK)
    counts = driver.execute_script(COUNTS)
    grown = entry(answer, answer["points"]["grow_node"])["output"]
    scattered = entry(answer, answer["points"]["node"])["output"]["points"]
    check(counts["points"] == scattered and counts["points"] == grown["points"],
          f"the points layer holds the scatter's {scattered} points: {counts['points']}")
    check(abs(counts["killed"] - grown["killed"]) <= max(2, grown["points"] // 500),
          f"killed points (no node within their kill distance): {counts['killed']}, the growth reports {grown['killed']}")
    lit_points, points_hash, _, _ = driver.execute_script(CANVAS_PIXELS)
    check(lit_points >= lit and points_hash != base_hash, f"showing the points changes the pixels ({lit} -> {lit_points} lit)")
    driver.execute_script("const s = document.getElementById('point-colour'); s.value = 'alive'; s.dispatchEvent(new Event('change'));")
    _, alive_hash, _, _ = driver.execute_script(CANVAS_PIXELS)
    check(alive_hash != points_hash, "colouring the points by killed/alive changes the pixels")
    driver.find_element(By.CSS_SELECTOR, '#layers input[data-layer="points"]').click()

    # The skeleton by radius, and the leaf spots.
    driver.execute_script("const s = document.getElementById('skeleton-colour'); s.value = 'radius'; s.dispatchEvent(new Event('change'));")
    _, radius_hash, _, _ = driver.execute_script(CANVAS_PIXELS)
    check(radius_hash != base_hash, "the skeleton coloured by radius changes the pixels")
    # Its radii as tubes: 12 triangles a segment, more pixels than one-pixel lines; lines again
    # cover what they did.
    lit_lines = driver.execute_script(CANVAS_PIXELS)[0]
    driver.find_element(By.ID, "skeleton-tubes").click()
    tubes = driver.execute_script(COUNTS)
    lit_tubes, tubes_hash, _, _ = driver.execute_script(CANVAS_PIXELS)
    check(tubes["tube_triangles"] == 12 * tubes["segments"] and tubes["segments"] > 1000,
          f"the radii as tubes: {tubes['tube_triangles']} triangles for {tubes['segments']} segments")
    check(lit_tubes > lit_lines and tubes_hash != radius_hash, f"tubes cover more of the canvas than lines ({lit_lines} -> {lit_tubes} lit)")
    driver.find_element(By.ID, "skeleton-tubes").click()
    lit_back, back_hash, _, _ = driver.execute_script(CANVAS_PIXELS)
    # (not bit for bit: the layers are added to the scene again, in another order)
    check(abs(lit_back - lit_lines) <= lit_lines // 100 and back_hash != tubes_hash and driver.execute_script(COUNTS)["tube_triangles"] == 0,
          f"lines again cover what they did: {lit_back} lit against {lit_lines}")
    leaves = answer["skeleton"]["leaves"]["count"]
    check(counts["leaves"] == leaves and leaves > 0, f"the leaf spots layer: {counts['leaves']} of {leaves}")
    driver.find_element(By.CSS_SELECTOR, '#layers input[data-layer="leaves"]').click()
    _, no_leaves_hash, _, _ = driver.execute_script(CANVAS_PIXELS)
    check(no_leaves_hash != radius_hash, "hiding the leaf spots changes the pixels")

    # Drag the crown's gizmo (a box from the file_mesh's bounds) to the right.
    crown_translate = json.load(open(graph))["nodes"]["crown"]["params"]["translate"]
    _, before_gizmos, _, _ = driver.execute_script(CANVAS_PIXELS)
    driver.find_element(By.CSS_SELECTOR, '#layers input[data-layer="gizmos"]').click()
    _, gizmos_hash, _, _ = driver.execute_script(CANVAS_PIXELS)
    primitives = [n for n, spec in json.load(open(graph))["nodes"].items() if spec["type"] in ("sphere", "box", "torus", "cone")]
    check(counts["gizmos"] == 1 + len(primitives) and gizmos_hash != before_gizmos,
          f"gizmos shown: {counts['gizmos']} (the crown and {primitives}), and they change the pixels")
    canvas = driver.find_element(By.CSS_SELECTOR, "#viewport canvas")
    x, y = driver.execute_script("return window.studio.viewport.gizmoOnScreen('crown')")
    size = canvas.size
    cooks, before_nodes = counter(driver, "cooks"), answer["skeleton"]["count"]
    ActionChains(driver).move_to_element_with_offset(canvas, int(x - size["width"] / 2), int(y - size["height"] / 2)) \
        .click_and_hold().move_by_offset(40, 0).move_by_offset(40, 0).release().perform()
    wait.until(lambda d: counter(d, "moves") >= 1 and counter(d, "cooks") > cooks)
    _, graph_answer, _ = server.request("GET", "/api/graph")
    translate = next(n for n in graph_answer["nodes"] if n["name"] == "crown")["params"]["translate"]
    moved = driver.execute_script(LAST_COOK)
    check(translate != crown_translate and abs(translate[1] - crown_translate[1]) < 0.05,
          f"the drag moved the crown sideways on the server: translate {crown_translate} -> {translate}")
    check(any(e["name"] == "crown" and e["cache"] == "miss" for e in moved["entries"]) and moved["skeleton"]["count"] != before_nodes,
          f"and the tree grew again: {before_nodes} -> {moved['skeleton']['count']} nodes")

    # The mesh: display the convert_vdb node.
    cooks = counter(driver, "cooks")
    ActionChains(driver).double_click(driver.find_element(By.CSS_SELECTOR, '#network .node[data-node="mesh"] rect')).perform()
    wait.until(lambda d: counter(d, "cooks") > cooks)
    mesh_answer = driver.execute_script(LAST_COOK)
    counts = driver.execute_script(COUNTS)
    faces = entry(mesh_answer, "mesh")["output"].get("faces")
    lit_mesh, mesh_hash, _, _ = driver.execute_script(CANVAS_PIXELS)
    check(mesh_answer["node"] == "mesh" and counts["triangles"] > 1000 and counts["triangles"] == faces,
          f"the mesh layer: {counts['triangles']} triangles, the report {faces}")
    check(mesh_hash != gizmos_hash, f"and it is drawn ({lit_mesh} lit pixels)")

    # Save as: a refused path, then a copy beside the graph.
    saves = counter(driver, "saves")
    driver.find_element(By.ID, "save-as-path").send_keys("../outside.json")
    driver.find_element(By.ID, "save-as").click()
    wait.until(lambda d: counter(d, "saves") > saves)
    status = driver.find_element(By.ID, "status")
    check("error" in status.get_attribute("class") and not os.path.exists(os.path.join(scratch, "outside.json")),
          f"Save as ../outside.json is refused: {status.text!r}")
    driver.find_element(By.ID, "save-as-path").clear()
    driver.find_element(By.ID, "save-as-path").send_keys("copy.json")
    driver.find_element(By.ID, "save-as").click()
    wait.until(lambda d: counter(d, "saves") > saves + 1)
    copy = os.path.join(scene, "copy.json")
    saved = json.load(open(copy)) if os.path.exists(copy) else {}
    check(saved.get("nodes", {}).get("crown", {}).get("params", {}).get("translate") == translate,
          f"Save as copy.json wrote the moved crown: {driver.find_element(By.ID, 'status').text!r}")

    # The Embree preview at the current parameters: the PNG `scatree run` writes from the copy.
    driver.find_element(By.ID, "render-preview").click()
    wait.until(lambda d: counter(d, "renders") >= 1)
    size = driver.execute_script("const i = document.getElementById('render-image'); return [i.naturalWidth, i.naturalHeight];")
    check(size == [480, 270], f"the preview image is shown at the node's resolution: {size}")
    page_png = base64.b64decode(driver.execute_script("return document.getElementById('render-image').src").split(",", 1)[1])
    out = os.path.join(scratch, "tools_run")
    subprocess.run([scatree, "run", copy, "--var", "DETAIL=0.3", "--var", f"OUT={out}", "--node", "preview", "--quiet"], check=True)
    check(page_png == open(os.path.join(out, "preview.0001.png"), "rb").read(),
          f"and it is byte for byte the preview `scatree run` renders from the saved copy ({len(page_png)} bytes)")
    print(driver.find_element(By.ID, "render-caption").text)

    # A POV-Ray frame (its EXR tone-mapped to PNG).
    driver.find_element(By.ID, "render-povray").click()
    wait.until(lambda d: counter(d, "renders") >= 2)
    size = driver.execute_script("const i = document.getElementById('render-image'); return [i.naturalWidth, i.naturalHeight];")
    spread = driver.execute_script("""
      const i = document.getElementById('render-image'), c = document.createElement('canvas');
      c.width = i.naturalWidth; c.height = i.naturalHeight;
      const g = c.getContext('2d'); g.drawImage(i, 0, 0);
      const d = g.getImageData(0, 0, c.width, c.height).data;
      let lo = 255, hi = 0;
      for (let k = 0; k < d.length; k += 4) { lo = Math.min(lo, d[k + 1]); hi = Math.max(hi, d[k + 1]); }
      return hi - lo;""")
    check(size == [480, 270] and spread > 50, f"the POV-Ray frame is shown: {size}, green spread {spread}")
    print(driver.find_element(By.ID, "render-caption").text)

    # Randomize twice; the first thumbnail opens the first tree again.
    trees = []
    for k in (1, 2):
        loads = counter(driver, "loads")
        driver.find_element(By.ID, "randomize").click()
        wait.until(lambda d: counter(d, "loads") > loads)
        trees.append(driver.execute_script(TREE_STATE))
    thumbnails = driver.find_elements(By.CSS_SELECTOR, "#gallery img")
    check(len(thumbnails) == 2 and trees[0] != trees[1], f"two random trees in the gallery: {len(thumbnails)}")
    loads = counter(driver, "loads")
    thumbnails[0].click()
    wait.until(lambda d: counter(d, "loads") > loads)
    again = driver.execute_script(TREE_STATE)
    first = json.loads(trees[0])
    check(again == trees[0], f"the first thumbnail opens the first tree again: {first['skeleton']['count']} nodes, same arrays and parameters")
    check(driver.find_element(By.CSS_SELECTOR, "#gallery img.current").get_attribute("data-id") == "1", "and marks it current")

    # The served graph opens again from the gallery, with its edits gone.
    loads = counter(driver, "loads")
    driver.find_element(By.ID, "open-served").click()
    wait.until(lambda d: counter(d, "loads") > loads)
    served = json.loads(driver.execute_script(TREE_STATE))
    check([n[0] for n in served["params"]] == list(json.load(open(graph))["nodes"]) and
          next(p for name, _, p in served["params"] if name == "crown")["translate"] == crown_translate,
          "'served graph' opens the scene again, as in its file")
    check(driver.execute_script(COUNTS)["gizmos"] == 1 + len(primitives),
          "and its crown's gizmo is back (its bounds asked for, though everything was a cache hit)")

    if screenshot:
        cooks = counter(driver, "cooks")
        driver.execute_script("const s = document.getElementById('point-colour'); s.value = 'cloud'; s.dispatchEvent(new Event('change'));"
                              "const k = document.getElementById('skeleton-colour'); k.value = 'depth'; k.dispatchEvent(new Event('change'));"
                              "document.getElementById('render').hidden = true; document.getElementById('params-panel').scrollTop = 0;")
        driver.find_element(By.CSS_SELECTOR, '#layers input[data-layer="points"]').click()
        wait.until(lambda d: counter(d, "cooks") > cooks)
        driver.save_screenshot(screenshot)
        print(f"screenshot {screenshot} ({os.path.getsize(screenshot)} bytes)")

    logs = [e for e in driver.get_log("browser") if e["level"] == "SEVERE" and "/api/save - " not in e["message"]]
    check(not logs, f"no errors in the browser console: {logs}")
finally:
    if driver:
        driver.quit()
    server.stop()

if failures:
    sys.exit(f"{len(failures)} failures")
print("all ok")
