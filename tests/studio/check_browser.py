"""The studio in a real browser (headless Chromium through Selenium, WebGL by SwiftShader), used as
a person uses it: the page loads with the token, the network and the viewport appear with pixels
drawn, a slider edit re-grows the tree (the status line gives a new node count, the canvas
changes), undo and redo re-grow either tree, the growth scrubber draws fewer segments, a bad value shows the CLI's text at the
parameter, Save writes the edit alone into the file, and a cook that fails shows the CLI's text in its node's panel with
the node marked, until a good value cooks.

usage: check_browser.py SCATREE SOURCE_DIR SCRATCH [SCREENSHOT.png]
"""
import json
import os
import re
import subprocess
import sys
import time

from selenium.webdriver.common.action_chains import ActionChains
from selenium.webdriver.common.by import By
from selenium.webdriver.support.ui import WebDriverWait

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from studio_browser import CANVAS_PIXELS, chromium, counter  # noqa: E402
from studio_server import Server, copy_default_scene  # noqa: E402

scatree, source, scratch = sys.argv[1:4]
screenshot = sys.argv[4] if len(sys.argv) > 4 else None
graph = copy_default_scene(source, os.path.join(scratch, "browser_scene"))
failures = []


def check(condition, message):
    print(("ok   " if condition else "FAIL ") + message)
    if not condition:
        failures.append(message)


def node_count(text):
    match = re.search(r"(\d+) nodes", text)
    return int(match.group(1)) if match else None


def cooks(driver):
    return counter(driver, "cooks")


