#!/usr/bin/env python3
"""Long work (issue 22, items 2, 3, 7 and 8's preview): SIGTERM inside
long work, photon maps that memory cannot hold, the ray tree's bound, the
white-level meter's cost, previews wider than OpenGL's viewport.

    python3 -m pytest tests/cli/test_longwork.py [--r ./r] [-k NAME]   (tests/cli/conftest.py)

SIGTERM, sent 0.5 s into a render that would take minutes (ten million
photons; one pixel of a thesis ray tree of recursion 1000 with 100000
shadow rays at every point; a pixel of a million samples; a path-traced
frame of 2^31 - 1 paths), ends it within 2 s with the driver's
interrupted status (143) and no frame.  Under an address-space limit of
1 GB (RLIMIT_AS) a photon map of 10^8 or 2^31 - 1 photons fails at once
with "out of memory tracing photons" (release build only: AddressSanitizer
cannot run under such a limit), and a count that fits renders.  The thesis profile's ray tree of a box
where every material has kr and kt ends in seconds at recursion 1000,
says it was cut, and its image is the converged one (a tree pruned by
weight alone, 1e-6, within what RGBE keeps).  The meter costs what 16
shadow rays a point cost, its rays are counted (a 2x2 frame at 100000
shadow rays and a one-row part report rays/s like a whole frame's), and
R_WHITE is one value in every part.  Previews of 32768 and 65536 pixels
across are drawn in tiles: their geometry sits where a 4096-pixel
preview's does; a texture past OpenGL's size (Mesa 22's 16384) is
refused naming both.  Scenes: the bundled Cornell boxes with .3de files
made here, and one textured quad by tools/mk3ds.py.
"""
import os
import re
import resource
import signal
import subprocess
import struct
import sys
import threading
import time
import zlib

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
R = None  # the binary under test: conftest.py binds it (pytest --r PATH, default ./r)
ASAN = False  # conftest.py: the binary is an AddressSanitizer build
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "tools"))
import mk3ds  # noqa: E402
import test_faults  # noqa: E402
from harness import frame_metadata  # noqa: E402
from test_preview import read_png  # noqa: E402
from test_render import read_hdr  # noqa: E402

SCENES = os.path.join(ROOT, "scenes")
CORNELL = os.path.join(SCENES, "cornell", "cornell.3ds")
AREA = os.path.join(SCENES, "cornell_area", "cornell_area.3ds")
DL = ["--set", "render_mode=RM_DIRECT_LIGHT"]
GiB = 1 << 30


def res(w, h=None):
    return ["--set", "res_x=%d" % w, "--set", "res_y=%d" % (h or w)]


def sets(*kv):
    out = []
    for a in kv:
        out += ["--set", a]
    return out


def run(args, timeout=120, **kw):
    """test_faults.py's run() on this module's binary: a run past the
    timeout is a failed one (status -9), not a hang"""
    test_faults.R = R
    return test_faults.run(args, timeout=timeout, **kw)


def run_timed(args, timeout=120, **kw):
    """(process, seconds)"""
    test_faults.R = R
    return test_faults.run_timed(args, timeout=timeout, **kw)


def terminated(args, after=0.5, within=2.0, started="render:"):
    """./r args, sent SIGTERM `after` seconds past the line that starts
    with `started` (the run's opening line: the signal handler is in
    place); (status, seconds from the signal to the end, stderr).  A run
    still going `within` s after the signal is killed: status -9."""
    env = dict(os.environ)
    env.setdefault("ASAN_OPTIONS", "detect_leaks=1")
    p = subprocess.Popen([R] + args, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, env=env)
    err, seen = [], threading.Event()

    def read():
        for line in iter(p.stderr.readline, b""):
            err.append(line.decode(errors="replace"))
            if line.decode(errors="replace").startswith(started):
                seen.set()
        seen.set()

    reader = threading.Thread(target=read)
    reader.start()
    seen.wait(60)
    time.sleep(after)
    t0 = time.time()
    p.send_signal(signal.SIGTERM)
    try:
        rc = p.wait(timeout=within)
    except subprocess.TimeoutExpired:
        p.kill()
        p.wait()
        rc = -9
    t = time.time() - t0
    reader.join()
    return rc, t, "".join(err)


def files(d):
    return sorted(f for f in os.listdir(d)) if os.path.isdir(d) else []


