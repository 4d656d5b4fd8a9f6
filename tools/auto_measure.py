#!/usr/bin/env python3
"""make leave-out, second part: what RM_AUTO chooses and what it costs.

    python3 tools/auto_measure.py [--res 160] [--runs 3] [--out doc/leaveout.md]

For every .3ds file of scenes/assimp/3DS and the bundled scenes, frame 0 is
rendered (a) as a converged reference with every part (RM_MONTE_CARLO_FAST,
--no-leave-out, 16 samples per pixel, ten times the photons), (b) by each
fixed mode (RM_DIRECT_LIGHT and RM_MONTE_CARLO_FAST with 1 and 4 samples,
RM_MONTE_CARLO, RM_PATH_TRACING with 16 and 64 paths) and (c) by RM_AUTO.
Each is timed end to end (the process's wall time: the pilot is in it),
the median of --runs runs (one where the first took over 3 s), and compared with the reference in 8-bit levels
of the default tone curve (linear at the frame's R_WHITE, sRGB-encoded,
before JPEG compression): the mean over pixels and channels, and the 99th
percentile of the pixels' largest channel difference, and relMSE.  The
table says which fixed mode is the fastest within 1 level mean and 8 at
the 99th percentile, RM_AUTO's time over it, and where indirect light or
caustics show, RM_AUTO's relMSE over the best fixed mode's that took no
longer.  Its section of --out lies between the markers below.
"""
import argparse
import math
import os
import re
import statistics
import struct
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
R = os.path.abspath(os.environ.get("R_BIN", os.path.join(ROOT, "r")))
BEGIN = "<!-- auto_measure%s begin -->"
END = "<!-- auto_measure%s end -->"

FIXED = [
    ("RM_DIRECT_LIGHT, 1 sample", ["render_mode=RM_DIRECT_LIGHT", "pixel_samples=1"]),
    ("RM_DIRECT_LIGHT, 4 samples", ["render_mode=RM_DIRECT_LIGHT", "pixel_samples=4"]),
    ("RM_MONTE_CARLO_FAST, 1 sample", ["render_mode=RM_MONTE_CARLO_FAST", "pixel_samples=1"]),
    ("RM_MONTE_CARLO_FAST, 4 samples", ["render_mode=RM_MONTE_CARLO_FAST", "pixel_samples=4"]),
    ("RM_MONTE_CARLO", ["render_mode=RM_MONTE_CARLO"]),
    ("RM_PATH_TRACING, 16 paths", ["render_mode=RM_PATH_TRACING", "path_samples=16"]),
    ("RM_PATH_TRACING, 64 paths", ["render_mode=RM_PATH_TRACING", "path_samples=64"]),
]
REF = ["render_mode=RM_MONTE_CARLO_FAST", "pixel_samples=16", "max_photon_count=200000",
       "max_caustic_photon_count=200000"]


def scenes():
    out = []
    d = os.path.join(ROOT, "scenes", "assimp", "3DS")
    out += sorted(os.path.join(d, f) for f in os.listdir(d) if f.lower().endswith(".3ds"))
    for name in ("anim", "cornell", "cornell_area", "demo", "tf_caustic", "tf_move"):
        out.append(os.path.join(ROOT, "scenes", name, name + ".3ds"))
    return out


def read_hdr(path):
    """(w, h, floats, metadata) of a .hdr the renderer wrote, through pfstools"""
    head = open(path, "rb").read(4096)
    meta = dict(l.split("=", 1) for l in head[:head.index(b"\n\n")].decode().split("\n")[1:]
                if "=" in l)
    pfm = subprocess.run("pfsinrgbe '%s' | pfsoutpfm -" % path, shell=True, check=True,
                         capture_output=True).stdout
    parts = pfm.split(b"\n", 3)
    w, h = map(int, parts[1].split())
    scale = float(parts[2])
    fmt = "<" if scale < 0 else ">"
    px = struct.unpack(fmt + "%df" % (3 * w * h), parts[3][:12 * w * h])
    return w, h, px, meta


