#!/usr/bin/env python3
"""RM_AUTO, the default mode (issue 25): a pilot measures what each part of
the light adds and the frame leaves out what does not show: direct light
alone on open models, the path tracer for indirect light without
caustics, the photon maps where caustics show.

    python3 -m pytest tests/cli/test_auto.py [--r ./r]

Each choice is checked against renders made without the pilot: a part the
pilot leaves out must change the frame by less than the frame can show
(against RM_MONTE_CARLO_FAST with every part, --no-leave-out), a part it
keeps must really show (the same render without it differs), and the
choice must be the same for every thread count and frame range.  Frames are
read back with pfstools (pfsinrgbe | pfsoutpfm) and compared in 8-bit levels
of the default tone curve (linear at the frame's R_WHITE, sRGB), as the
pilot measures.
"""
import json
import math
import os
import re
import struct
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
R = None  # the binary under test: conftest.py binds it
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "tools"))
from harness import frame_metadata, frame_pixels  # noqa: E402
import mk3ds  # noqa: E402

FELS = os.path.join(ROOT, "scenes", "assimp", "3DS", "fels.3ds")
ROLL = os.path.join(ROOT, "scenes", "assimp", "3DS", "CameraRollAnim.3ds")
TEXTURED = os.path.join(ROOT, "scenes", "assimp", "3DS", "cube_with_diffuse_texture.3DS")
BOX = os.path.join(ROOT, "scenes", "cornell_area", "cornell_area.3ds")
CAUSTIC = os.path.join(ROOT, "scenes", "tf_caustic", "tf_caustic.3ds")
MOVE = os.path.join(ROOT, "scenes", "tf_move", "tf_move.3ds")
AUTO = ["--set", "render_mode=RM_AUTO"]


def run(*args):
    p = subprocess.run([R] + list(args), capture_output=True, text=True)
    return p.returncode, p.stdout, p.stderr


def size(n):
    return ["--set", "res_x=%d" % n, "--set", "res_y=%d" % n, "-f", "0:0"]


def info(*args):
    rc, out, err = run("--info", *args)
    assert rc == 0, err
    return json.loads(out)


def parts(d):
    return {p["what"].split(" (")[0]: p for p in d["auto"]["parts"]}


def render(tmp, name, scene, *args):
    out = os.path.join(tmp, name)
    rc, _, err = run("-o", out, *(list(args) + [scene]))
    assert rc == 0, err
    return os.path.join(out, "frame_0000.hdr"), err


def levels(path, white=None):
    """the frame's 8-bit levels by the default tone curve, and its white"""
    pfm = subprocess.run("pfsinrgbe '%s' | pfsoutpfm -" % path, shell=True, check=True,
                         capture_output=True).stdout
    _, dims, scale, data = pfm.split(b"\n", 3)
    w, h = map(int, dims.split())
    px = struct.unpack(("<" if float(scale) < 0 else ">") + "%df" % (3 * w * h), data[:12 * w * h])
    white = white or float(frame_metadata(path)["R_WHITE"])
    out = []
    for v in px:
        d = v / white
        e = 0 if not d > 0 else 1 if d >= 1 else (12.92 * d if d <= 0.0031308
                                                   else 1.055 * d ** (1 / 2.4) - 0.055)
        out.append(int(255 * e + 0.5))
    return out, white


def differ(a, b):
    """mean over pixels and channels, and the 99th percentile of the pixels'
    largest channel difference, in levels"""
    n = len(a) // 3
    per = sorted(max(abs(a[3 * i + k] - b[3 * i + k]) for k in range(3)) for i in range(n))
    return sum(abs(x - y) for x, y in zip(a, b)) / len(a), per[int(math.floor(0.99 * (n - 1) + 0.5))]


def test_open_model_renders_direct_light(tmp):
    """fels.3ds, open under the studio sky: the global map adds almost
    nothing, so RM_AUTO renders direct light only, says so, and its frame is
    within what the eye sees of the render with every part"""
    d = info(*(size(64) + AUTO + [FELS]))
    assert d["render_mode"] == "RM_DIRECT_LIGHT" and d["auto"]["mode"] == "RM_DIRECT_LIGHT", d["auto"]
    p = parts(d)
    assert not p["indirect light"]["kept"] and p["indirect light"]["mean_levels"] < 0.5, p
    assert all(q["kept"] for w, q in p.items() if w.startswith("direct light")), p
    a, err = render(tmp, "auto", FELS, *(size(64) + AUTO))
    assert "RM_AUTO: RM_DIRECT_LIGHT (" in err and "auto: indirect light" in err, err
    assert "photon maps" not in re.search(r"^frame 0:.*$", err, re.M).group(0), err
    meta = frame_metadata(a)
    assert meta["R_MODE"] == "RM_DIRECT_LIGHT" and meta["R_AUTO"].startswith("RM_DIRECT_LIGHT"), meta
    full, _ = render(tmp, "full", FELS, *(size(64) + ["--set", "render_mode=RM_MONTE_CARLO_FAST",
                                                      "--no-leave-out"]))
    la, white = levels(a)
    lf, _ = levels(full, white)
    mean, p99 = differ(la, lf)
    assert mean < 1 and p99 <= 8, "left out, the global map changes %.2f levels mean, %d at p99" % (
        mean, p99)