def every_material(tmp, name, scene, kr, kt):
    """scene's .3ds beside a .3de that gives each of its materials kr and
    kt (energy conservation then scales kd into what is left)"""
    d = os.path.join(tmp, name)
    os.makedirs(d, exist_ok=True)
    src = os.path.splitext(scene)[0]
    out = os.path.join(d, name + ".3ds")
    with open(scene, "rb") as a, open(out, "wb") as b:
        b.write(a.read())
    lines = []
    for line in open(src + ".3de"):
        if line.startswith("kr ") or line.startswith("kt "):
            continue
        lines.append(line.rstrip("\n"))
        if line.startswith("mat "):
            lines += ["kr %g %g %g" % (kr, kr, kr), "kt %g %g %g" % (kt, kt, kt)]
    open(os.path.join(d, name + ".3de"), "w").write("\n".join(lines) + "\n")
    open(os.path.join(d, name + ".cfg"), "w").write(open(src + ".cfg").read())
    return out


# ---- SIGTERM inside long work ---------------------------------------------------------

def check_terminated(what, args, out):
    rc, t, err = terminated(args + ["-o", out])
    assert rc == 143 and "interrupted (SIGTERM)" in err and t < 2.0, (
            "%s: SIGTERM 0.5 s in ends the run within 2 s with status 143: status %d after "
            "%.1f s, %r" % (what, rc, t, err[-300:]))
    assert not [f for f in files(out) if f.endswith(".hdr")], (
            "%s: no frame is written: %s" % (what, files(out)))


def test_sigterm_photon_tracing(tmp):
    # ten million photons: about half a minute of tracing (fill() did not
    # look at the signal)
    check_terminated("photon tracing", res(8) + sets(
        "render_mode=RM_MONTE_CARLO_FAST", "max_photon_count=10000000") + [CORNELL],
        os.path.join(tmp, "pm"))


def test_sigterm_ray_tree(tmp):
    # one pixel: a thesis ray tree of recursion 1000 (its 16384 rays) with
    # 100000 shadow rays to the area light at every point: hours, which
    # the workers' poll between rows never interrupted
    scene = every_material(tmp, "tree", AREA, 0.4, 0.4)
    check_terminated("a thesis ray tree", res(1) + sets(
        "profile=thesis", "recursion=1000", "shadow_ray_samples=100000") + [scene],
        os.path.join(tmp, "tree_out"))


def test_sigterm_giant_pixel(tmp):
    # one pixel of a million samples of 64 shadow rays each (half a
    # minute; the workers looked at the signal between rows)
    check_terminated("a pixel of 10^6 samples", DL + res(1) + sets(
        "pixel_samples=1000000", "shadow_ray_samples=64") + [AREA],
        os.path.join(tmp, "px"))
    # a path-traced frame of 2^31 - 1 paths per pixel (passes of one path
    # each: this one the signal always stopped)
    check_terminated("2^31 - 1 paths", res(4) + sets(
        "render_mode=RM_PATH_TRACING", "path_samples=2147483647") + [AREA],
        os.path.join(tmp, "pt"))


# ---- photon maps that memory cannot hold --------------------------------------------

def limit_as():
    resource.setrlimit(resource.RLIMIT_AS, (GiB, GiB))


def test_photon_memory(tmp):
    if ASAN:
        pytest.skip("AddressSanitizer cannot run under an address-space limit (RLIMIT_AS): "
                    "release build only")
    fast = sets("render_mode=RM_MONTE_CARLO_FAST") + res(8)
    for count in (100000000, 2147483647):
        out = os.path.join(tmp, "oom%d" % count)
        p, t = run_timed(fast + sets("max_photon_count=%d" % count) + ["-o", out, CORNELL],
                         timeout=60, preexec_fn=limit_as)
        want = ("error: out of memory tracing photons: frame 0's global photon map holds 0 of "
                "its %d photons (max_photon_count" % count)
        assert p.returncode == 1 and want in p.stderr and t < 10, (
                "%d photons under a 1 GB address space: the map fails at once (the old "
                "renderer traced for ever): status %d after %.1f s, %r"
                % (count, p.returncode, t, p.stderr[-400:]))
        assert not [f for f in files(out) if f.endswith(".hdr")], files(out)
    # 2^31 - 1 photons need some 200 GB: said before tracing
    phys = os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    if phys < 150e9:
        assert "more than this machine's" in p.stderr, (
                "the maps' memory against the machine's: %r" % p.stderr[-400:])
    # a count that fits renders under the same limit
    out = os.path.join(tmp, "fits")
    p = run(fast + sets("max_photon_count=200000") + ["-o", out, CORNELL], timeout=120,
            preexec_fn=limit_as)
    assert p.returncode == 0 and os.path.exists(os.path.join(out, "frame_0000.hdr")), (
            "200000 photons fit in 1 GB: %r" % p.stderr[-300:])


