#!/usr/bin/env python3
"""make tf-measure: temporal filtering of photon-map estimates, measured.

    python3 tools/tf_measure.py [--res 64] [--no-sheets]

On the two 24-frame animations scenes/tf_move (a box slides, camera still)
and scenes/tf_caustic (a glass sphere rolls, its caustic moves), at the
photon counts of the thesis' caustic_tf (16000 global, k 220; 3000
caustic, k 160), every filter setting is rendered twice, with seeds 1 and
2, and measured:
  flicker  = over still pixels (direct light within 5% in every frame), the
             standard deviation across frames of the photon noise alone,
             (L_seed1 - L_seed2) / sqrt(2), relative to the mean luminance:
             the true image, its real changes and any bias cancel in the
             difference, what is left is what changes from frame to frame
             only because of the random numbers;
  raw      = the standard deviation of L_seed1 itself across frames (it also
             counts the indirect light's real change as the object moves);
  accuracy = relMSE against path-traced references of frames 0, 12, 23;
  caustic  = relMSE over the pixels where the reference exceeds direct
             light by half (tf_caustic's moving caustic).
Then RM_MONTE_CARLO (final gathering with the filtered estimates, thesis
sec. 3.7.5) and contact sheets (and an .mp4
where ffmpeg is installed) of tf_caustic at 128 x 128 with and without
filtering.  Writes doc/temporal.md and doc/images/tf_*.  window_cost(), the
window's time and memory, is run by make bench (tools/bench.py).
"""
import argparse
import math
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import pm_measure  # noqa: E402  (read_hdr)

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
R = os.path.join(ROOT, "r")
FRAMES = 24
REF_FRAMES = (0, 12, 23)
T = "temporal_filter_type=TEMPORAL_FILTER_"


def s(*kv):
    out = []
    for x in kv:
        out += ["--set", x]
    return out


Z2 = "temporal_filter_noise=2"
SETTINGS = [
    ("none (per-frame maps)", s(T + "NONE")),
    ("simple, 7", s(T + "SIMPLE")),
    ("cone, 7", s(T + "CONE")),
    ("Gauss, 7", s(T + "GAUSS")),
    ("Epanechnikov, 7", s(T + "EPANECHNIKOV")),
    ("cone, 7, no variable window (alpha 100)", s(T + "CONE", "temporal_filter_alpha=100")),
    ("cone, 7, bilateral (1-d/dmax)^2", s(T + "CONE", "bilateral=1")),
    ("cone, 7, bilateral 1-d/dmax (eq. 3.21)", s(T + "CONE", "bilateral=1",
                                                 "bilateral_weight=linear")),
    ("cone, 7, bilateral 1-(d/dmax)^2 (eq. 3.23)", s(T + "CONE", "bilateral=1",
                                                     "bilateral_weight=one_minus_square")),
    ("cone, M=0 K=5, bilateral (thesis Fig. 3.13)", s(T + "CONE", "bilateral=1",
                                                      "temporal_filter_back=0",
                                                      "temporal_filter_forward=5")),
    ("simple, 17", s(T + "SIMPLE", "temporal_filter_size=17")),
    ("simple, 7, z=2", s(T + "SIMPLE", Z2)),
    ("simple, 17, z=2", s(T + "SIMPLE", "temporal_filter_size=17", Z2)),
    ("cone, 17, z=2", s(T + "CONE", "temporal_filter_size=17", Z2)),
    ("Epanechnikov, 17, z=2", s(T + "EPANECHNIKOV", "temporal_filter_size=17", Z2)),
    ("cone, 17, bilateral (1-d/dmax)^2, z=2", s(T + "CONE", "temporal_filter_size=17",
                                                "bilateral=1", Z2)),
    ("simple, 25, z=2", s(T + "SIMPLE", "temporal_filter_size=25", Z2)),
]
MC_SETTINGS = [SETTINGS[0], SETTINGS[12], SETTINGS[15]]
PHOTONS = s("max_photon_count=16000", "estimate_photon_count=220",
            "max_caustic_photon_count=3000", "estimate_caustic_photon_count=160",
            "shadow_ray_samples=100")
SHEET_SETTING = SETTINGS[12]
MARK = "<!-- written by hand from here on; tools/tf_measure.py keeps it -->"


def lum(px):
    return 0.2126 * px[0] + 0.7152 * px[1] + 0.0722 * px[2]