server = Server(scatree, graph)
driver = None
try:
    driver = chromium()
    wait = WebDriverWait(driver, 60, poll_frequency=0.02)
    start = time.perf_counter()
    driver.get(server.url)
    wait.until(lambda d: d.find_elements(By.CSS_SELECTOR, "#network .node"))
    network_seconds = time.perf_counter() - start
    wait.until(lambda d: cooks(d) >= 1)
    cooked_seconds = time.perf_counter() - start
    timing = driver.execute_script("const t = performance.getEntriesByType('navigation')[0]; return [t.domContentLoadedEventEnd, t.loadEventEnd];")
    print(f"page load: DOMContentLoaded {timing[0] / 1000:.3f} s, load {timing[1] / 1000:.3f} s, network drawn {network_seconds:.3f} s, "
          f"first skeleton on screen {cooked_seconds:.3f} s")
    names = [e.get_attribute("data-node") for e in driver.find_elements(By.CSS_SELECTOR, "#network .node")]
    check(names == list(json.load(open(graph))["nodes"]), f"the network shows the scene's nodes: {names}")
    status = driver.find_element(By.ID, "status").text
    first = node_count(status)
    check(first is not None and first > 1000, f"the status line gives the node count: {status!r}")
    lit, first_hash, width, height = driver.execute_script(CANVAS_PIXELS)
    check(lit > 500, f"the viewport ({width}x{height}) has {lit} non-background pixels")

    # Select the growth node; its parameters come from the catalogue.
    driver.find_element(By.CSS_SELECTOR, '#network .node[data-node="tree"] rect').click()
    wait.until(lambda d: d.find_elements(By.CSS_SELECTOR, '#params .param[data-param="segment_length"] input[type=range]'))
    row = driver.find_element(By.CSS_SELECTOR, '#params .param[data-param="segment_length"]')
    check("length of every new segment" in row.get_attribute("title"), f"the doc is the tooltip: {row.get_attribute('title')!r}")
    check(len(driver.find_elements(By.CSS_SELECTOR, '#params .param[data-param="bias"] input[type=number]')) == 3,
          "a vector is three number fields")
    check(driver.find_element(By.CSS_SELECTOR, '#params .param[data-param="seed"] input').get_attribute("value") == "$SEED",
          "an expression is shown as text")

    # Drag the slider (its value, then the change event a release sends).
    slider = row.find_element(By.CSS_SELECTOR, "input[type=range]")
    done = cooks(driver)
    start = time.perf_counter()
    driver.execute_script("arguments[0].value = 0.06; arguments[0].dispatchEvent(new Event('input'));"
                          "arguments[0].dispatchEvent(new Event('change'));", slider)
    wait.until(lambda d: cooks(d) > done)
    status = driver.find_element(By.ID, "status").text
    print(f"slider edit to the new skeleton on screen: {time.perf_counter() - start:.3f} s (status line: {status})")
    second = node_count(status)
    check(second is not None and second != first, f"after segment_length 0.06 the node count changed: {first} -> {second} ({status!r})")
    lit, second_hash, _, _ = driver.execute_script(CANVAS_PIXELS)
    check(lit > 500 and second_hash != first_hash, f"and so did the canvas pixels ({lit} lit)")

    # Undo grows the first tree again; redo the edited one.
    for button, expected in (("undo", first), ("redo", second)):
        done = cooks(driver)
        driver.find_element(By.ID, button).click()
        wait.until(lambda d: cooks(d) > done)
        count = node_count(driver.find_element(By.ID, "status").text)
        check(count == expected, f"{button}: {count} nodes, expected {expected}")
    check(driver.find_element(By.CSS_SELECTOR, '#params .param[data-param="segment_length"] input[type=number]').get_attribute("value") == "0.06",
          "the field shows the redone value")
    row = driver.find_element(By.CSS_SELECTOR, '#params .param[data-param="segment_length"]')

    # The scrubber at half draws fewer segments, without a cook.
    scrubber = driver.find_element(By.ID, "scrubber")
    done = cooks(driver)
    driver.execute_script("arguments[0].value = Math.round(arguments[0].max / 2); arguments[0].dispatchEvent(new Event('input'));", scrubber)
    shown = driver.find_element(By.ID, "scrubber-value").text
    half = int(re.search(r"\((\d+) segments\)", shown).group(1))
    lit_half, _, _, _ = driver.execute_script(CANVAS_PIXELS)
    check(0 < half < second - 1 and lit_half < lit and cooks(driver) == done,
          f"the scrubber at half: {shown!r}, {lit_half} lit pixels against {lit}")

    # A bad value: the CLI's text at the parameter, and the tree stays.
    number = row.find_element(By.CSS_SELECTOR, "input[type=number]")
    driver.execute_script("arguments[0].value = -1; arguments[0].dispatchEvent(new Event('change'));", number)
    wait.until(lambda d: d.find_element(By.CSS_SELECTOR, '#params .param[data-param="segment_length"] .error').text)
    shown_error = driver.find_element(By.CSS_SELECTOR, '#params .param[data-param="segment_length"] .error').text
    cli = subprocess.run([scatree, "check", graph, "--set", "tree.segment_length=-1"], capture_output=True, text=True)
    check(shown_error == cli.stderr.strip().removeprefix("error: "), f"the parameter shows the CLI's text: {shown_error!r}")
    check(cooks(driver) == done, "and nothing was cooked")
    # Save: the file differs from the scene in the edited value alone.
    driver.find_element(By.ID, "save").click()
    wait.until(lambda d: d.find_element(By.ID, "status").text.startswith("saved "))
    changed = [(a, b) for a, b in zip(open(os.path.join(source, "scenes", "default.json")).read().splitlines(),
                                       open(graph).read().splitlines()) if a != b]
    check(changed == [('        "segment_length": 0.04,', '        "segment_length": 0.06,')], f"Save changed segment_length alone: {changed}")

    # A cook that fails (a voxel too small for the budget): the CLI's text in the failing node's
    # panel, the node marked in the network; a good value clears both.
    driver.find_element(By.CSS_SELECTOR, '#network .node[data-node="tubes"] rect').click()
    # (an expression, "0.008/sqrt($DETAIL)", so a text field)
    voxel = wait.until(lambda d: d.find_element(By.CSS_SELECTOR, '#params .param[data-param="voxel_size"] input[type=text]'))
    expression = voxel.get_attribute("value")
    done = cooks(driver)
    driver.execute_script("arguments[0].value = '0.00002'; arguments[0].dispatchEvent(new Event('change'));", voxel)
    wait.until(lambda d: cooks(d) > done)  # the displayed skeleton does not need the tubes: it cooks
    display = driver.find_element(By.CSS_SELECTOR, '#network .node[data-node="tubes"]')
    ActionChains(driver).double_click(display.find_element(By.TAG_NAME, "rect")).perform()
    shown = wait.until(lambda d: d.find_element(By.CSS_SELECTOR, "#params .cook-error").text)
    cli = subprocess.run([scatree, "run", graph, "--node", "tubes", "--set", "tubes.voxel_size=0.00002"], capture_output=True, text=True)
    check(cli.returncode == 1 and shown == cli.stderr.strip().splitlines()[-1].removeprefix("error: "),
          f"the failed cook's error is the CLI's text, in its node's panel: {shown!r}")
    check(driver.find_elements(By.CSS_SELECTOR, '#network .node.failed[data-node="tubes"]') and
          len(driver.find_elements(By.CSS_SELECTOR, "#network .node.failed")) == 1, "the network marks the failed node alone")
    check("error" in driver.find_element(By.ID, "status").get_attribute("class"), "the status line shows the error too")
    done = cooks(driver)
    voxel = driver.find_element(By.CSS_SELECTOR, '#params .param[data-param="voxel_size"] input')
    driver.execute_script("arguments[0].value = arguments[1]; arguments[0].dispatchEvent(new Event('change'));", voxel, expression)
    wait.until(lambda d: cooks(d) > done)
    check(not driver.find_elements(By.CSS_SELECTOR, "#params .cook-error") and not driver.find_elements(By.CSS_SELECTOR, "#network .node.failed"),
          "a good value cooks and clears the error")
    done = cooks(driver)
    ActionChains(driver).double_click(driver.find_element(By.CSS_SELECTOR, '#network .node[data-node="radii"] rect')).perform()
    wait.until(lambda d: cooks(d) > done)
    if screenshot:
        driver.execute_script("arguments[0].value = arguments[0].max; arguments[0].dispatchEvent(new Event('input'));", scrubber)
        driver.save_screenshot(screenshot)
        print(f"screenshot {screenshot}")
    # The refused bad value is a 400 the browser logs; anything else is a fault of the page.
    driver.refresh()
    wait.until(lambda d: cooks(d) >= 1)
    timing = driver.execute_script("const t = performance.getEntriesByType('navigation')[0]; return [t.domContentLoadedEventEnd, t.loadEventEnd];")
    print(f"page reload: DOMContentLoaded {timing[0] / 1000:.3f} s, load {timing[1] / 1000:.3f} s")
    # (and the failed cook's a 400 of /api/cook)
    logs = [entry for entry in driver.get_log("browser") if entry["level"] == "SEVERE" and "/api/set - " not in entry["message"] and
            "/api/cook - " not in entry["message"]]
    check(not logs, f"no errors in the browser console: {logs}")
finally:
    if driver:
        driver.quit()
    server.stop()

if failures:
    sys.exit(f"{len(failures)} failures")
print("all ok")
