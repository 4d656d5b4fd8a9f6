#!/usr/bin/env python3
"""Error against run time to the end (issue 24, item 4): progressive photon
mapping beside both path tracers, and the frames' own error estimate.

    python3 tools/ppm_bench.py [--boxes diffuse,mirror,glass] [--res 256] [--threads N]
                               [--pt-spp 256] [--passes 48] [--photons 400000] [--k 50]
                               [--mi-ladder 16,64,256,1024] [--target 0.003] [--quick]
                               [--out doc/progressive.md]

On the three Mitsuba-compared boxes of tools/mitsuba_bench.py, against the
long references of tools/long_reference.py (./r's path tracer in chunks of
independent seeds; their own relMSE, measured from the chunks' spread, is
subtracted from every relMSE below, since a reference's error adds to the
error measured against it), in one run:

  ./r RM_PATH_TRACING       path_samples --pt-spp, one curve from its --stats rows
  ./r RM_MONTE_CARLO_FAST   progressive: passes --passes, max_photon_count and
                            max_caustic_photon_count --photons, both k --k
  Mitsuba 3 path            the --mi-ladder sample counts (after a warm-up render)
  --target-error            ./r RM_MONTE_CARLO_FAST and RM_PATH_TRACING with
                            --target-error --target: where they stop, against the truth

Every ./r curve comes from one render's --stats rows (a row per pass: the
seconds since the frame began, the relMSE against the reference, the frame's
own estimate), so its points are one render's passes.  Timed as in
tools/mitsuba_bench.py.  Writes --out (default doc/progressive.md), its
data doc/data/ppm_<box>.csv and plots doc/images/ppm_<box>.png (gnuplot).
Runs under Mitsuba's virtual environment (tools/install-deps bench).
"""
import argparse
import math
import re
import os
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "tools"))
import mitsuba_bench as mb  # noqa: E402
import long_reference as lr  # noqa: E402

R = mb.R
RUNGS = (1e-2, 5e-3, 2e-3, 1e-3)


def write_hdr(img, path):
    import mitsuba as mi
    import numpy as np
    mi.Bitmap(np.asarray(img, dtype=np.float32)).write(path)


def run_r(path, args, ref_hdr, threads, tmp, tag):
    """[(seconds, relMSE measured, estimate or None)] per pass, the stderr"""
    out = os.path.join(tmp, "out_" + tag)
    csv = os.path.join(tmp, tag + ".csv")
    p = subprocess.run([R, "--threads", str(threads), "-f", "0:0", "-o", out,
                        "--reference", ref_hdr, "--stats", csv] + args + [path],
                       cwd=ROOT, capture_output=True, text=True)
    if p.returncode:
        sys.exit("tools/ppm_bench.py: ./r failed: %s" % p.stderr.strip()[-600:])
    rows = []
    for line in open(csv).read().splitlines()[1:]:
        c = line.split(",")
        rows.append((float(c[1]), float(c[4]), float(c[6]) if c[6] else None))
    return rows, p.stderr


def time_to(rows, target):
    """seconds to reach relMSE target, log-log between points (None: never)"""
    pts = sorted((t, e) for t, e in rows if e > 0)
    for (t0, e0), (t1, e1) in zip(pts, pts[1:]):
        if e0 >= target >= e1 and e0 != e1:
            a = (math.log(target) - math.log(e0)) / (math.log(e1) - math.log(e0))
            return math.exp(math.log(t0) + a * (math.log(t1) - math.log(t0)))
    if pts and pts[0][1] <= target:
        return pts[0][0]
    return None


def error_at(rows, when):
    """the relMSE of a curve at `when` seconds, log-log between its points
    (None: outside the curve)"""
    pts = sorted((t, e) for t, e in rows if e > 0 and t > 0)
    for (t0, e0), (t1, e1) in zip(pts, pts[1:]):
        if t0 <= when <= t1 and t1 > t0:
            f = (math.log(when) - math.log(t0)) / (math.log(t1) - math.log(t0))
            return math.exp(math.log(e0) + f * (math.log(e1) - math.log(e0)))
    return None


