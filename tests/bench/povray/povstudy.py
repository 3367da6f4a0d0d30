"""Shared helpers for the POV-Ray studies (study.py, strips.py): scene rewriting, running povray the
way src/render/povray.cpp does, reading EXRs and the error metric.

Nothing here is part of the build or the tests; see README.md in this folder.
"""

import hashlib
import json
import os
import re
import shutil
import subprocess
import sys
import time

import numpy as np
import OpenEXR

POVRAY = os.environ.get("SCATREE_POVRAY", "povray")

# The presets before the study of 2026-12-16 (povray.cpp now writes study.CHOSEN's).
TODAY = {
    "final": dict(count=400, error_bound=0.4, recursion_limit=2, pretrace_start=0.08, pretrace_end=0.005,
                  nearest_count=10, low_error_factor=0.5, light=8, adaptive=1, aa=0.05, depth=3, method=2),
    "preview": dict(count=40, error_bound=1.6, recursion_limit=1, pretrace_start=0.08, pretrace_end=0.04,
                    nearest_count=5, low_error_factor=0.5, light=4, adaptive=1, aa=0.3, depth=2, method=2),
}

# Radiosity keywords a variant may set, in the order they are written.
RAD_KEYS = ["count", "error_bound", "recursion_limit", "pretrace_start", "pretrace_end", "nearest_count",
            "low_error_factor", "minimum_reuse", "maximum_reuse", "always_sample", "adc_bailout", "normal"]
SHORT = {"count": "c", "error_bound": "e", "recursion_limit": "r", "pretrace_start": "ps", "pretrace_end": "pe",
         "nearest_count": "n", "low_error_factor": "lef", "minimum_reuse": "mr", "maximum_reuse": "xr",
         "always_sample": "as", "adc_bailout": "adc", "normal": "nrm"}


def fmt(v):
    if isinstance(v, bool):
        return "on" if v else "off"
    if isinstance(v, float):
        return "%.6g" % v
    return str(v)


def label(v):
    """A compact, stable name for a variant (a dict of settings)."""
    parts = []
    for k in RAD_KEYS:
        if k in v:
            parts.append(SHORT[k] + fmt(v[k]))
    s = " ".join(parts)
    s += " | L%sa%s" % (v.get("light", 8), v.get("adaptive", 1))
    if v.get("aa") is None:
        s += " | -A"
    else:
        s += " | A%sR%sM%s" % (fmt(v["aa"]), v.get("depth", 3), v.get("method", 2))
    for m in v.get("mods", []):
        s += " +" + m
    return s


def radiosity_block(v):
    return "radiosity { " + " ".join("%s %s" % (k, fmt(v[k])) for k in RAD_KEYS if k in v) + " }"


def rewrite_scene(text, v):
    """The scene text with the variant's radiosity block, area light and scene modifications."""
    mods = set(v.get("mods", []))
    out, n = re.subn(r"radiosity \{[^}]*\}", lambda m: radiosity_block(v), text, count=1)
    if n != 1:
        raise RuntimeError("no radiosity block in the scene")
    if "no_radiosity" in mods:
        out = re.sub(r"radiosity \{[^}]*\}", "", out, count=1)
    light = "%d, %d adaptive %d" % (v.get("light", 8), v.get("light", 8), v.get("adaptive", 1))
    out, n = re.subn(r"(area_light <[^>]*>, <[^>]*>, )\d+, \d+ adaptive \d+", lambda m: m.group(1) + light, out, count=1)
    if n != 1:
        raise RuntimeError("no area_light in the scene")
    if "point_light" in mods:
        out = re.sub(r" area_light <[^>]*>, <[^>]*>, \d+, \d+ adaptive \d+ circular orient", "", out, count=1)
    if "no_leaves" in mods:
        out = out.replace("object { Scatree_Leaves }\n", "")
    if "no_bark" in mods:
        out = out.replace("object { Scatree_Bark }\n", "")
    if "no_ground" in mods:
        out = re.sub(r"disc \{.*?\}\s*\}\s*\n finish \{[^}]*\}[^\n]*\n", "", out, flags=re.S)
    return out


