#!/usr/bin/env python3
"""make pm-measure: the photon-map modes against the path tracer.

    python3 tools/pm_measure.py [--res 64] [--ref-spp 4096]

For the demo boxes (cornell_area: area light; cornell: point light), a
path-traced reference (--ref-spp paths per pixel, seed 1001), then:
every photon mode and kernel at the default photon counts; RM_MONTE_CARLO_FAST
with 5k to 160k global photons (estimate counts scaled with them); the path
tracer progressively, so that its error is known at every time.  Error is
relMSE over the image and over the caustic region (the floor around the
glass sphere's shadow).  Writes doc/photonmaps_onepass.md, doc/data/pm_*.csv and
doc/images/pm_vs_pt.png (gnuplot).
"""
import argparse
import csv
import os
import re
import struct
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
R = os.path.join(ROOT, "r")
LINE = re.compile(r"^frame (-?\d+): ([0-9.]+) s, .*?(?:photon maps ([0-9.]+) s)?(?:\s\(|$)")
# the caustic region: the floor right of and below the glass sphere, as
# fractions of the image (x0, y0, x1, y1), rows from the top
REGION = (0.45, 0.80, 0.85, 0.96)
KERNELS = ["KERNEL_SIMPLE", "KERNEL_CONE", "KERNEL_GAUSS", "KERNEL_EPANECHNIKOV"]


def read_hdr(path):
    pfm = subprocess.run("pfsinrgbe '%s' | pfsoutpfm -" % path, shell=True, check=True,
                         capture_output=True).stdout
    _, rest = pfm.split(b"\n", 1)
    dims, rest = rest.split(b"\n", 1)
    scale, data = rest.split(b"\n", 1)
    w, h = map(int, dims.split())
    v = struct.unpack(("<" if float(scale) < 0 else ">") + "%df" % (w * h * 3), data[:w * h * 12])
    rows = [[v[(y * w + x) * 3:(y * w + x) * 3 + 3] for x in range(w)] for y in range(h)]
    return w, h, rows[::-1]


def relmse(img, ref, region=None):
    w, h, a = img
    _, _, b = ref
    x0, y0, x1, y1 = (0, 0, w, h) if region is None else (int(region[0] * w), int(region[1] * h),
                                                         int(region[2] * w), int(region[3] * h))
    s = n = 0
    for y in range(y0, y1):
        for x in range(x0, x1):
            for c in range(3):
                d = a[y][x][c] - b[y][x][c]
                s += d * d / (b[y][x][c] ** 2 + 0.01)
                n += 1
    return s / n


