#!/usr/bin/env python3
"""Quality/time study of POV-Ray settings for rop_povray's presets (issue 13 item 1).

Takes a scene written by rop_povray (a .pov and its geometry .inc, e.g. kept with
--set turntable.keep_scene=true), writes variants of the .pov with other radiosity settings, area
light samples and antialiasing, renders each with the flags src/render/povray.cpp uses (+FE +UA -D -J
+WT1 ...) and compares it against a reference rendered at about 4x the final candidates' settings
(REFERENCE below). Prints a table: settings, wall time, CPU time, mean error, p99 error, p99 of 4x4 block
averages (a diagnostic, not part of the bar), pass/fail. Renders are cached in --work by a hash
of the scene text and flags, so a second run only prints.

  build/venv/bin/python tests/bench/povray/study.py --base /work/povray-study/base probe
  build/venv/bin/python tests/bench/povray/study.py --base /work/povray-study/base final
  build/venv/bin/python tests/bench/povray/study.py --base /work/povray-study/base preview
  build/venv/bin/python tests/bench/povray/study.py --base ... --size 1280x720 chosen
  build/venv/bin/python tests/bench/povray/study.py --base ... custom 'count=200,error_bound=0.6,light=4,aa=0.1'

The metric (per variant, against the reference at the same size):
  Y      = Rec.709 luminance of linear RGB: 0.2126 R + 0.7152 G + 0.0722 B
  a      = the reference's alpha, clamped to [0, 1]
  mean   = sum(a |Y_c - Y_r|) / sum(a Y_r)
  p99    = the alpha-weighted 99th percentile of |Y_c - Y_r| / max(Y_r, 0.1 * mean_a(Y_r)),
           mean_a(Y_r) = sum(a Y_r) / sum(a)
  final passes with mean <= 1% and p99 <= 5%; preview with mean <= 3% and p99 <= 15%.
"""

import argparse
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import povstudy as ps  # noqa: E402

# The reference: about 4x today's final preset in every direction that costs time.
# The brief suggested count 1600, error_bound 0.1-0.2; measured here, count 1600 alone (recursion 1, error_bound
# 0.4, no antialiasing) costs 727 CPU s at 640x360 and recursion 2 multiplies radiosity time by ~6.7, so that
# reference would take most of a day on this machine. This one is ~2x today's final in count, 1.6x finer
# error bound, 2x nearest_count, 2x finer pretrace end, 2x the light samples with more adaptive depth, 4x finer
# antialiasing threshold and one more antialiasing level.
# It renders in two passes, as the strip recipe does: pass 1 (pretrace, -A, always_sample off) saves the
# samples; pass 2 loads them (no pretrace, always_sample off, +HR) and renders with the heavy light and
# antialiasing. The same samples then also give a radiosity-only reference (no antialiasing, point light) for
# radiosity candidates rendered the same way, and the AA/light study loads one cheaper sample file into every
# candidate so that only the light and antialiasing differ.
# The earlier two-pass reference (c800 e0.25 recursion 2, samples saved and reloaded) was too slow to
# finish on this machine (recursion 2 multiplies radiosity time by ~6.7). Kept for the record:
REFERENCE_RAD_R2 = dict(count=800, error_bound=0.25, recursion_limit=2, pretrace_start=0.08, pretrace_end=0.0025,
                        nearest_count=20, low_error_factor=0.5)
REFERENCE_TWO_PASS = dict(load=REFERENCE_RAD_R2, light=16, adaptive=2, aa=0.0125, depth=4, method=2)
RADIOSITY_REFERENCE = dict(load=REFERENCE_RAD_R2, aa=None, mods=["point_light"])
# The reference used: one pass, rendered like the candidates, at about 4x the candidate family's settings
# (count 100 -> 400, error_bound 0.6 -> 0.3, pretrace_end 0.01 -> 0.005, nearest_count 10 -> 20,
# area light 5 -> 10 per side, antialiasing threshold 0.2 -> 0.05 with one more level). recursion_limit
# stays 1, as in the candidates; the recursion 1 vs 2 difference is measured separately (see the report).
REFERENCE = dict(count=400, error_bound=0.3, recursion_limit=1, pretrace_start=0.08, pretrace_end=0.005,
                 nearest_count=20, low_error_factor=0.5, light=10, adaptive=1, aa=0.05, depth=3, method=2)

BARS = {"final": (0.01, 0.05), "preview": (0.03, 0.15)}


def v(base, **changes):
    out = dict(ps.TODAY[base] if isinstance(base, str) else base)
    out.update(changes)
    return out


