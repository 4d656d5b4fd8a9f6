#!/usr/bin/env python3
"""make bench, second half: doc/performance.md (issue 9).

    python3 tools/perf.py [--runs N] [--quick]

Ray casting against Intel Embree (build/release/bench_rt), photon lookups
against nanoflann and a brute force (build/release/bench_knn), scaling of
render time with resolution, triangles, photons, k and threads (log-log
PNGs with gnuplot), and the thesis' tables 5.1-5.8 in shape on generated
scenes of the thesis' scenes' sizes, with the ratio of intersection tests
per second to its Athlon XP figures.  Medians of --runs runs, all in one
run on one machine: read the ratios, not the absolute times.  --quick
makes everything small (for a smoke test, not for the doc).
"""
import argparse
import math
import os
import re
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "tools"))
import mk3ds  # noqa: E402
import realfiles  # noqa: E402

R = os.path.abspath(os.environ.get("R_BIN", os.path.join(ROOT, "r")))
BRT = os.path.join(ROOT, "build", "release", "bench_rt")
BKNN = os.path.join(ROOT, "build", "release", "bench_knn")
IMG = os.path.join(ROOT, "doc", "images")
FRAME_RAYS = re.compile(r"^frame -?\d+: ([0-9.]+) s, (\d+) rays, \d+ rays/s, (\d+) shadow rays")
LINE = re.compile(r"^frame -?\d+: ([0-9.]+) s, (\d+) rays, .*?, (\d+) triangle tests")
# the thesis' tables 5.1/5.2: scene, triangles, intersections/s on an Athlon XP 2600+
THESIS_RT = [("sp2.3ds", 1048, 5373904), ("ring4.3ds", 3254, 5610516),
             ("ref3a.3ds", 31096, 6400399), ("cornell6.3ds (area)", 38, 4780342),
             ("ss.3ds (area)", 5082, 8118446), ("cave.3ds", 33188, 4394225)]


def thesis_size_scenes(tmp):
    """the Cornell box with glass and diffuse geospheres, for about the
    thesis' scenes' triangle counts (1048 -> 1.6k, 3254/5082 -> 5.5k,
    31096/33188 -> 31k), point-lit and area-lit"""
    out = []
    for name, spheres in (("room_1k", [(3, "Glass", (6.3, 3.8, 1.8))]),
                          ("room_5k", [(4, "Glass", (6.3, 3.8, 1.8))]),
                          ("room_31k", [(5, "White", (3.0, 6.0, 2.0)), (4, "Glass", (6.3, 3.8, 1.8)),
                                        (4, "Red", (7.0, 7.5, 5.5))])):
        for area in (False, True):
            sc, tde, cfg = mk3ds.cornell(area)
            sc.name = name + ("a" if area else "")  # 12 characters at most
            sc.meshes = [m for m in sc.meshes if m.name != "Sphere"]
            for i, (sub, mat, pos) in enumerate(spheres):
                v, f = mk3ds.geosphere(1.6, sub)
                sc.add(mk3ds.Mesh("Ball%d" % i, v, f, mat, smoothing=1, pos=[(0, pos)]))
            d = os.path.join(tmp, sc.name)
            os.makedirs(d, exist_ok=True)
            path = os.path.join(d, sc.name + ".3ds")
            sc.write(path)
            with open(os.path.join(d, sc.name + ".3de"), "w") as f:
                f.write(tde.replace("cornell_area" if area else "cornell", sc.name))
            out.append((sc.name, path))
    return out