def render(scene, out, extra):
    p = subprocess.run([R, "-f", "0:0", "-o", out] + extra +
                       [os.path.join(ROOT, "scenes", scene, scene + ".3ds")], cwd=ROOT,
                       capture_output=True, text=True, check=True)
    line = [l for l in p.stderr.splitlines() if l.startswith("frame ")][-1]
    secs = float(re.search(r"^frame -?\d+: ([0-9.]+) s", line).group(1))
    m = re.search(r"photon maps ([0-9.]+) s", line)
    return secs, float(m.group(1)) if m else 0.0, read_hdr(os.path.join(out, "frame_0000.hdr"))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--res", type=int, default=64)
    ap.add_argument("--ref-spp", type=int, default=4096)
    a = ap.parse_args()
    size = ["--set", "res_x=%d" % a.res, "--set", "res_y=%d" % a.res]
    os.makedirs(os.path.join(ROOT, "doc", "data"), exist_ok=True)
    md = ["# Photon maps against the path tracer\n",
          "Measured by `make pm-measure` (`tools/pm_measure.py --res %d --ref-spp %d`) on %s, "
          "%d cores, frame 0 at %dx%d.  References: `RM_PATH_TRACING` at %d paths per pixel.  "
          "relMSE = mean of (x - ref)^2 / (ref^2 + 0.01); *caustic* = the same over the floor "
          "around the glass sphere's shadow (image fractions x %.2f-%.2f, y %.2f-%.2f from the "
          "top).  Times are the whole frame (photon maps included; *maps* is their part), "
          "4 samples per pixel for the photon modes.\n" %
          (a.res, a.ref_spp, time.strftime("%Y-%m-%d"), os.cpu_count(), a.res, a.res, a.ref_spp,
           REGION[0], REGION[2], REGION[1], REGION[3])]
    plotdata = {}
    with tempfile.TemporaryDirectory() as tmp:
        for scene in ("cornell_area", "cornell"):
            rt, _, ref = render(scene, os.path.join(tmp, scene + "_ref"), size + [
                "--set", "render_mode=RM_PATH_TRACING", "--set", "path_samples=%d" % a.ref_spp,
                "--seed", "1001"])
            md.append("\n## %s\n\nReference: %.0f s.%s\n\n" % (
                scene, rt, "  The light is a point: no path tracer sees its caustic through "
                "the sphere, so the reference has none and the photon modes' caustic counts "
                "as error here (their caustic is right; the reference is not)."
                if scene == "cornell" else ""))
            md.append("| mode | kernel | seconds | maps s | relMSE | caustic relMSE |\n"
                      "|---|---|---|---|---|---|\n")
            rows = []
            for mode, extra in (("RM_MONTE_CARLO_FAST", []),
                                ("RM_MONTE_CARLO", ["--set", "precompute_irradiance=1"])):
                for k in KERNELS:
                    t, pm, img = render(scene, os.path.join(tmp, "%s_%s_%s" % (scene, mode, k)),
                                        size + ["--set", "render_mode=" + mode, "--set",
                                                "kernel_type=" + k, "--set", "pixel_samples=4"] +
                                        extra)
                    e, ec = relmse(img, ref), relmse(img, ref, REGION)
                    rows.append((mode, k, t, pm, e, ec))
                    md.append("| %s%s | %s | %.2f | %.3f | %.4g | %.4g |\n" % (
                        mode, " (precomputed irradiance)" if extra else "", k, t, pm, e, ec))
            ladder = []
            for n in (5000, 20000, 80000, 160000):
                kk = max(50, int(300 * (n / 20000) ** 0.5))
                t, pm, img = render(scene, os.path.join(tmp, "%s_l%d" % (scene, n)), size + [
                    "--set", "render_mode=RM_MONTE_CARLO_FAST", "--set", "pixel_samples=4",
                    "--set", "max_photon_count=%d" % n, "--set", "max_caustic_photon_count=%d" % n,
                    "--set", "estimate_photon_count=%d" % kk])
                ladder.append((n, kk, t, pm, relmse(img, ref), relmse(img, ref, REGION)))
            md.append("\nRM_MONTE_CARLO_FAST, Epanechnikov, photons in each map against error "
                      "(k grows as the square root of the count):\n\n"
                      "| photons | k | seconds | maps s | relMSE | caustic relMSE |\n"
                      "|---|---|---|---|---|---|\n")
            for n, kk, t, pm, e, ec in ladder:
                md.append("| %d | %d | %.2f | %.3f | %.4g | %.4g |\n" % (n, kk, t, pm, e, ec))
            # the path tracer at equal time, pass by pass
            pts = []
            for spp in (4, 16, 64, 256):
                t, _, img = render(scene, os.path.join(tmp, "%s_pt%d" % (scene, spp)), size + [
                    "--set", "render_mode=RM_PATH_TRACING", "--set", "path_samples=%d" % spp,
                    "--seed", "7"])
                pts.append((spp, t, relmse(img, ref), relmse(img, ref, REGION)))
            md.append("\nThe path tracer (another seed) for comparison:\n\n"
                      "| paths/pixel | seconds | relMSE | caustic relMSE |\n|---|---|---|---|\n")
            for spp, t, e, ec in pts:
                md.append("| %d | %.2f | %.4g | %.4g |\n" % (spp, t, e, ec))
            plotdata[scene] = (rows, ladder, pts)
            with open(os.path.join(ROOT, "doc", "data", "pm_%s.csv" % scene), "w") as f:
                w = csv.writer(f)
                w.writerow(["kind", "setting", "seconds", "map_seconds", "relmse", "caustic_relmse"])
                for r in rows:
                    w.writerow([r[0], r[1], r[2], r[3], r[4], r[5]])
                for r in ladder:
                    w.writerow(["FAST_photons", r[0], r[2], r[3], r[4], r[5]])
                for r in pts:
                    w.writerow(["PT_spp", r[0], r[1], 0, r[2], r[3]])
    # the plot: relMSE against time, the path tracer's ladder and the
    # photon modes' points, on cornell_area
    rows, ladder, pts = plotdata["cornell_area"]
    dat = os.path.join(ROOT, "doc", "data")
    with open(os.path.join(dat, "pm_plot_pt.dat"), "w") as f:
        for spp, t, e, ec in pts:
            f.write("%g %g %g\n" % (t, e, ec))
    with open(os.path.join(dat, "pm_plot_fast.dat"), "w") as f:
        for n, kk, t, pm, e, ec in ladder:
            f.write("%g %g %g\n" % (t, e, ec))
    with open(os.path.join(dat, "pm_plot_mc.dat"), "w") as f:
        for r in rows:
            if r[0] == "RM_MONTE_CARLO":
                f.write("%g %g %g\n" % (r[2], r[4], r[5]))
    gp = "\n".join([
        "set terminal pngcairo size 800,560", "set termoption noenhanced",
        "set output '%s'" % os.path.join(ROOT, "doc", "images", "pm_vs_pt.png"),
        "set logscale xy", "set grid", "set xlabel 'seconds'", "set ylabel 'relMSE'",
        "set title 'cornell_area %dx%d: error against time (solid: image, dashed: caustic region)'"
        % (a.res, a.res),
        "plot '%s/pm_plot_pt.dat' u 1:2 w lp lw 2 t 'RM_PATH_TRACING', "
        "'%s/pm_plot_pt.dat' u 1:3 w lp dt 2 t 'RM_PATH_TRACING caustic', "
        "'%s/pm_plot_fast.dat' u 1:2 w lp lw 2 t 'RM_MONTE_CARLO_FAST (5k-160k photons)', "
        "'%s/pm_plot_fast.dat' u 1:3 w lp dt 2 t 'RM_MONTE_CARLO_FAST caustic', "
        "'%s/pm_plot_mc.dat' u 1:2 w p pt 7 t 'RM_MONTE_CARLO (4 kernels)', "
        "'%s/pm_plot_mc.dat' u 1:3 w p pt 6 t 'RM_MONTE_CARLO caustic'" % ((dat,) * 6)])
    subprocess.run(["gnuplot"], input=gp, text=True, check=True)
    md.append("\n![error against time](images/pm_vs_pt.png)\n")
    with open(os.path.join(ROOT, "doc", "photonmaps_onepass.md"), "w") as f:
        f.write("".join(md))
    print("".join(md))


if __name__ == "__main__":
    sys.exit(main())
