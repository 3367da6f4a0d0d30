#!/usr/bin/env python3
"""One frame on every core, deterministically (issue 13 item 2): a radiosity pretrace pass that saves
its samples, then horizontal strips rendered by separate single-threaded POV-Ray processes that load
them, assembled into one EXR. Checks that the assembled pixels are bit-identical (a) on a second run,
(b) with another number of strips run one after another, (c) against one full-frame process with the
same loaded samples, and times the recipe against one process rendering the whole frame.

  build/venv/bin/python tests/bench/povray/strips.py --base /work/povray-study/base --size 1280x720
  build/venv/bin/python tests/bench/povray/strips.py --size 640x360 --preset preview   # quicker

The recipe (README.md has it in words):
  pass 1  the frame's scene with radiosity { <preset> always_sample off }, one process:
          povray +I<scene> -F -A -RVP +WT1 +UA -D +W<w> +H<h> +RFO +RF<name>.rad
  pass 2  the frame's scene with radiosity { <preset> pretrace_start 1 pretrace_end 1 always_sample off },
          strip i of n in its own process, all at once:
          povray +I<scene> +O<strip>.exr +FE +UA -D -J +WT1 +HR +RFI +RF<name>.rad
                 +SR<first row, 1-based> +ER<last row> +W<w> +H<h> <the preset's +A +R +AM>
          strips start at multiples of 32 rows (POV-Ray's render block), split so that each holds the
          same number of covered pixels of the pass 1 image
  assemble rows [first, last] of each strip's full-height EXR (the rows outside are black, alpha 1)
"""

import argparse
import hashlib
import os
import shutil
import subprocess
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import povstudy as ps  # noqa: E402
import study  # noqa: E402

BLOCK = 32  # POV-Ray's default Render_Block_Size


def digest(arr):
    return hashlib.sha1(np.ascontiguousarray(arr).view(np.uint8)).hexdigest()[:12]


class Recipe:
    def __init__(self, renderer, preset, name):
        self.r = renderer
        self.preset = dict(preset)
        self.name = name

    def scene(self, tag, rad_changes, mods=()):
        v = dict(self.preset)
        v.update(rad_changes)
        if mods:
            v["mods"] = list(v.get("mods", [])) + list(mods)
        text = ps.rewrite_scene(self.r.pov_text, v)
        inc = os.path.join(self.r.work, self.r.inc_name)
        if not os.path.exists(inc):
            shutil.copyfile(self.r.inc, inc)
        pov = os.path.join(self.r.work, "%s-%s.pov" % (self.name, tag))
        open(pov, "w").write(text)
        return pov, v

    def base_args(self, pov, v, out, threads=1):
        args = [ps.POVRAY, "+I" + os.path.basename(pov), "+UA", "-D", "-J", "+W%d" % self.r.width,
                "+H%d" % self.r.height, "+WT%d" % threads]
        if out is None:
            args.append("-F")
        else:
            args += ["+FE", "+O" + os.path.basename(out)]
        return args

    def aa_args(self, v):
        if v.get("aa") is None:
            return ["-A"]
        return ["+A%s" % ps.fmt(v["aa"]), "+R%d" % v.get("depth", 3), "+AM%d" % v.get("method", 2)]

    def pass1(self, tag, mods=(), threads=1, hr=False, image=True):
        """The pretrace pass; returns (rad file, pass-1 image or None, wall, stats)."""
        pov, v = self.scene("p1" + tag, {"always_sample": False}, mods)
        rad = "%s-p1%s.rad" % (self.name, tag)
        out = os.path.join(self.r.work, "%s-p1%s.exr" % (self.name, tag)) if image else None
        if os.path.exists(os.path.join(self.r.work, rad)):
            os.remove(os.path.join(self.r.work, rad))
        args = self.base_args(pov, v, out, threads) + ["-A", "-RVP", "+RFO", "+RF" + rad] + (["+HR"] if hr else [])
        wall, stats = ps.run(args, self.r.work, os.path.join(self.r.work, "%s-p1%s.log" % (self.name, tag)))
        return os.path.join(self.r.work, rad), out, wall, stats, args

    def pass2_args(self, rad, rows, out, threads=1, hr=True, tag=""):
        pov, v = self.scene("p2", {"pretrace_start": 1.0, "pretrace_end": 1.0, "always_sample": False})
        args = self.base_args(pov, v, out, threads) + self.aa_args(v) + ["+RFI", "+RF" + os.path.basename(rad)]
        if hr:
            args.append("+HR")
        if rows is not None:
            args += ["+SR%d" % (rows[0] + 1), "+ER%d" % rows[1]]
        return args

    def pass2(self, rad, strips, tag, concurrent=True, threads=1, hr=True):
        """Renders the strips (list of (first, end) 0-based half-open row ranges, or [None] for the full frame);
        returns (assembled half-float RGBA, wall of the pass, per-process stats)."""
        procs = []
        outs = []
        for i, rows in enumerate(strips):
            out = os.path.join(self.r.work, "%s-p2%s-%d.exr" % (self.name, tag, i))
            args = self.pass2_args(rad, rows, out, threads, hr)
            log = os.path.join(self.r.work, "%s-p2%s-%d.log" % (self.name, tag, i))
            outs.append((rows, out, log, args))
        t0 = time.monotonic()
        stats = []
        if concurrent:
            running = []
            for rows, out, log, args in outs:
                f = open(log, "wb")
                running.append((subprocess.Popen(args, cwd=self.r.work, stdout=f, stderr=subprocess.STDOUT), f, log))
            for p, f, log in running:
                _, status, usage = os.wait4(p.pid, 0)
                f.close()
                if os.waitstatus_to_exitcode(status) != 0:
                    raise RuntimeError("povray failed, see " + log)
                s = ps.parse_stats(log)
                s["cpu"] = usage.ru_utime + usage.ru_stime
                stats.append(s)
        else:
            for rows, out, log, args in outs:
                _, s = ps.run(args, self.r.work, log)
                stats.append(s)
        wall = time.monotonic() - t0
        image = None
        for rows, out, log, args in outs:
            part = ps.read_exr_raw(out)
            if image is None:
                image = np.zeros_like(part)
                if rows is None:
                    image[:] = part
            if rows is not None:
                image[rows[0]:rows[1]] = part[rows[0]:rows[1]]
        return image, wall, stats, [o[3] for o in outs]