def rewrite_include(text, v):
    """The geometry include with the variant's leaf modifications (or the text unchanged)."""
    mods = set(v.get("mods", []))
    if "no_double_illuminate" in mods:
        text = text.replace(" double_illuminate\n}", "\n}")
    if "no_back_diffuse" in mods:
        text = text.replace("diffuse 0.65, 0.35", "diffuse 0.65")
    return text


def povray_args(pov, exr, width, height, v, extra=()):
    """The command line povray.cpp uses, with the variant's antialiasing."""
    args = [POVRAY, "+I" + os.path.basename(pov), "+FE", "+UA", "+W%d" % width, "+H%d" % height, "-D", "-J",
            "+WT%d" % v.get("threads", 1)]
    if exr is None:
        args.append("-F")
    else:
        args.append("+O" + os.path.basename(exr))
    if v.get("aa") is None:
        args.append("-A")
    else:
        args += ["+A%s" % fmt(v["aa"]), "+R%d" % v.get("depth", 3), "+AM%d" % v.get("method", 2)]
    args += list(extra)
    return args


def run(args, cwd, log):
    """Runs povray in cwd, its output into log; returns (wall seconds, statistics dict with its CPU seconds)."""
    t0 = time.monotonic()
    with open(log, "wb") as f:
        p = subprocess.Popen(args, cwd=cwd, stdout=f, stderr=subprocess.STDOUT)
        _, status, usage = os.wait4(p.pid, 0)
        p.returncode = os.waitstatus_to_exitcode(status)
    wall = time.monotonic() - t0
    stats = parse_stats(log)
    stats["cpu"] = usage.ru_utime + usage.ru_stime
    if p.returncode != 0:
        raise RuntimeError("povray failed (%d): %s; see %s" % (p.returncode, " ".join(args), log))
    return wall, stats


def parse_stats(log):
    text = open(log, "rb").read().decode("latin-1").replace("\r", "\n")
    s = {}
    m = re.search(r"Radiosity samples calculated:\s+(\d+)", text)
    s["rad_samples"] = int(m.group(1)) if m else 0
    m = re.search(r"Radiosity \(final\) calculated:\s+(\d+)", text)
    s["rad_final"] = int(m.group(1)) if m else 0
    for name, key in (("Parse Time", "parse"), ("Bounding Time", "bounding"), ("Radiosity Time", "radiosity"),
                      ("Trace Time", "trace")):
        m = re.search(name + r":\s+.*?\(([\d.]+) seconds\)\s*using \d+ thread\(s\) with ([\d.]+) CPU-seconds", text)
        s[key] = float(m.group(1)) if m else 0.0
        s[key + "_cpu"] = float(m.group(2)) if m else 0.0
    m = re.search(r"Pixels:\s+(\d+)\s+Samples:\s+(\d+)", text)
    if m:
        s["pixels"], s["samples"] = int(m.group(1)), int(m.group(2))
    m = re.search(r"Shadow Ray Tests:\s+(\d+)", text)
    s["shadow_rays"] = int(m.group(1)) if m else 0
    m = re.search(r"Rays:\s+(\d+)", text)
    s["rays"] = int(m.group(1)) if m else 0
    # The per-pass sample table: "  1   96  620  716", "  Final  67  1  68".
    passes = {}
    for m in re.finditer(r"^  (\d\+?|Final)\s+([\d -]+?)\s*$", text, flags=re.M):
        nums = [int(x) for x in m.group(2).split() if x.isdigit()]
        if nums:
            passes[m.group(1)] = nums[-1]
    s["passes"] = passes
    return s


def read_exr(path):
    """RGBA float32 array (height, width, 4)."""
    f = OpenEXR.File(path)
    ch = f.channels()
    if "RGBA" in ch:
        return ch["RGBA"].pixels.astype(np.float32)
    return np.dstack([ch[c].pixels.astype(np.float32) for c in "RGBA"])


def read_exr_raw(path):
    """The pixel array exactly as stored (half floats), for byte comparisons."""
    f = OpenEXR.File(path)
    ch = f.channels()
    if "RGBA" in ch:
        return ch["RGBA"].pixels.copy()
    return np.dstack([ch[c].pixels for c in "RGBA"])