def test_closed_box_keeps_indirect_light(tmp):
    """the Cornell box: the pilot's indirect light is what the global map
    adds in real renders (RM_MONTE_CARLO_FAST against RM_DIRECT_LIGHT), and
    RM_AUTO keeps it and the glass sphere's caustic"""
    d = info(*(size(64) + AUTO + [BOX]))
    p = parts(d)
    assert d["render_mode"] == "RM_MONTE_CARLO_FAST", d["auto"]
    assert p["indirect light"]["kept"] and p["caustics"]["kept"], p
    direct, _ = render(tmp, "direct", BOX, *(size(64) + ["--set", "render_mode=RM_DIRECT_LIGHT"]))
    full, _ = render(tmp, "full", BOX, *(size(64) + ["--set", "render_mode=RM_MONTE_CARLO_FAST"]))
    lf, white = levels(full)
    ld, _ = levels(direct, white)
    mean, _ = differ(lf, ld)
    pilot = p["indirect light"]["mean_levels"] + p["caustics"]["mean_levels"]
    assert mean > 10 and 0.5 < pilot / mean < 2, (
        "indirect light and caustics: %.1f levels mean in the frames, %.1f by the pilot" % (mean, pilot))
    a, err = render(tmp, "auto", BOX, *(size(64) + AUTO + ["--set", "adaptive_sampling=0"]))
    assert frame_pixels(a) == frame_pixels(full), (
        "RM_AUTO keeping every part (its anti-aliasing not adaptive) renders RM_MONTE_CARLO_FAST")


def test_indirect_light_without_caustics_is_path_traced(tmp):
    """tf_move, a box with nothing specular: indirect light shows, no
    caustic does, and the path tracer renders it (what it leaves out is
    said); its frame matches RM_PATH_TRACING's to the bit"""
    d = info(*(size(32) + AUTO + [MOVE]))
    p = parts(d)
    assert d["render_mode"] == "RM_PATH_TRACING", d["auto"]
    assert p["indirect light"]["kept"] and not p["caustics"]["kept"], p
    assert p["indirect light"]["mean_levels"] > 5, p
    a, _ = render(tmp, "auto", MOVE, *(size(32) + AUTO + ["--set", "path_samples=4"]))
    b, _ = render(tmp, "pt", MOVE, *(size(32) + ["--set", "render_mode=RM_PATH_TRACING",
                                                  "--set", "path_samples=4"]))
    assert frame_pixels(a) == frame_pixels(b)


def test_small_caustic_kept_by_its_photons():
    """tf_caustic's caustic is too small for the pilot's grid (its grid
    change stays under the threshold) but the caustic photons the camera
    sees show it: it is kept (at 176x176 no pixel of the grids of its
    three frames falls on it)"""
    p = parts(info(*(size(176) + AUTO + [CAUSTIC])))["caustics"]
    assert p["kept"] and p["caustic_sites"] >= 0.1, p
    assert p["mean_levels"] < 0.5 and p["p99_levels"] < 8, (
        "the grid alone would leave it out: %s" % p)


