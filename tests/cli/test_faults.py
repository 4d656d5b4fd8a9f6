#!/usr/bin/env python3
"""Hostile input and faults (issue 15): each case the issue found, through
the command line.

    python3 -m pytest tests/cli/test_faults.py [--r ./r] [-k NAME]   (tests/cli/conftest.py)

--join refuses a frame whose parts miss rows (the last rows too) and keeps
its parts, so that --rows --resume renders them; frame ranges at the int
limits (a segment ending at INT_MAX, one of INT_MIN..INT_MAX, one of two
billion frames) end, in a render, -p, --info and --photon-frames; -o ""
is refused; negative frames render in every mode and are named
frame_-0001; 100k keys in reverse order load at once; the ray tree of a
kr + kt glass stays bounded at recursion 1000; per-pixel warnings stop
after 50 with one closing count; absurd emission is refused (.3de) or
clamped (.3ds); a directory, a FIFO or a NUL byte get the right message;
k-nearest searches of 2^31-1 photons; --join part names of frames beyond
an int are skipped, never renamed; -t goes on past a damaged frame;
photon files of another frame or with damaged powers are refused; an -o
path longer than a path may be, a file size limit (SIGXFSZ), a folder
that takes no files; names with control bytes are escaped on stderr; the
stray-bytes warning comes once.  Scenes are made with tools/mk3ds.py.
The ASan build leaves out nothing: every case is quick.
"""
import json
import os
import resource
import struct
import subprocess
import sys
import time

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
R = None  # the binary under test: conftest.py binds it (pytest --r PATH, default ./r)
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "tools"))
from harness import frame_pixels  # noqa: E402
import mk3ds  # noqa: E402

CORNELL = os.path.join(ROOT, "scenes", "cornell", "cornell.3ds")
INT_MIN, INT_MAX = -2 ** 31, 2 ** 31 - 1
DL = ["--set", "render_mode=RM_DIRECT_LIGHT"]
FAST = ["--set", "render_mode=RM_MONTE_CARLO_FAST", "--set", "max_photon_count=500",
        "--set", "max_caustic_photon_count=200"]
MC = ["--set", "render_mode=RM_MONTE_CARLO", "--set", "max_photon_count=500",
      "--set", "max_caustic_photon_count=200", "--set", "final_gather_diffuse_samples=2"]


def res(w, h=None):
    return ["--set", "res_x=%d" % w, "--set", "res_y=%d" % (h or w)]


def run(args, timeout=120, cwd=None, **kw):
    """./r args; a run past the timeout is a failed one (status -9), not a hang"""
    env = dict(os.environ)
    env.setdefault("ASAN_OPTIONS", "detect_leaks=1")
    try:
        return subprocess.run([R] + args, capture_output=True, text=True, env=env,
                              timeout=timeout, cwd=cwd, **kw)
    except subprocess.TimeoutExpired:
        return subprocess.CompletedProcess(args, -9, "", "timed out after %d s" % timeout)


def run_timed(args, timeout=120, **kw):
    """(process, seconds)"""
    t0 = time.time()
    p = run(args, timeout=timeout, **kw)
    return p, time.time() - t0


def tiny(path, first=0, last=0, multiplier=1.0, mat="White"):
    """one quad, an omni light and a camera; the segment first..last may be
    any pair of ints (mk3ds writes it unsigned: set here by hand)"""
    sc = mk3ds.Scene("x", 0, 0)
    sc.add(mk3ds.Material("White", mk3ds.WHITE))
    sc.add(mk3ds.quad_mesh("Floor", 10, 10, mat, (0, 0, 0), "+z"))
    sc.add(mk3ds.Omni("Omni", [(0, (0, 0, 5))], (1, 1, 1), multiplier))
    sc.add(mk3ds.Camera("Cam", [(0, (0, -10, 6))], [(0, (0, 0, 0))], lens=35))
    data = sc.data()
    seg = struct.pack("<HIII", 0xB008, 14, 0, 0)
    assert data.count(seg) == 1
    data = data.replace(seg, struct.pack("<HIii", 0xB008, 14, first, last))
    with open(path, "wb") as fp:
        fp.write(data)
    return path


def lines(err, prefix):
    return [l for l in err.splitlines() if l.startswith(prefix)]


def names(d, ext):
    return sorted(f for f in os.listdir(d) if f.endswith(ext) and not f.startswith("."))