def split_rows(height, n, weights=None, block=BLOCK):
    """n row ranges with boundaries at multiples of block, balancing weights (per row) when given."""
    if weights is None:
        weights = np.ones(height)
    cum = np.concatenate([[0.0], np.cumsum(weights)])
    total = cum[-1]
    bounds = [0]
    for i in range(1, n):
        target = total * i / n
        row = int(np.searchsorted(cum, target))
        row = int(round(row / block)) * block if block > 1 else row
        row = min(max(row, bounds[-1] + block), height - (n - i) * block)
        bounds.append(row)
    bounds.append(height)
    return [(bounds[i], bounds[i + 1]) for i in range(n)]


def compare_raw(a, b, strips=None):
    """'identical' or a description of what differs: pixels, rows, max |difference| (as floats)."""
    if np.array_equal(a.view(np.uint16), b.view(np.uint16)):
        return True, "identical (sha1 %s)" % digest(a)
    fa, fb = a.astype(np.float32), b.astype(np.float32)
    d = np.abs(fa - fb).max(axis=2)
    rows = np.nonzero(d.max(axis=1) > 0)[0]
    msg = "%d pixels differ in %d rows, max |d| %.3g, mean |d| over differing %.3g" % (
        (d > 0).sum(), rows.size, d.max(), d[d > 0].mean())
    if strips:
        seams = [s[0] for s in strips[1:]]
        near = [r for r in rows if any(abs(r - s) <= 2 or abs(r - (s - 1)) <= 2 for s in seams)]
        msg += "; %d of those rows within 2 rows of a seam %s" % (len(near), seams)
    return False, msg


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--base", default="/work/povray-study/base")
    ap.add_argument("--work", default=None)
    ap.add_argument("--size", default="1280x720")
    ap.add_argument("--preset", default="final", choices=["final", "preview"])
    ap.add_argument("--strips", type=int, default=2, help="strips of the main recipe (one per core)")
    ap.add_argument("--skip-baseline", action="store_true", help="do not time the one-process single-pass render")
    ap.add_argument("--quick", action="store_true", help="only the recipe, (a) and (c)")
    args = ap.parse_args()
    width, height = (int(x) for x in args.size.split("x"))
    work = args.work or "/work/povray-study/strips-%s-%dx%d" % (args.preset, width, height)
    r = ps.Renderer(args.base, work, width, height)
    preset = study.CHOSEN[args.preset] or ps.TODAY[args.preset]
    rec = Recipe(r, preset, args.preset)
    rows_out = []

    def row(what, wall, cpu, result):
        rows_out.append((what, wall, cpu, result))
        print("%-58s %7.1f %7.1f  %s" % (what, wall, cpu, result), flush=True)

    print("preset %s: %s at %dx%d" % (args.preset, ps.label(preset), width, height))
    print("%-58s %7s %7s  %s" % ("step", "wall s", "cpu s", "result"))

    rad1, img1, w1, s1, p1args = rec.pass1("")
    row("pass 1 (pretrace, -A -RVP, +WT1), run 1", w1, s1["cpu"], "%d samples saved" % sum(1 for _ in open(rad1)))
    print("   " + " ".join(p1args[1:]))
    rad_bytes = open(rad1, "rb").read()

    pass1_img = ps.read_exr(img1)
    coverage = (pass1_img[..., 3] > 0.01).sum(axis=1).astype(float)
    strips = split_rows(height, args.strips, coverage)
    img_a, wa, sa, a_args = rec.pass2(rad1, strips, "A", concurrent=True)
    row("pass 2, %d strips %s at once" % (len(strips), strips), wa, sum(s["cpu"] for s in sa),
        "strip cpu %s, final-trace samples %s, pretrace rows %s" % (
            [round(s["cpu"], 1) for s in sa], [s["rad_final"] for s in sa], [s["passes"] for s in sa]))
    for a_ in a_args:
        print("   " + " ".join(a_[1:]))
    recipe_wall = w1 + wa
    row("recipe total (pass 1 + pass 2)", recipe_wall, s1["cpu"] + sum(s["cpu"] for s in sa), "")
    ps.write_exr(os.path.join(work, "%s-assembled.exr" % args.preset), img_a)

    # (a) the same recipe again, from pass 1.
    rad2, _, w2, s2, _ = rec.pass1("-again", image=False)
    same_rad = open(rad2, "rb").read() == rad_bytes
    img_a2, wa2, _, _ = rec.pass2(rad2, strips, "A2", concurrent=True)
    ok, msg = compare_raw(img_a, img_a2, strips)
    row("(a) recipe again: pass 1 file %s; pixels" % ("identical" if same_rad else "DIFFERS"), w2 + wa2, 0, msg)

    # (c) one full-frame pass 2 process with the same samples.
    img_c, wc, sc, _ = rec.pass2(rad1, [None], "C", concurrent=False)
    ok, msg = compare_raw(img_a, img_c, strips)
    row("(c) full frame pass 2, one process +WT1", wc, sc[0]["cpu"], msg)

    if not args.quick:
        # (b) a different number of strips, one after another.
        strips3 = split_rows(height, 3, coverage)
        img_b, wb, sb, _ = rec.pass2(rad1, strips3, "B", concurrent=False)
        ok, msg = compare_raw(img_a, img_b, strips3)
        row("(b) %d strips %s one after another" % (len(strips3), strips3), wb, sum(s["cpu"] for s in sb), msg)

        # One process, two threads, same samples.
        img_d, wd, sd, _ = rec.pass2(rad1, [None], "D", concurrent=False, threads=2)
        ok, msg = compare_raw(img_c, img_d)
        row("full frame pass 2, one process +WT2 +HR vs (c)", wd, sd[0]["cpu"], msg)

        # What the recipe's details are for: strips not on block boundaries, and no +HR.
        half = height // 2
        if half % BLOCK:
            odd = [(0, half), (half, height)]
            img_e, we, se, _ = rec.pass2(rad1, odd, "E", concurrent=True)
            ok, msg = compare_raw(img_c, img_e, odd)
            row("2 strips split at row %d (not a multiple of %d) vs (c)" % (half, BLOCK), we,
                sum(s["cpu"] for s in se), msg)
        img_f, wf, sf, _ = rec.pass2(rad1, strips, "F", concurrent=True, hr=False)
        img_g, wg, sg, _ = rec.pass2(rad1, [None], "G", concurrent=False, hr=False)
        ok, msg = compare_raw(img_g, img_f, strips)
        row("without +HR: %d strips vs full frame" % len(strips), wf, sum(s["cpu"] for s in sf), msg)

        # Multi-threaded pass 1: is its sample file the same?
        rad_h, _, wh, sh, _ = rec.pass1("-hr2", threads=2, hr=True, image=False)
        rad_h2, _, wh2, sh2, _ = rec.pass1("-hr2b", threads=2, hr=True, image=False)
        a_lines, b_lines = open(rad_h).read().splitlines(), open(rad_h2).read().splitlines()
        row("pass 1 with +WT2 +HR, twice", wh + wh2, sh["cpu"] + sh2["cpu"],
            "files %s; as sorted sets %s (%d vs %d samples)" % (
                "identical" if a_lines == b_lines else "differ",
                "identical" if sorted(a_lines) == sorted(b_lines) else "differ", len(a_lines), len(b_lines)))

    if not args.skip_baseline:
        res = ps.Renderer(args.base, work, width, height).render(preset)
        row("baseline: one process, whole frame, single pass +WT1", res["wall"], res["stats"]["cpu"],
            "(the ordinary render, as povray.cpp does it)")
        ref_path = os.path.join("/work/povray-study/work-%dx%d" % (width, height))
        try:
            ref = ps.Renderer(args.base, ref_path, width, height).prepare(study.REFERENCE)[0]
            ref_exr = os.path.join(ref_path, ref + ".exr")
            if os.path.exists(ref_exr):
                reference = ps.read_exr(ref_exr)
                m1, p1, _ = ps.compare(ps.read_exr(res["exr"]), reference)
                m2, p2, _ = ps.compare(img_a.astype(np.float32), reference)
                print("against the reference at %dx%d: single pass mean %.2f%% p99 %.2f%%; recipe mean %.2f%% p99 %.2f%%"
                      % (width, height, 100 * m1, 100 * p1, 100 * m2, 100 * p2))
        except Exception as e:  # noqa: BLE001
            print("no reference comparison: %s" % e)


if __name__ == "__main__":
    main()
