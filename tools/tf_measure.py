#!/usr/bin/env python3
"""make tf-measure: temporal filtering of photon-map estimates, measured.

    python3 tools/tf_measure.py [--res 64]

On the two 12-frame animations scenes/tf_move (a box slides, camera still)
and scenes/tf_caustic (a glass sphere rolls, its caustic moves), in
RM_MONTE_CARLO_FAST with few photons (3000 global, k 100; 2000 caustic,
k 50) so that flicker shows:
  flicker  = mean over still pixels (direct light within 5% in every frame)
             of the standard deviation of luminance across the 12 frames,
             relative to its mean;
  accuracy = relMSE against path-traced references of frames 0, 6, 11;
  caustic  = relMSE over the pixels where the reference exceeds direct
             light by half (tf_caustic's moving caustic).
And the cost of the window: time per frame and peak memory for K = 0..16
(M = 0) with 50000 + 20000 photons per frame.  Writes doc/temporal.md.
"""
import argparse
import math
import os
import re
import resource
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import pm_measure  # noqa: E402  (read_hdr)

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
R = os.path.join(ROOT, "r")
FRAMES = 12
REF_FRAMES = (0, 6, 11)
SETTINGS = [
    ("none (per-frame maps)", ["--set", "temporal_filter_type=TEMPORAL_FILTER_NONE"]),
    ("simple, 7", ["--set", "temporal_filter_type=TEMPORAL_FILTER_SIMPLE"]),
    ("cone, 7", ["--set", "temporal_filter_type=TEMPORAL_FILTER_CONE"]),
    ("Gauss, 7", ["--set", "temporal_filter_type=TEMPORAL_FILTER_GAUSS"]),
    ("Epanechnikov, 7", ["--set", "temporal_filter_type=TEMPORAL_FILTER_EPANECHNIKOV"]),
    ("cone, 7, no variable window (alpha 100)",
     ["--set", "temporal_filter_type=TEMPORAL_FILTER_CONE", "--set", "temporal_filter_alpha=100"]),
    ("cone, 7, bilateral (1-d/dmax)^2",
     ["--set", "temporal_filter_type=TEMPORAL_FILTER_CONE", "--set", "bilateral=1"]),
    ("cone, 7, bilateral 1-d/dmax (eq. 3.21)",
     ["--set", "temporal_filter_type=TEMPORAL_FILTER_CONE", "--set", "bilateral=1",
      "--set", "bilateral_weight=linear"]),
    ("cone, 7, bilateral 1-(d/dmax)^2 (eq. 3.23)",
     ["--set", "temporal_filter_type=TEMPORAL_FILTER_CONE", "--set", "bilateral=1",
      "--set", "bilateral_weight=one_minus_square"]),
    ("cone, 15, bilateral (1-d/dmax)^2",
     ["--set", "temporal_filter_type=TEMPORAL_FILTER_CONE", "--set", "bilateral=1",
      "--set", "temporal_filter_size=15"]),
]
FEW = ["--set", "max_photon_count=3000", "--set", "estimate_photon_count=100",
       "--set", "max_caustic_photon_count=2000", "--set", "estimate_caustic_photon_count=50",
       "--set", "shadow_ray_samples=100"]


def lum(px):
    return 0.2126 * px[0] + 0.7152 * px[1] + 0.0722 * px[2]


def render(scene, out, extra, frames="0:%d" % (FRAMES - 1)):
    p = subprocess.run([R, "-f", frames, "-o", out] + extra +
                       [os.path.join(ROOT, "scenes", scene, scene + ".3ds")], cwd=ROOT,
                       capture_output=True, text=True, check=True)
    secs = [float(m) for m in re.findall(r"^frame -?\d+: ([0-9.]+) s", p.stderr, re.M)]
    return secs


def frames_of(out, which):
    return {f: pm_measure.read_hdr(os.path.join(out, "frame_%04d.hdr" % f))[2] for f in which}