# ---- 1. --join and missing rows ---------------------------------------------

def test_join_missing_rows(tmp):
    small = DL + res(16)
    whole = os.path.join(tmp, "jw")
    assert run(small + ["-o", whole, "--format", "both", CORNELL]).returncode == 0, "whole frame"
    for fmt in ("hdr", "exr"):
        d = os.path.join(tmp, "jm_" + fmt)
        p = run(small + ["--format", fmt, "-f", "0:0", "--rows", "0:7", "-o", d, CORNELL])
        j = run(["--join", d])
        part = os.path.join(d, "frame_0000.rows_0-7_of_16." + fmt)
        assert (j.returncode == 1 and "rows 8-15 are missing" in j.stderr and
                os.path.exists(part) and not os.path.exists(os.path.join(d, "frame_0000." + fmt))), (
                "%s: a frame missing its last rows is not joined, its part stays: %r"
                % (fmt, j.stderr))
        r = run(small + ["--format", fmt, "-f", "0:0", "--rows", "8:15", "--resume", "-o", d,
                         CORNELL])
        assert (r.returncode == 0 and "already written" not in r.stderr and
                os.path.exists(os.path.join(d, "frame_0000.rows_8-15_of_16." + fmt))), (
                "%s: --rows 8:15 --resume renders the missing rows: %r" % (fmt, r.stderr[-300:]))
        j = run(["--join", d])
        out = os.path.join(d, "frame_0000." + fmt)
        assert (j.returncode == 0 and os.path.exists(out) and
                frame_pixels(out) == frame_pixels(os.path.join(whole, "frame_0000." + fmt))), (
                "%s: then the join gives the whole frame's bits: %r" % (fmt, j.stderr))
    d = os.path.join(tmp, "jm2")
    for rows in ("0:4", "5:9"):
        run(small + ["--rows", rows, "-o", d, CORNELL])
    j = run(["--join", d])
    assert (j.returncode == 1 and "rows 10-15 are missing" in j.stderr and
            len(names(d, ".hdr")) == 2), ("parts 0:4 + 5:9 of 16: rows 10-15 missing: %r" % j.stderr)


# ---- 2. frame ranges at the int limits ----------------------------------------

def test_frames_at_int_max(tmp):
    scene = tiny(os.path.join(tmp, "imax.3ds"), 2147483600, INT_MAX)
    p, t = run_timed(["--info", scene], timeout=60)
    assert p.returncode == 0 and '"frames":[2147483600,2147483647]' in p.stdout, (
            "--info on a segment ending at INT_MAX: %r" % p.stderr[-300:])
    out = os.path.join(tmp, "imax")
    p, t = run_timed(DL + res(4) + ["-q", "-o", out, scene], timeout=120)
    want = ["frame_%d.hdr" % f for f in range(2147483600, INT_MAX + 1)]
    assert p.returncode == 0 and names(out, ".hdr") == want, (
            "a render of frames 2147483600..INT_MAX writes those 48 frames and ends: %s %r"
            % (names(out, ".hdr")[-2:], p.stderr[-300:]))
    p, t = run_timed(res(4) + ["-q", "-p", "-o", out, scene], timeout=120)
    assert p.returncode == 0 and len(names(os.path.join(out, "preview"), ".png")) == 48, (
            "-p on that segment draws 48 frames and ends: %r" % p.stderr[-300:])
    p, t = run_timed(FAST + ["--set", "temporal_filter_type=TEMPORAL_FILTER_SIMPLE",
                             "--photon-frames", scene], timeout=60)
    assert p.returncode == 0 and p.stdout.split() == ["2147483600", "2147483647"], (
            "--photon-frames over the segment: %r %r" % (p.stdout, p.stderr[-200:]))
    p, t = run_timed(FAST + res(4) + ["--set", "temporal_filter_type=TEMPORAL_FILTER_SIMPLE",
                                      "-q", "-f", "2147483647", "-o", out, scene], timeout=60)
    assert p.returncode == 0, "a photon-mode frame at INT_MAX with a window: %r" % p.stderr[-300:]