def slope(rows, lo=1e-3, hi=1e-2):
    """least-squares slope of log relMSE against log seconds over the points
    with relMSE in [lo, hi] (None: fewer than 3)"""
    pts = [(math.log(t), math.log(e)) for t, e in rows if lo <= e <= hi and t > 0]
    if len(pts) < 3:
        return None
    n = len(pts)
    mx, my = sum(p[0] for p in pts) / n, sum(p[1] for p in pts) / n
    sxx = sum((p[0] - mx) ** 2 for p in pts)
    return sum((p[0] - mx) * (p[1] - my) for p in pts) / sxx if sxx > 0 else None


COARSE = ["--set", "render_mode=RM_MONTE_CARLO_FAST", "--set", "max_photon_count=5000",
          "--set", "max_caustic_photon_count=5000", "--set", "estimate_photon_count=50",
          "--set", "estimate_caustic_photon_count=50", "--set", "pixel_samples=1",
          "--set", "passes=48"]


def coarse(path, ref_hdr, own, a, tmp, kind):
    """progressive photon mapping with small passes (5000 photons, one sample
    per pixel), whose first passes are far from converged: the estimate's
    calibration at the rungs 1e-1 to 1e-2 that the benchmark's passes start
    below"""
    rows, _ = run_r(path, COARSE, ref_hdr, a.threads, tmp, kind + "_coarse")
    return [(t, e - own, est) for t, e, est in rows]


def measure_box(kind, a, tmp, log):
    import numpy as np
    ref, info = lr.reference(kind, a.res, a.ref_spp[kind], a.chunk, a.cache, a.threads, log)
    own = info["own_relmse"]
    d = os.path.join(tmp, kind)
    sc, tde, cfg = mb.box_scene(kind)
    path = mb.write_box(sc, tde, cfg, d, a.res)
    ref_hdr = os.path.join(d, "ref.hdr")
    write_hdr(ref, ref_hdr)
    res = {"kind": kind, "own": own, "ref_spp": info["spp"]}
    ppm = ["--set", "render_mode=RM_MONTE_CARLO_FAST", "--set", "max_photon_count=%d" % a.photons,
           "--set", "max_caustic_photon_count=%d" % a.photons,
           "--set", "estimate_photon_count=%d" % a.k,
           "--set", "estimate_caustic_photon_count=%d" % a.k,
           "--set", "pixel_samples=%d" % a.pixel_samples, "--set", "ppm_alpha=%g" % a.alpha]
    t0 = os.getloadavg()[0]
    rows, _ = run_r(path, ["--set", "path_samples=%d" % a.pt_spp], ref_hdr, a.threads, tmp,
                    kind + "_pt")
    res["pt"] = [(t, e - own, est) for t, e, est in rows]
    rows, _ = run_r(path, ppm + ["--set", "passes=%d" % a.passes], ref_hdr, a.threads, tmp,
                    kind + "_ppm")
    res["ppm"] = [(t, e - own, est) for t, e, est in rows]
    res["coarse"] = coarse(path, ref_hdr, own, a, tmp, kind)
    # Mitsuba
    import drjit as dr
    scene = mb.mitsuba_scene(sc, path, d, a.res)
    mb.render_mi(scene, a.mi_ladder[0], 1)  # compile
    res["mi"] = []
    for spp in a.mi_ladder:
        t, img = mb.render_mi_long(scene, spp, 31 + len(res["mi"]))  # drjit: seeds < 2^32
        res["mi"].append((t, float(np.mean((img - ref) ** 2 / (ref * ref + 0.01))) - own, spp))
        log("%-8s Mitsuba %5d spp: %.2f s, relMSE %.4g" % (kind, spp, t, res["mi"][-1][1]))
    del dr
    # --target-error
    # (adaptive sampling, the default, and uniform passes: their curves too,
    # for the comparison at equal time)
    res["target"] = []
    for mode, extra in (("RM_MONTE_CARLO_FAST", ppm), ("RM_PATH_TRACING", [])):
        for adaptive in (1, 0):
            rows, err = run_r(path, extra + ["--target-error", "%g" % a.target, "--time-budget",
                                             "%g" % a.target_budget, "--set",
                                             "adaptive_sampling=%d" % adaptive],
                              ref_hdr, a.threads, tmp, "%s_target_%s_%d" % (kind, mode, adaptive))
            t, e, est = rows[-1]
            m = re.search(r"adaptive sampling: (\d+)%", err)
            res["target"].append((mode, t, e - own, est, len(rows),
                                  "--target-error reached" in err, adaptive,
                                  int(m.group(1)) / 100 if m else 1.0,
                                  [(t, e - own) for t, e, _ in rows]))
            log("%-8s --target-error %g %s adaptive_sampling %d: %d passes, %.1f s, true "
                "relMSE %.4g (estimate %.4g), %s of the pixels' passes" %
                (kind, a.target, mode, adaptive, len(rows), t, e - own, est or -1,
                 m.group(1) + "%" if m else "all"))
    res["load"] = (t0, os.getloadavg()[0])
    for who in ("pt", "ppm"):
        log("%-8s %s: %s" % (kind, who, ", ".join(
            "%.0e in %s s" % (g, "%.1f" % time_to([(t, e) for t, e, _ in res[who]], g)
                                 if time_to([(t, e) for t, e, _ in res[who]], g) else "-")
            for g in RUNGS)))
    return res