def levels(px, white, exposure=0.0):
    mul = 2 ** exposure / white if white > 0 else 0
    out = []
    for v in px:
        d = v * mul
        if not d > 0:
            out.append(0)
        elif d >= 1:
            out.append(255)
        else:
            e = 12.92 * d if d <= 0.0031308 else 1.055 * d ** (1 / 2.4) - 0.055
            out.append(int(255 * e + 0.5))
    return out


def compare(a, ref, white):
    la, lr = levels(a[2], white), levels(ref[2], white)
    n = len(la) // 3
    # both of each pixel's largest channel, as the pilot measures (its mean
    # was over the channels until 2026-12-24: a third to a half of this on
    # a saturated object, whose dark channels hardly differ)
    per = [max(abs(la[3 * i + k] - lr[3 * i + k]) for k in range(3)) for i in range(n)]
    mean = sum(per) / n
    per.sort()
    p99 = per[int(math.floor(0.99 * (n - 1) + 0.5))]
    rel = sum((x - y) ** 2 / (y * y + 0.01) for x, y in zip(a[2], ref[2])) / len(la)
    return mean, p99, rel


def render(scene, out, sets, res, runs, extra=(), shares=None):
    """the median wall time of `runs` renders of frame 0, its image and the
    last run's messages; shares, a list, gets each run's pilot time over
    frame 0's render time (both from its messages: the same run, so the
    machine's load of the moment cancels)"""
    times, log = [], ""
    for _ in range(runs):
        cmd = [R, "-o", out, "-f", "0:0", "--set", "res_x=%d" % res, "--set", "res_y=%d" % res]
        for s in sets:
            cmd += ["--set", s]
        cmd += list(extra) + [scene]
        t = time.time()
        p = subprocess.run(cmd, capture_output=True, text=True)
        times.append(time.time() - t)
        if p.returncode:
            raise SystemExit("%s failed: %s" % (" ".join(cmd), p.stderr[-2000:]))
        log = p.stderr
        pilot = re.search(r"auto: the pilot took ([0-9.]+) s", log)
        frame = re.search(r"frame 0: ([0-9.]+) s", log)
        if shares is not None and pilot and frame and float(frame.group(1)) > 0:
            shares.append(float(pilot.group(1)) / float(frame.group(1)))
        if times[0] > 3:  # a slow render's time is steady enough once
            break
    hdr = [f for f in os.listdir(out) if f.endswith(".hdr")]
    return statistics.median(times), read_hdr(os.path.join(out, sorted(hdr)[0])), log


def aa_rows(scene, base, ref, white, a):
    """adaptive anti-aliasing against uniform pixel_samples at equal time:
    RM_AUTO as chosen with 4 and 8 samples (adaptive), and with
    adaptive_sampling 0 (every sample everywhere) at 2, 3, 4, 6 and 8"""
    out = []
    for label, sets in ([("adaptive %d" % n, ["render_mode=RM_AUTO", "pixel_samples=%d" % n])
                         for n in (4, 8)] +
                        [("uniform %d" % n, ["render_mode=RM_AUTO", "adaptive_sampling=0",
                                             "pixel_samples=%d" % n]) for n in (2, 3, 4, 6, 8)]):
        t, im, log = render(scene, base + label.replace(" ", "_"), sets, a.res, a.runs)
        m, p, r = compare(im, ref, white)
        share = re.search(r"adaptive anti-aliasing: (\d+)%", log)
        out.append((label, t, m, p, r, int(share.group(1)) if share else 100))
    return out


