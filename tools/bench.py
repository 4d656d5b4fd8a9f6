#!/usr/bin/env python3
"""make bench: render times and ray throughput of the demo scenes.

    python3 tools/bench.py [--runs N] [--out doc/bench.md]

Each demo scene is rendered N times (default 5) with 1 thread and with all
cores; the table gives the median of the runs: seconds per frame, rays per
frame, rays/s, and the ratio of the two thread counts.  The numbers come
from ./r's own per-frame lines ("frame N: T s, R rays, X rays/s").  The
machine is shared and noisy: read ratios measured in one run, not
absolute times.
"""
import argparse
import json
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
R = os.path.abspath(os.environ.get("R_BIN", os.path.join(ROOT, "r")))
sys.path.insert(0, os.path.join(ROOT, "tools"))
import realfiles  # noqa: E402
SCENES = [("cornell", "scenes/cornell/cornell.3ds", []),
          ("cornell 512x512, 4 samples", "scenes/cornell/cornell.3ds",
           ["--set", "res_x=512", "--set", "res_y=512", "--set", "pixel_samples=4"]),
          ("anim (24 frames)", "scenes/anim/anim.3ds", []),
          ("cornell_area, RM_DIRECT_LIGHT (10 shadow rays per area light)",
           "scenes/cornell_area/cornell_area.3ds", [])]
PT = ["--set", "render_mode=RM_PATH_TRACING", "--set", "res_x=128", "--set", "res_y=128",
      "--set", "path_samples=16"]
SCENES += [("%s, RM_PATH_TRACING 128x128, 16 paths/pixel" % n, "scenes/%s/%s.3ds" % (n, n),
            PT + (["-f", "0:0"] if n == "anim" else [])) for n in ("cornell", "cornell_area", "anim")]
LINE = re.compile(r"^frame (-?\d+): ([0-9.]+) s, (\d+) rays, ([0-9.]+) rays/s.*, (\d+) samples per pixel")
RES = re.compile(r"res_x=(\d+)")


def run(scene, extra, threads):
    with tempfile.TemporaryDirectory() as out:
        p = subprocess.run([R, "--threads", str(threads), "-o", out] + extra + [scene],
                           cwd=ROOT, capture_output=True, text=True, check=True)
    frames = [LINE.match(l) for l in p.stderr.splitlines()]
    frames = [m for m in frames if m]
    secs = sum(float(m.group(2)) for m in frames)
    rays = sum(int(m.group(3)) for m in frames)
    info = json.loads(subprocess.run([R, "--info"] + extra + [scene], cwd=ROOT, capture_output=True,
                                     text=True, check=True).stdout)["options"]
    samples = sum(int(m.group(5)) for m in frames) * info["res_x"] * info["res_y"]
    return secs / len(frames), rays / len(frames), rays / secs, samples / secs


def scene_facts(scene):
    d = json.loads(subprocess.run([R, "--info", scene], cwd=ROOT, capture_output=True, text=True,
                                  check=True).stdout)
    return (sum(o["vertices"] for o in d["objects"]), sum(o["faces"] for o in d["objects"]),
            len(d["objects"]), "%d%s" % (len(d["lights"]) + len(d["area_lights"]),
                                        " (area)" if d["area_lights"] else ""))


FRAME = re.compile(r"^frame -?\d+: ([0-9.]+) s, \d+ rays, .*?(\d+) triangle tests.*?"
                   r"(?:photon maps ([0-9.]+) s|$)")


def photon_run(scene, extra):
    with tempfile.TemporaryDirectory() as out:
        p = subprocess.run([R, "-f", "0:0", "-o", out, "--set", "res_x=256", "--set", "res_y=256",
                            "--set", "recursion=3", "--set", "max_photon_count=30000",
                            "--set", "estimate_photon_count=300",
                            "--set", "max_caustic_photon_count=20000",
                            "--set", "estimate_caustic_photon_count=50",
                            "--set", "shadow_ray_samples=20"] + extra + [scene],
                           cwd=ROOT, capture_output=True, text=True, check=True)
    line = [l for l in p.stderr.splitlines() if l.startswith("frame ")][-1]
    m = FRAME.match(line)
    total, tests = float(m.group(1)), int(m.group(2))
    build = float(m.group(3)) if m.group(3) else 0.0
    return total - build, build, tests / max(1e-9, total - build)