# ---- the ray tree's bound ---------------------------------------------------------------

def test_thesis_ray_tree_bounded(tmp):
    # every material kr 0.5 kt 0.5 (kd 0 once energy is conserved), the
    # thesis' recursion by depth alone: the tree grew by 1.28 a level
    # (recursion 40 took 9 s at 16x16, 1000 never ended)
    n = 16
    scene = every_material(tmp, "stiff", CORNELL, 0.5, 0.5)
    # (the profile sets the thesis' RM_MONTE_CARLO_FAST: the scene's own
    # RM_DIRECT_LIGHT after it, whose ray tree is all there is)
    p, t = run_timed(res(n) + sets("profile=thesis", "render_mode=RM_DIRECT_LIGHT", "recursion=1000") +
                     ["-o", os.path.join(tmp, "stiff_out"), scene], timeout=120)
    assert p.returncode == 0 and t < 30 and "ray trees of more than 16384 rays" in p.stderr, (
            "kr 0.5 kt 0.5 everywhere, recursion 1000, profile thesis, %dx%d: ends (%.1f s) "
            "and says the trees were cut: %r" % (n, n, t, p.stderr[-300:]))
    # kr 0.4 kt 0.4 (kd 0.2 left): the bounded tree's image is the
    # converged thesis image: the tree pruned by weight alone at 1e-6 (no
    # bound reached) within RGBE's precision; recursion 12 (never cut)
    # still lacks its tail
    scene = every_material(tmp, "lit", CORNELL, 0.4, 0.4)
    imgs = {}
    for name, extra in (("bounded", ["recursion=1000"]),
                        ("weight", ["recursion=1000", "ray_weight_cutoff=1e-6"]),
                        ("r12", ["recursion=12"])):
        out = os.path.join(tmp, "lit_" + name)
        p = run(res(n) + sets("profile=thesis", "render_mode=RM_DIRECT_LIGHT", *extra) +
                ["-o", out, scene], timeout=120)
        assert p.returncode == 0, p.stderr[-300:]
        assert ("ray trees of more than" in p.stderr) == (name == "bounded"), (
                "%s: %r" % (name, p.stderr[-300:]))
        imgs[name] = [c for row in read_hdr(os.path.join(out, "frame_0000.hdr"))[2]
                      for px in row for c in px]
    top = max(imgs["weight"])

    def diff(a, b):
        return max(abs(x - y) for x, y in zip(imgs[a], imgs[b])) / top
    assert diff("bounded", "weight") < 2e-4 < diff("r12", "weight"), (
            "bounded vs pruned by weight %.2g, recursion 12 vs pruned %.2g (of the brightest)"
            % (diff("bounded", "weight"), diff("r12", "weight")))


# ---- the meter --------------------------------------------------------------------------

FRAME = re.compile(r"^frame \d+: ([0-9.]+) s, (\d+) rays, (\d+) rays/s", re.M)


def rate(err):
    m = FRAME.search(err)
    assert m, err[-300:]
    return float(m.group(3))


def test_meter_bounded_and_counted(tmp):
    base = DL + sets("pixel_samples=1")
    # a whole frame's rays/s, the yardstick
    whole = os.path.join(tmp, "whole")
    p = run(base + res(64) + ["-o", whole, AREA])
    assert p.returncode == 0, p.stderr[-300:]
    yard = rate(p.stderr)
    # 2x2 at 100000 shadow rays: the meter's 48 x 48 points paid them all
    # (27 s, reported as 38215 rays/s)
    p, t = run_timed(base + res(2) + sets("shadow_ray_samples=100000") +
                     ["-o", os.path.join(tmp, "tiny"), AREA])
    assert p.returncode == 0 and t < 15 and yard / 4 < rate(p.stderr) < yard * 4, (
            "2x2 at 100000 shadow rays: %.1f s, %.0f rays/s against a frame's %.0f: %r"
            % (t, rate(p.stderr), yard, p.stderr[-300:]))
    # a one-row part pays the meter too, and counts it
    parts = os.path.join(tmp, "parts")
    whites = []
    for rows in ("0:0", "1:63"):
        p = run(base + res(64) + ["--rows", rows, "-o", parts, AREA])
        assert p.returncode == 0, p.stderr[-300:]
        if rows == "0:0":
            assert yard / 4 < rate(p.stderr) < yard * 4, (
                    "one row of 64: %.0f rays/s against the frame's %.0f"
                    % (rate(p.stderr), yard))
    for f in files(parts):
        whites.append(frame_metadata(os.path.join(parts, f))["R_WHITE"])
    whites.append(frame_metadata(os.path.join(whole, "frame_0000.hdr"))["R_WHITE"])
    assert len(whites) == 3 and len(set(whites)) == 1, (
            "R_WHITE is one value in every part and the whole frame: %s" % whites)
    # above 16 shadow rays the meter takes 16: the reading is shadow_ray_samples 16's
    # to the bit, within 1 % of 10's (the default, whose bits it keeps)
    w = {100000: float(frame_metadata(os.path.join(tmp, "tiny", "frame_0000.hdr"))["R_WHITE"])}
    for s in (10, 16):
        out = os.path.join(tmp, "w%d" % s)
        assert run(base + res(2) + sets("shadow_ray_samples=%d" % s) +
                   ["-o", out, AREA]).returncode == 0
        w[s] = float(frame_metadata(os.path.join(out, "frame_0000.hdr"))["R_WHITE"])
    assert w[100000] == w[16] and abs(w[10] / w[16] - 1) < 0.01, (
            "R_WHITE at 10, 16, 100000 shadow rays: %s" % w)