def at_time(rows, t):
    """the uniform runs' relMSE at time t, log-log between the two around it"""
    u = sorted((x[1], x[4]) for x in rows if x[0].startswith("uniform"))
    for (t0, e0), (t1, e1) in zip(u, u[1:]):
        if t0 <= t <= t1 and t1 > t0 and e0 > 0 and e1 > 0:
            f = math.log(t / t0) / math.log(t1 / t0)
            return math.exp(math.log(e0) + f * (math.log(e1) - math.log(e0)))
    return None


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--res", type=int, default=160)
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--out", default=os.path.join(ROOT, "doc", "leaveout.md"))
    ap.add_argument("--only", default="", help="comma-separated parts of the files' names")
    ap.add_argument("--modes", default="", help="only the fixed modes whose label holds this")
    ap.add_argument("--tag", default="", help="a section of its own in --out (its markers' name)")
    ap.add_argument("--aa", action="store_true",
                    help="adaptive anti-aliasing against uniform samples instead of the modes")
    a = ap.parse_args()
    rows, fails = [], []
    with tempfile.TemporaryDirectory() as tmp:
        for k, scene in enumerate(scenes()):
            name = os.path.basename(scene)
            if a.only and not any(o in name for o in a.only.split(",")):
                continue
            base = os.path.join(tmp, "%d" % k)
            _, ref, _ = render(scene, base + "ref", REF, a.res, 1, ["--no-leave-out"])
            white = float(ref[3].get("R_WHITE", "0") or 0)
            if a.aa:
                _, _, kept = render(scene, base + "kept", ["render_mode=RM_AUTO"], a.res, 1)
                if "adaptive anti-aliasing" not in kept:
                    continue
                aa = aa_rows(scene, base, ref, white, a)
                rows.append(dict(name=name, aa=aa))
                print(name, ["%s %.2f s %.2g" % (x[0], x[1], x[4]) for x in aa], flush=True)
                continue
            shares = []
            t_auto, im, log = render(scene, base + "auto", ["render_mode=RM_AUTO"], a.res, a.runs,
                                     shares=shares)
            pilot = re.search(r"auto: the pilot took ([0-9.]+) s", log)
            chose = re.search(r"render: [^,]*, RM_AUTO: (.*?\)), \d+x\d+", log)
            shows = re.search(r"auto: indirect light[^:]*: ([0-9.]+) levels mean", log)
            ma, pa, ra = compare(im, ref, white)
            fixed = []
            for label, sets in [f for f in FIXED if a.modes in f[0]]:
                t, fim, _ = render(scene, base + label.replace(" ", "_").replace(",", ""), sets,
                                   a.res, a.runs)
                m, p, r = compare(fim, ref, white)
                fixed.append((label, t, m, p, r))
            ok = [f for f in fixed if f[2] <= 1 and f[3] <= 8]
            fastest = min(ok, key=lambda f: f[1]) if ok else None
            no_longer = [f for f in fixed if f[1] <= t_auto]
            best = min(no_longer, key=lambda f: f[4]) if no_longer else None
            kept = chose.group(1) if chose else "?"
            gi = "indirect light" in kept or "caustics" in kept
            rows.append(dict(name=name, auto=(t_auto, ma, pa, ra), kept=kept,
                             pilot=float(pilot.group(1)) if pilot else 0,
                             share=statistics.median(shares) if shares else float("nan"),
                             fixed=fixed,
                             fastest=fastest, best=best, gi=gi))
            ratio = t_auto / fastest[1] if fastest else float("nan")
            print("%s: auto %.2f s (%s) %.2f/%d levels; fastest within: %s %.2f s; ratio %.2f"
                  % (name, t_auto, kept, ma, pa, fastest[0] if fastest else "none",
                     fastest[1] if fastest else 0, ratio), flush=True)
            if fastest and ratio > 1.5:
                fails.append(name)
    write(a, rows)
    if fails:
        print("over 1.5x the fastest mode within 1/255 mean and 8/255 at p99: " +
              ", ".join(fails))