def test_frames_whole_int_range(tmp):
    scene = tiny(os.path.join(tmp, "iall.3ds"), INT_MIN, INT_MAX)
    p, t = run_timed(FAST + ["--info", scene], timeout=60)
    why = [l["why"] for l in json.loads(p.stdout)["left_out"]
           if l["what"] == "photon-map tracing"] if p.returncode == 0 else []
    assert (p.returncode == 0 and '"frames":[-2147483648,2147483647]' in p.stdout and
            why and "examined" in why[0]), (
            "--info in a photon mode on INT_MIN..INT_MAX: bounded, and says so: %r %r"
            % (why, p.stderr[-300:]))
    for f in ("0", "999", "-1"):
        p, t = run_timed(FAST + res(4) + ["-q", "-f", f, "-o", os.path.join(tmp, "iall"),
                                          scene], timeout=60)
        assert p.returncode == 0 and t < 30, (
                "photon mode, -f %s of INT_MIN..INT_MAX: the walk back is bounded (%.1f s): %r"
                % (f, t, p.stderr[-300:]))
    p, t = run_timed(FAST + ["--photon-frames", "-f", "0:0", scene], timeout=60)
    assert p.returncode == 0 and p.stdout.split() == ["0", "0"], "--photon-frames: %r" % p.stdout
    big = tiny(os.path.join(tmp, "i2e9.3ds"), 0, 2000000000)
    p, t = run_timed(FAST + ["--info", big], timeout=60)
    assert p.returncode == 0 and t < 30 and "of 2000000000" in p.stdout, (
            "--info on a segment 0..2e9 scans a bounded number of frames (%.1f s): %r"
            % (t, p.stderr[-300:]))


# ---- 3. -o "" ------------------------------------------------------------------

def test_empty_output(tmp):
    for extra in ([], ["-p"], ["--save-photons", ""]):
        args = DL + res(4) + extra + (["-o", ""] if "--save-photons" not in extra else [])
        p = run(args + [CORNELL], cwd=tmp)
        assert p.returncode == 2 and "empty value" in p.stderr and len(p.stderr.splitlines()) == 1, (
                "%s: an empty path is refused: %r" % (extra, p.stderr))
    assert (not os.path.exists("/frame_0000.hdr") or os.path.getmtime("/frame_0000.hdr") <
            time.time() - 60), ("nothing written into /")


# ---- 4. negative frames -----------------------------------------------------------

def test_negative_frames(tmp):
    scene = tiny(os.path.join(tmp, "neg.3ds"), -3, 2)
    for mode in (DL, FAST, MC):
        out = os.path.join(tmp, "neg_%s" % mode[1][12:])
        p = run(mode + res(4) + ["-f", "-1:0", "-o", out, scene])
        assert p.returncode == 0 and names(out, ".hdr") == ["frame_-0001.hdr", "frame_0000.hdr"], (
                "%s: frames -1 and 0 of a segment from -3, named frame_-0001: %s %r"
                % (mode[1], names(out, ".hdr") if os.path.isdir(out) else None, p.stderr[-300:]))
    out = os.path.join(tmp, "neg_src")
    p = run(FAST + res(4) + ["-f", "-1", "-o", out, scene])
    assert p.returncode == 0 and "since frame -3, whose maps serve" in p.stderr, (
            "frame -1 reuses frame -3's maps (a still run from the segment's start): %r"
            % p.stderr[-300:])
    p = run(FAST + res(4) + ["-f", "-1:-1", "-o", out, tiny(os.path.join(tmp, "z.3ds"))])
    assert p.returncode == 0 and "out of memory" not in p.stderr, (
            "-f -1:-1 before a one-frame animation: %r" % p.stderr[-300:])
    ph = os.path.join(tmp, "neg_ph")
    a = run(FAST + res(4) + ["-f", "-2:-1", "--save-photons", ph, "-o", out, scene])
    b = run(FAST + res(4) + ["-f", "-2:-1", "--load-photons", ph, "-o", out + "b", scene])
    assert (a.returncode == 0 and b.returncode == 0 and
            names(ph, ".phm") == ["photons_-0001.phm", "photons_-0002.phm"] and
            frame_pixels(os.path.join(out, "frame_-0002.hdr")) ==
            frame_pixels(os.path.join(out + "b", "frame_-0002.hdr"))), (
            "photon files of negative frames: %r %r" % (a.stderr[-200:], b.stderr[-200:]))
    d = os.path.join(tmp, "neg_rows")
    for rows in ("0:1", "2:3"):
        run(DL + res(4) + ["-f", "-1", "--rows", rows, "-o", d, scene])
    j = run(["--join", d])
    assert j.returncode == 0 and names(d, ".hdr") == ["frame_-0001.hdr"], (
            "--join of a negative frame's parts: %s %r" % (names(d, ".hdr"), j.stderr))