# ---- previews wider than OpenGL's viewport ------------------------------------------

def column_profile(path, bins):
    w, h, rows = read_png(path)
    s, n = [0.0] * bins, [0] * bins
    for row in rows:
        for x, px in enumerate(row):
            b = x * bins // w
            s[b] += sum(px)
            n[b] += 3
    return [a / c for a, c in zip(s, n)]


def test_wide_preview(tmp):
    # Mesa draws at most 16384 x 16384: a 32768-pixel frame had its
    # geometry at half the scale, a 65536-pixel one none, exit 0.  In
    # tiles each gets the geometry of a 4096 x 1 preview (same aspect),
    # 64 columns' means within 3 of 255
    ref_out = os.path.join(tmp, "p4096")
    p = run(["-p", "-f", "0:0"] + res(4096, 1) + ["-o", ref_out, CORNELL])
    assert p.returncode == 0, p.stderr[-300:]
    ref = column_profile(os.path.join(ref_out, "preview", "frame_0000.png"), 64)
    for w in (32768, 65536):
        out = os.path.join(tmp, "p%d" % w)
        p = run(["-p", "-f", "0:0"] + res(w, w // 4096) + ["-o", out, CORNELL])
        assert p.returncode == 0, p.stderr[-300:]
        got = column_profile(os.path.join(out, "preview", "frame_0000.png"), 64)
        worst = max(abs(a - b) for a, b in zip(got, ref))
        assert worst < 3, (
                "%dx%d: the geometry where the 4096 x 1 preview has it: columns off by %.1f"
                % (w, w // 4096, worst))


def write_png(path, w, h):
    """an 8-bit RGB PNG of one colour"""
    def part(tag, data):
        return (struct.pack(">I", len(data)) + tag + data +
                struct.pack(">I", zlib.crc32(tag + data) & 0xFFFFFFFF))
    raw = b"".join(b"\0" + bytes([200, 100, 50]) * w for _ in range(h))
    with open(path, "wb") as f:
        f.write(b"\x89PNG\r\n\x1a\n" +
                part(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0)) +
                part(b"IDAT", zlib.compress(raw)) + part(b"IEND", b""))


def test_preview_texture_limit(tmp):
    # a texture wider than OpenGL takes (Mesa 22: 16384): named with the
    # limit (it was "OpenGL refused the scene's textures"), status 1, no
    # preview
    write_png(os.path.join(tmp, "wide.png"), 16385, 2)
    sc = mk3ds.Scene("x", 0, 0)
    sc.add(mk3ds.Material("Tex", mk3ds.WHITE, texture="wide.png"))
    sc.add(mk3ds.quad_mesh("Floor", 10, 10, "Tex", (0, 0, 0), "+z"))
    sc.add(mk3ds.Omni("Omni", [(0, (0, 0, 5))], (1, 1, 1), 1.0))
    sc.add(mk3ds.Camera("Cam", [(0, (0, -10, 6))], [(0, (0, 0, 0))], lens=35))
    scene = os.path.join(tmp, "tex.3ds")
    sc.write(scene)
    out = os.path.join(tmp, "tex_out")
    p = run(["-p"] + res(16) + ["-o", out, scene])
    assert (p.returncode == 1 and "material 'Tex': its texture wide.png is 16385x2, OpenGL here "
            "takes textures up to 16384x16384" in p.stderr and not files(out)), (
            "a texture past OpenGL's limit: %r" % p.stderr[-300:])