def render(scene, out, extra, frames="0:%d" % (FRAMES - 1)):
    p = subprocess.run([R, "-f", frames, "-o", out] + extra +
                       [os.path.join(ROOT, "scenes", scene, scene + ".3ds")], cwd=ROOT,
                       capture_output=True, text=True, check=True)
    return [float(m) for m in re.findall(r"^frame -?\d+: ([0-9.]+) s", p.stderr, re.M)]


def frames_of(out, which):
    return {f: pm_measure.read_hdr(os.path.join(out, "frame_%04d.hdr" % f))[2] for f in which}


def relmse(a, b, mask=None):
    s_ = n = 0
    for y in range(len(a)):
        for x in range(len(a[0])):
            if mask is not None and not mask[y][x]:
                continue
            for c in range(3):
                d = a[y][x][c] - b[y][x][c]
                s_ += d * d / (b[y][x][c] ** 2 + 0.01)
                n += 1
    return s_ / max(1, n)


def std(v):
    m = sum(v) / len(v)
    return math.sqrt(sum((q - m) ** 2 for q in v) / len(v))


def measure(scene, tmp, tag, extra, still, refs, caustic):
    seqs, secs = [], []
    for seed in (1, 2):
        out = os.path.join(tmp, "%s_%s_%d" % (scene, tag, seed))
        secs += render(scene, out, extra + ["--seed", str(seed)])
        seqs.append(frames_of(out, range(FRAMES)))
    a, b = seqs
    noise = raw = tot = 0
    for y, row in enumerate(still):
        for x, ok in enumerate(row):
            if not ok:
                continue
            va = [lum(a[f][y][x]) for f in range(FRAMES)]
            vb = [lum(b[f][y][x]) for f in range(FRAMES)]
            noise += std([(p - q) / math.sqrt(2) for p, q in zip(va, vb)])
            raw += std(va)
            tot += sum(va) / FRAMES
    err = sum(relmse(a[f], refs[f]) for f in REF_FRAMES) / len(REF_FRAMES)
    cerr = sum(relmse(a[f], refs[f], caustic[f]) for f in REF_FRAMES) / len(REF_FRAMES)
    return noise / tot, raw / tot, err, cerr, sum(secs) / len(secs)


def table(md, scene, rows, base, settings, still_n, npx):
    md.append("\n| filter | flicker | raw std | relMSE | caustic relMSE | s/frame |\n"
              "|---|---|---|---|---|---|\n")
    for (name, _), (fl, raw, err, cerr, sec) in zip(settings, rows):
        md.append("| %s | %.4f (x%.2f, %.1fx lower) | %.4f | %.4f | %s | %.2f |\n" % (
            name, fl, fl / base, base / fl if fl else 0, raw, err,
            "%.4f" % cerr if scene == "tf_caustic" else "-", sec))


def sheets(tmp, md):
    """tf_caustic at its own 128 x 128, per-frame maps and the filter: contact sheets"""
    img = os.path.join(ROOT, "doc", "images")
    os.makedirs(img, exist_ok=True)
    md.append("\n## The animations\n\n`scenes/tf_caustic` at 128 x 128, the photon counts "
              "above, seed 1, tone-mapped by `./r -t DIR --sheet FILE` (frames 0-23 row by "
              "row).  Per-frame maps:\n\n![per-frame maps](images/tf_caustic_none.jpg)\n\n"
              "%s:\n\n![filtered](images/tf_caustic_filtered.jpg)\n" % SHEET_SETTING[0])
    for tag, extra in (("none", SETTINGS[0][1]), ("filtered", SHEET_SETTING[1])):
        out = os.path.join(tmp, "sheet_" + tag)
        render("tf_caustic", out, PHOTONS + extra + ["--seed", "1"])
        subprocess.run([R, "-t", out, "--sheet", os.path.join(img, "tf_caustic_%s.jpg" % tag)],
                       check=True, capture_output=True)
        if shutil.which("ffmpeg"):
            subprocess.run(["ffmpeg", "-y", "-loglevel", "error", "-framerate", "12", "-i",
                            os.path.join(out, "frame_%04d.jpg"), "-pix_fmt", "yuv420p",
                            os.path.join(img, "tf_caustic_%s.mp4" % tag)], check=True)
    if shutil.which("ffmpeg"):
        md.append("\nVideos: [per-frame maps](images/tf_caustic_none.mp4), "
                  "[filtered](images/tf_caustic_filtered.mp4).\n")
    else:
        md.append("\n(ffmpeg was not installed where this ran, so no video; "
                  "`ffmpeg -framerate 12 -i DIR/frame_%04d.jpg -pix_fmt yuv420p out.mp4` "
                  "makes one from the JPEGs.)\n")