def thesis_tables(f):
    """the shape of thesis tables 5.3-5.8 on the demo scenes, 256x256, the
    thesis' photon counts (30000/300 global, 20000/50 caustic)"""
    scenes = [("cornell", "scenes/cornell/cornell.3ds"),
              ("cornell_area", "scenes/cornell_area/cornell_area.3ds"),
              ("anim (frame 0)", "scenes/anim/anim.3ds")]
    facts = [scene_facts(p) for _, p in scenes]
    f.write("\n## The thesis' tables 5.3-5.8, on the demo scenes\n\n"
            "256x256, recursion 3, global map 30000 photons (k = 300), caustic map 20000 "
            "(k = 50), 20 shadow rays per area light, one run each (these take minutes).  "
            "Render time excludes the photon maps' build time, as in the thesis; "
            "intersections/s = ray-triangle tests per second of render time.  The thesis' "
            "figures were on an Athlon XP 2600+ (2 GHz) and its scenes; these are on this "
            "machine, %d threads.\n\n" % os.cpu_count())
    head = "| | " + " | ".join(n for n, _ in scenes) + " |\n|---|" + "---|" * len(scenes) + "\n"
    facts_rows = ("| vertices | %s |\n| triangles | %s |\n| objects | %s |\n| lights | %s |\n" %
                  tuple(" | ".join(str(x[i]) for x in facts) for i in range(4)))
    runs = [("Table 5.3/5.4 shape: RM_MONTE_CARLO_FAST (Epanechnikov)",
             ["--set", "render_mode=RM_MONTE_CARLO_FAST"]),
            ("Table 5.5/5.6 shape: RM_MONTE_CARLO, 7x7 final gathering, 32 glossy samples, "
             "precomputed irradiance",
             ["--set", "render_mode=RM_MONTE_CARLO", "--set", "final_gather_diffuse_samples=7",
              "--set", "final_gather_specular_samples=32", "--set", "precompute_irradiance=1"])]
    for k in ("KERNEL_SIMPLE", "KERNEL_CONE", "KERNEL_GAUSS", "KERNEL_EPANECHNIKOV"):
        runs.append(("Table 5.7/5.8 shape: RM_MONTE_CARLO_FAST, %s" % k,
                     ["--set", "render_mode=RM_MONTE_CARLO_FAST", "--set", "kernel_type=" + k]))
    for title, extra in runs:
        res = [photon_run(p, extra) for _, p in scenes]
        f.write("**%s**\n\n" % title + head + facts_rows +
                "| render time (s) | %s |\n| photon-map build time (s) | %s |\n"
                "| intersections/s | %s |\n\n" %
                (" | ".join("%.2f" % r[0] for r in res), " | ".join("%.2f" % r[1] for r in res),
                 " | ".join("%.0f" % r[2] for r in res)))
        print(title, ["%.2f s + %.2f s maps, %.3g tests/s" % r for r in res])


PREVIEW = [("anim", "scenes/anim/anim.3ds", []),
           ("TargetCameraAnim.3ds, frames 0-100",
            realfiles.path("3DS/TargetCameraAnim.3ds"),
            ["-f", "0:100"]),
           ("cornell", "scenes/cornell/cornell.3ds", [])]
PV_LINE = re.compile(r"^preview: frames (-?\d+) to (-?\d+) in .* \(([0-9.]+) s,")