def plot(res, a):
    kind = res["kind"]
    dat = os.path.join(a.data, "ppm_%s.csv" % kind)
    with open(dat, "w") as f:
        f.write("# renderer seconds relmse estimate\n")
        for who in ("pt", "ppm"):
            for t, e, est in res[who]:
                f.write("%s %g %g %s\n" % (who, t, e, "%g" % est if est is not None else "nan"))
        for t, e, spp in res["mi"]:
            f.write("mi %g %g nan\n" % (t, e))
    png = os.path.join(a.images, "ppm_%s.png" % kind)
    term = "pngcairo size 720,520" if "pngcairo" in subprocess.run(
        ["gnuplot", "-e", "set terminal"], capture_output=True, text=True).stderr else \
        "png size 720,520"
    sel = lambda who, col: "'< grep ^%s %s' using 2:%d" % (who, dat, col)  # noqa: E731
    gp = ["set terminal " + term, "set output '%s'" % png, "set termoption noenhanced",
          "set logscale xy", "set grid", "set key bottom left",
          "set xlabel 'seconds (%d threads each)'" % a.threads, "set ylabel 'relMSE'",
          "set title '%s box, %dx%d: relMSE against render time'" % (kind, a.res, a.res),
          "plot %s with lines lw 2 title './r RM_MONTE_CARLO_FAST progressive', "
          "%s with lines lw 1 dt 2 title '... its own estimate', "
          "%s with lines lw 2 title './r RM_PATH_TRACING', "
          "%s with lines lw 1 dt 2 title '... its own estimate', "
          "%s with linespoints lw 2 pt 5 title 'Mitsuba %s path', "
          "%g with lines dt 3 lc rgb 'gray' title 'the reference''s own (subtracted)'" %
          (sel("ppm", 3), sel("ppm", 4), sel("pt", 3), sel("pt", 4), sel("mi", 3),
           mb.MITSUBA_VERSION, res["own"])]
    subprocess.run(["gnuplot"], input="\n".join(gp), text=True, check=True)


def fmt(v, f="%.1f"):
    return f % v if v is not None else "-"