def window_cost(md, tmp, size, runs=1):
    """Thesis table 5.10's shape: time per frame and peak memory against the
    window, on scenes/tf_move with 50000 global and 20000 caustic photons
    per frame (k = 300, 50), cone filter: M = 0 and K = 0..16, and the
    centred window of 7 (M = K = 3).  Medians of `runs` runs."""
    import statistics
    md.append("\n## The window's cost\n\n`scenes/tf_move` (24 frames), 50000 global and 20000 "
              "caustic photons per frame (k = 300, 50), cone filter; peak memory is the "
              "process's maximum resident size, time the mean per frame over the animation "
              "(each frame's maps are traced once; only the window's are held)%s.\n\n"
              "| window | s/frame | peak memory (MB) |\n|---|---|---|\n" %
              (", medians of %d runs" % runs if runs > 1 else ""))
    code = ("import resource, subprocess, sys; p = subprocess.run(sys.argv[1:], "
            "capture_output=True, text=True); print(resource.getrusage("
            "resource.RUSAGE_CHILDREN).ru_maxrss); sys.stderr.write(p.stderr)")
    for label, M, K in [("M = 0, K = %d" % k, 0, k) for k in (0, 1, 2, 4, 8, 16)] + [
            ("M = K = 3 (size 7)", 3, 3)]:
        out = os.path.join(tmp, "cost%d_%d" % (M, K))
        args = [R, "-o", out] + size + s(
            "max_photon_count=50000", "max_caustic_photon_count=20000",
            T + ("CONE" if K or M else "NONE"), "temporal_filter_back=%d" % M,
            "temporal_filter_forward=%d" % K) + [
            os.path.join(ROOT, "scenes", "tf_move", "tf_move.3ds")]
        secs, mem = [], []
        for _ in range(runs):
            p = subprocess.run([sys.executable, "-c", code] + args, capture_output=True,
                               text=True, check=True)
            f = [float(m) for m in re.findall(r"^frame -?\d+: ([0-9.]+) s", p.stderr, re.M)]
            secs.append(sum(f) / len(f))
            mem.append(int(p.stdout.strip()) / 1024)
        md.append("| %s | %.2f | %.0f |\n" % (label, statistics.median(secs),
                                              statistics.median(mem)))
        print("window", label, md[-1].strip(), flush=True)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--res", type=int, default=64)
    ap.add_argument("--no-sheets", action="store_true")
    a = ap.parse_args()
    size = s("res_x=%d" % a.res, "res_y=%d" % a.res)
    t0 = time.time()
    md = ["# Temporal filtering: flicker, accuracy, caustic sharpness\n\n"
          "Measured by `make tf-measure` (`tools/tf_measure.py --res %d`) on %s, %d cores "
          "(shared with other work: the s/frame column is indicative).  The two 24-frame "
          "animations `scenes/tf_move` (a box slides across the floor, the camera stands "
          "still) and `scenes/tf_caustic` (a glass sphere rolls across it; its caustic "
          "moves), `RM_MONTE_CARLO_FAST` with the photon counts of the thesis' caustic_tf "
          "(16000 global photons, k = 220; 3000 caustic, k = 160) and 100 shadow rays per "
          "area light, %dx%d.  Every setting is rendered twice, with seeds 1 and 2.\n\n"
          "* *flicker*: over the still pixels (whose direct light stays within 5%% in every "
          "frame), the mean standard deviation across the 24 frames of the noise alone, "
          "(L1 - L2) / sqrt(2) for the two seeds, relative to the mean luminance there.  "
          "The true image, its real changes and any bias of the filter cancel in the "
          "difference; what is left changes from frame to frame only because of the random "
          "numbers, which is what the eye sees as flicker.  It includes the direct light's "
          "own noise (100 shadow rays), which no photon-map filter touches: about 0.001.\n"
          "* *raw std*: the issue's first reading, the standard deviation of L1 itself "
          "across frames.  It also counts the real change of the indirect light at the "
          "'still' pixels as the object moves (a few per cent over the animation here: "
          "the box is large), so below about 0.005 it stops measuring noise.\n"
          "* *relMSE*: seed 1 against path-traced references (1024 paths per pixel) of "
          "frames 0, 12 and 23, averaged.  *caustic relMSE*: the same over the pixels where "
          "the reference exceeds the direct light by half (tf_caustic only).\n\n"
          "Window sizes 7 and 17 are M = K = 3 and M = K = 8; 25 reaches every frame from "
          "the middle one.  The variable window of eq. 3.20 is on at alpha 0.33 unless "
          "said.  *z=2* is `temporal_filter_noise 2` (an extension, `doc/manual.md`): "
          "differences up to two standard errors of the photon estimates (which the "
          "estimates report, `pm_irradiance`) pass eq. 3.20 and keep their full bilateral "
          "weight; z = 0, the default, is the thesis' test.\n" %
          (a.res, time.strftime("%Y-%m-%d"), os.cpu_count(), a.res, a.res)]
    results = {}
    with tempfile.TemporaryDirectory() as tmp:
        for scene in ("tf_move", "tf_caustic"):
            ref = os.path.join(tmp, scene + "_ref")
            for f in REF_FRAMES:
                render(scene, ref, size + s("render_mode=RM_PATH_TRACING", "path_samples=1024") +
                       ["--seed", "1001"], frames="%d:%d" % (f, f))
            refs = frames_of(ref, REF_FRAMES)
            dl = os.path.join(tmp, scene + "_dl")
            render(scene, dl, size + s("render_mode=RM_DIRECT_LIGHT", "shadow_ray_samples=256"))
            direct = frames_of(dl, range(FRAMES))
            h, w = len(direct[0]), len(direct[0][0])
            still = [[all(abs(lum(direct[f][y][x]) - lum(direct[0][y][x])) <=
                          0.05 * lum(direct[0][y][x]) + 1e-9 for f in range(FRAMES))
                      and lum(direct[0][y][x]) > 0 for x in range(w)] for y in range(h)]
            caustic = {f: [[lum(refs[f][y][x]) > 1.5 * lum(direct[f][y][x]) + 0.01 and
                            y > h // 2 for x in range(w)] for y in range(h)] for f in REF_FRAMES}
            nstill = sum(map(sum, still))
            rows = []
            for i, (name, extra) in enumerate(SETTINGS):
                rows.append(measure(scene, tmp, "s%d" % i, size + PHOTONS + extra, still, refs,
                                    caustic))
                print(scene, name, rows[-1], flush=True)
            md.append("\n## %s, RM_MONTE_CARLO_FAST\n\nStill pixels: %d of %d.\n" %
                      (scene, nstill, w * h))
            table(md, scene, rows, rows[0][0], SETTINGS, nstill, w * h)
            results[scene] = rows
            mrows = []
            for i, (name, extra) in enumerate(MC_SETTINGS):
                mrows.append(measure(scene, tmp, "m%d" % i,
                                     size + PHOTONS + extra +
                                     s("render_mode=RM_MONTE_CARLO", "precompute_irradiance=1"),
                                     still, refs, caustic))
                print(scene, "MC", name, mrows[-1], flush=True)
            md.append("\n### %s, RM_MONTE_CARLO (final gathering, 6 x 6 gather rays, "
                      "precomputed irradiance)\n\nThe filtered estimates are the ones each "
                      "gather ray finds (thesis sec. 3.7.5, way 2).\n" % scene)
            table(md, scene, mrows, mrows[0][0], MC_SETTINGS, nstill, w * h)
        md.append("\n## The window's cost\n\nTime per frame and peak memory against the "
                  "window (thesis table 5.10's shape): `doc/bench.md`, from `make bench` "
                  "(`window_cost()` here).\n")
        if not a.no_sheets:
            sheets(tmp, md)
    md.append("\n(%d s for the whole measurement.)\n" % (time.time() - t0))
    doc = os.path.join(ROOT, "doc", "temporal.md")
    # the reading of the numbers is written by hand below the marker and kept
    kept = ""
    if os.path.exists(doc):
        old = open(doc).read()
        if MARK in old:
            kept = old[old.index(MARK):]
    with open(doc, "w") as f:
        f.write("".join(md) + "\n" + (kept or MARK + "\n"))
    print("".join(md))


if __name__ == "__main__":
    sys.exit(main())
