#!/usr/bin/env python3
"""make leave-out: what the leave-out analysis saves, measured.

    python3 tools/leave_out_measure.py [--res 64] [--runs 3]

For each demo scene (in its own render mode and in the photon modes) and a
real camera-only animation, the whole animation is rendered with and
without --no-leave-out (which does the skipped work anyway): time per
frame (median of --runs runs), peak resident memory, and whether the
frames are the same bits.  Where the skipped work could not change the
image they must be; where photon maps are reused over still frames they
differ by noise only (relMSE between the two given).  Writes
doc/leaveout.md.
"""
import argparse
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import importlib.machinery  # noqa: E402
import realfiles  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
R = os.path.join(ROOT, "r")
conv = importlib.machinery.SourceFileLoader("conv", os.path.join(ROOT, "tools",
                                                                 "convergence")).load_module()
sys.path.insert(0, os.path.join(ROOT, "tests", "cli"))
from harness import frame_pixels  # noqa: E402
PEAK = ("import resource, subprocess, sys, time; t = time.time(); "
        "p = subprocess.run(sys.argv[1:], capture_output=True, text=True); "
        "print(resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss, time.time() - t); "
        "sys.stderr.write(p.stderr); sys.exit(p.returncode)")
R = os.path.abspath(os.environ.get("R_BIN", R))
TEX_SIZE = 4096


def png(path, w, h, seed=1):
    """an RGB PNG of noise (so that it does not compress away), written with zlib"""
    import random
    import struct
    import zlib
    rnd = random.Random(seed)
    row = bytes(rnd.getrandbits(8) for _ in range(3 * w))
    # rows shifted copies of one noise row: decoding costs what a photo's does
    raw = b"".join(b"\0" + row[3 * (y % w):] + row[:3 * (y % w)] for y in range(h))

    def chunk(tag, data):
        return (struct.pack(">I", len(data)) + tag + data +
                struct.pack(">I", zlib.crc32(tag + data) & 0xFFFFFFFF))
    with open(path, "wb") as f:
        f.write(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0)) +
                chunk(b"IDAT", zlib.compress(raw, 1)) + chunk(b"IEND", b""))


def textured_cornell(tmp):
    """the cornell box with one more material, textured by a 4096 x 4096 PNG,
    that no face uses (a leftover in the file, as exporters write them)"""
    import mk3ds
    sc, tde, cfg = mk3ds.cornell(False)
    sc.name = "cornell_tex"
    sc.add(mk3ds.Material("Poster", mk3ds.WHITE, texture="poster.png"))
    d = os.path.join(tmp, "cornell_tex")
    os.makedirs(d, exist_ok=True)
    sc.write(os.path.join(d, "cornell_tex.3ds"))
    png(os.path.join(d, "poster.png"), TEX_SIZE, TEX_SIZE)
    for ext, text in ((".3de", tde.replace("cornell", "cornell_tex")), (".cfg", cfg)):
        with open(os.path.join(d, "cornell_tex" + ext), "w") as f:
            f.write(text)
    return os.path.join(d, "cornell_tex.3ds")


CASES = [
    ("cornell", "scenes/cornell/cornell.3ds", []),
    ("cornell_area", "scenes/cornell_area/cornell_area.3ds", []),
    ("anim", "scenes/anim/anim.3ds", []),
    ("anim, path tracing", "scenes/anim/anim.3ds",
     ["--set", "render_mode=RM_PATH_TRACING", "--set", "path_samples=4"]),
    ("tf_move", "scenes/tf_move/tf_move.3ds", []),
    ("tf_caustic", "scenes/tf_caustic/tf_caustic.3ds", []),
    ("cornell with an unused %d x %d texture (generated)" % (TEX_SIZE, TEX_SIZE), textured_cornell,
     []),
    ("TargetCameraAnim.3ds, RM_MONTE_CARLO_FAST",
     realfiles.path("3DS/TargetCameraAnim.3ds"),
     ["--set", "render_mode=RM_MONTE_CARLO_FAST", "-f", "0:100"]),
]