def write_aa(a, rows):
    L = ["", "### Adaptive anti-aliasing against uniform samples (`%s`)" % (
             "python3 tools/auto_measure.py --aa --res %d --runs %d --tag %s" % (
                 a.res, a.runs, a.tag)), "",
         "Files where RM_AUTO keeps anti-aliasing in one pass; RM_AUTO as it chooses, its "
         "pixel_samples adaptive (a pixel whose centre differs from none of its 8 neighbours' by "
         "2 levels keeps it; the others take every sample) or uniform (`adaptive_sampling 0`): time (median of "
         "%d runs), samples taken, relMSE against the converged render, and the uniform runs' "
         "relMSE at the adaptive run's time (log-log between the two uniform runs around it): "
         "*uniform / adaptive* above 1 is adaptive's gain at equal time." % a.runs, "",
         "| file | run | s | samples | levels | relMSE | uniform at equal time | uniform / adaptive |",
         "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        for label, t, m, p, rel, share in r["aa"]:
            u = at_time(r["aa"], t) if label.startswith("adaptive") else None
            L.append("| %s | %s | %.2f | %d %% | %.2f / %d | %.3g | %s | %s |" % (
                r["name"], label, t, share, m, p, rel, "%.3g" % u if u else "-",
                "%.2f" % (u / rel) if u and rel > 0 else "-"))
    return L


def put(a, lines):
    """lines between this run's markers in --out, in place of the last ones"""
    begin, end = BEGIN % a.tag, END % a.tag
    L = [begin] + lines + ["", end]
    text = open(a.out).read() if os.path.exists(a.out) else ""
    if begin in text:
        text = text[:text.index(begin)] + "\n".join(L) + text[text.index(end) + len(end):]
    else:
        text = text.rstrip("\n") + "\n\n" + "\n".join(L) + "\n"
    open(a.out, "w").write(text)


def write(a, rows):
    if a.aa:
        put(a, write_aa(a, rows))
        return
    cmd = "python3 tools/auto_measure.py --res %d --runs %d" % (a.res, a.runs) + "".join(
        " --%s %s" % (k, getattr(a, k)) for k in ("only", "modes", "tag") if getattr(a, k))
    L = ["", "### RM_AUTO at %dx%d%s (`make leave-out`)" % (
             a.res, a.res, ", %s" % a.only.replace(",", ", ") if a.only else ""), "",
         "`%s` on a 2-core machine: frame 0 of "
         "every file, time end to end (the pilot included; median of %d runs), difference from "
         "a converged render with every part (RM_MONTE_CARLO_FAST, `--no-leave-out`, 16 samples, "
         "200000 photons per map) in 8-bit levels of the default tone curve: mean / 99th "
         "percentile of the pixels' largest channel.  *Fastest within* is the fastest fixed mode "
         "within 1 level mean and 8 at the 99th percentile; *relMSE vs best* is RM_AUTO's relMSE "
         "over that of the best fixed mode that took no longer; *pilot* is the last run's pilot and, "
         "in brackets, the median over the runs of the pilot's time over frame 0's render time in "
         "the same run." % (cmd, a.runs), "",
         "| file | RM_AUTO keeps | RM_AUTO s | pilot s | levels | fastest within | its s | "
         "its levels | time ratio | relMSE vs best |",
         "|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        t, m, p, rel = r["auto"]
        f = r["fastest"]
        b = r["best"]
        rb = "%.2f (%s)" % (rel / b[4], b[0]) if b and b[4] > 0 else "-"
        L.append("| %s | %s | %.2f | %.3f (%.1f %%) | %.2f / %d | %s | %s | %s | %s | %s |" % (
            r["name"], r["kept"], t, r["pilot"], 100 * r["share"], m, p, f[0] if f else "none",
            "%.2f" % f[1] if f else "-", "%.2f / %d" % (f[2], f[3]) if f else "-",
            "%.2f" % (t / f[1]) if f else "-", rb))
    L += ["", "Every fixed mode, seconds and levels (mean / p99) and relMSE:", "",
          "| file | " + " | ".join(l for l, _ in FIXED if a.modes in l) + " |",
          "|---|" + "---|" * len([l for l, _ in FIXED if a.modes in l])]
    for r in rows:
        L.append("| %s | " % r["name"] + " | ".join(
            "%.2f s, %.2f / %d, %.2g" % (t, m, p, rel) for _, t, m, p, rel in r["fixed"]) + " |")
    put(a, L)


if __name__ == "__main__":
    main()
