#!/usr/bin/env python3
"""The path tracer's error against run time, for every demo scene.

    python3 tools/pt_convergence.py [--res 128] [--ref-spp 4096] [--budget 20]

For each demo scene: a converged reference (RM_PATH_TRACING, --ref-spp paths
per pixel, seed 1001), then a progressive render with another seed under
--time-budget, ./r --reference --stats writing relMSE after every pass.  The
slope of log relMSE against log time is fitted over the passes after the
first second (an unbiased Monte Carlo estimator has slope -1).  Writes
doc/pathtracing.md, doc/data/pt_<scene>.csv and doc/images/pt_convergence.png
(gnuplot: tools/install-deps doc).
"""
import argparse
import csv
import math
import os
import re
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
R = os.path.join(ROOT, "r")
SCENES = ["cornell_area", "cornell", "anim"]
LINE = re.compile(r"^frame (-?\d+): ([0-9.]+) s, (\d+) rays, ([0-9.]+) rays/s")


def render(scene, out, extra):
    p = subprocess.run([R, "--set", "render_mode=RM_PATH_TRACING", "-f", "0:0", "-o", out] + extra +
                       [os.path.join(ROOT, "scenes", scene, scene + ".3ds")], cwd=ROOT,
                       capture_output=True, text=True, check=True)
    m = [LINE.match(l) for l in p.stderr.splitlines()]
    m = [x for x in m if x][-1]
    return float(m.group(2)), int(m.group(3))


