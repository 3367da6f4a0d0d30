#!/usr/bin/env python3
"""The presets as rop_povray renders them today (issue 13 item 1, the study's second round): each
candidate goes through the strip path's two passes (a prepass at a fraction of the size, saving its
radiosity samples; then the whole frame loading them, as one strip) or through one process (a
preview below 720 rows), and is compared against a reference that is affordable on two cores: a
window of the 640x360 frame holding the crown, the trunk and its shadow (columns 200-439, rows
40-319: 29% of the frame and nearly all its hard pixels), rendered at the study's REFERENCE
settings (about 4x the final preset) from a full-size prepass at those settings.

  build/venv/bin/python tests/bench/povray/window.py --base DIR [--work DIR] [names...]

DIR holds a frame's .pov and .inc, kept with --set turntable.keep_scene=true (e.g. the default
scene's frame 1 at quality preview). The reference takes about 15 minutes of two cores, each
candidate 0.3-2.5 minutes of one; renders are cached in --work. Prints per candidate: POV-Ray CPU
seconds (both passes, parsing included), radiosity samples of each pass, and the metric of
study.py (mean and p99 of the alpha-weighted luminance error) on the window, and on 4x4 blocks.
"""

import argparse
import json
import os
import re
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import povstudy as ps  # noqa: E402

# What src/render/povray.cpp writes (kPreview, kFinal), and the candidates of 2026-12-17.
PREVIEW = dict(count=20, error_bound=0.6, nearest_count=5, pe=0.04, light=3, adaptive=0, aa="0.3", depth=1, div=4)
FINAL = dict(count=60, error_bound=0.6, nearest_count=10, pe=0.01, light=5, adaptive=1, aa="0.1", depth=3, div=4)
REFERENCE = dict(count=400, error_bound=0.3, nearest_count=20, pe=0.005, light=10, adaptive=1, aa="0.05", depth=3, div=1,
                 threads=2)
WINDOW = (200, 440, 40, 320)  # columns [a, b), rows [c, d) of the 640x360 frame


def v(base, **changes):
    out = dict(base)
    out.update(changes)
    return out


CANDIDATES = {
    "final": FINAL,
    "final c40": v(FINAL, count=40),
    "final L4 adaptive 0": v(FINAL, light=4, adaptive=0),
    "final c40 L4 a0": v(FINAL, count=40, light=4, adaptive=0),
    "final e0.8": v(FINAL, error_bound=0.8),
    "final A0.2 R2": v(FINAL, aa="0.2", depth=2),
    "final A0.1 R2": v(FINAL, aa="0.1", depth=2),
    "final prepass 1/2": v(FINAL, div=2),
    "final point light": v(FINAL, light=0),
    "preview (before)": v(PREVIEW, count=40, adaptive=1),
    "preview": PREVIEW,
    "preview L2 e1.0": v(PREVIEW, light=2, error_bound=1.0),
    "preview max_reuse 0.1": v(PREVIEW, radiosity="maximum_reuse 0.1"),
    "preview max_reuse 0.05": v(PREVIEW, radiosity="maximum_reuse 0.05"),
    "preview single": v(PREVIEW, single=True),
    "preview single max_reuse 0.1": v(PREVIEW, single=True, radiosity="maximum_reuse 0.1"),
}


def scene(text, c, role):
    """The frame's scene with candidate c's settings, for role pre (the prepass), strip or single."""
    pretrace = "pretrace_start 1 pretrace_end 1" if role == "strip" else "pretrace_start 0.08 pretrace_end %g" % c["pe"]
    rad = "radiosity { count %d error_bound %g recursion_limit 1 %s nearest_count %d low_error_factor 0.5%s%s }" % (
        c["count"], c["error_bound"], pretrace, c["nearest_count"], " always_sample off" if role == "strip" else "",
        (" " + c["radiosity"]) if c.get("radiosity") else "")
    out, n = re.subn(r"radiosity \{[^}]*\}", rad, text, count=1)
    if n != 1:
        raise SystemExit("no radiosity block in the scene")
    if role == "pre" or c["light"] == 0:
        out = re.sub(r" area_light <[^>]*>, <[^>]*>, \d+, \d+ adaptive \d+ circular orient", "", out, count=1)
    else:
        out = re.sub(r"(area_light <[^>]*>, <[^>]*>, )\d+, \d+ adaptive \d+",
                     lambda m: m.group(1) + "%d, %d adaptive %d" % (c["light"], c["light"], c["adaptive"]), out, count=1)
    return out