def write_exr(path, rgba):
    header = {"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage}
    OpenEXR.File(header, {"RGBA": rgba}).write(path)


def luminance(img):
    return 0.2126 * img[..., 0] + 0.7152 * img[..., 1] + 0.0722 * img[..., 2]


# The metric (README.md states it in words).
FLOOR_FRACTION = 0.1   # per-pixel relative error divides by max(Y_ref, 0.1 x the alpha-weighted mean Y_ref)
PERCENTILE = 99.0


def compare(candidate, reference):
    """(mean error, p99 error, max abs dY) of a candidate against the reference, weighted by the reference's alpha."""
    a = np.clip(reference[..., 3], 0.0, 1.0).astype(np.float64)
    yr = luminance(reference).astype(np.float64)
    yc = luminance(candidate).astype(np.float64)
    dy = np.abs(yc - yr)
    wsum = a.sum()
    mean_ref = (a * yr).sum() / wsum
    mean_err = (a * dy).sum() / (a * yr).sum()
    rel = dy / np.maximum(yr, FLOOR_FRACTION * mean_ref)
    order = np.argsort(rel, axis=None)
    cum = np.cumsum(a.ravel()[order])
    idx = np.searchsorted(cum, PERCENTILE / 100.0 * cum[-1])
    p99 = rel.ravel()[order][min(idx, order.size - 1)]
    return mean_err, p99, float((a * dy).max())


def box(img, k=4):
    """The image averaged over k x k pixel blocks (for the coarse-scale diagnostic, not the bar)."""
    h, w = img.shape[:2]
    img = img[:h // k * k, :w // k * k]
    return img.reshape(h // k, k, w // k, k, -1).mean(axis=(1, 3))


def compare_coarse(candidate, reference, k=4):
    """compare() on k x k block averages: how much of the error is pixel-scale (leaf to leaf) rather than blotches."""
    return compare(box(candidate, k), box(reference, k))


def sha(*parts):
    h = hashlib.sha1()
    for p in parts:
        h.update(p.encode() if isinstance(p, str) else p)
        h.update(b"\0")
    return h.hexdigest()[:12]


def find_scene(base):
    """(.pov path, .inc path) in base."""
    povs = sorted(f for f in os.listdir(base) if f.endswith(".pov"))
    incs = sorted(f for f in os.listdir(base) if f.endswith(".inc"))
    if not povs or not incs:
        raise SystemExit("no .pov/.inc pair in %s" % base)
    return os.path.join(base, povs[0]), os.path.join(base, incs[0])


def include_name(pov_text):
    m = re.search(r'#include "([^"]+)"', pov_text)
    return m.group(1)


class Renderer:
    """Renders variants of one scene into a cache folder; a variant renders once per settings and size."""

    def __init__(self, base, work, width, height, force=False):
        self.pov, self.inc = find_scene(base)
        self.pov_text = open(self.pov).read()
        self.inc_text = open(self.inc).read()
        self.inc_name = include_name(self.pov_text)
        self.work = work
        self.width, self.height = width, height
        self.force = force
        os.makedirs(work, exist_ok=True)

    def prepare(self, v, tag=""):
        """Writes the variant's scene (and include, if it changes) into the work folder; returns (key, pov path)."""
        inc_text = rewrite_include(self.inc_text, v)
        if inc_text == self.inc_text:
            inc_name = self.inc_name
            dst = os.path.join(self.work, inc_name)
            if not os.path.exists(dst):
                shutil.copyfile(self.inc, dst)
        else:
            inc_name = "mod-" + sha(inc_text) + ".inc"
            dst = os.path.join(self.work, inc_name)
            if not os.path.exists(dst):
                open(dst, "w").write(inc_text)
        text = rewrite_scene(self.pov_text, v).replace('#include "%s"' % self.inc_name, '#include "%s"' % inc_name)
        key = sha(text, inc_text, "%dx%d" % (self.width, self.height), json.dumps(povray_args("x", "y", 1, 1, v)), tag)
        pov = os.path.join(self.work, key + ".pov")
        open(pov, "w").write(text)
        return key, pov

    def pass1(self, v, quiet=False):
        """The radiosity pretrace of a variant's radiosity settings (always_sample off, -A -RVP -F, samples saved
        with +RFO); returns (the .rad file name in the work folder, result dict). Cached like render()."""
        v1 = {k: v[k] for k in RAD_KEYS if k in v}
        v1.update(always_sample=False, light=v.get("light", 8), adaptive=v.get("adaptive", 1), aa=None,
                  mods=[m for m in v.get("mods", []) if m not in ("point_light",)])
        key, pov = self.prepare(v1, tag="pass1")
        rad = key + ".rad"
        meta = os.path.join(self.work, key + ".json")
        if not self.force and os.path.exists(os.path.join(self.work, rad)) and os.path.exists(meta):
            return rad, json.load(open(meta))
        args = povray_args(pov, None, self.width, self.height, v1, extra=["-RVP", "+RFO", "+RF" + rad])
        if not quiet:
            print("  pass 1 %s at %dx%d ..." % (label(v1), self.width, self.height), file=sys.stderr, flush=True)
        wall, stats = run(args, self.work, os.path.join(self.work, key + ".log"))
        result = dict(key=key, label="pass1 " + label(v1), settings=v1, rad=rad, wall=wall, stats=stats, args=args[1:],
                      width=self.width, height=self.height)
        json.dump(result, open(meta, "w"), indent=1)
        return rad, result

    def render(self, v, quiet=False):
        """Renders a variant (or takes it from the cache); returns a result dict with exr, wall and stats.
        A variant with "load": {radiosity settings} renders as pass 2 of the strip recipe: no pretrace
        (pretrace_start/end 1), always_sample off, +HR, the samples of that pass 1 loaded with +RFI."""
        extra = []
        tag = ""
        if "load" in v:
            rad, p1 = self.pass1(v["load"], quiet)
            v = dict(v)
            for k in RAD_KEYS:
                v.pop(k, None)
            v.update({k: v["load"][k] for k in RAD_KEYS if k in v["load"]})
            v.update(pretrace_start=1.0, pretrace_end=1.0, always_sample=False)
            extra = ["+HR", "+RFI", "+RF" + rad]
            tag = rad
        key, pov = self.prepare(v, tag=tag)
        exr = os.path.join(self.work, key + ".exr")
        meta = os.path.join(self.work, key + ".json")
        if not self.force and os.path.exists(exr) and os.path.exists(meta):
            return json.load(open(meta))
        args = povray_args(pov, exr, self.width, self.height, v, extra=extra)
        if not quiet:
            print("  rendering %s at %dx%d ..." % (label(v), self.width, self.height), file=sys.stderr, flush=True)
        wall, stats = run(args, self.work, os.path.join(self.work, key + ".log"))
        result = dict(key=key, label=label(v), settings=v, exr=exr, wall=wall, stats=stats, args=args[1:],
                      width=self.width, height=self.height)
        if "load" in v:
            result["pass1"] = p1
            result["label"] = "load[%s] %s" % (label(dict(v["load"], aa=None)).split(" |")[0], label(v).split("| ", 1)[1])
        json.dump(result, open(meta, "w"), indent=1)
        return result


def to_png(exr_or_img, png, scale=1.0):
    """A quick sRGB PNG of an EXR over grey, for looking at it (zlib only, no PIL)."""
    import struct
    import zlib
    img = read_exr(exr_or_img) if isinstance(exr_or_img, str) else exr_or_img
    rgb = img[..., :3] * scale + (1 - np.clip(img[..., 3:4], 0, 1)) * 0.5 ** 2.2
    srgb = np.where(rgb <= 0.0031308, 12.92 * rgb, 1.055 * np.power(np.clip(rgb, 0, None), 1 / 2.4) - 0.055)
    data = (np.clip(srgb, 0, 1) * 255 + 0.5).astype(np.uint8)
    h, w = data.shape[:2]
    raw = b"".join(b"\0" + data[y].tobytes() for y in range(h))

    def chunk(t, d):
        c = struct.pack(">I", len(d)) + t + d
        return c + struct.pack(">I", zlib.crc32(t + d) & 0xffffffff)
    open(png, "wb").write(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0)) +
                          chunk(b"IDAT", zlib.compress(raw, 6)) + chunk(b"IEND", b""))