def bench_rt(args, runs):
    p = subprocess.run([BRT, "--runs", str(runs)] + args, capture_output=True, text=True,
                       check=True)
    rows = []
    for l in p.stdout.splitlines():
        f = l.split("\t")
        rows.append({"name": f[0], "set": f[1], "rays": int(f[2]), "tris": int(f[3]),
                     "bvh": float(f[4]), "sah": float(f[5]), "mid": float(f[6]),
                     "embree": float(f[7]), "ratio": float(f[8]), "sah_ratio": float(f[9]),
                     "bvh_sah": float(f[10]), "agree": float(f[11]), "b_bvh": float(f[12]),
                     "b_sah": float(f[13]), "b_mid": float(f[14]), "b_em": float(f[15]),
                     "tests": float(f[16]), "tests_sah": float(f[17])})
    return rows


def plot(png, title, xlabel, ylabel, series, logx=True, logy=True, extra=""):
    """series: [(title, [(x, y)])] -> a PNG with gnuplot, if it is there"""
    if not shutil.which("gnuplot"):
        return None
    os.makedirs(IMG, exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        parts = []
        for i, (t, pts) in enumerate(series):
            dat = os.path.join(tmp, "%d.dat" % i)
            with open(dat, "w") as f:
                for x, y in pts:
                    f.write("%g %g\n" % (x, y))
            parts.append("'%s' with linespoints title '%s'" % (dat, t.replace("_", "\\_")))
        script = ("set terminal png size 800,520; set output '%s'; %s %s "
                  "set xlabel '%s'; set ylabel '%s'; set title '%s'; set key left top; %s "
                  "plot %s\n" % (png, "set logscale x;" if logx else "",
                                 "set logscale y;" if logy else "", xlabel, ylabel, title, extra,
                                 ", ".join(parts)))
        subprocess.run(["gnuplot"], input=script, text=True, check=True)
    return os.path.relpath(png, os.path.join(ROOT, "doc"))


def slope(pts):
    """least-squares slope of log y against log x"""
    xs = [math.log(x) for x, _ in pts]
    ys = [math.log(y) for _, y in pts]
    mx, my = sum(xs) / len(xs), sum(ys) / len(ys)
    return sum((x - mx) * (y - my) for x, y in zip(xs, ys)) / sum((x - mx) ** 2 for x in xs)


def render_seconds(scene, extra, runs):
    """median over runs of the frames' own times (loading excluded), and the
    rays and triangle tests of one run"""
    secs, rays, tests = [], 0, 0
    for _ in range(runs):
        with tempfile.TemporaryDirectory() as out:
            p = subprocess.run([R, "-o", out] + extra + [scene], cwd=ROOT, capture_output=True,
                               text=True, check=True)
        m = [LINE.match(l) for l in p.stderr.splitlines()]
        m = [x for x in m if x]
        secs.append(sum(float(x.group(1)) for x in m))
        rays = sum(int(x.group(2)) for x in m)
        tests = sum(int(x.group(3)) for x in m)
    return statistics.median(secs), rays, tests


def splice_section(out, head, parts, runs, only="raycast", after=None):
    """replace the section of out that starts at head (up to the next "## ")
    with parts, saying when and how it was measured; a section not there
    yet goes before the one headed `after`"""
    doc = open(out).read()
    if head not in doc:
        a = e = doc.index(after)
    else:
        a = doc.index(head)
        e = doc.find("\n## ", a + len(head))
        e = len(doc) if e < 0 else e + 1
    body = "".join(parts).lstrip("\n").rstrip("\n") + "\n\n"
    body = body.replace("\n\n", "\n\nThis section alone measured on %s (`tools/perf.py --only "
                        "%s --runs %d`), medians of %d runs.\n\n"
                        % (time.strftime("%Y-%m-%d"), only, runs, runs), 1)
    with open(out, "w") as f:
        f.write(doc[:a] + body + doc[e:])
    print("wrote", out)


FRAMES_HEAD = "## Whole frames of a big scene against Embree's casting"


def whole_frames(tmp, runs, quick):
    """issue 28: whole RM_DIRECT_LIGHT frames of many-object scenes with two
    area lights (mk3ds.many_objects), one thread, against Embree's raw
    casting of the same kinds of rays on the same triangles (bench_rt, in
    the same run): our rays per second of frame time over the rate at which
    Embree casts that frame's mix of camera and shadow rays"""
    cases = [("many", 8, 5, 2 if quick else 4)]
    if not quick:
        cases.append(("many1m", 10, 5, 5))
    md = ["\n" + FRAMES_HEAD + "\n\n"
          "`tools/mk3ds.py`'s `many_objects`: the box lit by two area lights, with rows of "
          "geospheres (every other one sliding over the 4 frames), rendered whole by `./r "
          "--threads 1` in `RM_DIRECT_LIGHT` at 256 x 256, 4 samples a pixel, 10 shadow rays "
          "a light (all 4 frames: frames 1-3 move objects; a frame's rays from its frame line, "
          "its time the run's CPU seconds less those of `./r --info` on the file, over the "
          "frames, as `bench_rt` times its casts in CPU seconds), against "
          "`build/release/bench_rt` on the same file in the same run (Embree's "
          "`rtcIntersect1` on primary rays and `rtcOccluded1` on shadow rays).  "
          "*Embree's rate for the frame's rays*: the frame's camera and shadow rays over "
          "the time Embree takes to cast as many of each, at its primary and shadow rates.  "
          "The goal (issue 28): 0.5.\n\n"
          "| scene | triangles | accel | CPU s/frame | rays/frame | of them shadow | "
          "Mrays/s, whole frame | Embree primary / shadow Mrays/s | Embree's rate for the "
          "frame's rays | ratio |\n|---|---|---|---|---|---|---|---|---|---|\n"]
    tail = []
    for name, rows, cols, sub in cases:
        sc, tde, cfg = mk3ds.many_objects(name, rows, cols, sub)
        d = os.path.join(tmp, name)
        os.makedirs(d, exist_ok=True)
        path = os.path.join(d, name + ".3ds")
        sc.write(path)
        with open(os.path.join(d, name + ".3de"), "w") as f:
            f.write(tde)
        with open(os.path.join(d, name + ".cfg"), "w") as f:
            f.write(cfg)
        em = {r["set"]: r for r in bench_rt(["--res", "64" if quick else "256", path], runs)}
        tris = em["primary"]["tris"]
        load = statistics.median(child_cpu([R, "--info", "-f", "0", path])[0]
                                 for _ in range(runs))
        for accel in ("bvh", "bvh_objects"):
            per = []
            for _ in range(runs):
                with tempfile.TemporaryDirectory() as out:
                    cpu, p = child_cpu([R, "--threads", "1", "-o", out, "--set", "accel=" + accel]
                                       + (["--set", "res_x=64", "--set", "res_y=64"] if quick
                                          else []) + [path])
                fl = [FRAME_RAYS.match(x) for x in p.stderr.splitlines()]
                fl = [x for x in fl if x]
                per.append(((cpu - load) / len(fl),
                            sum(int(x.group(2)) for x in fl) / len(fl),
                            sum(int(x.group(3)) for x in fl) / len(fl)))
            secs = statistics.median(x[0] for x in per)
            rays, shadow = per[0][1], per[0][2]
            e_p, e_s = em["primary"]["embree"], em["shadow"]["embree"]
            e_rate = rays / ((rays - shadow) / e_p + shadow / e_s)
            ours = rays / secs / 1e6
            md.append("| %s | %d | %s | %.3f | %.0f | %.0f | %.2f | %.2f / %.2f | %.2f | **%.2f** "
                      "|\n" % (name, tris, accel, secs, rays, shadow, ours, e_p, e_s, e_rate,
                               ours / e_rate))
        if name == "many":  # after the table: a paragraph inside it would cut it in two
            tail.append(sample_cost(path, em, runs, quick))
    return md + tail


def child_cpu(cmd):
    """the CPU seconds (user and system) of running cmd, and its result: the
    frames are timed as bench_rt times its casts, in CPU time, so that the
    shared machine's load falls on both alike"""
    r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    p = subprocess.run(cmd, capture_output=True, text=True, check=True)
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    return (r1.ru_utime + r1.ru_stime) - (r0.ru_utime + r0.ru_stime), p


def sample_cost(path, em, runs, quick):
    """issue 28, item 3: what an area-light sample costs in a whole frame
    (the slope of frame 1's time against its shadow rays, 5 and 20 a
    light) against what casting its ray alone costs (bench_rt's BVH and
    Embree shadow rates on the same file)"""
    pts = {}
    for m in (5, 20):
        t, n = [], 0
        for _ in range(runs):
            with tempfile.TemporaryDirectory() as out:
                cpu, p = child_cpu([R, "--threads", "1", "-f", "1", "-o", out, "--set",
                                    "shadow_ray_samples=%d" % m] +
                                   (["--set", "res_x=64", "--set", "res_y=64"] if quick else []) +
                                   [path])
            fl = [FRAME_RAYS.match(x) for x in p.stderr.splitlines()]
            t.append(cpu)
            n = int([x for x in fl if x][0].group(3))
        pts[m] = (statistics.median(t), n)
    per = (pts[20][0] - pts[5][0]) / (pts[20][1] - pts[5][1]) * 1e9
    cast, emb = 1e3 / em["shadow"]["bvh"], 1e3 / em["shadow"]["embree"]
    return ("\nWhat an area-light sample costs (`many`, frame 1, 5 and 20 shadow rays a light, "
            "the slope of the run's CPU time against the frame's shadow rays): %.0f ns a "
            "sample, its point on the light, its way, its shadow ray, its BRDF and its sum; "
            "`bench_rt` casts a shadow ray from a primary hit to a light in %.0f ns (Embree "
            "in %.0f ns), rays of another mix (the frame's are short where they start in a "
            "crowd of balls), so the two say how near a sample is to its cast, not what the "
            "rest costs to the nanosecond.\n" % (per, cast, emb))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--out", default=os.path.join(ROOT, "doc", "performance.md"))
    ap.add_argument("--only", choices=["raycast", "frames"],
                    help="measure only the ray casting against Embree (or only the whole "
                         "frames of big scenes against it) and replace that section of --out, "
                         "keeping the rest")
    a = ap.parse_args()
    q = a.quick
    cores = os.cpu_count()
    md = ["# Performance\n\n"
          "Measured by `make bench` (`tools/perf.py --runs %d`) on %s, %s, %d cores, one run: "
          "every ratio below compares things measured side by side on the same machine, "
          "medians of %d runs.  Absolute times on this shared machine are noisy; ratios are "
          "what to read.\n\n" % (a.runs, time.strftime("%Y-%m-%d"), os.uname().machine, cores,
                                 a.runs)]
    tmp = tempfile.mkdtemp(prefix="r_perf_")
    try:
        if a.only == "frames":
            splice_section(a.out, FRAMES_HEAD, whole_frames(tmp, a.runs, q), a.runs, "frames",
                           after="## Photon lookups against nanoflann")
            return 0
        rooms = thesis_size_scenes(tmp)
        # ---- ray casting against Embree ----------------------------------
        scenes = [os.path.join(ROOT, "scenes", n, n + ".3ds") for n in
                  ("cornell", "cornell_area", "anim", "tf_caustic")]
        scenes += [realfiles.path("3DS/fels.3ds")]
        scenes += [p for n, p in rooms if not n.endswith("a")]
        meshes = [1000, 10000] if q else [1000, 10000, 100000, 1000000]
        res = "64" if q else "256"
        rows = bench_rt(["--res", res] + [s for s in scenes if os.path.exists(s)], a.runs)
        for n in meshes:
            rows += bench_rt(["--res", res, "--mesh", str(n)], a.runs)
        md.append("## Ray casting against Intel Embree\n\n"
                  "`build/release/bench_rt` casts the same rays at the same triangles: primary "
                  "rays through the %s x %s pixel centres of each scene's camera, a diffuse "
                  "(cosine) bounce from every primary hit, a shadow ray from every primary hit "
                  "to a light.  Ours: the renderer's own `scene_intersect`/`scene_occluded` (hit "
                  "point, normals and texture coordinates included) with the default `accel "
                  "bvh` (`bvh8.h`: eight-wide float BVH, SSE, watertight float test with "
                  "double distances; scenes of up to 2097152 triangles as one world-space tree "
                  "per frame), and with `accel kdtree` (the thesis' two-level structure, each "
                  "object's kd-tree in object space, double precision) of SAH and of "
                  "mid-split trees; Embree 3: one BVH over the frame's world triangles "
                  "(`RTC_BUILD_QUALITY_HIGH`), `rtcIntersect1`/`rtcOccluded1`, float.  One "
                  "thread each, timed in the thread's CPU time, the four taking turns in each "
                  "run.  Generated meshes (`bumpy sphere N`) are one object: ours is then "
                  "`bvh8_intersect` or `kd_intersect` alone.  *agree*: share of rays on which "
                  "the BVH and Embree give the same hit or miss and, for hits, t within 1e-4 "
                  "relative.\n\n"
                  "| case | triangles | rays | Mrays/s BVH | kd SAH | kd mid-split | Embree | "
                  "BVH / Embree | kd SAH / Embree | BVH / kd SAH | agree | tests per ray BVH | "
                  "kd SAH |\n"
                  "|---|---|---|---|---|---|---|---|---|---|---|---|---|\n" % (res, res))
        for r in rows:
            md.append("| %s, %s | %d | %d | %.2f | %.2f | %.2f | %.2f | **%.2f** | %.2f | %.2f | "
                      "%.4f | %.1f | %.1f |\n"
                      % (r["name"], r["set"], r["tris"], r["rays"], r["bvh"], r["sah"], r["mid"],
                         r["embree"], r["ratio"], r["sah_ratio"], r["bvh_sah"], r["agree"],
                         r["tests"], r["tests_sah"]))

        def span(key, which):
            v = [r[key] for r in rows if r["set"] == which]
            return "%.2f to %.2f (median %.2f)" % (min(v), max(v), statistics.median(v))
        md.append("\nIncoherent (diffuse) rays: the BVH reaches %s of Embree's single-ray "
                  "throughput, the SAH kd-trees %s; primary rays %s (kd-trees %s), shadow rays "
                  "%s (kd-trees %s).  The BVH is %.2f to %.2f times as fast as the SAH "
                  "kd-trees (median %.2f); the SAH kd-trees %.2f to %.2f times as fast as the "
                  "mid-split ones (median %.2f).\n\n"
                  % (span("ratio", "diffuse"), span("sah_ratio", "diffuse"),
                     span("ratio", "primary"), span("sah_ratio", "primary"),
                     span("ratio", "shadow"), span("sah_ratio", "shadow"),
                     min(r["bvh_sah"] for r in rows), max(r["bvh_sah"] for r in rows),
                     statistics.median(r["bvh_sah"] for r in rows),
                     min(r["sah"] / r["mid"] for r in rows), max(r["sah"] / r["mid"] for r in rows),
                     statistics.median(r["sah"] / r["mid"] for r in rows)))
        md.append("Build times (seconds; ours: the whole scene load and its first frame for "
                  "scene files (a world-space BVH is the frame's), the one tree for meshes):\n\n"
                  "| case | triangles | BVH | kd SAH | kd mid-split | Embree |\n"
                  "|---|---|---|---|---|---|\n")
        for r in rows:
            if r["set"] == "primary":
                md.append("| %s | %d | %.4f | %.4f | %.4f | %.4f |\n" % (
                    r["name"], r["tris"], r["b_bvh"], r["b_sah"], r["b_mid"], r["b_em"]))
        mesh_rows = [r for r in rows if r["name"].startswith("bumpy")]
        tri_plot = plot(os.path.join(IMG, "perf_triangles.png"),
                        "time per ray against triangles (bumpy spheres)", "triangles",
                        "microseconds per ray",
                        [("%s %s" % (who, s), [(r["tris"], 1 / r[who]) for r in mesh_rows
                                               if r["set"] == s])
                         for who in ("bvh", "sah", "embree") for s in ("primary", "diffuse")])
        builds = [(r["tris"], r["b_sah"]) for r in mesh_rows if r["set"] == "primary"]
        builds_bvh = [(r["tris"], r["b_bvh"]) for r in mesh_rows if r["set"] == "primary"]
        if a.only == "raycast":
            splice_section(a.out, "## Ray casting against Intel Embree", md[1:], a.runs)
            return 0
        md += whole_frames(tmp, a.runs, q)
        # ---- photon lookups --------------------------------------------
        sizes = ["10000", "100000"] if q else ["10000", "100000", "1000000"]
        p = subprocess.run([BKNN, "--runs", str(a.runs), "--queries", "2000" if q else "20000"] +
                           sizes, capture_output=True, text=True, check=True)
        knn = [l.split("\t") for l in p.stdout.splitlines()]
        md.append("\n## Photon lookups against nanoflann\n\n"
                  "`build/release/bench_knn`: the photon map's left-balanced heap kd-tree "
                  "(`pm_locate`, thesis Algorithm 6, with the incremental cell distance of Arya "
                  "& Mount) against nanoflann %s (`KDTreeSingleIndexAdaptor`, leaves of 10) and "
                  "a brute force, on the same photons (on the faces of a unit box, density "
                  "varying 100:1) and query points, no radius limit, one thread.  *agree*: the "
                  "k-th distance equals nanoflann's (brute force: on a sample).\n\n"
                  "| photons | k | queries/s ours | nanoflann | brute force | ours / nanoflann | "
                  "build s ours | nanoflann | agree | agree (brute) |\n"
                  "|---|---|---|---|---|---|---|---|---|---|\n" % "1.4.3")
        for f in knn:
            md.append("| %s | %s | %.3g | %.3g | %.3g | **%.2f** | %.4f | %.4f | %s | %s |\n" % (
                f[0], f[1], float(f[2]), float(f[3]), float(f[4]), float(f[2]) / float(f[3]),
                float(f[5]), float(f[6]), f[7], f[8]))
        ks = "10,50,100,300,1000"
        p = subprocess.run([BKNN, "--runs", str(a.runs), "--queries", "2000" if q else "10000",
                            "--k", ks, "100000"], capture_output=True, text=True, check=True)
        kq = [(int(l.split("\t")[1]), 1e6 / float(l.split("\t")[2])) for l in p.stdout.splitlines()]
        kn = [(int(l.split("\t")[1]), 1e6 / float(l.split("\t")[3])) for l in p.stdout.splitlines()]
        k_plot = plot(os.path.join(IMG, "perf_k.png"), "query time against k (100000 photons)",
                      "k", "microseconds per query", [("ours", kq), ("nanoflann", kn)])
        pb = [(int(f[0]), float(f[5])) for f in knn if f[1] == "50"]
        # ---- scaling -----------------------------------------------------
        cornell = os.path.join(ROOT, "scenes", "cornell", "cornell.3ds")
        resl = [64, 128, 256] if q else [64, 128, 256, 512, 1024]
        rs = [(r * r, render_seconds(cornell, ["--set", "res_x=%d" % r, "--set", "res_y=%d" % r,
                                               "--threads", "1"], a.runs)[0]) for r in resl]
        res_plot = plot(os.path.join(IMG, "perf_resolution.png"),
                        "render time against pixels (cornell, RM_DIRECT_LIGHT, 1 thread)",
                        "pixels", "seconds per frame", [("cornell", rs)])
        build_plot = plot(os.path.join(IMG, "perf_build.png"), "build time against size",
                          "triangles or photons", "seconds",
                          [("BVH (triangles)", builds_bvh), ("SAH kd-tree (triangles)", builds),
                           ("photon map balance (photons)", pb)])
        room = [p for n, p in rooms if n == "room_5k"][0]
        thr = []
        for t in sorted(set([1, 2, cores])):
            s, _, _ = render_seconds(room, ["--set", "res_x=%d" % (128 if q else 512),
                                            "--set", "res_y=%d" % (128 if q else 512),
                                            "--set", "render_mode=RM_DIRECT_LIGHT",
                                            "--threads", str(t)], a.runs)
            thr.append((t, s))
        md.append("\n## Scaling\n\n")
        for png in (res_plot, tri_plot, build_plot, k_plot):
            if png:
                md.append("![](%s)\n\n" % png)
        md.append("* Pixels: log-log slope of render time against pixel count %.2f (1 is "
                  "linear): %s.\n" % (slope(rs), ", ".join("%d px %.3f s" % x for x in rs)))
        for s in ("primary", "diffuse"):
            for who, what in (("bvh", "BVH"), ("sah", "SAH kd-tree")):
                pts = [(r["tris"], 1 / r[who]) for r in mesh_rows if r["set"] == s]
                md.append("* Triangles, %s rays, %s: time per ray from %.2f to %.2f us over %d "
                          "to %d triangles: x%.1f for x%.0f the triangles (log-log slope %.2f), "
                          "far from linear; a pure log2 n would give x%.1f, the rest, "
                          "presumably, memory as the tree outgrows the caches (not measured).\n"
                          % (s, what, pts[0][1], pts[-1][1], pts[0][0], pts[-1][0],
                             pts[-1][1] / pts[0][1], pts[-1][0] / pts[0][0], slope(pts),
                             math.log2(pts[-1][0]) / math.log2(pts[0][0])))
        md.append("* Building: BVH %s; per triangle and log2 n: %s.  SAH kd-tree %s; per "
                  "triangle and log2 n: %s.  Photon map "
                  "balance %s; per photon and log2 n: %s (n log n is constant here).\n" % (
                      ", ".join("%d: %.3f s" % x for x in builds_bvh),
                      ", ".join("%.3g" % (t / (n * math.log2(n))) for n, t in builds_bvh),
                      ", ".join("%d: %.3f s" % x for x in builds),
                      ", ".join("%.3g" % (t / (n * math.log2(n))) for n, t in builds),
                      ", ".join("%d: %.4f s" % x for x in pb),
                      ", ".join("%.3g" % (t / (n * math.log2(n))) for n, t in pb)))
        md.append("* k: query time %s (us); nanoflann %s.\n" % (
            ", ".join("k %d: %.1f" % x for x in kq), ", ".join("k %d: %.1f" % x for x in kn)))
        md.append("* Threads (room_5k, 512 x 512, `RM_DIRECT_LIGHT`): %s; the images are the "
                  "same bits for every thread count (tested).\n" % ", ".join(
                      "%d: %.3f s (x%.2f)" % (t, s, thr[0][1] / s) for t, s in thr))
        # ---- the thesis' tables -------------------------------------------
        md.append("\n## The thesis' tables 5.1-5.8, in shape\n\n"
                  "256 x 256, recursion 3, the thesis' photon counts (global 30000, k 300; "
                  "caustic 20000, k 50), 20 shadow rays per area light, one thread (as the "
                  "thesis' one CPU), on the "
                  "Cornell box with geospheres of about the thesis' scenes' sizes "
                  "(`tools/perf.py`'s `thesis_size_scenes`).  With the thesis' structure, "
                  "`accel kdtree` (SAH kd-trees): intersections/s are ray-triangle tests per "
                  "second of render time, the thesis' measure; with SAH trees far fewer tests "
                  "are needed per ray, so rays/s is given too.  Then the same frame with the "
                  "default `accel bvh`, and how much faster the whole frame is.\n\n"
                  "| table | scene | triangles | mode | render s | tests/s | rays/s | "
                  "render s BVH | rays/s BVH | speed-up |\n"
                  "|---|---|---|---|---|---|---|---|---|---|\n")
        modes = [("5.1/5.2", "RM_DIRECT_LIGHT", []),
                 ("5.3/5.4", "RM_MONTE_CARLO_FAST", []),
                 ("5.5/5.6", "RM_MONTE_CARLO", ["--set", "final_gather_diffuse_samples=7",
                                                "--set", "precompute_irradiance=1"]),
                 ("5.7/5.8 cone", "RM_MONTE_CARLO_FAST", ["--set", "kernel_type=KERNEL_CONE"])]
        common = ["--set", "res_x=%d" % (64 if q else 256), "--set", "res_y=%d" % (64 if q else 256),
                  "--set", "recursion=3", "--set", "max_photon_count=30000",
                  "--set", "estimate_photon_count=300", "--set", "max_caustic_photon_count=20000",
                  "--set", "estimate_caustic_photon_count=50", "--set", "shadow_ray_samples=20",
                  "--threads", "1"]
        ours_rt = {}
        for tab, mode, extra in modes:
            for name, path in rooms:
                info = subprocess.run([R, "--info", path], capture_output=True, text=True)
                tris = sum(o["faces"] for o in __import__("json").loads(info.stdout)["objects"])
                s, rays, tests = render_seconds(path, common + ["--set", "render_mode=" + mode,
                                                         "--set", "accel=kdtree"] + extra, 1)
                sb, raysb, _ = render_seconds(path, common + ["--set", "render_mode=" + mode] +
                                              extra, 1)
                md.append("| %s | %s | %d | %s | %.2f | %.3g | %.3g | %.2f | %.3g | %.2f |\n" % (
                    tab, name, tris, mode, s, tests / s, rays / s, sb, raysb / sb, s / sb))
                if mode == "RM_DIRECT_LIGHT":
                    ours_rt[name] = (tris, tests / s, rays / s)
                print(tab, name, mode, "%.2f s" % s, flush=True)
        md.append("\nAgainst the thesis' Athlon XP 2600+ (tables 5.1 and 5.2, `RM_DIRECT_LIGHT`, "
                  "intersection tests per second, its mid-split trees and one core; ours "
                  "`accel kdtree`):\n\n"
                  "| thesis scene | triangles | thesis tests/s | ours (scene) | ours tests/s | "
                  "ratio |\n|---|---|---|---|---|---|\n")
        pick = {"sp2.3ds": "room_1k", "ring4.3ds": "room_5k", "ref3a.3ds": "room_31k",
                "cornell6.3ds (area)": "room_1ka", "ss.3ds (area)": "room_5ka",
                "cave.3ds": "room_31k"}
        for name, tris, ips in THESIS_RT:
            o = ours_rt.get(pick[name])
            if o:
                md.append("| %s | %d | %.3g | %s (%d) | %.3g | %.2f |\n" % (
                    name, tris, ips, pick[name], o[0], o[1], o[1] / ips))
        md.append("\n<!-- written by hand from here on; tools/perf.py keeps it -->\n")
    finally:
        shutil.rmtree(tmp)
    mark = "<!-- written by hand from here on; tools/perf.py keeps it -->"
    body = "".join(md)
    if os.path.exists(a.out) and mark in open(a.out).read():
        body = body.split(mark)[0] + mark + open(a.out).read().split(mark, 1)[1]
    with open(a.out, "w") as f:
        f.write(body)
    print("wrote", a.out)


if __name__ == "__main__":
    sys.exit(main())