def render(base_text, work, c, width, height, window=None):
    """Renders candidate c (cached by its settings); returns its result dict."""
    key = ps.sha(json.dumps(c, sort_keys=True), "%dx%d" % (width, height), json.dumps(window))
    meta = os.path.join(work, key + ".json")
    if os.path.exists(meta):
        return json.load(open(meta))
    threads = "+WT%d" % c.get("threads", 1)
    aa = ["+A" + c["aa"], "+R%d" % c["depth"], "+AM2"]
    common = ["+FE", "+UA", "-D", "-J", threads]
    result = dict(settings=c, exr=os.path.join(work, key + ".exr"), pre_cpu=0.0, pre_samples=0)
    if c.get("single"):
        open(os.path.join(work, key + ".pov"), "w").write(scene(base_text, c, "single"))
        _, s = ps.run(["povray", "+I%s.pov" % key, "+W%d" % width, "+H%d" % height] + common + aa + ["+O%s.exr" % key], work,
                      os.path.join(work, key + ".log"))
    else:
        d = c["div"]
        open(os.path.join(work, key + ".pre.pov"), "w").write(scene(base_text, c, "pre"))
        open(os.path.join(work, key + ".st.pov"), "w").write(scene(base_text, c, "strip"))
        _, p = ps.run(["povray", "+I%s.pre.pov" % key, "+W%d" % -(-width // d), "+H%d" % -(-height // d)] + common +
                      ["-A", "-RVP", "+RFO", "Radiosity_File_Name=%s.rad" % key, "+O%s.pre.exr" % key], work,
                      os.path.join(work, key + ".pre.log"))
        result.update(pre_cpu=p["cpu"], pre_samples=p["rad_samples"])
        crop = []
        if window:
            a, b, top, bottom = window
            crop = ["+SC%d" % (a + 1), "+EC%d" % b, "+SR%d" % (top + 1), "+ER%d" % bottom]
        _, s = ps.run(["povray", "+I%s.st.pov" % key, "+W%d" % width, "+H%d" % height] + common + aa +
                      ["+RFI", "Radiosity_File_Name=%s.rad" % key] + crop + ["+O%s.exr" % key], work,
                      os.path.join(work, key + ".st.log"))
    result.update(cpu=result["pre_cpu"] + s["cpu"], samples=s["rad_samples"])
    json.dump(result, open(meta, "w"))
    return result


def crop(img):
    a, b, top, bottom = WINDOW
    return img[top:bottom, a:b] if img.shape[0] == 360 else img


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--base", default="/work/povray-study/base")
    ap.add_argument("--work", default="/work/povray-study/work-window")
    ap.add_argument("names", nargs="*", help="candidates to render (default: all)")
    args = ap.parse_args()
    os.makedirs(args.work, exist_ok=True)
    pov, inc = ps.find_scene(args.base)
    text = open(pov).read()
    link = os.path.join(args.work, os.path.basename(inc))
    if not os.path.exists(link):
        os.symlink(os.path.abspath(inc), link)
    print("reference: the window at %s ..." % json.dumps(REFERENCE), file=sys.stderr, flush=True)
    ref = crop(ps.read_exr(render(text, args.work, REFERENCE, 640, 360, WINDOW)["exr"]))
    print("%-22s %7s %9s %9s %8s %8s %10s %10s" % ("candidate", "cpu s", "samples1", "samples2", "mean %", "p99 %",
                                                 "4x4 mean", "4x4 p99"))
    for name in args.names or CANDIDATES:
        r = render(text, args.work, CANDIDATES[name], 640, 360)
        img = crop(ps.read_exr(r["exr"]))
        mean, p99, _ = ps.compare(img, ref)
        mean4, p994, _ = ps.compare(ps.box(img), ps.box(ref))
        print("%-22s %7.1f %9d %9d %8.2f %8.2f %10.2f %10.2f" % (name, r["cpu"], r["pre_samples"], r["samples"], 100 * mean,
                                                              100 * p99, 100 * mean4, 100 * p994), flush=True)


if __name__ == "__main__":
    main()