# Quick, targeted runs: where does the time go? Each changes one thing from a cheap base.
def probe_variants():
    cheap = v("preview")
    return [
        cheap,
        v(cheap, mods=["no_radiosity"]),
        v(cheap, mods=["no_leaves"]),
        v(cheap, mods=["no_double_illuminate"]),
        v(cheap, mods=["no_back_diffuse"]),
        v(cheap, light=8),
        v(cheap, mods=["point_light"]),
        v(cheap, aa=0.05, depth=3),
        v(cheap, aa=None),
        v(cheap, count=400),
        v(cheap, error_bound=0.4),
        v(cheap, error_bound=0.8),
        v(cheap, recursion_limit=2),
        v(cheap, pretrace_end=0.005),
        v(cheap, nearest_count=10),
        v(cheap, error_bound=0.4, minimum_reuse=0.03),
    ]


def fin(**changes):
    """A final candidate: today's final with recursion_limit 1, pretrace_end 0.01, area light 5x5 adaptive 1,
    +A0.2 +R2 +AM2, then the changes."""
    return v("final", **dict(dict(recursion_limit=1, pretrace_end=0.01, light=5, aa=0.2, depth=2), **changes))


def pre(**changes):
    """A preview candidate: today's preview with area light 3x3 adaptive 1, +A0.3 +R1 +AM2, then the changes."""
    return v("preview", **dict(dict(light=3, aa=0.3, depth=1), **changes))


# Rendered in the study of 2026-12-16 (see the report); `study.py final` / `preview` lists them against the
# reference from the cache.
CANDIDATES = {
    "final": [
        fin(count=100, error_bound=0.6),
        fin(count=100, error_bound=0.8),
        fin(count=100, error_bound=1.0),
        fin(count=60, error_bound=1.0),
        fin(count=60, error_bound=0.8),
        fin(count=60, error_bound=0.8, nearest_count=20),
        fin(count=100, error_bound=0.4),
        fin(count=100, error_bound=0.6, aa=0.1),
        fin(count=60, error_bound=0.4),
        fin(count=60, error_bound=0.3, pretrace_end=0.005),
        fin(count=40, error_bound=0.25, pretrace_end=0.005),
        fin(count=60, error_bound=0.3, pretrace_end=0.005, light=9),
        fin(count=60, error_bound=0.3, pretrace_end=0.005, aa=0.1, depth=3),
        fin(count=100, error_bound=0.3, pretrace_end=0.005),
        fin(count=60, error_bound=0.8, depth=3),
        fin(count=60, error_bound=0.6, aa=0.1, depth=3),
    ],
    "preview": [
        v("preview"),
        v("preview", error_bound=0.8),
        v("preview", error_bound=0.4),
        pre(),
        pre(aa=None),
        pre(count=60, error_bound=1.2, pretrace_end=0.02, nearest_count=8),
        pre(error_bound=1.0),
        pre(error_bound=0.8),
        pre(error_bound=0.8, depth=2),
        pre(error_bound=0.6),
    ],
}

CHOSEN = {
    # What src/render/povray.cpp now writes. Final meets the mean bar (0.96%), not p99 <= 5%, which no
    # affordable candidate met: two renders far above today's final differ by more than that, leaf by
    # leaf. c60 e0.8 +A0.2 +R2 is the one within the 1280x720 time target (mean 1.90%).
    "final": fin(count=60, error_bound=0.6, aa=0.1, depth=3),
    "preview": pre(error_bound=0.6, count=20, adaptive=0),  # since 2026-12-17 (window.py: half the CPU)
}


def parse_custom(text):
    """'count=200,error_bound=0.6,aa=None,mods=point_light+no_leaves,load.count=100' -> a dict of changes;
    load.* keys make it a pass-2 render loading the samples of a pass 1 with those radiosity settings
    (over today's final radiosity settings)."""
    out = {}
    for item in text.split(","):
        k, _, val = item.partition("=")
        k = k.strip()
        if val in ("on", "off"):
            val = val == "on"
        elif val == "None":
            val = None
        elif k == "mods":
            val = val.split("+")
        else:
            val = float(val) if "." in val else int(val)
        if k.startswith("load."):
            load = out.setdefault("load", {kk: ps.TODAY["final"][kk] for kk in ps.RAD_KEYS if kk in ps.TODAY["final"]})
            load[k[5:]] = val
        else:
            out[k] = val
    return out