def run(scene, out, extra):
    p = subprocess.run([sys.executable, "-c", PEAK, R, "-o", out] + extra + [scene], cwd=ROOT,
                       capture_output=True, text=True)
    if p.returncode:
        sys.exit("leave_out_measure: ./r failed: " + p.stderr[-300:])
    secs = [float(m) for m in re.findall(r"^frame -?\d+: ([0-9.]+) s", p.stderr, re.M)]
    left = len(re.findall(r"left out: tracing this frame's photon maps", p.stderr))
    kb, wall = p.stdout.split()
    return sum(secs), len(secs), int(kb) / 1024, left, float(wall)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--res", type=int, default=64)
    ap.add_argument("--runs", type=int, default=3)
    a = ap.parse_args()
    size = ["--set", "res_x=%d" % a.res, "--set", "res_y=%d" % a.res]
    md = ["# Leaving out what a scene does not need: measured\n\n"
          "`make leave-out` (`tools/leave_out_measure.py --res %d --runs %d`) on %s, %d cores. "
          "Every case renders its whole animation (TargetCameraAnim: frames 0-100) at %dx%d, "
          "with the analysis and with `--no-leave-out`, which does the skipped work all the same "
          "(builds the photon maps that RM_DIRECT_LIGHT and RM_PATH_TRACING never read, traces "
          "caustic photons where nothing is specular, decodes unused textures, traces every "
          "frame's photon maps).  Time: the frames' total, median of %d runs, and the whole "
          "run's wall time (loading, textures and writing included); memory: peak "
          "resident size.  `./r --info` lists what is left out and why (`left_out`); the frame "
          "log says when a frame reuses another's maps.\n\n"
          "| case | frames | s (left out) | s (--no-leave-out) | saved | wall s | wall s | MB | MB "
          "| frames that reuse maps | images |\n|---|---|---|---|---|---|---|---|---|---|---|\n" %
          (a.res, a.runs, time.strftime("%Y-%m-%d"), os.cpu_count(), a.res, a.res, a.runs)]
    with tempfile.TemporaryDirectory() as tmp:
        for name, scene, extra in CASES:
            scene = scene(tmp) if callable(scene) else os.path.join(ROOT, scene)
            if not os.path.exists(scene):
                md.append("| %s | (not found: %s) |||||||\n" % (name, scene))
                continue
            res = {}
            for tag, flag in (("lo", []), ("full", ["--no-leave-out"])):
                runs = [run(scene, os.path.join(tmp, "%s_%d" % (tag, i)), size + extra + flag)
                        for i in range(a.runs)]
                res[tag] = (statistics.median(r[0] for r in runs), runs[0][1],
                            max(r[2] for r in runs), runs[0][3],
                            statistics.median(r[4] for r in runs))
            frames = sorted(f for f in os.listdir(os.path.join(tmp, "lo_0")) if f.endswith(".hdr"))
            same = all(frame_pixels(os.path.join(tmp, "lo_0", f)) ==
                       frame_pixels(os.path.join(tmp, "full_0", f)) for f in frames)
            if same:
                verdict = "same bits"
            else:
                errs = [conv.errors(conv.read_hdr(os.path.join(tmp, "lo_0", f))[2],
                                    conv.read_hdr(os.path.join(tmp, "full_0", f))[2],
                                    (0, 0, 1, 1))[1] for f in frames]
                verdict = "differ by noise: relMSE %.2g between them" % (sum(errs) / len(errs))
            lo, full = res["lo"], res["full"]
            md.append("| %s | %d | %.2f | %.2f | %.0f%% | %.2f | %.2f | %.0f | %.0f | %d | %s |\n" % (
                name, lo[1], lo[0], full[0], 100 * (1 - lo[0] / full[0]) if full[0] else 0,
                lo[4], full[4], lo[2], full[2], lo[3], verdict))
            print(md[-1], end="", flush=True)
            for tag in ("lo", "full"):
                for i in range(a.runs):
                    subprocess.run(["rm", "-rf", os.path.join(tmp, "%s_%d" % (tag, i))])
    doc = os.path.join(ROOT, "doc", "leaveout.md")
    mark = "<!-- written by hand from here on; tools/leave_out_measure.py keeps it -->"
    kept = mark + "\n"
    if os.path.exists(doc) and mark in open(doc).read():
        kept = open(doc).read().split(mark, 1)[1]
        kept = mark + kept
    with open(doc, "w") as f:
        f.write("".join(md) + "\n" + kept)
    print("".join(md))


if __name__ == "__main__":
    sys.exit(main())