def relmse(a, b, mask=None):
    s = n = 0
    for y in range(len(a)):
        for x in range(len(a[0])):
            if mask is not None and not mask[y][x]:
                continue
            for c in range(3):
                d = a[y][x][c] - b[y][x][c]
                s += d * d / (b[y][x][c] ** 2 + 0.01)
                n += 1
    return s / max(1, n)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--res", type=int, default=64)
    a = ap.parse_args()
    size = ["--set", "res_x=%d" % a.res, "--set", "res_y=%d" % a.res]
    md = ["# Temporal filtering: flicker, accuracy, caustic sharpness\n\n"
          "Measured by `make tf-measure` (`tools/tf_measure.py --res %d`) on %s, %d cores.  "
          "The two 12-frame animations `scenes/tf_move` (a box slides across the floor, the "
          "camera stands still) and `scenes/tf_caustic` (a glass sphere rolls across it; its "
          "caustic moves), `RM_MONTE_CARLO_FAST` with few photons per frame (3000 global, "
          "k = 100; 2000 caustic, k = 50) and 100 shadow rays per area light (so that the direct light's own noise, which no photon-map filter touches, stays small), %dx%d.  *Flicker*: the mean, over still pixels "
          "(whose direct light stays within 5%% in every frame), of the standard deviation of "
          "luminance across the 12 frames, relative to the mean luminance there.  *relMSE*: "
          "against path-traced references (1024 paths per pixel) of frames 0, 6 and 11, "
          "averaged.  *Caustic*: the same over the pixels where the reference exceeds the "
          "direct light by half (tf_caustic only).  Filters of size 7 are M = K = 3, with the "
          "variable window of eq. 3.20 at alpha 0.33 unless said.\n" %
          (a.res, time.strftime("%Y-%m-%d"), os.cpu_count(), a.res, a.res)]
    with tempfile.TemporaryDirectory() as tmp:
        for scene in ("tf_move", "tf_caustic"):
            ref = os.path.join(tmp, scene + "_ref")
            for f in REF_FRAMES:
                render(scene, ref, size + ["--set", "render_mode=RM_PATH_TRACING",
                                           "--set", "path_samples=1024", "--seed", "1001"],
                       frames="%d:%d" % (f, f))
            refs = frames_of(ref, REF_FRAMES)
            dl = os.path.join(tmp, scene + "_dl")
            render(scene, dl, size + ["--set", "render_mode=RM_DIRECT_LIGHT",
                                      "--set", "shadow_ray_samples=256"])
            direct = frames_of(dl, range(FRAMES))
            h, w = len(direct[0]), len(direct[0][0])
            still = [[all(abs(lum(direct[f][y][x]) - lum(direct[0][y][x])) <=
                          0.05 * lum(direct[0][y][x]) + 1e-9 for f in range(FRAMES))
                      and lum(direct[0][y][x]) > 0 for x in range(w)] for y in range(h)]
            caustic = {f: [[lum(refs[f][y][x]) > 1.5 * lum(direct[f][y][x]) + 0.01 and
                            y > h // 2 for x in range(w)] for y in range(h)] for f in REF_FRAMES}
            nstill = sum(map(sum, still))
            md.append("\n## %s\n\nStill pixels: %d of %d.\n\n"
                      "| filter | flicker | relMSE | caustic relMSE | s/frame |\n"
                      "|---|---|---|---|---|\n" % (scene, nstill, w * h))
            base = None
            for name, extra in SETTINGS:
                out = os.path.join(tmp, "%s_%d" % (scene, len(md)))
                secs = render(scene, out, size + FEW + extra)
                seq = frames_of(out, range(FRAMES))
                fl = tot = 0
                for y in range(h):
                    for x in range(w):
                        if not still[y][x]:
                            continue
                        v = [lum(seq[f][y][x]) for f in range(FRAMES)]
                        m = sum(v) / FRAMES
                        fl += math.sqrt(sum((q - m) ** 2 for q in v) / FRAMES)
                        tot += m
                flick = fl / tot if tot else 0
                err = sum(relmse(seq[f], refs[f]) for f in REF_FRAMES) / len(REF_FRAMES)
                cerr = sum(relmse(seq[f], refs[f], caustic[f]) for f in REF_FRAMES) / len(REF_FRAMES)
                if base is None:
                    base = (flick, err, cerr)
                md.append("| %s | %.4f (x%.2f) | %.4f | %s | %.2f |\n" % (
                    name, flick, flick / base[0] if base[0] else 0, err,
                    "%.4f" % cerr if scene == "tf_caustic" else "-", sum(secs) / len(secs)))
                print(scene, name, flick, err, cerr)
        # the window's cost: K = 0..16 forwards, M = 0, 50000 + 20000 photons
        md.append("\n## The window's cost\n\n`scenes/tf_move`, M = 0 and K frames forward, "
                  "50000 global and 20000 caustic photons per frame (k = 300, 50), cone "
                  "filter; peak memory is the process's maximum resident size, time the "
                  "mean per frame over the 12 frames (each frame's maps are traced once).\n\n"
                  "| K | s/frame | peak memory (MB) |\n|---|---|---|\n")
        for K in (0, 1, 2, 4, 8, 16):
            out = os.path.join(tmp, "cost%d" % K)
            code = ("import resource, subprocess, sys; p = subprocess.run(sys.argv[1:], "
                    "capture_output=True, text=True); print(resource.getrusage("
                    "resource.RUSAGE_CHILDREN).ru_maxrss); sys.stderr.write(p.stderr)")
            args = [R, "-o", out] + size + [
                "--set", "max_photon_count=50000", "--set", "max_caustic_photon_count=20000",
                "--set", "temporal_filter_type=%s" % ("TEMPORAL_FILTER_CONE" if K else
                                                      "TEMPORAL_FILTER_NONE"),
                "--set", "temporal_filter_back=0", "--set", "temporal_filter_forward=%d" % K,
                os.path.join(ROOT, "scenes", "tf_move", "tf_move.3ds")]
            p = subprocess.run([sys.executable, "-c", code] + args, capture_output=True,
                               text=True, check=True)
            secs = [float(m) for m in re.findall(r"^frame -?\d+: ([0-9.]+) s", p.stderr, re.M)]
            md.append("| %d | %.2f | %.0f |\n" % (K, sum(secs) / len(secs),
                                                  int(p.stdout.strip()) / 1024))
            print("K", K, sum(secs) / len(secs), p.stdout.strip())
    with open(os.path.join(ROOT, "doc", "temporal.md"), "w") as f:
        f.write("".join(md))
    print("".join(md))


if __name__ == "__main__":
    sys.exit(main())
