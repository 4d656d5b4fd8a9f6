#!/usr/bin/env python3
"""Rendering tests of ./r on the real files, the way a user runs it.

    python3 -m pytest tests/cli/test_render.py [--r ./r] [-k NAME]   (tests/cli/conftest.py)

A rendered object's silhouette must match the projection of its vertices
computed independently: vertex positions and the camera from lib3ds
(build/release/l3ds_info, with the conventions' end-key correction), the
pinhole projection of doc/conventions.md written out here.  Frames are read
back with pfstools (pfsinrgbe | pfsoutpfm), an independent RGBE reader.
"""
import json
import math
import re
import os
import struct
import subprocess
import sys
import time

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
R = None  # the binary under test: conftest.py binds it (pytest --r PATH, default ./r)
REF = os.path.join(ROOT, "build", "release", "l3ds_info")

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "tools"))
from harness import frame_pixels  # noqa: E402
from conftest import list_modes  # noqa: E402
import realfiles  # noqa: E402


def read_hdr(path):
    """(w, h, rows of (r,g,b)) read by pfstools; rows from the top"""
    pfm = subprocess.run("pfsinrgbe '%s' | pfsoutpfm -" % path, shell=True, check=True,
                         capture_output=True).stdout
    head, rest = pfm.split(b"\n", 1)
    dims, rest = rest.split(b"\n", 1)
    scale, data = rest.split(b"\n", 1)
    w, h = map(int, dims.split())
    fmt = "<" if float(scale) < 0 else ">"
    vals = struct.unpack(fmt + "%df" % (w * h * 3), data[:w * h * 12])
    rows = [[vals[(y * w + x) * 3:(y * w + x) * 3 + 3] for x in range(w)] for y in range(h)]
    return w, h, rows[::-1]  # PFM stores the bottom row first


def project(cam, p, w, h):
    px, py, pz = cam["position"]
    f = [cam["target"][i] - cam["position"][i] for i in range(3)]
    n = math.sqrt(sum(c * c for c in f))
    f = [c / n for c in f]
    up0 = [0, 0, 1] if (f[0] or f[1]) else [-1, 0, 0]
    r = [f[1] * up0[2] - f[2] * up0[1], f[2] * up0[0] - f[0] * up0[2], f[0] * up0[1] - f[1] * up0[0]]
    n = math.sqrt(sum(c * c for c in r))
    r = [c / n for c in r]
    u = [r[1] * f[2] - r[2] * f[1], r[2] * f[0] - r[0] * f[2], r[0] * f[1] - r[1] * f[0]]
    b = math.radians(cam["roll"])  # positive bank: up tilts to the image's left
    r, u = ([math.cos(b) * r[i] + math.sin(b) * u[i] for i in range(3)],
            [math.cos(b) * u[i] - math.sin(b) * r[i] for i in range(3)])
    v = [p[0] - px, p[1] - py, p[2] - pz]
    x, y, z = (sum(v[i] * r[i] for i in range(3)), sum(v[i] * u[i] for i in range(3)),
               sum(v[i] * f[i] for i in range(3)))
    t = math.tan(math.radians(cam["fov"]) / 2)
    return ((x / (z * t) + 1) / 2 * w, (1 - y / (z * t * h / w)) / 2 * h)


def hull(pts):
    """convex hull, counter-clockwise (Andrew's monotone chain)"""
    pts = sorted(set(pts))
    def cross(o, a, b):
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
    lo, hi = [], []
    for p in pts:
        while len(lo) >= 2 and cross(lo[-2], lo[-1], p) <= 0:
            lo.pop()
        lo.append(p)
    for p in reversed(pts):
        while len(hi) >= 2 and cross(hi[-2], hi[-1], p) <= 0:
            hi.pop()
        hi.append(p)
    return lo[:-1] + hi[:-1]


def inside_distance(poly, q):
    """signed distance of q to the convex polygon's boundary, > 0 inside"""
    d = float("inf")
    for i in range(len(poly)):
        a, b = poly[i], poly[(i + 1) % len(poly)]
        ex, ey = b[0] - a[0], b[1] - a[1]
        n = math.hypot(ex, ey)
        d = min(d, (ex * (q[1] - a[1]) - ey * (q[0] - a[0])) / n)
    return d


def test_projection(tmp):
    W, H = 160, 120
    cases = [("TargetCameraAnim.3ds", 30), ("TargetCameraAnim.3ds", 75),
             ("CameraRollAnim.3ds", 60), ("CameraRollAnim.3ds", 120)]
    for name, frame in cases:
        path = realfiles.path("3DS/" + name)
        ref = json.loads(subprocess.run([REF, path, str(frame), str(frame)], check=True,
                                        capture_output=True, text=True).stdout)["frames_eval"][0]
        out = os.path.join(tmp, name + str(frame))
        # a black background: the studio rig's sky lights the object only
        p = subprocess.run([R, "--set", "render_mode=RM_DIRECT_LIGHT", "--set", "res_x=%d" % W,
                            "--set", "res_y=%d" % H, "--set", "environment_background=0",
                            "-f", "%d:%d" % (frame, frame), "-o", out, path],
                           capture_output=True, text=True)
        assert p.returncode == 0, "%s renders frame %d: %s" % (name, frame, p.stderr)
        if p.returncode:
            continue
        w, h, rows = read_hdr(os.path.join(out, "frame_%04d.hdr" % frame))
        assert (w, h) == (W, H), "%s: image size %dx%d" % (name, w, h)
        cam = list(ref["cameras"].values())[0]
        # image y grows downwards: flip to keep the hull counter-clockwise
        pts = [project(cam, v, W, H) for v in ref["objects_vertices"]["Box01"]]
        poly = hull([(x, -y) for x, y in pts])
        wrong = 0
        for y in range(H):
            for x in range(W):
                d = inside_distance(poly, (x + 0.5, -(y + 0.5)))
                lit = max(rows[y][x]) > 0
                # a pixel centre more than a pixel inside the outline must be
                # lit, more than a pixel outside must be dark
                if (d > 1 and not lit) or (d < -1 and lit):
                    wrong += 1
        assert wrong == 0, ("%s frame %d: %d pixels disagree with the projected outline" %
                (name, frame, wrong))


def test_every_real_file_renders(tmp):
    rendered = 0
    for path in realfiles.files("3DS"):
        name = os.path.basename(path)
        with open(path, "rb") as fh:
            if fh.read(2) != b"MM":
                continue
        rendered += 1
        out = os.path.join(tmp, "all_" + name)
        p = subprocess.run([R, "--set", "render_mode=RM_DIRECT_LIGHT", "--set", "res_x=32",
                            "--set", "res_y=24", "-o", out, path], capture_output=True, text=True)
        assert p.returncode == 0, "%s renders: %s" % (name, p.stderr[-400:])
        warn = [l for l in p.stderr.splitlines() if l.startswith("warning:")]
        assert all("not found beside the scene" in l for l in warn), (
                "%s: no warnings but missing textures: %s" % (name, warn))
        lines = [l for l in p.stderr.splitlines() if l.startswith("frame ")]
        info = json.loads(subprocess.run([R, "--info", path], capture_output=True,
                                         text=True).stdout)
        a, b = info["frames"]
        assert len(lines) == b - a + 1 and len(os.listdir(out)) == b - a + 1, (
                "%s: %d frames, a line and a file each" % (name, b - a + 1))
        assert all(" rays/s" in l for l in lines), "%s: summary lines give rays/s" % name
    # the loop must have rendered something: no real files is a failure,
    # not a pass (tools/realfiles.py says where they live)
    assert rendered > 0, "no real .3ds files in %s/3DS" % realfiles.OWN