def slope(rows, t_from, floor=0.0):
    pts = [(math.log(float(r["seconds"])), math.log(float(r["relmse"]) - floor)) for r in rows
           if float(r["seconds"]) >= t_from and float(r["relmse"]) > floor]
    n = len(pts)
    mx = sum(p[0] for p in pts) / n
    my = sum(p[1] for p in pts) / n
    return (sum((p[0] - mx) * (p[1] - my) for p in pts) /
            sum((p[0] - mx) ** 2 for p in pts)), n


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--res", type=int, default=128)
    ap.add_argument("--ref-spp", type=int, default=4096)
    ap.add_argument("--budget", type=float, default=20)
    a = ap.parse_args()
    size = ["--set", "res_x=%d" % a.res, "--set", "res_y=%d" % a.res]
    os.makedirs(os.path.join(ROOT, "doc", "data"), exist_ok=True)
    os.makedirs(os.path.join(ROOT, "doc", "images"), exist_ok=True)
    results = []
    with tempfile.TemporaryDirectory() as tmp:
        for sc in SCENES:
            ref = os.path.join(tmp, sc + "_ref")
            rt, rrays = render(sc, ref, size + ["--set", "path_samples=%d" % a.ref_spp,
                                                "--seed", "1001"])
            data = os.path.join(ROOT, "doc", "data", "pt_%s.csv" % sc)
            # the measured run gets at most 1/16 of the reference's samples,
            # so the reference's own noise stays a small floor
            budget = min(a.budget, rt / 16)
            t, rays = render(sc, os.path.join(tmp, sc), size + [
                "--set", "path_samples=%d" % (a.ref_spp // 16), "--seed", "7",
                "--time-budget", str(budget),
                "--reference", os.path.join(ref, "frame_0000.hdr"), "--stats", data])
            rows = list(csv.DictReader(open(data)))
            spp = int(rows[-1]["samples_per_pixel"])
            # same estimator, same variance per sample: the reference adds
            # about relMSE(final) * spp / ref_spp to every row
            floor = float(rows[-1]["relmse"]) * spp / a.ref_spp
            k, n = slope(rows, t / 20)
            kc, _ = slope(rows, t / 20, floor)
            paths = spp * a.res * a.res
            results.append((sc, rt, a.ref_spp, k, n, rows[-1], t, rays / t, paths / t, kc))
            print("%-13s reference %d spp in %.1f s; slope %.3f (%.3f without the reference's "
                  "floor) over %d passes; %.3g paths/s" % (sc, a.ref_spp, rt, k, kc, n, paths / t))
    plot = os.path.join(ROOT, "doc", "images", "pt_convergence.png")
    gp = ["set terminal pngcairo size 800,560" if "pngcairo" in subprocess.run(
              ["gnuplot", "-e", "set terminal"], capture_output=True, text=True).stderr + "pngcairo"
          else "set terminal png size 800,560",
          "set output '%s'" % plot, "set termoption noenhanced", "set logscale xy", "set datafile separator ','",
          "set xlabel 'seconds (%d threads)'" % os.cpu_count(), "set ylabel 'relMSE'",
          "set key top right", "set grid",
          "set title 'RM_PATH_TRACING: relMSE against run time, %dx%d, against %d-spp references'"
          % (a.res, a.res, a.ref_spp)]
    curves = ["'%s' using 2:5 every ::1 with lines lw 2 title '%s (slope %.2f)'" %
              (os.path.join(ROOT, "doc", "data", "pt_%s.csv" % r[0]), r[0], r[3]) for r in results]
    curves.append("%g/x with lines dt 2 lc rgb 'gray' title 'slope -1'" %
                  (float(results[0][5]["relmse"]) * float(results[0][5]["seconds"])))
    gp.append("plot " + ", ".join(curves))
    subprocess.run(["gnuplot"], input="\n".join(gp), text=True, check=True)
    md = os.path.join(ROOT, "doc", "pathtracing.md")
    mark = "<!-- written by hand from here on; tools/pt_convergence.py keeps it -->"
    kept = ""
    if os.path.exists(md):
        with open(md) as f:
            old = f.read()
        if mark in old:
            kept = "\n" + old[old.index(mark):]
    with open(md, "w") as f:
        f.write("# Path tracing: error against run time\n\n"
                "Measured by `make pt-convergence` (`tools/pt_convergence.py --res %d "
                "--ref-spp %d --budget %g`) on %s, %d cores.  `RM_PATH_TRACING`, frame 0 "
                "of each demo scene at %dx%d.  The reference of each scene is the path "
                "tracer itself at %d paths per pixel (seed 1001); the measured run uses "
                "another seed (7) and at most 1/16 of the reference's samples (its budget is "
                "the smaller of %g s and 1/16 of the reference's time), so the reference's "
                "own noise is independent and only a small floor: the same estimator has the "
                "same variance per sample, so the floor is about the last row's relMSE times "
                "spp/%d.  The slope is fitted to log relMSE against log seconds over the passes "
                "after 1/20 of the run, as measured and with that floor taken off: an "
                "unbiased estimator converges with slope -1.\n\n"
                "![relMSE against time](images/pt_convergence.png)\n\n" %
                (a.res, a.ref_spp, a.budget, time.strftime("%Y-%m-%d"), os.cpu_count(), a.res,
                 a.res, a.ref_spp, a.budget, a.ref_spp))
        f.write("| scene | reference: spp, seconds | measured: seconds, spp | final RMSE | "
                "final relMSE | fitted slope (passes) | slope less the reference's floor | "
                "rays/s | paths/s |\n|---|---|---|---|---|---|---|---|---|\n")
        for sc, rt, rspp, k, n, last, t, rps, pps, kc in results:
            f.write("| %s | %d, %.1f | %.1f, %s | %.4g | %.4g | %.3f (%d) | %.3f | %.3g | %.3g |\n" %
                    (sc, rspp, rt, float(last["seconds"]), last["samples_per_pixel"],
                     float(last["rmse"]), float(last["relmse"]), k, n, kc, rps, pps))
        f.write("\nThe data: `doc/data/pt_<scene>.csv` (one row per pass: frame, seconds, "
                "samples per pixel, RMSE, relMSE, mean relative luminance error), written by "
                "`./r --reference REF.hdr --stats FILE.csv --time-budget S`.\n\n"
                "What the path tracer cannot find: caustics of point lights (`cornell`, "
                "`anim`: light reaching a diffuse surface through the glass sphere from the "
                "omni light needs a path that hits a point), as in every path tracer; the "
                "photon maps are for those.  Through a planar mirror (`cornell`'s) the "
                "light's image is found by a next event of its own (`pt_mirror_nee`, "
                "`doc/manual.md`).\n")
        f.write(kept)
    print("wrote doc/pathtracing.md and", plot)


if __name__ == "__main__":
    sys.exit(main())