# ---- 5. keys in reverse order ---------------------------------------------------------

def test_many_keys_reversed(tmp):
    sc = mk3ds.Scene("keys", 0, 100)
    sc.add(mk3ds.Material("White", mk3ds.WHITE))
    m = sc.add(mk3ds.quad_mesh("Floor", 10, 10, "White", (0, 0, 0), "+z"))
    m.pos = [(f, (0, 0, 0)) for f in reversed(range(100000))]
    path = os.path.join(tmp, "keys.3ds")
    sc.write(path)
    p, t = run_timed(["--info", path], timeout=120)
    assert p.returncode == 0 and os.path.getsize(path) > 1500000 and t < 10, (
            "100k keys in reverse order: --info in %.2f s: %r" % (t, p.stderr[-200:]))


# ---- 6. the ray tree -----------------------------------------------------------------

def glass_box(tmp):
    d = os.path.join(tmp, "rt")
    os.makedirs(d, exist_ok=True)
    scene = os.path.join(d, "rt.3ds")
    with open(CORNELL, "rb") as a, open(scene, "wb") as b:
        b.write(a.read())
    tde = open(os.path.join(ROOT, "scenes", "cornell", "cornell.3de")).read()
    open(os.path.join(d, "rt.3de"), "w").write(
        tde.replace("kt 1 1 1", "kt 0.5 0.5 0.5\nkr 0.5 0.5 0.5"))
    return scene


def test_ray_tree_bounded(tmp):
    scene = glass_box(tmp)
    for mode in (DL, FAST):
        p, t = run_timed(mode + res(32) + ["--set", "recursion=1000", "-q", "-o",
                                           os.path.join(tmp, "rt1000"), scene], timeout=120)
        assert p.returncode == 0 and t < 30, (
                "%s: kr 0.5 + kt 0.5 glass and a mirror at recursion 1000: %.1f s %r"
                % (mode[1], t, p.stderr[-200:]))
    p = run(["--set", "profile=thesis", "--info", scene])
    assert p.returncode == 0 and '"ray_weight_cutoff":0,' in p.stdout, (
            "profile thesis keeps the thesis' recursion by depth alone")


# ---- 7. warnings and emission ------------------------------------------------------------

def test_warnings_capped(tmp):
    s = 1e-6  # a light a millionth of a unit above the floor: irradiance overflows a float
    sc = mk3ds.Scene("hot", 0, 0)
    sc.add(mk3ds.Material("White", (1, 1, 1)))
    sc.add(mk3ds.quad_mesh("Floor", 10 * s, 10 * s, "White", (0, 0, 0), "+z"))
    sc.add(mk3ds.Omni("Omni", [(0, (0, 0, s))]))
    sc.add(mk3ds.Camera("Cam", [(0, (0, -5 * s, 10 * s))], [(0, (0, 0, 0))], lens=35))
    path = os.path.join(tmp, "hot.3ds")
    sc.write(path)
    p = run(DL + res(32) + ["--set", "light_power=1e30", "-o", os.path.join(tmp, "hot"), path])
    # bad pixels are one kind of warning: the first said, the rest
    # counted in one closing line
    bad = lines(p.stderr, "warning: frame 0: pixel")
    count = [l for l in p.stderr.splitlines() if "times in all in frame 0" in l]
    n = int(count[0].split()[1]) if count else 0
    assert (p.returncode == 0 and len(bad) == 1 and len(count) == 1 and n >= 40 and
            "pixel" in count[0] and not lines(p.stderr, "warning: further warnings")), (
            "bad pixels: one line, then one count: %d lines, %r" % (len(bad), p.stderr[-300:]))