def test_degenerate_keys(tmp):
    """A zero scale key flattens an object instead of removing it; a lens
    wider than 180 degrees is clamped; both say so on stderr."""
    sys.path.insert(0, os.path.join(ROOT, "tools"))
    import mk3ds
    def scene(lens):
        sc = mk3ds.Scene("flat", 0, 2)
        sc.add(mk3ds.Material("W", (1, 1, 1)))
        v, f = mk3ds.quad(20, 20)
        sc.add(mk3ds.Mesh("Floor", v, f, "W", scl=[(0, (1, 1, 1)), (1, (1, 1, 0)), (2, (1, 1, 1))]))
        sc.add(mk3ds.Omni("O", [(0, (0, 0, 5))]))
        sc.add(mk3ds.Camera("C", [(0, (0, -10, 10))], [(0, (0, 0, 0))], lens=lens))
        path = os.path.join(tmp, "flat%d.3ds" % lens)
        sc.write(path)
        out = os.path.join(tmp, "flat_out%d" % lens)
        p = subprocess.run([R, "--set", "render_mode=RM_DIRECT_LIGHT", "--set", "res_x=21",
                            "--set", "res_y=21", "-o", out, path], capture_output=True, text=True)
        assert p.returncode == 0, "zero-scale scene renders: %s" % p.stderr
        return p, out
    p, _ = scene(8)
    assert "field of view" in p.stderr, "the 300-degree lens is reported: %r" % p.stderr
    p, out = scene(50)
    assert "zero scale" in p.stderr and "frame 1:" in p.stderr, (
            "the zero scale is reported: %r" % p.stderr)
    means = []
    for fr in range(3):
        w, h, rows = read_hdr(os.path.join(out, "frame_%04d.hdr" % fr))
        means.append(sum(px[0] for row in rows for px in row) / (w * h))
    assert all(m > 0 for m in means) and abs(means[1] - means[0]) < 0.05 * means[0], (
            "the flattened floor still renders like the flat floor it is: %s" % means)


def test_demo_scenes_render(tmp):
    for name in ("cornell", "cornell_area", "anim", "tf_move", "tf_caustic"):
        out = os.path.join(tmp, "demo_" + name)
        p = subprocess.run([R, "--set", "res_x=40", "--set", "res_y=30", "-o", out,
                            os.path.join(ROOT, "scenes", name, name + ".3ds")],
                           capture_output=True, text=True)
        frames = [l for l in p.stderr.splitlines() if l.startswith("frame ")]
        assert (p.returncode == 0 and not [l for l in p.stderr.splitlines()
                                           if l.startswith(("warning", "error"))]), (
                "%s renders without warnings: %s" % (name, p.stderr[-300:]))
        assert len(frames) == len(os.listdir(out)) == {"anim": 24, "tf_move": 24, "tf_caustic": 24}.get(name, 1), (
                "%s: every frame written" % name)


# the settings each mode is run with by test_threads_same_bits (a mode
# without an entry: its defaults)
THREAD_SETTINGS = {"RM_PATH_TRACING": [["path_samples=4"], ["path_samples=2", "pt_split=3"]],
                   # passes=3: progressive photon mapping's own maps per pass
                   "RM_MONTE_CARLO_FAST": [["max_photon_count=2000"],
                                           ["max_photon_count=2000", "passes=3"]],
                   # its passes run the same hook as the fast mode's
                   "RM_MONTE_CARLO": [["max_photon_count=2000",
                                       "final_gather_diffuse_samples=4"]],
                   "RM_DIRECT_LIGHT": [["passes=3"]]}


def test_threads_same_bits(tmp, mode):
    """The image is the same bits for any --threads: one worker against
    three (more than this machine may have cores), in every render mode,
    photon maps included (make check runs this under ThreadSanitizer too:
    a data race fails the run)."""
    scene = os.path.join(ROOT, "scenes", "cornell_area", "cornell_area.3ds")
    for extra in THREAD_SETTINGS.get(mode, [[]]):
        frames = []
        for threads in (1, 3):
            out = os.path.join(tmp, "threads_%s_%d_%d" % (mode, len(extra), threads))
            args = [R, "-o", out, "--threads", str(threads), "--seed", "3", "--set", "res_x=20",
                    "--set", "res_y=16", "--set", "render_mode=" + mode]
            p = subprocess.run(args + sum([["--set", x] for x in extra], []) + [scene],
                               capture_output=True, text=True)
            assert p.returncode == 0, "%s --threads %d renders: %s" % (mode, threads,
                                                                      p.stderr[-3000:])
            frames.append(frame_pixels(os.path.join(out, "frame_0000.hdr")))
        assert frames[0] == frames[1], "%s: --threads 1 and 3 give the same bits" % mode


@pytest.mark.parametrize("rmode", ["RM_DIRECT_LIGHT", "RM_PATH_TRACING"])
def test_frame_coherent_samples(tmp, rmode):
    """an animation whose frames show the same thing (its one track holds
    the box still): with the default animate_seed 0 every frame draws the
    same numbers for its pixels, so the sky's shadow rays (RM_DIRECT_LIGHT)
    and the paths (RM_PATH_TRACING) give frames 0 and 3 the same bits, a
    noise that holds still; animate_seed 1 (the build before, profile
    thesis) draws them afresh and the frames differ"""
    sys.path.insert(0, os.path.join(ROOT, "tools"))
    import mk3ds
    sc = mk3ds.Scene("still", 0, 3)
    sc.add(mk3ds.Material("Grey", (0.6, 0.6, 0.6)))
    v, f = mk3ds.box(1, 1, 1)
    sc.add(mk3ds.Mesh("Box", v, f, "Grey", pos=[(0, (0, 0, 0.5)), (3, (0, 0, 0.5))]))
    v, f = mk3ds.box(6, 6, 0.1)
    sc.add(mk3ds.Mesh("Floor", v, f, "Grey"))
    sc.add(mk3ds.Omni("Omni", [(0, (2, -3, 4))]))
    sc.add(mk3ds.Camera("Camera01", [(0, (0, -5, 3))], [(0, (0, 0, 0.5))], lens=35))
    path = os.path.join(tmp, "still", "still.3ds")
    sc.write(path)
    got = {}
    for seed in (0, 1):
        out = os.path.join(tmp, "still_%s_%d" % (rmode, seed))
        p = subprocess.run([R, "-q", "-o", out, "--set", "res_x=24", "--set", "res_y=24",
                            "--set", "render_mode=" + rmode, "--set", "environment=0.3",
                            "--set", "path_samples=4", "--set", "animate_seed=%d" % seed, path],
                           capture_output=True, text=True)
        assert p.returncode == 0, p.stderr
        got[seed] = [frame_pixels(os.path.join(out, "frame_%04d.hdr" % k)) for k in (0, 3)]
    assert got[0][0] == got[0][1], "animate_seed 0: frames 0 and 3 the same bits"
    assert got[1][0] != got[1][1], "animate_seed 1: each frame's own noise"
    assert got[0][0] == got[1][0], "frame 0 draws the same numbers either way"