def write_doc(results, a, cpu):
    with open(a.out, "w") as f:
        f.write("# Progressive photon mapping: error against run time\n\n")
        f.write("Measured by `tools/ppm_bench.py --res %d --threads %d --pt-spp %d --passes %d "
                "--photons %d --k %d --pixel-samples %d --alpha %g --mi-ladder %s --target %g` "
                "on %s, %s, %d cores (%s); "
                "Mitsuba %s (`%s`).  One run per curve (a curve is one render's passes, from "
                "its `--stats` rows), all in the same run, taking turns box by box.\n\n" %
                (a.res, a.threads, a.pt_spp, a.passes, a.photons, a.k, a.pixel_samples, a.alpha,
                 ",".join(str(s) for s in a.mi_ladder), a.target, a.date, os.uname().machine,
                 os.cpu_count(), cpu, mb.MITSUBA_VERSION, mb.VARIANT))
        f.write("**Settings.** `./r RM_MONTE_CARLO_FAST` progressive: `passes %d`, "
                "`max_photon_count` and `max_caustic_photon_count` %d per pass, "
                "`estimate_photon_count` and `estimate_caustic_photon_count` %d (the first "
                "pass's k; later passes keep a shrinking part of the k-nearest disc, "
                "`ppm_alpha` %g), `pixel_samples` %d per pass, the defaults otherwise "
                "(`search_cap 16`, `edge_correction 1`).  `./r RM_PATH_TRACING`: its "
                "defaults, `path_samples %d`.  Mitsuba: its `path` integrator as in "
                "doc/mitsuba.md.\n\n" % (a.passes, a.photons, a.k, a.alpha, a.pixel_samples,
                                         a.pt_spp))
        f.write("**References** (`tools/long_reference.py`): ./r's path tracer in chunks of "
                "512 paths per pixel with independent seeds; the reference's own relMSE, "
                "measured from the chunks' spread, is subtracted from every relMSE here.\n\n")
        f.write("| box | reference spp | its own relMSE | load at start / end |\n|---|---|---|---|\n")
        for r in results:
            f.write("| %s | %d | %.3g | %.1f / %.1f |\n" % (r["kind"], r["ref_spp"], r["own"],
                                                         r["load"][0], r["load"][1]))
        f.write("\n## Time to an error\n\nSeconds to reach each relMSE (log-log between the "
                "passes; - where a curve does not get there), and the ratio of progressive "
                "photon mapping's time to each path tracer's (below 1: photon mapping "
                "faster).  *slope*: the least-squares slope of log relMSE against log seconds "
                "of the progressive curve between relMSE 1e-2 and 1e-3.\n\n")
        f.write("| box | relMSE | PPM s | ./r PT s | Mitsuba s | PPM / ./r PT | PPM / Mitsuba |\n"
                "|---|---|---|---|---|---|---|\n")
        for r in results:
            for g in RUNGS:
                tp = time_to([(t, e) for t, e, _ in r["ppm"]], g)
                tr = time_to([(t, e) for t, e, _ in r["pt"]], g)
                tm = time_to([(t, e) for t, e, _ in r["mi"]], g)
                f.write("| %s | %g | %s | %s | %s | %s | %s |\n" % (
                    r["kind"], g, fmt(tp), fmt(tr), fmt(tm),
                    fmt(tp / tr if tp and tr else None, "%.2f"),
                    fmt(tp / tm if tp and tm else None, "%.2f")))
        f.write("\n| box | progressive slope, 1e-2 to 1e-3 | PT slope |\n|---|---|---|\n")
        for r in results:
            f.write("| %s | %s | %s |\n" % (
                r["kind"], fmt(slope([(t, e) for t, e, _ in r["ppm"]]), "%.2f"),
                fmt(slope([(t, e) for t, e, _ in r["pt"]]), "%.2f")))
        for r in results:
            f.write("\n![relMSE against time, %s box](images/ppm_%s.png)\n" % (r["kind"],
                                                                              r["kind"]))
        f.write("\n## The frames' own estimate against the truth\n\nAt the passes nearest "
                "each relMSE from 1e-1 down: the frame's estimate (`estimated_relmse` of "
                "`--stats`, the frame line's and `R_ERROR`'s) over its relMSE against the "
                "reference; within 0.5-2 is the goal.  *PPM, small passes*: the same mode "
                "with passes of 5000 photons and one sample per pixel (48 passes), whose "
                "errors start above 1e-1.\n\n"
                "| box | renderer | rung | passes | relMSE | estimate | estimate / relMSE |\n"
                "|---|---|---|---|---|---|---|\n")
        for r in results:
            for who, name in (("coarse", "PPM, small passes"), ("ppm", "PPM"),
                              ("pt", "./r PT")):
                for g in (1e-1, 3e-2, 1e-2, 3e-3, 1e-3):
                    pts = [(abs(math.log(e / g)), i, t, e, est)
                           for i, (t, e, est) in enumerate(r[who]) if e > 0 and est]
                    if not pts:
                        continue
                    dist, i, t, e, est = min(pts)
                    if dist > math.log(2):
                        continue
                    f.write("| %s | %s | %g | %d | %.3g | %.3g | **%.2f** |\n" % (
                        r["kind"], name, g, i + 1, e, est, est / e))
        f.write("\n## --target-error %g\n\nEach run stops at the first pass whose estimate "
                "(on the probe, every 4th pixel of every 4th row) is below the target, or "
                "at the %g s budget; the true relMSE there against the reference, and its "
                "ratio to the target (0.5-2 is the goal).\n\n"
                "| box | mode | passes | seconds | reached | true relMSE | estimate | true / "
                "target |\n|---|---|---|---|---|---|---|---|\n" % (a.target, a.target_budget))
        for r in results:
            for mode, t, e, est, n, ok, ad, share, _ in r["target"]:
                f.write("| %s | %s%s | %d | %.1f | %s | %.4g | %s | **%.2f** |\n" % (
                    r["kind"], mode, "" if ad else ", uniform", n, t, "yes" if ok else "no", e,
                    fmt(est, "%.4g"), e / a.target))
        f.write("\n## Adaptive sampling against uniform passes\n\n`adaptive_sampling 1` (the "
                "default with `--target-error`) against `adaptive_sampling 0`, the runs "
                "above: *pixels' passes*, the share of passes x pixels that adaptive sampling "
                "rendered; *uniform's relMSE at that time*, read off the uniform run's curve "
                "(its passes' true relMSE, log-log between them) at the adaptive run's "
                "seconds; *uniform's time to that relMSE*, the seconds the uniform curve "
                "needs to reach the adaptive run's true relMSE, over the adaptive run's "
                "(above 1: adaptive sampling faster at equal error; -: the uniform run "
                "stopped at the target before it got there).  Adaptive sampling begins "
                "after 8 passes: a run that reaches the target in fewer (the photon mode's "
                "here) renders the uniform run's passes, and the two differ by the "
                "machine's noise alone.\n\n"
                "| box | mode | adaptive s | its relMSE | pixels' passes | uniform's relMSE "
                "at that time | uniform's time to that relMSE / adaptive's |\n"
                "|---|---|---|---|---|---|---|\n")
        for r in results:
            runs = {(m, ad): (t, e, share, curve)
                    for m, t, e, est, n, ok, ad, share, curve in r["target"]}
            for mode in ("RM_MONTE_CARLO_FAST", "RM_PATH_TRACING"):
                if (mode, 1) not in runs or (mode, 0) not in runs:
                    continue
                t, e, share, _ = runs[(mode, 1)]
                curve = runs[(mode, 0)][3]
                eu = error_at(curve, t)
                tu = time_to(curve, e)
                f.write("| %s | %s | %.1f | %.4g | %.0f%% | %s | %s |\n" % (
                    r["kind"], mode, t, e, 100 * share, fmt(eu, "%.4g"),
                    fmt(tu / t if tu else None, "%.2f")))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--boxes", default=",".join(mb.BOXES))
    ap.add_argument("--res", type=int, default=256)
    ap.add_argument("--threads", type=int, default=os.cpu_count())
    ap.add_argument("--pt-spp", type=int, default=512)
    ap.add_argument("--passes", type=int, default=96)
    ap.add_argument("--photons", type=int, default=50000)
    ap.add_argument("--k", type=int, default=100)
    ap.add_argument("--pixel-samples", type=int, default=1)
    ap.add_argument("--alpha", type=float, default=0.75)
    ap.add_argument("--mi-ladder", default="16,64,256,1024,2048")
    ap.add_argument("--target", type=float, default=0.003)
    ap.add_argument("--target-budget", type=float, default=300)
    ap.add_argument("--ref-spp", default="", help="box=spp,...: the references' paths per pixel "
                    "(tools/long_reference.py's defaults)")
    ap.add_argument("--chunk", type=int, default=512)
    ap.add_argument("--cache")
    ap.add_argument("--out", default=os.path.join(ROOT, "doc", "progressive.md"))
    ap.add_argument("--data", default=os.path.join(ROOT, "doc", "data"))
    ap.add_argument("--images", default=os.path.join(ROOT, "doc", "images"))
    ap.add_argument("--doc-only", action="store_true",
                    help="rewrite the doc and plots from DATA/ppm.json, render nothing")
    ap.add_argument("--coarse-only", action="store_true",
                    help="render the small passes' curve again into DATA/ppm.json")
    ap.add_argument("--quick", action="store_true",
                    help="64x64, short curves, into build/ppm-quick (a smoke test)")
    a = ap.parse_args()
    mb.ensure_env()
    import drjit as dr
    import mitsuba as mi
    mi.set_variant(mb.VARIANT)
    dr.set_thread_count(a.threads)
    mb.register_refractor()
    a.cache = lr.cache_dir(a)
    spp_arg, a.ref_spp = a.ref_spp, dict(lr.DEFAULT_SPP)
    if a.quick:
        a.res, a.pt_spp, a.passes, a.photons, a.mi_ladder = 64, 32, 8, 50000, "16,64"
        a.ref_spp = {k: 1024 for k in a.ref_spp}
        q = os.path.join(ROOT, "build", "ppm-quick")
        a.out, a.data, a.images = os.path.join(q, "progressive.md"), q, q
    for kv in filter(None, spp_arg.split(",")):
        k, v = kv.split("=")
        a.ref_spp[k] = int(v)
    a.mi_ladder = [int(x) for x in a.mi_ladder.split(",")]
    for d in (a.data, a.images, os.path.dirname(a.out)):
        os.makedirs(d, exist_ok=True)
    a.date = time.strftime("%Y-%m-%d")
    cpu = mb.cpu_name()

    def log(s):
        print(s, flush=True)

    import json
    saved = os.path.join(a.data, "ppm.json")
    if a.doc_only or a.coarse_only:
        d = json.load(open(saved))
        results, cpu, a.date = d["results"], d["cpu"], d["date"]
        for k, v in d["args"].items():
            setattr(a, k, v)
    else:
        results = []
    with tempfile.TemporaryDirectory() as tmp:
        if a.coarse_only:  # the small passes' curve again, into the saved results
            for r in results:
                ref, info = lr.reference(r["kind"], a.res, a.ref_spp[r["kind"]], a.chunk, a.cache,
                                         a.threads, log)
                d = os.path.join(tmp, r["kind"])
                sc, tde, cfg = mb.box_scene(r["kind"])
                path = mb.write_box(sc, tde, cfg, d, a.res)
                write_hdr(ref, os.path.join(d, "ref.hdr"))
                r["coarse"] = coarse(path, os.path.join(d, "ref.hdr"), r["own"], a, tmp,
                                     r["kind"])
        elif not a.doc_only:
            for kind in a.boxes.split(","):
                results.append(measure_box(kind, a, tmp, log))
    keys = ("res", "threads", "pt_spp", "passes", "photons", "k", "pixel_samples", "alpha",
            "mi_ladder", "target", "target_budget")
    with open(saved, "w") as f:  # what the doc is written from
        json.dump({"args": {k: getattr(a, k) for k in keys}, "cpu": cpu, "date": a.date,
                   "results": results}, f, indent=1)
    for r in results:
        plot(r, a)
    write_doc(results, a, cpu)
    log("wrote %s" % a.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