def test_absurd_emission(tmp):
    d = os.path.join(tmp, "em")
    os.makedirs(d)
    scene = os.path.join(d, "em.3ds")
    tiny(scene, mat="White")
    open(os.path.join(d, "em.3de"), "w").write("lom White 1 1 1 1e300\n")
    p = run(DL + res(8) + ["-o", os.path.join(tmp, "emo"), scene])
    assert (p.returncode == 1 and len(p.stderr.splitlines()) == 1 and "em.3de:1:" in p.stderr and
            "exitance" in p.stderr and not os.path.exists(os.path.join(tmp, "emo"))), (
            "lom 1e300 is refused at load, naming the line: %r" % p.stderr)
    os.remove(os.path.join(d, "em.3de"))
    neg = tiny(os.path.join(tmp, "negl.3ds"), multiplier=-2.0)
    p = run(DL + res(64) + ["-o", os.path.join(tmp, "negl"), neg])
    w = lines(p.stderr, "warning: ")
    assert p.returncode == 0 and len(w) == 1 and "light 'Omni'" in w[0] and "clamped" in w[0], (
            "a negative multiplier: one warning at load, no pixel warnings: %r" % p.stderr[-400:])


# ---- 8. messages ---------------------------------------------------------------------------

def test_messages(tmp):
    d = os.path.join(tmp, "dir.3ds")
    os.makedirs(d)
    p = run(["--info", d])
    assert p.returncode == 1 and "is a directory" in p.stderr and "memory" not in p.stderr, (
            "a directory as the scene: %r" % p.stderr)
    m = os.path.join(tmp, "m")
    os.makedirs(os.path.join(m, "s.3de"))
    scene = tiny(os.path.join(m, "s.3ds"))
    p = run(["--info", scene])
    assert p.returncode == 1 and "s.3de: is a directory" in p.stderr, (
            "a .3de that is a directory: %r" % p.stderr)
    os.rmdir(os.path.join(m, "s.3de"))
    open(os.path.join(m, "s.cfg"), "wb").write(b"res_x 8\nres_y 8\0\n")
    p = run(["--info", scene])
    assert (p.returncode == 1 and "s.cfg:2:" in p.stderr and "NUL byte" in p.stderr and
            "longer" not in p.stderr), ("a NUL byte in a .cfg line: %r" % p.stderr)
    os.remove(os.path.join(m, "s.cfg"))
    fifo = os.path.join(tmp, "fifo.3ds")
    os.mkfifo(fifo)
    p, t = run_timed(["--info", fifo], timeout=20)
    assert p.returncode == 1 and "FIFO" in p.stderr and t < 10, (
            "a FIFO as the scene is refused at once: %r" % p.stderr)
    fifo_ref = os.path.join(tmp, "ref.hdr")
    os.mkfifo(fifo_ref)
    p, t = run_timed(["--reference", fifo_ref, "-o", os.path.join(tmp, "fr")] + res(8) +
                     [scene], timeout=20)
    assert p.returncode == 1 and "FIFO" in p.stderr and t < 10, (
            "a FIFO as --reference is refused at once: %r" % p.stderr)
    if os.path.exists("/dev/full"):
        with open("/dev/full", "w") as full:
            p = subprocess.run([R, "--print-defaults"], stdout=full, stderr=subprocess.PIPE,
                               text=True, timeout=60)
        assert p.returncode == 1, "--print-defaults into a full device fails: %r" % p.stderr


def test_long_path_keeps_settings(tmp):
    """a scene deep in folders (a path of 270 characters) still reads its
    .3de and .cfg: the names of those were cut at 264 and 1024 characters,
    and a missing .3de or .cfg is no error, so the scene rendered without
    its materials and settings, silently"""
    import shutil
    d = os.path.join(tmp, "d" * 200, "e" * 60)
    os.makedirs(d)
    for ext in (".3ds", ".3de", ".cfg"):
        shutil.copy(os.path.splitext(CORNELL)[0] + ext, d)
    outs = []
    for k, scene in enumerate((CORNELL, os.path.join(d, "cornell.3ds"))):
        out = os.path.join(tmp, "o%d" % k)
        p = run(res(8) + ["-f", "0:0", "-o", out, scene])
        assert p.returncode == 0, p.stderr[-300:]
        outs.append(frame_pixels(os.path.join(out, "frame_0000.hdr")))
    assert len(os.path.join(d, "cornell.3ds")) > 264
    assert outs[0] == outs[1], "the deep copy renders with its .3de and .cfg, as the scene does"


# ---- 9. k of 2^31 - 1 ----------------------------------------------------------------------