def test_coherent_photons_moving(tmp):
    """tf_move (a box slides over a Cornell box's floor): where the direct
    light stays within 5 % (the still pixels, as tools/flicker.py takes
    them), frame-to-frame change in RM_MONTE_CARLO_FAST is photon noise.
    With the default animate_seed 0 every frame's photons come from frame
    0's numbers: only the photons whose paths meet the moving box change,
    and the still pixels change from frame to frame by a ninth of what
    each frame's own photons give (animate_seed 1; 0.0018 against 0.017 of
    the mean luminance here).  The build before, whose sample numbers were
    already the same in every frame but not its photons: 0.46 of it"""
    scene = os.path.join(ROOT, "scenes", "tf_move", "tf_move.3ds")
    base = ["-q", "-f", "0:7", "--set", "res_x=24", "--set", "res_y=24", "--set",
            "pixel_samples=1"]

    def lum(d, f):
        return [0.2126 * p[0] + 0.7152 * p[1] + 0.0722 * p[2]
                for row in read_hdr(os.path.join(d, "frame_%04d.hdr" % f))[2] for p in row]

    def run(extra, name):
        out = os.path.join(tmp, name)
        p = subprocess.run([R] + base + extra + ["-o", out, scene], capture_output=True,
                           text=True)
        assert p.returncode == 0, p.stderr[-500:]
        return [lum(out, f) for f in range(8)]
    direct = run(["--set", "render_mode=RM_DIRECT_LIGHT"], "direct")
    still = [i for i in range(len(direct[0]))
             if all(abs(f[i] - direct[0][i]) <= 0.05 * max(direct[0][i], 1e-6) for f in direct)]
    assert len(still) > 0.5 * len(direct[0]), len(still)

    def change(seq):
        return sum(abs(seq[f + 1][i] - seq[f][i]) for f in range(7) for i in still) / (
            7 * len(still) * (sum(seq[0][i] for i in still) / len(still)))
    coherent = change(run([], "coherent"))
    own = change(run(["--set", "animate_seed=1"], "own"))
    assert coherent < 0.25 * own, "still pixels' change: %g, each frame's own photons %g" % (
        coherent, own)