def test_dim_lights_get_no_shadow_rays(tmp):
    """of four omni lights three are 10^4 times dimmer: they get no shadow
    rays (fewer shadow rays than RM_DIRECT_LIGHT casts) and the frame is
    the same to the level"""
    path = os.path.join(tmp, "lights.3ds")
    s = mk3ds.Scene("lights")
    s.add(mk3ds.Material("Half", (0.5, 0.5, 0.5)))
    s.add(mk3ds.quad_mesh("Floor", 8, 8, "Half", (0, 0, 0), "+z"))
    v, f = mk3ds.box(1, 1, 1)
    s.add(mk3ds.Mesh("Cube", v, f, "Half", pos=[(0, (0, 0, 0.5))]))
    s.add(mk3ds.Omni("Key", [(0, (2, -2, 5))], (1, 1, 1), 1.0))
    for i, x in enumerate((-3, 0, 3)):
        s.add(mk3ds.Omni("Dim%d" % i, [(0, (x, 3, 4))], (1, 1, 1), 1e-4))
    s.add(mk3ds.Camera("Cam", [(0, (0, -9, 6))], [(0, (0, 0, 0))], lens=40))
    s.write(path)
    p = parts(info(*(size(48) + AUTO + [path])))
    dims = [q for w, q in p.items() if "Dim" in w]
    assert len(dims) == 3 and not any(q["kept"] for q in dims), p
    assert p["direct light from omni 'Key'"]["kept"], p
    a, err = render(tmp, "auto", path, *(size(48) + AUTO))
    d, err_d = render(tmp, "direct", path, *(size(48) + ["--set", "render_mode=RM_DIRECT_LIGHT",
                                                         "--set", "pixel_samples=%s" % (
                                                             re.search(r"(\d+) samples? per pixel",
                                                                       err).group(1))]))
    shadow = [int(re.search(r"(\d+) shadow rays", e).group(1)) for e in (err, err_d)]
    assert shadow[0] * 3 < shadow[1] * 2, "shadow rays: RM_AUTO %d, every light %d" % tuple(shadow)
    la, white = levels(a)
    ld, _ = levels(d, white)
    mean, p99 = differ(la, ld)
    assert mean < 0.5 and p99 <= 2, (mean, p99)


def test_adaptive_anti_aliasing(tmp):
    """RM_AUTO keeping anti-aliasing takes all of pixel_samples only where
    a pixel's first two samples differ (edges, texture): fewer samples,
    the same picture as every sample everywhere (adaptive_sampling 0) to
    half a level on average"""
    a, err = render(tmp, "adaptive", FELS, *(size(64) + AUTO))
    share = re.search(r"adaptive anti-aliasing: (\d+)% of the pixels' samples", err)
    assert share and 30 < int(share.group(1)) < 95, err
    u, err_u = render(tmp, "uniform", FELS, *(size(64) + AUTO + ["--set", "adaptive_sampling=0"]))
    assert "adaptive anti-aliasing" not in err_u
    la, white = levels(a)
    lu, _ = levels(u, white)
    mean, p99 = differ(la, lu)
    assert mean < 0.5 and p99 <= 4, (mean, p99)


def test_choice_reproducible(tmp):
    """the pilot reads no seed, no thread count and no frame range: the same
    choice and the same measured levels for --threads 1, 2 and 3, for every -f range and --seed, and the same
    frame bits for any thread count"""
    base = ["--set", "res_x=48", "--set", "res_y=48"] + AUTO
    a = info(*(base + ["-f", "0:0", "--threads", "1", ROLL]))["auto"]
    # 3 threads: more than the pilot's frames, so that a frame's rows run
    # on other threads than its maps
    for extra in (["-f", "0:0", "--threads", "2"], ["-f", "0:0", "--threads", "3"],
                  ["-f", "7:9"], ["--seed", "5"]):
        b = info(*(base + extra + [ROLL]))["auto"]
        assert [(q["what"], q["kept"], q["mean_levels"], q["p99_levels"]) for q in b["parts"]] == [
            (q["what"], q["kept"], q["mean_levels"], q["p99_levels"]) for q in a["parts"]], extra
    f1, _ = render(tmp, "t1", BOX, *(size(32) + AUTO + ["--threads", "1"]))
    f2, _ = render(tmp, "t2", BOX, *(size(32) + AUTO + ["--threads", "2"]))
    assert frame_pixels(f1) == frame_pixels(f2)


def test_rows_join_to_the_whole_frame(tmp):
    """--rows parts decide the pilot and the adaptive anti-aliasing as the
    whole frame does (each part renders the rows around it for the
    decision): joined, the same bits (a textured cube, whose texture and
    edges set pixels apart)"""
    args = size(32) + AUTO
    whole, _ = render(tmp, "whole", TEXTURED, *args)
    parts = os.path.join(tmp, "parts")
    for rows in ("0:9", "10:10", "11:31"):
        rc, _, err = run("-o", parts, "--rows", rows, "--threads", "1", *(args + [TEXTURED]))
        assert rc == 0 and "adaptive anti-aliasing" in err, err
    rc, _, err = run("--join", parts)
    assert rc == 0, err
    assert frame_pixels(os.path.join(parts, "frame_0000.hdr")) == frame_pixels(whole)


def test_thesis_profile_and_no_leave_out():
    """profile thesis renders the thesis' RM_MONTE_CARLO_FAST, with no pilot;
    --no-leave-out keeps every part"""
    d = info(*(size(32) + ["--set", "profile=thesis", FELS]))
    assert d["render_mode"] == "RM_MONTE_CARLO_FAST" and d["auto"] is None, d["auto"]
    d = info(*(size(32) + AUTO + ["--no-leave-out", FELS]))
    assert d["render_mode"] == "RM_MONTE_CARLO_FAST", d["auto"]