def test_huge_k(tmp):
    for mode, extra in ((MC, ["--set", "precompute_irradiance=1"]), (FAST, [])):
        p = run(mode + extra + res(8) + ["--set", "estimate_photon_count=2147483647",
                                         "--set", "estimate_caustic_photon_count=2147483647",
                                         "-o", os.path.join(tmp, "k"), CORNELL], timeout=300)
        assert p.returncode == 0 and "memory" not in p.stderr, (
                "%s with k = 2^31-1: %r" % (mode[1], p.stderr[-300:]))


# ---- 10. --join part names beyond an int ---------------------------------------------------

def test_join_frame_overflow(tmp):
    d = os.path.join(tmp, "jo")
    run(DL + res(16) + ["--rows", "0:15", "-o", d, CORNELL])
    big = os.path.join(d, "frame_99999999999999.rows_0-15_of_16.hdr")
    os.rename(os.path.join(d, "frame_0000.rows_0-15_of_16.hdr"), big)
    j = run(["--join", d])
    w = lines(j.stderr, "warning: ")
    assert (j.returncode == 1 and os.path.exists(big) and names(d, ".hdr") == [os.path.basename(big)]
            and len(w) == 1 and "skipped" in w[0]), (
            "a part of frame 99999999999999 is skipped with a warning, not joined as another "
            "frame: %s %r" % (names(d, ".hdr"), j.stderr))


# ---- 11. the smaller ones ------------------------------------------------------------------

def test_tonemap_goes_on(tmp):
    d = os.path.join(tmp, "tm")
    run(DL + res(8) + ["-q", "-f", "0:2", "-o", d, os.path.join(ROOT, "scenes", "anim",
                                                                     "anim.3ds")])
    with open(os.path.join(d, "frame_0000.hdr"), "r+b") as fp:
        fp.truncate(40)
    p = run(["-t", d])
    assert (p.returncode == 1 and "frame_0000.hdr" in p.stderr and
            names(d, ".jpg") == ["frame_0001.jpg", "frame_0002.jpg"]), (
            "-t converts the frames after a damaged one and exits 1: %s %r"
            % (names(d, ".jpg"), p.stderr))


def test_photon_files(tmp):
    scene = CORNELL  # closed: the global map fills (a lone quad keeps no photon in this mode)
    ph = os.path.join(tmp, "ph")
    a = run(FAST + res(4) + ["-f", "0:1", "--save-photons", ph, "--photons-only", scene])
    assert a.returncode == 0, "photon files written: %r" % a.stderr
    os.replace(os.path.join(ph, "photons_0000.phm"), os.path.join(ph, "photons_0001.phm"))
    p = run(FAST + res(4) + ["-f", "1", "--load-photons", ph, "-o", os.path.join(tmp, "pf"),
                             scene])
    assert p.returncode == 1 and "traced for frame 0, not 1" in p.stderr, (
            "a photon file of another frame is refused: %r" % p.stderr)
    data = bytearray(open(os.path.join(ph, "photons_0001.phm"), "rb").read())
    head = 32  # "R3DSPHM1", version, frame, mode, maps, the settings digest (photon.h)
    n = struct.unpack_from("<Q", data, head + 4)[0]
    assert n > 10, "photons in the map: %d" % n
    for value in (-1.0, float("nan"), 1e38):
        bad = bytearray(data)
        struct.pack_into("<i", bad, 12, 1)          # refer to frame 1: only the power is bad
        struct.pack_into("<f", bad, head + 20 + 5 * 28 + 12 + 4, value)  # photon 6's green power
        open(os.path.join(ph, "photons_0001.phm"), "wb").write(bad)
        p = run(FAST + res(4) + ["-f", "1", "--load-photons", ph, "-o",
                                 os.path.join(tmp, "pf"), scene])
        assert p.returncode == 1 and ("power" in p.stderr or "not finite" in p.stderr), (
                "a photon power of %g is refused: %r" % (value, p.stderr))


def test_long_output_path(tmp):
    os.chdir(tmp)
    long = "/".join(["d" * 200] * 21)  # 4220 characters
    p = run(DL + res(4) + ["-o", long, CORNELL], cwd=tmp)
    assert p.returncode == 1 and "4095" in p.stderr and not os.path.exists("d" * 200), (
            "an -o path over 4095 characters is refused before anything is made: %r" % p.stderr)
    p = run(DL + res(4) + ["-p", "-o", long, CORNELL], cwd=tmp)
    assert p.returncode == 1 and not os.path.exists("d" * 200), "... with -p too: %r" % p.stderr
    os.chdir(ROOT)