def test_world_tree_per_frame(tmp):
    """the world BVH is held from frame to frame and refitted where things
    move (scene_frame.c's world_build), yet each frame's tree is a
    function of the frame alone: in 16 frames of a dozen balls, every
    other one drifting by 1 (runs of 8 frames, from 0 and 8), frames 9-11
    cast the same rays against the same trees, the same triangle tests to
    the count, and give the same pixels, whether rendered after frames
    0-8, from frame 9 on, or one by one; a ball hidden at frame 10 alone
    (its visible set not the run's) changes none of that.  A run that
    started where the render starts (frame 9's own build, not frame 8's
    refitted) tests other triangles at frame 9 (32816 rather than 33743
    before the hidden ball was added)"""
    sys.path.insert(0, os.path.join(ROOT, "tools"))
    import mk3ds
    sc = mk3ds.Scene("drift", 0, 15)
    sc.add(mk3ds.Material("White", mk3ds.WHITE), mk3ds.Material("Light", (1, 1, 1)))
    sc.add(mk3ds.quad_mesh("Floor", 10, 10, "White", (5, 5, 0), "+z"),
           mk3ds.quad_mesh("AreaLight", 2.5, 2.5, "Light", (5, 5, 9.98), "-z"))
    v, f = mk3ds.geosphere(0.4, 2)
    for i in range(12):
        x, y, z = 1 + 8 * (i % 4) / 3, 2 + 3 * (i // 4), 0.5 + i % 3
        sc.add(mk3ds.Mesh("B%d" % i, v, f, "White", smoothing=1, pos=[(0, (x, y, z))] + (
            [(15, (x + i % 3 - 1, y + 1, z))] if i % 2 else [])))
    # and one that a zero scale key hides at frame 10 alone (visible again
    # after: the run's visible set changes inside it)
    sc.add(mk3ds.Mesh("Gone", v, f, "White", smoothing=1, pos=[(0, (5, 5, 1))],
                      scl=[(0, (1, 1, 1)), (10, (0, 0, 0)), (11, (1, 1, 1))]))
    sc.add(mk3ds.Camera("Camera01", [(0, (5, -12, 5))], [(0, (5, 5, 2))], lens=50))
    scene = os.path.join(tmp, "drift", "drift.3ds")
    sc.write(scene)
    with open(os.path.join(tmp, "drift", "drift.3de"), "w") as fp:
        fp.write("lom Light 1 1 1 80\n")
    base = ["--set", "res_x=24", "--set", "res_y=24", "--set", "render_mode=RM_DIRECT_LIGHT",
            "--threads", "1"]
    tests = re.compile(r"^frame (\d+): .* (\d+) triangle tests")

    def run(frames, name):
        out = os.path.join(tmp, name)
        p = subprocess.run([R] + base + ["-f", frames, "-o", out, scene], capture_output=True,
                           text=True)
        assert p.returncode == 0, p.stderr[-500:]
        got = {int(m.group(1)): int(m.group(2)) for m in map(tests.match, p.stderr.splitlines())
               if m}
        return got, {f: open(os.path.join(out, "frame_%04d.hdr" % f), "rb").read().split(
            b"\n\n", 1)[1] for f in got}
    whole, whole_px = run("0:11", "whole")
    part, part_px = run("9:11", "part")
    ones = [run("%d" % f, "one%d" % f) for f in (9, 10, 11)]
    for f in (9, 10, 11):
        alone = ones[f - 9][0][f]
        assert whole[f] == part[f] == alone, (
            "frame %d: %d triangle tests after frames 0-8, %d from frame 9 on, %d alone" % (
                f, whole[f], part[f], alone))
        assert whole_px[f] == part_px[f] == ones[f - 9][1][f], "frame %d's pixels differ" % f


def test_no_ghosting_fast_motion(tmp):
    """a light and a box that cross a closed room in 3 frames: each frame's
    error against its own path-traced reference (1024 paths) with the
    default frame-coherent photons is within 1.1x of each frame's own
    photons' (animate_seed 1): no frame shows another's light.  A window
    that averages without its test (alpha 100: what ghosting would be) is
    over 1.15x, so the measure sees a ghost"""
    sys.path.insert(0, os.path.join(ROOT, "tools"))
    import mk3ds as m
    sc = m.Scene("ghost", 0, 3)
    sc.add(m.Material("White", (0.7, 0.7, 0.7)), m.Material("Red", (0.7, 0.1, 0.1)),
           m.Material("Green", (0.1, 0.7, 0.1)), m.Material("Box", (0.8, 0.8, 0.2)))
    sc.add(m.quad_mesh("Floor", 10, 10, "White", (5, 5, 0), "+z"),
           m.quad_mesh("Ceiling", 10, 10, "White", (5, 5, 10), "-z"),
           m.quad_mesh("BackWall", 10, 10, "White", (5, 10, 5), "-y"),
           m.quad_mesh("LeftWall", 10, 10, "Red", (0, 5, 5), "+x"),
           m.quad_mesh("RightWall", 10, 10, "Green", (10, 5, 5), "-x"))
    v, f = m.box(2.5, 2.5, 2.5)
    sc.add(m.Mesh("Box", v, f, "Box", pos=[(0, (2.5, 3, 1.25)), (3, (7.5, 7, 1.25))]))
    sc.add(m.Omni("Omni01", [(0, (2, 5, 8.5)), (3, (8, 3, 8.5))]))
    sc.add(m.Camera("Camera01", [(0, (5, -12, 5))], [(0, (5, 5, 5))], lens=50))
    path = os.path.join(tmp, "ghost", "ghost.3ds")
    sc.write(path)
    size = ["-q", "--set", "res_x=24", "--set", "res_y=24"]

    def run(name, *sets):
        out = os.path.join(tmp, "ghost_" + name)
        cmd = [R] + size + ["-o", out]
        for kv in sets:
            cmd += ["--set", kv]
        p = subprocess.run(cmd + [path], capture_output=True, text=True)
        assert p.returncode == 0, p.stderr[-500:]
        return [read_hdr(os.path.join(out, "frame_%04d.hdr" % k))[2] for k in range(4)]
    ref = run("ref", "render_mode=RM_PATH_TRACING", "path_samples=1024")

    def relmse(frames):
        tot = 0
        for a, b in zip(frames, ref):
            vals = [(x - y) ** 2 / (y * y + 0.01) for ra, rb in zip(a, b) for pa, pb in zip(ra, rb)
                    for x, y in zip(pa, pb)]
            tot += sum(vals) / len(vals)
        return tot / len(frames)
    fast = "render_mode=RM_MONTE_CARLO_FAST"
    coherent = relmse(run("coherent", fast))
    own = relmse(run("own", fast, "animate_seed=1"))
    smear = relmse(run("smear", fast, "temporal_filter_type=TEMPORAL_FILTER_SIMPLE",
                       "temporal_filter_alpha=100"))
    assert coherent <= 1.1 * own and smear > 1.15 * own, (
        "relMSE: frame 0's photons %g, each frame's own %g, an untested window %g" % (
            coherent, own, smear))


def test_jitter_same_for_every_seed(tmp):
    """with the default animate_seed 0 a pixel's anti-aliasing positions are
    one pattern for every --seed, in one pass and over passes (the Sobol
    points): the Cornell box lit by its point light alone, which has no
    other noise, is the same bits for seeds 1 and 2; with animate_seed 1
    (profile thesis) the positions follow the seed"""
    scene = os.path.join(ROOT, "scenes", "cornell", "cornell.3ds")
    base = ["-q", "--set", "res_x=24", "--set", "res_y=24", "--set",
            "render_mode=RM_DIRECT_LIGHT", "--set", "pixel_samples=4"]
    got = {}
    for passes in (1, 2):
        for animate in (0, 1):
            for seed in (1, 2):
                out = os.path.join(tmp, "jit_%d_%d_%d" % (passes, animate, seed))
                p = subprocess.run([R] + base + ["--seed", str(seed), "--set",
                                                 "passes=%d" % passes, "--set",
                                                 "animate_seed=%d" % animate, "-o", out, scene],
                                   capture_output=True, text=True)
                assert p.returncode == 0, p.stderr[-500:]
                got[passes, animate, seed] = frame_pixels(os.path.join(out, "frame_0000.hdr"))
    for passes in (1, 2):
        assert got[passes, 0, 1] == got[passes, 0, 2], "passes %d: one pattern" % passes
        assert got[passes, 1, 1] != got[passes, 1, 2], "passes %d: the seed's" % passes
        assert got[passes, 0, 1] == got[passes, 1, 1], "seed 1: the same either way"


def test_progressive(tmp):
    scene = os.path.join(ROOT, "scenes", "cornell_area", "cornell_area.3ds")
    size = ["--set", "res_x=24", "--set", "res_y=24", "--set", "render_mode=RM_PATH_TRACING"]
    ref = os.path.join(tmp, "pref")
    subprocess.run([R, "-o", ref, "--set", "path_samples=64"] + size + [scene], check=True,
                   capture_output=True)
    csvp = os.path.join(tmp, "p.csv")
    t0 = time.time()
    p = subprocess.run([R, "-o", os.path.join(tmp, "prog"), "--set", "path_samples=100000000",
                        "--seed", "9", "--reference", os.path.join(ref, "frame_0000.hdr"),
                        "--stats", csvp, "--time-budget", "1.5"] + size + [scene],
                       capture_output=True, text=True)
    wall = time.time() - t0
    rows = [l.split(",") for l in open(csvp).read().splitlines()]
    assert (p.returncode == 0 and rows[0] == ["frame", "seconds", "samples_per_pixel", "rmse",
                                              "relmse", "lum_rel_err", "estimated_relmse"]), (
            "stats header: %r" % rows[:1])
    data = [(float(r[1]), int(r[2]), float(r[4])) for r in rows[1:]]
    assert len(data) > 10 and all(b[1] == a[1] + 1 for a, b in zip(data, data[1:])), (
            "a row per pass, one more sample each")
    assert 1.5 <= data[-1][0] < 3 and wall < 10, ("the time budget stops it: last pass at %g s, "
            "%g s in all" % (data[-1][0], wall))
    assert data[-1][2] < data[0][2] / 4, "relMSE falls: %g -> %g" % (data[0][2], data[-1][2])
    spp = int(re.search(r"(\d+) samples per pixel", p.stderr).group(1))
    assert spp == data[-1][1], "the image written is the last finished pass (%d spp)" % spp
    bad = subprocess.run([R, "-o", os.path.join(tmp, "bad"), "--reference",
                          os.path.join(ref, "frame_0000.hdr"), "--set", "res_x=25"] + size[2:] +
                         ["--set", "res_y=24", scene], capture_output=True, text=True)
    assert bad.returncode != 0 and "reference is 24x24" in bad.stderr, (
            "a reference of another size is refused: %r" % bad.stderr)


def test_instances(tmp):
    """An instance node (a second keyframer node of the same mesh) places
    the mesh a second time."""
    def chunk(cid, *parts):
        body = b"".join(parts)
        return struct.pack("<HI", cid, 6 + len(body)) + body

    def f32(*v):
        return struct.pack("<%df" % len(v), *v)

    def track(cid, keys):  # keys: (frame, values)
        body = struct.pack("<H8xI", 0, len(keys))
        for fr, vals in keys:
            body += struct.pack("<IH", fr, 0) + f32(*vals)
        return chunk(cid, body)

    def node(nid, name, inst, x):
        return chunk(0xB002, chunk(0xB030, struct.pack("<H", nid)),
                     chunk(0xB010, name + b"\0" + struct.pack("<HHH", 0x4000, 0, 0xFFFF)),
                     chunk(0xB011, inst + b"\0") if inst else b"",
                     chunk(0xB013, f32(0, 0, 0)),
                     track(0xB020, [(0, (x, 0, 0))]), track(0xB021, [(0, (0, 0, 0, 1))]),
                     track(0xB022, [(0, (1, 1, 1))]))
    # a 2x2 quad facing -y, stored at x = -3 (the primary node's pose)
    verts = [(-4, 0, -1), (-2, 0, -1), (-2, 0, 1), (-4, 0, 1)]
    mesh = chunk(0x4100, chunk(0x4110, struct.pack("<H", 4) + b"".join(f32(*v) for v in verts)),
                 chunk(0x4120, struct.pack("<H", 2) + struct.pack("<8H", 0, 2, 1, 0, 0, 3, 2, 0)),
                 chunk(0x4160, f32(1, 0, 0, 0, 1, 0, 0, 0, 1, -3, 0, 0)))
    mdata = chunk(0x3D3D, chunk(0x4000, b"Box\0", mesh),
                  chunk(0x4000, b"Cam\0", chunk(0x4700, f32(0, -20, 0, 0, 0, 0, 0, 50))),
                  chunk(0x4000, b"Lamp\0", chunk(0x4600, f32(0, -10, 0))))
    kf = chunk(0xB000, chunk(0xB008, struct.pack("<II", 0, 0)), node(0, b"Box", b"", -3),
               node(1, b"Box", b"b", 3))
    path = os.path.join(tmp, "inst.3ds")
    with open(path, "wb") as fh:
        fh.write(chunk(0x4D4D, mdata, kf))
    out = os.path.join(tmp, "inst_out")
    p = subprocess.run([R, "--set", "render_mode=RM_DIRECT_LIGHT", "--set", "res_x=64",
                        "--set", "res_y=32", "-o", out, path], capture_output=True, text=True)
    assert p.returncode == 0 and "warning" not in p.stderr, "instance scene renders: %r" % p.stderr
    w, h, rows = read_hdr(os.path.join(out, "frame_0000.hdr"))
    left = sum(max(px) > 0 for row in rows for px in row[:w // 2])
    right = sum(max(px) > 0 for row in rows for px in row[w // 2:])
    assert left > 20 and abs(left - right) <= 4, ("both placements are drawn: %d and %d lit pixels"
            % (left, right))


def test_photon_files(tmp):
    scene = os.path.join(ROOT, "scenes", "cornell_area", "cornell_area.3ds")
    fast = ["--set", "res_x=24", "--set", "res_y=24", "--set", "render_mode=RM_MONTE_CARLO_FAST",
            "--set", "max_photon_count=3000", "--set", "max_caustic_photon_count=2000"]
    ph = os.path.join(tmp, "ph")

    def run(*args):
        return subprocess.run([R] + list(args), capture_output=True, text=True)
    a = run(*(fast + ["--save-photons", ph, "-o", os.path.join(tmp, "pa"), scene]))
    b = run(*(fast + ["--load-photons", ph, "-o", os.path.join(tmp, "pb"), scene]))
    assert a.returncode == 0 and b.returncode == 0, "save and load: %s %s" % (a.stderr, b.stderr)
    assert (frame_pixels(os.path.join(tmp, "pa", "frame_0000.hdr")) ==
            frame_pixels(os.path.join(tmp, "pb", "frame_0000.hdr"))), (
            "a frame from loaded maps is bit-identical")
    c = run(*(fast + ["--save-photons", os.path.join(tmp, "ph2"), "--photons-only", "-o",
                      os.path.join(tmp, "pc"), scene]))
    assert (c.returncode == 0 and not os.listdir(os.path.join(tmp, "pc")) and
            os.path.exists(os.path.join(tmp, "ph2", "photons_0000.phm"))), (
            "--photons-only writes maps and no frame")
    d = run("--set", "render_mode=RM_MONTE_CARLO", "--load-photons", ph, "-o",
            os.path.join(tmp, "pd"), scene)
    assert d.returncode == 1 and "traced for render_mode RM_MONTE_CARLO_FAST" in d.stderr, (
            "maps of another mode are refused: %r" % d.stderr)
    data = open(os.path.join(ph, "photons_0000.phm"), "rb").read()
    for cut in (0, 10, 30, 1000, len(data) - 1):
        bad = os.path.join(tmp, "bad%d" % cut)
        os.makedirs(bad)
        with open(os.path.join(bad, "photons_0000.phm"), "wb") as fh:
            fh.write(data[:cut])
        e = run(*(fast + ["--load-photons", bad, "-o", os.path.join(tmp, "pe%d" % cut), scene]))
        # the opening line, then one error
        lines = [l for l in e.stderr.strip().splitlines() if not l.startswith("render: ")]
        assert e.returncode == 1 and len(lines) == 1 and "photons_0000.phm: byte" in lines[0], (
                "a truncated map file (%d bytes) is one error: %r" % (cut, e.stderr))


def chunk(cid, *parts):
    body = b"".join(parts)
    return struct.pack("<HI", cid, 6 + len(body)) + body


def box_room(segment_last):
    """a closed grey box [-1,1]^3 facing inwards with an omni light inside
    and a camera; nothing moves; keyframer segment 0..segment_last"""
    f32 = lambda *v: struct.pack("<%df" % len(v), *v)
    v = [(x, y, z) for z in (-1, 1) for y in (-1, 1) for x in (-1, 1)]
    quads = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    faces = b"".join(struct.pack("<8H", a, b, c, 0, a, c, d, 0) for a, b, c, d in quads)
    mat = chunk(0xAFFF, chunk(0xA000, b"Grey\0"),
                chunk(0xA020, chunk(0x0010, f32(0.6, 0.6, 0.6))))
    mesh = chunk(0x4100, chunk(0x4110, struct.pack("<H", 8) + b"".join(f32(*p) for p in v)),
                 chunk(0x4120, struct.pack("<H", 12) + faces,
                       chunk(0x4130, b"Grey\0" + struct.pack("<H", 12) +
                             struct.pack("<12H", *range(12)))))
    mdata = chunk(0x3D3D, mat, chunk(0x4000, b"Room\0", mesh),
                  chunk(0x4000, b"Cam\0", chunk(0x4700, f32(0, -0.9, 0.1, 0, 1, -0.2, 0, 25))),
                  chunk(0x4000, b"Lamp\0", chunk(0x4600, f32(0.3, 0.2, 0.6))))
    kf = chunk(0xB000, chunk(0xB008, struct.pack("<II", 0, segment_last)))
    return chunk(0x4D4D, mdata, kf)


def test_temporal_filtering(tmp):
    """A static scene's photon-map animation with per-frame maps
    (--no-leave-out) of each frame's own photons (animate_seed 1) flickers;
    a temporal filter over 5 frames cuts the flicker and keeps the mean,
    tracing each frame's maps once.  With the default animate_seed 0 the
    per-frame maps are traced from frame 0's numbers: the same maps, no
    flicker.  Left to itself the renderer sees that nothing moves and
    traces one set of maps for all frames: no flicker at all, and a frame
    rendered alone is the same bits as in the whole run."""
    path = os.path.join(tmp, "room.3ds")
    with open(path, "wb") as fh:
        fh.write(box_room(8))
    # pixel centres: the jitter of anti-aliasing would make frames differ too
    base = ["--set", "render_mode=RM_MONTE_CARLO_FAST", "--set", "res_x=16", "--set", "res_y=16",
            "--set", "max_photon_count=2000", "--set", "estimate_photon_count=60",
            "--set", "pixel_samples=1", "--no-leave-out"]

    made, logs = [], []

    def frames(extra, out):
        p = subprocess.run([R] + base + extra + ["-o", out, path], capture_output=True, text=True)
        assert p.returncode == 0, "room renders: %s" % p.stderr[-300:]
        made.append(sum(int(m) for m in re.findall(r"(\d+) frames' maps made", p.stderr)))
        logs.append(p.stderr)
        return [read_hdr(os.path.join(out, "frame_%04d.hdr" % f))[2] for f in range(9)]

    def flicker(seq):
        # mean over pixels of the standard deviation across frames 2..6
        tot = 0
        for y in range(16):
            for x in range(16):
                vals = [seq[f][y][x][0] for f in range(2, 7)]
                m = sum(vals) / len(vals)
                tot += math.sqrt(sum((v - m) ** 2 for v in vals) / len(vals))
        return tot / 256

    def mean(seq):
        return sum(seq[f][y][x][0] for f in range(2, 7) for y in range(16) for x in range(16)) / 1280
    ph = os.path.join(tmp, "room_ph")
    plain = frames(["--set", "animate_seed=1"], os.path.join(tmp, "room0"))
    coherent = frames([], os.path.join(tmp, "room0c"))
    assert flicker(coherent) == 0 and flicker(plain) > 0, (
        "frame 0's photons in every frame: %g, each frame's own: %g" % (flicker(coherent),
                                                                       flicker(plain)))
    filt = frames(["--set", "temporal_filter_type=TEMPORAL_FILTER_SIMPLE", "--set",
                   "temporal_filter_size=5", "--set", "temporal_filter_alpha=10",
                   "--save-photons", ph], os.path.join(tmp, "room1"))
    a, b = flicker(plain), flicker(filt)
    assert b < 0.6 * a, "the filter cuts the flicker: %g -> %g" % (a, b)
    assert abs(mean(filt) - mean(plain)) < 0.02 * mean(plain), ("and keeps the mean: %g vs %g" %
            (mean(plain), mean(filt)))
    # the opening line says whose photons each frame takes
    assert ("frame 0's numbers in every frame" in logs[1] and "each frame's own under "
            "TEMPORAL_FILTER_SIMPLE (5 frames)" in logs[2] and "in every frame" not in logs[0]), (
        [l for l in logs[0].splitlines() + logs[1].splitlines() + logs[2].splitlines()
         if l.startswith("render:")])
    assert sorted(os.listdir(ph)) == ["photons_%04d.phm" % f for f in range(9)] and made == [9, 9, 9], (
            "each frame's maps made once: %s, %s" % (made, sorted(os.listdir(ph))))
    # with the thesis' alpha 0.33 the window stops at noise; letting two
    # standard errors pass (temporal_filter_noise 2) keeps more of the gain
    thesis = frames(["--set", "temporal_filter_type=TEMPORAL_FILTER_SIMPLE", "--set",
                     "temporal_filter_size=5", "--load-photons", ph], os.path.join(tmp, "room2"))
    noise = frames(["--set", "temporal_filter_type=TEMPORAL_FILTER_SIMPLE", "--set",
                    "temporal_filter_size=5", "--set", "temporal_filter_noise=2",
                    "--load-photons", ph], os.path.join(tmp, "room3"))
    c, d = flicker(thesis), flicker(noise)
    assert d < 0.8 * c and d < 0.6 * a, (
            "noise-aware window: flicker %g (per-frame %g, thesis' test %g)" % (d, a, c))
    # leave-out: one set of maps serves every frame
    base.remove("--no-leave-out")
    ph2 = os.path.join(tmp, "room_ph2")
    p = subprocess.run([R] + base + ["--save-photons", ph2, "-o", os.path.join(tmp, "room4"),
                                     path], capture_output=True, text=True)
    left = [l for l in p.stderr.splitlines() if "left out: tracing this frame's photon maps" in l]
    same = [read_hdr(os.path.join(tmp, "room4", "frame_%04d.hdr" % f))[2] for f in range(9)]
    assert (p.returncode == 0 and len(left) == 8 and "1 frames' maps made" in p.stderr and
            sorted(os.listdir(ph2)) == ["photons_%04d.phm" % f for f in range(9)]), (
            "nothing moves: frame 0's maps serve all 9 frames (%d frames say so), every frame's "
            "file written" % len(left))
    # one map's mean against five maps' mean: within three of one map's
    # standard deviations, measured on the nine per-frame maps
    per = [sum(plain[f][y][x][0] for y in range(16) for x in range(16)) / 256 for f in range(9)]
    sd = math.sqrt(sum((v - sum(per) / 9) ** 2 for v in per) / 8)
    assert flicker(same) == 0 and abs(mean(same) - mean(plain)) < 3 * sd * math.sqrt(1.2), (
            "so no flicker at all, and the same mean: %g vs %g (one map's sd %g)" %
            (mean(same), mean(plain), sd))
    p = subprocess.run([R] + base + ["-f", "5:5", "-o", os.path.join(tmp, "room5"), path],
                       capture_output=True, text=True)
    assert (p.returncode == 0 and frame_pixels(os.path.join(tmp, "room5", "frame_0005.hdr")) ==
            frame_pixels(os.path.join(tmp, "room4", "frame_0005.hdr"))), (
            "frame 5 rendered alone is the same bits as in the whole run")


def test_convergence_tool(tmp):
    """tools/convergence runs every mode and its error is the renderer's own
    (--reference --stats), computed independently from the files."""
    scene = os.path.join(ROOT, "scenes", "cornell_area", "cornell_area.3ds")
    out = os.path.join(tmp, "conv")
    p = subprocess.run([sys.executable, os.path.join(ROOT, "tools", "convergence"), scene,
                        "--res", "12", "--ref-spp", "16", "--quick", "--out", out],
                       capture_output=True, text=True)
    assert p.returncode == 0, "tools/convergence runs: %s" % p.stderr[-300:]
    if p.returncode:
        return
    import csv
    rows = list(csv.DictReader(open(os.path.join(out, "convergence_cornell_area.csv"))))
    modes = {r["mode"] for r in rows}
    # every mode of ./r --list-modes; RM_MONTE_CARLO_FAST once per kernel;
    # both photon modes progressive too
    want = {m for m in list_modes(R) if m != "RM_MONTE_CARLO_FAST"} | {
        "RM_MONTE_CARLO_FAST " + k for k in ("simple", "cone", "gauss", "epanechnikov")} | {
        "RM_MONTE_CARLO_FAST progressive", "RM_MONTE_CARLO progressive"}
    assert modes == want, "every mode measured: %s" % sorted(modes)
    assert (all(float(r["seconds"]) >= float(r["photon_seconds"]) >= 0 and float(r["relmse"]) > 0
                for r in rows)), ("times and errors are sane")
    md = open(os.path.join(out, "convergence_cornell_area.md")).read()
    assert all("| %s |" % m in md for m in want), "the table has a row per mode"
    # its relMSE against the renderer's: one image, one reference
    sys.path.insert(0, os.path.join(ROOT, "tools"))
    import importlib.machinery
    import importlib.util
    loader = importlib.machinery.SourceFileLoader("conv", os.path.join(ROOT, "tools", "convergence"))
    conv = importlib.util.module_from_spec(importlib.util.spec_from_loader("conv", loader))
    loader.exec_module(conv)
    size = ["--set", "res_x=12", "--set", "res_y=12", "--set", "render_mode=RM_PATH_TRACING"]
    subprocess.run([R, "-o", os.path.join(tmp, "cref"), "--set", "path_samples=16"] + size +
                   [scene], check=True, capture_output=True)
    refp = os.path.join(tmp, "cref", "frame_0000.hdr")
    csvp = os.path.join(tmp, "c.csv")
    subprocess.run([R, "-o", os.path.join(tmp, "cimg"), "--set", "path_samples=2", "--seed", "7",
                    "--reference", refp, "--stats", csvp] + size + [scene], check=True,
                   capture_output=True)
    stats = list(csv.DictReader(open(csvp)))[-1]
    mine = conv.errors(conv.read_hdr(os.path.join(tmp, "cimg", "frame_0000.hdr"))[2],
                       conv.read_hdr(refp)[2], (0, 0, 1, 1))
    # the renderer measures before RGBE rounding (up to 2^-8 per channel)
    assert (abs(mine[1] - float(stats["relmse"])) <= 1e-2 * float(stats["relmse"]) and
            abs(mine[0] - float(stats["rmse"])) <= 1e-2 * float(stats["rmse"])), (
            "tools/convergence's errors equal the renderer's: %s vs %s" % (mine, stats))


def test_leave_out(tmp):
    """What the analysis leaves out could not change the image: with
    --no-leave-out the direct-light and path-traced frames are the same
    bits, only slower (the unused photon maps are built); caustic photons
    are traced for a scene with nothing specular and none is stored.
    --info says what was left out and why."""
    for name, mode in (("cornell_area", "RM_DIRECT_LIGHT"), ("cornell_area", "RM_PATH_TRACING"),
                       ("tf_move", "RM_MONTE_CARLO_FAST")):
        scene = os.path.join(ROOT, "scenes", name, name + ".3ds")
        outs, logs = [], []
        for extra in ([], ["--no-leave-out"]):
            out = os.path.join(tmp, "lo_%s_%s_%d" % (name, mode, len(extra)))
            p = subprocess.run([R, "-v", "-f", "0:0", "-o", out, "--set", "res_x=24", "--set",
                                "res_y=24", "--set", "render_mode=" + mode] +
                               (["--set", "path_samples=4"] if mode == "RM_PATH_TRACING" else [])
                               + extra + [scene], capture_output=True, text=True)
            assert p.returncode == 0, "%s %s %s renders: %s" % (name, mode, extra, p.stderr[-200:])
            outs.append(frame_pixels(os.path.join(out, "frame_0000.hdr")))
            logs.append(p.stderr)
        if mode != "RM_MONTE_CARLO_FAST":
            fl = [[l for l in g.splitlines() if l.startswith("frame 0:")][0] for g in logs]
            assert (outs[0] == outs[1] and "photon maps" not in fl[0] and "photon maps" in fl[1] and
                    "left out: global photon map" in logs[0]), (
                    "%s %s: the same bits without the maps it never reads" % (name, mode))
        else:
            m = re.search(r"(\d+) caustic photons; \d+ and (\d+) emitted", logs[1])
            assert outs[0] == outs[1] and m and m.group(1) == "0" and int(m.group(2)) > 0, (
                    "tf_move has nothing specular: caustic photons traced only with "
                    "--no-leave-out (%s), none stored, the same bits" % (m.groups() if m else None,))
    p = subprocess.run([R, "--info", "--set", "render_mode=RM_MONTE_CARLO_FAST",
                        os.path.join(ROOT, "scenes", "tf_move", "tf_move.3ds")],
                       capture_output=True, text=True)
    left = {x["what"]: x["why"] for x in json.loads(p.stdout)["left_out"]}
    assert ("caustic photon map" in left and "kd-tree rebuilds" not in left and
            "photon-map tracing" not in left and "point-light shadow rays" in left), (
            "--info on tf_move lists what it leaves out (the world BVH8, accel bvh, is "
            "rebuilt in every frame where something moved: no rebuild left out): %s"
            % sorted(left))
    # the kd-trees are built once in object space: their rebuilds are left out
    p = subprocess.run([R, "--info", "--set", "render_mode=RM_MONTE_CARLO_FAST", "--set",
                        "accel=kdtree", os.path.join(ROOT, "scenes", "tf_move", "tf_move.3ds")],
                       capture_output=True, text=True)
    left = {x["what"]: x["why"] for x in json.loads(p.stdout)["left_out"]}
    assert "kd-tree rebuilds" in left, "accel kdtree on tf_move: %s" % sorted(left)
    # a camera-only animation lit by the default light at the camera: the
    # light moves with it; the point light is there
    a3 = realfiles.path("3DS/CameraRollAnim.3ds")
    p = subprocess.run([R, "--info", "--set", "render_mode=RM_MONTE_CARLO_FAST", a3],
                       capture_output=True, text=True)
    left = {x["what"]: x["why"] for x in json.loads(p.stdout)["left_out"]}
    assert "point-light shadow rays" not in left, ("the default light's shadow rays are kept: %s"
            % sorted(left))
    p = subprocess.run([R, "--info", "--no-leave-out", a3], capture_output=True, text=True)
    assert json.loads(p.stdout)["left_out"] == [], "--no-leave-out leaves nothing out"
    # a textured material that no face uses is not decoded: its file is
    # corrupt, so decoding it would warn
    sys.path.insert(0, os.path.join(ROOT, "tools"))
    import mk3ds
    sc, tde, _ = mk3ds.cornell(False)
    sc.name = "lo_tex"
    sc.add(mk3ds.Material("Poster", mk3ds.WHITE, texture="poster.png"))
    d = os.path.join(tmp, "lo_tex")
    os.makedirs(d)
    sc.write(os.path.join(d, "lo_tex.3ds"))
    with open(os.path.join(d, "lo_tex.3de"), "w") as f:
        f.write(tde.replace("cornell", "lo_tex"))
    with open(os.path.join(d, "poster.png"), "wb") as f:
        f.write(b"\x89PNG\r\n\x1a\n not a png")
    outs, logs = [], []
    for extra in ([], ["--no-leave-out"]):
        out = os.path.join(tmp, "lo_tex_%d" % len(extra))
        p = subprocess.run([R, "-v", "-o", out, "--set", "res_x=16", "--set", "res_y=16", "--set",
                            "render_mode=RM_DIRECT_LIGHT"] + extra + [os.path.join(d, "lo_tex.3ds")],
                           capture_output=True, text=True)
        outs.append(frame_pixels(os.path.join(out, "frame_0000.hdr")) if not p.returncode
                    else None)
        logs.append(p.stderr)
    assert (outs[0] is not None and outs[0] == outs[1] and "Poster" not in logs[0] and
            "Poster" in logs[1] and "left out: texture decoding" in logs[0]), (
            "an unused texture is decoded only with --no-leave-out, the same bits: %s" %
            [l for g in logs for l in g.splitlines() if "Poster" in l or "texture" in l])



# ---- next events through planar mirrors (pt_mirror_nee) ---------------------

def mirror_box(tmp, kind, res):
    """tools/mitsuba_bench.py's Cornell box of that kind ("mirror": the
    planar mirror quad, kr 1) at res x res, path-traced"""
    import mitsuba_bench
    sc, tde, cfg = mitsuba_bench.box_scene(kind)
    return mitsuba_bench.write_box(sc, tde, cfg, os.path.join(tmp, kind), res)


def render_pt(tmp, scene, nee, spp, seed, extra=()):
    """the frame's rows (read_hdr) of one RM_PATH_TRACING render"""
    out = os.path.join(tmp, "pt_%s_%d_%d_%d" % (os.path.basename(scene), nee, spp, seed))
    args = [R, "-q", "--threads", "2", "--seed", str(seed), "-o", out, "--set",
            "render_mode=RM_PATH_TRACING", "--set", "path_samples=%d" % spp, "--set",
            "pt_mirror_nee=%d" % nee]
    subprocess.run(args + sum([["--set", x] for x in extra], []) + [scene], check=True,
                   capture_output=True)
    return read_hdr(os.path.join(out, "frame_0000.hdr"))[2]


def region_means(rows, n=4):
    """the channel-averaged means of an n x n grid of blocks, then the whole image's"""
    h, w = len(rows), len(rows[0])
    out = [sum(sum(rows[y][x]) / 3 for y in range(i * h // n, (i + 1) * h // n)
               for x in range(j * w // n, (j + 1) * w // n)) / ((h // n) * (w // n))
           for i in range(n) for j in range(n)]
    return out + [sum(out) / len(out)]


def mean_and_se(runs):
    """per entry of the runs' lists (region_means of independent renders):
    the mean and its standard error"""
    k = len(runs)
    mean = [sum(r[i] for r in runs) / k for i in range(len(runs[0]))]
    se = [math.sqrt(sum((r[i] - mean[i]) ** 2 for r in runs) / (k - 1) / k)
          for i in range(len(mean))]
    return mean, se


def z_scores(a, b):
    """b's means less a's, in standard errors of the difference"""
    return [(b[0][i] - a[0][i]) / math.hypot(a[1][i], b[1][i]) for i in range(len(a[0]))]


def test_mirror_nee_converges_to_the_same_image(tmp):
    """The mirror box with pt_mirror_nee 1 and 0 (the caustic by the light's
    image in the mirror, or by lucky bounces) converges to the same image:
    twelve renders of each, other seeds, agree in the mean of every block of
    a 4 x 4 grid and of the whole within 4.5 standard errors of the
    difference (counting the caustic twice is 28 of them).  Both without
    splitting (pt_split 1), so that the spreads compare the option alone,
    not also the branches the pilot chooses for each."""
    scene = mirror_box(tmp, "mirror", 32)
    stats = [mean_and_se([region_means(render_pt(tmp, scene, nee, 128, 100 + k,
                                                 ("pt_split=1",)))
                          for k in range(12)]) for nee in (0, 1)]
    z = z_scores(stats[0], stats[1])
    assert max(abs(v) for v in z) < 4.5, (
        "pt_mirror_nee 1 and 0 agree: differences in standard errors %s (means %s vs %s)" %
        (["%.2f" % v for v in z], ["%.4f" % v for v in stats[1][0]],
         ["%.4f" % v for v in stats[0][0]]))
    assert stats[1][1][-1] < 0.7 * stats[0][1][-1], (
        "the image's mean is less noisy with the option: %g vs %g" % (stats[1][1][-1],
                                                                      stats[0][1][-1]))


def test_mirror_nee_lowers_the_error(tmp):
    """The reason for it: relMSE (render_compare's, (x - ref)^2 / (ref^2 +
    0.01)) of 64-path renders of the mirror box against a 1024-path
    reference is below a third with the option (0.11-0.13 of it measured at
    32 x 32, 0.11 at 128 x 128: doc/pathtracing.md), both without splitting
    (pt_split 1: the pilot chooses more branches for the fireflies of
    pt_mirror_nee 0, which would be measured too)."""
    scene = mirror_box(tmp, "mirror", 32)
    ref = render_pt(tmp, scene, 1, 1024, 1001, ("pt_split=1",))

    def relmse(rows):
        vals = [(a - b) ** 2 / (b * b + 0.01) for ra, rb in zip(rows, ref)
                for pa, pb in zip(ra, rb) for a, b in zip(pa, pb)]
        return sum(vals) / len(vals)
    for seed in (7, 8):
        off, on = (relmse(render_pt(tmp, scene, nee, 64, seed, ("pt_split=1",)))
                   for nee in (0, 1))
        assert on < off / 3, "seed %d: relMSE %g with pt_mirror_nee 1, %g with 0" % (seed, on,
                                                                                     off)


def test_mirror_nee_leaves_other_scenes_alone(tmp):
    """Without a planar mirror the option changes no bit (its numbers have
    dimensions of their own and nothing is drawn): the diffuse and glass
    boxes and the animated demo scene; with the mirror box it does."""
    import harness
    anim = os.path.join(ROOT, "scenes", "anim", "anim.3ds")
    for scene, same in ((mirror_box(tmp, "diffuse", 24), True),
                        (mirror_box(tmp, "glass", 24), True), (anim, True),
                        (mirror_box(tmp, "mirror", 24), False)):
        px = []
        for nee in (0, 1):
            out = os.path.join(tmp, "bits_%s_%d" % (os.path.basename(scene), nee))
            subprocess.run([R, "-q", "--seed", "4", "-o", out, "-f", "0", "--set", "res_x=24",
                            "--set", "res_y=24", "--set", "render_mode=RM_PATH_TRACING",
                            "--set", "path_samples=8", "--set", "pt_mirror_nee=%d" % nee,
                            scene], check=True, capture_output=True)
            px.append(harness.frame_pixels(os.path.join(out, "frame_0000.hdr")))
        assert (px[0] == px[1]) == same, "%s: pt_mirror_nee 0 and 1 %s" % (
            scene, "give the same bits" if same else "differ")


def test_spot_light_through_a_mirror(tmp):
    """A spot light aimed at a vertical mirror (placed by its keyframer node,
    so its plane comes through the node's matrix) lights the floor only
    through it: black with pt_mirror_nee 0 (a path cannot hit a point), and
    with 1 the floor under the camera as a second light at the spot's image
    does, times kr: L = kd/pi kr I cos / r^2, within 1 % (0.02 % measured:
    the floor's own light that the mirror returns is below that)."""
    import mk3ds
    d = os.path.join(tmp, "spotm")
    os.makedirs(d)
    sc = mk3ds.Scene("spotm")
    sc.add(mk3ds.Material("Floor", (1, 1, 1)), mk3ds.Material("Mirror", (0, 0, 0)))
    sc.add(mk3ds.quad_mesh("Floor", 30, 30, "Floor", (0, 0, 0), "+z"),
           mk3ds.quad_mesh("Mirror", 8, 8, "Mirror", (5, 0, 3), "-x"))
    # aimed at (5, 0, 3): the image (10, 0, 6) sends the beam's axis to the origin
    sc.add(mk3ds.Spot("Spot", [(0, (0, 0, 6))], [(0, (5, 0, 3))], 20, 30))
    sc.add(mk3ds.Camera("Cam", [(0, (0, -0.5, 20))], [(0, (0, 0, 0))], lens=50))
    path = os.path.join(d, "spotm.3ds")
    sc.write(path)
    with open(os.path.join(d, "spotm.3de"), "w") as f:
        f.write("mat Floor\nkd 0.2 0.2 0.2\nmat Mirror\nkd 0 0 0\nkr 0.9 0.9 0.9\n")
    size = ["res_x=33", "res_y=33"]
    dark = render_pt(tmp, path, 0, 16, 3, size)
    assert max(max(p) for row in dark for p in row) == 0, "pt_mirror_nee 0: a black image"
    lit = render_pt(tmp, path, 1, 64, 3, size)
    centre = [lit[y][x][0] for y in (15, 16, 17) for x in (15, 16, 17)]
    got = sum(centre) / len(centre)
    r2 = 10 * 10 + 6 * 6
    want = 0.2 / math.pi * 0.9 * 1000 / (4 * math.pi) * (6 / math.sqrt(r2)) / r2
    assert abs(got - want) < 0.01 * want, "the floor under the camera: %g, want %g" % (got, want)
    corner = [lit[y][x][0] for y in range(4) for x in range(4)]
    assert max(corner) < 0.05 * want, "outside the beam the floor stays dark: %s" % corner

if __name__ == "__main__":
    import harness
    sys.exit(harness.main(__file__))


# ---- paths split at their first rough vertex (pt_split) ---------------------

def test_split_converges_to_the_same_image(tmp):
    """The glass box (the sphere's caustic, the walls' indirect light) with
    paths split 4 ways at their first diffuse point and not split at all
    converges to the same image: twelve renders of each at 128 branches per
    pixel (32 paths of 4, 128 of 1), other seeds, agree in the mean of every
    block of a 4 x 4 grid and of the whole within 4.5 standard errors of the
    difference (branches that kept the whole weight would be far brighter)."""
    scene = mirror_box(tmp, "glass", 32)
    stats = [mean_and_se([region_means(render_pt(tmp, scene, 1, spp, 100 + k,
                                                 ("pt_split=%d" % split,)))
                          for k in range(12)]) for split, spp in ((1, 128), (4, 32))]
    z = z_scores(stats[0], stats[1])
    assert max(abs(v) for v in z) < 4.5, (
        "pt_split 4 and 1 agree: differences in standard errors %s (means %s vs %s)" %
        (["%.2f" % v for v in z], ["%.4f" % v for v in stats[1][0]],
         ["%.4f" % v for v in stats[0][0]]))


def test_split_the_same_for_every_seed(tmp):
    """pt_split 0's pilot draws the default seed's numbers (animate_seed 0):
    every --seed then splits its paths alike and the seeds' renders differ
    in their noise alone, so their error is one figure.  With the pilot on
    --seed's numbers (animate_seed 1, the build before) the diffuse box at
    64 x 64, 16 paths split 2 ways under seed 7919 and 3 under seed 31676,
    whose error was then 0.7 of the others'."""
    box = mirror_box(tmp, "diffuse", 64)
    said = {}
    for animate in (0, 1):
        for seed in (1, 7919, 31676, 39595):
            out = os.path.join(tmp, "seedsplit_%d_%d" % (animate, seed))
            p = subprocess.run([R, "--threads", "2", "--seed", str(seed), "-o", out, "--set",
                                "path_samples=16", "--set", "animate_seed=%d" % animate, box],
                               capture_output=True, text=True)
            assert p.returncode == 0, p.stderr[-2000:]
            m = re.search(r"each path split (\d+) ways", p.stderr)
            said[animate, seed] = int(m.group(1)) if m else 1
    assert len({said[0, s] for s in (1, 7919, 31676, 39595)}) == 1, said
    assert len({said[1, s] for s in (1, 7919, 31676, 39595)}) > 1, (
        "animate_seed 1: the pilot draws each seed's own numbers %s" % said)


def test_split_is_chosen_by_the_scene(tmp):
    """pt_split 0 (the default) splits where it pays: the Cornell box's
    indirect light varies far more than its camera rays' part (the pilot
    chose 2 there), test1.3ds' sky-lit objects vary in the camera rays'
    part (edges, the direct light) and are not split; the frame's line
    says so.  pt_split 1 never splits."""
    box = mirror_box(tmp, "diffuse", 64)
    real = os.path.join(ROOT, "scenes", "assimp", "3DS", "test1.3ds")
    said = {}
    for name, scene, split in (("box", box, 0), ("real", real, 0), ("box1", box, 1)):
        out = os.path.join(tmp, "split_" + name)
        p = subprocess.run([R, "--threads", "2", "-o", out, "--set", "res_x=64", "--set",
                            "res_y=48", "--set", "render_mode=RM_PATH_TRACING", "--set",
                            "path_samples=16", "--set", "pt_split=%d" % split, scene],
                           capture_output=True, text=True)
        assert p.returncode == 0, p.stderr[-2000:]
        m = re.search(r"each path split (\d+) ways", p.stderr)
        said[name] = int(m.group(1)) if m else 1
    assert said["box"] >= 2, "the Cornell box's paths are split: %s" % said
    assert said["real"] == 1, "test1.3ds' paths are not: %s" % said
    assert said["box1"] == 1, "pt_split 1 splits nothing: %s" % said