def preview_cost(f, runs, cores):
    """-p against RM_DIRECT_LIGHT on the same frames at 512 x 512: the
    preview's whole run (context, drawing, PNG and sheet writing) against
    the ray tracer's frame times alone"""
    size = ["--set", "res_x=512", "--set", "res_y=512"]
    f.write("\n## The OpenGL preview (-p, 512 x 512)\n\n"
            "Whole `-p` runs (OSMesa's software rasteriser, its own threads; frames written "
            "as PNG and a contact sheet) against the `RM_DIRECT_LIGHT` frames' own times with "
            "%d threads, on the same frames; medians of %d runs.\n\n"
            "| scene | frames | preview s | ms a frame | RM_DIRECT_LIGHT s | ratio |\n"
            "|---|---|---|---|---|---|\n" % (cores, runs))
    for name, scene, extra in PREVIEW:
        if not os.path.exists(os.path.join(ROOT, scene)):
            continue
        pv, dl = [], []
        n = 0
        for _ in range(runs):
            with tempfile.TemporaryDirectory() as out:
                p = subprocess.run([R, "-p", "-o", out] + size + extra + [scene], cwd=ROOT,
                                   capture_output=True, text=True, check=True)
                m = [PV_LINE.match(l) for l in p.stderr.splitlines()]
                m = [x for x in m if x][0]
                n = int(m.group(2)) - int(m.group(1)) + 1
                pv.append(float(m.group(3)))
                q = subprocess.run([R, "-o", out, "--set", "render_mode=RM_DIRECT_LIGHT"] + size +
                                   extra + [scene], cwd=ROOT, capture_output=True, text=True,
                                   check=True)
                dl.append(sum(float(x.group(2)) for x in map(LINE.match, q.stderr.splitlines())
                              if x))
        a, b = statistics.median(pv), statistics.median(dl)
        f.write("| %s | %d | %.2f | %.1f | %.2f | %.0fx |\n" % (name, n, a, 1e3 * a / n, b, b / a))
        print("preview %-30s %.2f s (%d frames) vs ray tracing %.2f s" % (name, a, n, b))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--out", default=os.path.join(ROOT, "doc", "bench.md"))
    ap.add_argument("--preview-only", action="store_true",
                    help="print the preview table only (to stdout), write nothing")
    a = ap.parse_args()
    if a.preview_only:
        preview_cost(sys.stdout, a.runs, os.cpu_count())
        return 0
    cores = os.cpu_count()
    rows = []
    for name, scene, extra in SCENES:
        res = {}
        for th in (1, cores):
            runs = [run(scene, extra, th) for _ in range(a.runs)]
            res[th] = tuple(statistics.median(r[i] for r in runs) for i in range(4))
        rows.append((name, res))
        print("%-28s 1 thread %8.4f s/frame %10.0f rays/s; %d threads %8.4f s/frame (x%.2f)" %
              (name, res[1][0], res[1][2], cores, res[cores][0], res[1][0] / res[cores][0]))
    with open(a.out, "w") as f:
        f.write("# Benchmarks\n\n")
        f.write("Measured by `make bench` (`tools/bench.py --runs %d`) on %s, %s, %d cores.\n"
                "Medians of %d runs; RM_DIRECT_LIGHT with each scene's own .cfg. Times\n"
                "exclude loading (kd-tree builds) and writing; rays include camera,\n"
                "secondary and shadow rays.\n\n" %
                (a.runs, time.strftime("%Y-%m-%d"), os.uname().machine, cores, a.runs))
        f.write("| scene | rays/frame | 1 thread: s/frame | rays/s | samples/s | %d threads: "
                "s/frame | rays/s | samples/s | speed-up |\n|---|---|---|---|---|---|---|---|---|\n"
                % cores)
        for name, res in rows:
            f.write("| %s | %.0f | %.4f | %.3g | %.3g | %.4f | %.3g | %.3g | %.2f |\n" %
                    (name, res[1][1], res[1][0], res[1][2], res[1][3], res[cores][0], res[cores][2],
                     res[cores][3], res[1][0] / res[cores][0]))
        f.write("\nSamples are camera samples: pixels x samples per pixel (for RM_PATH_TRACING "
                "one camera path each, so samples/s is camera paths/s; `pt_split 0`, the "
                "default, lets each branch k ways at its first diffuse point, k chosen per "
                "frame: 8 on `cornell` and `cornell_area`, whose camera paths cost that much more).\n")
        thesis_tables(f)
        preview_cost(f, a.runs, cores)
        # the temporal window's cost (issue 6, thesis table 5.10's shape)
        import tf_measure
        md = []
        with tempfile.TemporaryDirectory() as tmp:
            tf_measure.window_cost(md, tmp, ["--set", "res_x=64", "--set", "res_y=64"],
                                   runs=a.runs)
        f.write("".join(md).replace("## The window's cost", "## The temporal window's cost "
                                    "(64 x 64)"))
    print("wrote", a.out)


if __name__ == "__main__":
    sys.exit(main())