def test_file_size_limit(tmp):
    out = os.path.join(tmp, "fsz")
    os.makedirs(out)

    def limit():
        resource.setrlimit(resource.RLIMIT_FSIZE, (2000, 2000))
    p = run(DL + res(64) + ["-o", out, CORNELL], preexec_fn=limit)
    assert p.returncode == 1 and "File too large" in p.stderr and os.listdir(out) == [], (
            "past a file size limit: one error, no temporary left (status %d): %r %s"
            % (p.returncode, p.stderr[-300:], os.listdir(out)))


def test_output_folder_checked_first(tmp):
    probe = "/sys/.r-test-probe"
    try:
        open(probe, "w").close()
        os.remove(probe)
        writable = True
    except OSError:
        writable = False
    if not writable:
        p = run(DL + res(64) + ["-o", "/sys", CORNELL])
        assert (p.returncode == 1 and "cannot write into" in p.stderr and
                not lines(p.stderr, "frame 0:") and not lines(p.stderr, "render:")), (
                "a folder that takes no files is refused before the first frame: %r" % p.stderr)
    else:
        print("SKIP folder that takes no files: /sys is writable here")  # pytest -rP shows it
    out = os.path.join(tmp, "made", "here")
    p = run(FAST + res(4) + ["--load-photons", os.path.join(tmp, "nophotons"), "-o", out,
                             CORNELL])
    assert p.returncode == 1 and not os.path.exists(os.path.join(tmp, "made")), (
            "an output folder this run made is removed after an error: %r" % p.stderr)
    keep = os.path.join(tmp, "keep")
    os.makedirs(keep)
    p = run(FAST + res(4) + ["--load-photons", os.path.join(tmp, "nophotons"), "-o", keep,
                             CORNELL])
    assert p.returncode == 1 and os.path.isdir(keep), "one that was there stays"


def test_names_escaped(tmp):
    sc = mk3ds.Scene("esc", 0, 0)
    sc.add(mk3ds.Material("White", mk3ds.WHITE))
    sc.add(mk3ds.quad_mesh("Floor", 10, 10, "MISSINGMAT", (0, 0, 0), "+z"))
    sc.add(mk3ds.Camera("Cam", [(0, (0, -10, 6))], [(0, (0, 0, 0))], lens=35))
    data = sc.data()
    evil = b"\x1b[2J\xff\x07\xc3\xa9X"  # clear screen, a bare 0xff, BEL, then a valid e-acute
    assert len(evil) == len(b"MISSINGMAT") - 1
    data = data.replace(b"MISSINGMAT", evil + b"Z")
    path = os.path.join(tmp, "esc.3ds")
    open(path, "wb").write(data)
    p = subprocess.run([R, "--info", path], capture_output=True, timeout=60)
    err = p.stderr
    assert (p.returncode == 0 and b"\x1b" not in err and b"\x07" not in err and
            b"\\x1b[2J\\xff\\x07\xc3\xa9XZ" in err), (
            "control bytes and bare 0xff escaped, UTF-8 kept: %r" % err)


def test_stray_bytes_once(tmp):
    sc = mk3ds.Scene("stray", 0, 0)
    sc.add(mk3ds.Material("White", mk3ds.WHITE))
    m = sc.add(mk3ds.quad_mesh("Floor", 10, 10, "White", (0, 0, 0), "+z"))
    obj = m.chunk()
    stray = obj[:2] + struct.pack("<I", len(obj) + 3) + obj[6:] + b"\0\0\0"
    data = sc.data().replace(obj, stray)
    # the parents grow by the same 3 bytes
    data = bytearray(data)
    for cid in (0x4D4D, 0x3D3D):
        at = data.index(struct.pack("<H", cid))
        n = struct.unpack_from("<I", data, at + 2)[0]
        struct.pack_into("<I", data, at + 2, n + 3)
    path = os.path.join(tmp, "stray.3ds")
    open(path, "wb").write(bytes(data))
    p = run(["--info", path])
    w = [l for l in p.stderr.splitlines() if "stray bytes" in l]
    assert p.returncode == 0 and len(w) == 1, "the stray-bytes warning comes once: %r" % p.stderr


if __name__ == "__main__":
    import harness
    sys.exit(harness.main(__file__))