def table(rows, bar=None):
    head = "%-78s %7s %7s %7s %7s %7s %8s %8s %s" % ("settings", "wall s", "cpu s", "rad s", "mean %", "p99 %",
                                                   "p99/4 %", "samples", "pass" if bar else "")
    print(head)
    print("-" * len(head))
    for r in rows:
        ok = ""
        if bar and r.get("mean") is not None:
            ok = "pass" if (r["mean"] <= bar[0] and r["p99"] <= bar[1]) else "FAIL"
        mean = "%7.2f" % (100 * r["mean"]) if r.get("mean") is not None else "      -"
        p99 = "%7.2f" % (100 * r["p99"]) if r.get("p99") is not None else "      -"
        p99c = "%8.2f" % (100 * r["p99_coarse"]) if r.get("p99_coarse") is not None else "       -"
        print("%-78s %7.1f %7.1f %7.1f %s %s %s %8d %s" % (r["label"][:78], r["wall"], r["stats"].get("cpu", 0),
                                                        r["stats"].get("radiosity", 0), mean, p99, p99c,
                                                        r["stats"].get("rad_samples", 0), ok))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--base", default="/work/povray-study/base", help="folder with the .pov and its .inc")
    ap.add_argument("--work", default=None, help="render cache (default /work/povray-study/work-WxH)")
    ap.add_argument("--size", default="640x360")
    ap.add_argument("--force", action="store_true", help="render again even when cached")
    ap.add_argument("--no-reference", action="store_true", help="times only, no comparison")
    ap.add_argument("group", choices=["probe", "final", "preview", "chosen", "today", "reference", "custom", "cached",
                                      "pair"])
    ap.add_argument("custom", nargs="*", help="for 'custom': key=value,key=value settings over today's final; for "
                    "'cached': label substrings to list; for 'pair': two cache keys (candidate, reference)")
    args = ap.parse_args()
    width, height = (int(x) for x in args.size.split("x"))
    work = args.work or "/work/povray-study/work-%dx%d" % (width, height)
    r = ps.Renderer(args.base, work, width, height, force=args.force)

    bar = None
    if args.group == "probe":
        variants = probe_variants()
    elif args.group in ("final", "preview"):
        variants = CANDIDATES[args.group]
        bar = BARS[args.group]
    elif args.group == "chosen":
        variants = [CHOSEN["final"], CHOSEN["preview"]]
    elif args.group == "today":
        variants = [ps.TODAY["preview"], ps.TODAY["final"]]
    elif args.group == "reference":
        variants = []
    elif args.group == "custom":
        variants = [v("final", **parse_custom(c)) for c in args.custom]

    if args.group == "cached":
        import glob
        import json
        rows = []
        for meta in sorted(glob.glob(os.path.join(work, "*.json")), key=os.path.getmtime):
            res = json.load(open(meta))
            if all(c in res["label"] for c in args.custom):
                st = dict(res["stats"])
                log = os.path.join(work, res["key"] + ".log")
                if os.path.exists(log):
                    cpu = st.get("cpu", 0)
                    st = ps.parse_stats(log)
                    st["cpu"] = cpu
                rows.append(res)
                print("%s  %-80s cpu %6.1f = parse %5.1f + pretrace %6.1f + trace %6.1f; samples %6d (final %5d)" % (
                    res["key"], res["label"][:80], st.get("cpu", 0), st.get("parse_cpu", 0), st.get("radiosity_cpu", 0),
                    st.get("trace_cpu", 0), st.get("rad_samples", 0), st.get("rad_final", 0)))
        return
    if args.group == "pair":
        a, b = (ps.read_exr(os.path.join(work, k + ".exr")) for k in args.custom[:2])
        mean, p99, _ = ps.compare(a, b)
        p99c = ps.compare_coarse(a, b)[1]
        print("mean %.2f%%  p99 %.2f%%  p99/4 %.2f%%" % (100 * mean, 100 * p99, 100 * p99c))
        return

    reference = None
    if not args.no_reference:
        ref = r.render(REFERENCE)
        reference = ps.read_exr(ref["exr"])
        print("reference: %s, %.1f s at %dx%d" % (ref["label"], ref["wall"], width, height))
    rows = []
    for var in variants:
        res = r.render(var)
        if reference is not None:
            img = ps.read_exr(res["exr"])
            res["mean"], res["p99"], _ = ps.compare(img, reference)
            res["p99_coarse"] = ps.compare_coarse(img, reference)[1]
        rows.append(res)
    if args.group == "chosen" and reference is not None:
        print("final bar mean <= %g%%, p99 <= %g%%; preview bar mean <= %g%%, p99 <= %g%%" % (
            100 * BARS["final"][0], 100 * BARS["final"][1], 100 * BARS["preview"][0], 100 * BARS["preview"][1]))
    table(rows, bar)


if __name__ == "__main__":
    main()
