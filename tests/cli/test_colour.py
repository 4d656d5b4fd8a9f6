#!/usr/bin/env python3
"""Colour and tone mapping through the command line (issue 14, items 1-2).

    python3 -m pytest tests/cli/test_colour.py [--r ./r] [-k NAME]   (tests/cli/conftest.py)

What is checked, on files written here with tools/mk3ds.py and on the real
assimp files:
* energy conservation keeps a grey specular colour grey (pyramob's gold +
  grey case), and `profile thesis` scales each channel alone (--info);
* the default -t JPEG of cube_with_diffuse_texture.3DS and test1.3ds has,
  over the object's pixels (not black in the rendered frame nor in the
  preview), a mean colour within x0.75..x1.33 of the preview's in every
  channel (the issue's criterion, computed from the images);
* an animation with a fixed light and camera where a cube turns: pixels of
  equal HDR value in the first and last frame differ by at most 2/255 on
  average after the default -t, while a curve per frame (the thesis)
  changes them more;
* -t reads the scene's .cfg named by R_SCENE in the first frame's header,
  or beside a scene named on the command line, in the order default.cfg,
  scene .cfg, --set;
* tools/animate passes its options to the tone mapping as well.
JPEGs are decoded by ffmpeg (an independent decoder), PNGs and .hdr frames
by the readers of test_preview.py and test_render.py (pfstools).
"""
import json
import math
import os
import shutil
import subprocess
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
R = None  # the binary under test: conftest.py binds it (pytest --r PATH, default ./r)
sys.path.insert(0, os.path.join(ROOT, "tools"))
import realfiles  # noqa: E402
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "tools"))
import mk3ds  # noqa: E402
from test_preview import read_png  # noqa: E402
from test_render import read_hdr  # noqa: E402


def run(args, **kw):
    return subprocess.run([R] + args, capture_output=True, text=True, **kw)


def read_jpeg(path):
    """(w, h, flat list of bytes) decoded by ffmpeg"""
    q = subprocess.run(["ffprobe", "-v", "error", "-show_entries", "stream=width,height", "-of",
                        "csv=p=0", path], capture_output=True, text=True, check=True)
    w, h = map(int, q.stdout.strip().split(","))
    raw = subprocess.run(["ffmpeg", "-v", "error", "-i", path, "-f", "rawvideo", "-pix_fmt",
                          "rgb24", "-"], capture_output=True, check=True).stdout
    return w, h, raw[:w * h * 3]


def write_hdr(path, w, h, px, meta=()):
    """flat RGBE (Ward's encoding) with NAME=value header lines"""
    with open(path, "wb") as fp:
        fp.write(b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n")
        for k, v in meta:
            fp.write(("%s=%s\n" % (k, v)).encode())
        fp.write(b"\n-Y %d +X %d\n" % (h, w))
        out = bytearray()
        for i in range(w * h):
            v = px[3 * i:3 * i + 3]
            m = max(v)
            if m < 1e-32:
                out += b"\0\0\0\0"
                continue
            f, e = math.frexp(m)
            s = f * 256.0 / m
            out += bytes([int(v[0] * s), int(v[1] * s), int(v[2] * s), e + 128])
        fp.write(out)


@pytest.fixture(scope="module", autouse=True)
def ffmpeg():
    assert shutil.which("ffmpeg"), "ffmpeg is installed (tools/install-deps): it decodes the JPEGs here"


def box_scene(tmp, name, material, light):
    """tmp/name/name.3ds: a 2 x 2 x 2 box of `material`, an omni light at
    `light`, a camera looking at the box from the front and above"""
    sc = mk3ds.Scene(name, 0, 0)
    sc.add(material)
    v, f = mk3ds.box(2, 2, 2)
    sc.add(mk3ds.Mesh("Box", v, f, material.name))
    sc.add(mk3ds.Omni("Omni", [(0, light)]))
    sc.add(mk3ds.Camera("Camera01", [(0, (0, -8, 3))], [(0, (0, 0, 0))], lens=50))
    path = os.path.join(tmp, name, name + ".3ds")
    sc.write(path)
    return path


def test_grey_specular(tmp):
    """pyramob's case: gold diffuse (display 1, 0.77, 0.34) and a grey
    specular 0.44 at full strength exceed 1 in red; by default ks stays
    grey and kd keeps its ratios; profile thesis turns ks blue"""
    path = box_scene(tmp, "gold", mk3ds.Material("Gold", (1.0, 0.77, 0.34),
                                               specular=(0.44, 0.44, 0.44), shininess=50,
                                               shin_strength=100), (0, -6, 6))

    def mat(extra):
        p = run(["--info"] + extra + [path])
        if p.returncode != 0:
            return None
        return [m for m in json.loads(p.stdout)["materials"] if m["name"] == "Gold"][0]
    m = mat([])
    assert m is not None and max(m["ks"]) - min(m["ks"]) < 1e-12 and m["ks"][0] > 0, (
            "default: the grey specular stays grey after conservation: %s" % (m and m["ks"]))
    if m:
        ratio = [m["kd"][c] / m["kd"][0] for c in range(3)]
        want = [((c + 0.055) / 1.055) ** 2.4 for c in m["diffuse"]]  # sRGB decoded
        assert (all(abs(ratio[c] - want[c] / want[0]) < 1e-6 for c in range(3)) and
                abs(m["kd"][0] + m["ks"][0] - 1) < 1e-9), (
                "default: kd keeps its hue, red sums to 1: kd %s ks %s" % (m["kd"], m["ks"]))
    t = mat(["--set", "profile=thesis"])
    assert t is not None and t["ks"][2] > t["ks"][0] + 0.05, (
            "profile thesis: each channel alone, the grey turns blue: %s" % (t and t["ks"]))


def test_shininess_zero_no_highlight(tmp):
    """mar_rifle.3ds's material: olive diffuse, specular 229/255 at
    strength 100 % but shininess 0.  assimp reads it as Gouraud shading,
    without a highlight; so does the default (ks 0, and the rendered
    object keeps the olive's hue: blue well under green), while
    highlight_rule stored (profile thesis) keeps ks = specular x strength,
    whose exponent-1 sheen greys the object"""
    path = box_scene(tmp, "rifle", mk3ds.Material("Camo", (0.35, 0.36, 0.22),
                                                specular=(0.898, 0.898, 0.898), shininess=0,
                                                shin_strength=100), (2, -6, 6))

    def look(extra):
        p = run(["--info"] + extra + [path])
        assert p.returncode == 0, p.stderr
        ks = [m for m in json.loads(p.stdout)["materials"] if m["name"] == "Camo"][0]["ks"]
        out = os.path.join(tmp, "out%d" % len(extra))
        p = run(["-o", out, "--set", "res_x=32", "--set", "res_y=32", "--set",
                 "render_mode=RM_DIRECT_LIGHT", "--set", "default_light=0"] + extra + [path])
        assert p.returncode == 0, p.stderr
        _, _, rows = read_hdr(os.path.join(out, "frame_0000.hdr"))
        px = [v for row in rows for v in row if max(v) > 0]
        return ks, [sum(v[c] for v in px) / len(px) for c in range(3)]
    ks, m = look([])
    assert ks == [0, 0, 0], "shininess 0: no highlight, ks %s" % ks
    assert m[2] < 0.6 * m[1], "the object keeps the olive's hue: mean RGB %s" % m
    ks, m = look(["--set", "highlight_rule=stored"])
    assert min(ks) > 0.5 and m[2] > 0.8 * m[1], (
        "highlight_rule stored: ks %s, a grey sheen: mean RGB %s" % (ks, m))
    ks2, _ = look(["--set", "profile=thesis"])
    assert min(ks2) > 0.5, "profile thesis keeps the stored ks: %s" % ks2


def object_means(hdr, png, jpg):
    """mean colour of the JPEG and of the preview over the pixels that are
    not black in the rendered frame nor in the preview"""
    w, h, rows = hdr
    pw, ph, prow = png
    jw, jh, jraw = jpg
    assert (w, h) == (pw, ph) == (jw, jh)
    sj, sp, n = [0.0] * 3, [0.0] * 3, 0
    for y in range(h):
        for x in range(w):
            if max(rows[y][x]) > 0 and max(prow[y][x]) > 0:
                n += 1
                for c in range(3):
                    sj[c] += jraw[3 * (y * w + x) + c]
                    sp[c] += prow[y][x][c]
    return n, [s / max(n, 1) for s in sj], [s / max(n, 1) for s in sp]


@pytest.mark.usefixtures("not_asan")  # analytic values: the release builds
def test_preview_ratio(tmp):
    """the issue's criterion on the real files: the default -t JPEG against
    the preview, over the object's pixels, within x0.75..x1.33 per channel
    (frame 0 at the default resolution; the other options at their
    defaults)"""
    for name in ("cube_with_diffuse_texture.3DS", "test1.3ds"):
        scene = realfiles.path("3DS/" + name)
        if not os.path.exists(scene):
            pytest.fail("%s is there" % scene)
        out = os.path.join(tmp, "ratio_" + name)
        p = run(["-o", out, "-f", "0:0", scene])
        q = run(["-p", "-o", out, "-f", "0:0", scene])
        t = run(["-t", out])
        if p.returncode or q.returncode or t.returncode:
            pytest.fail("%s renders, previews and tone-maps: %s %s %s" % (
                      name, p.stderr[-200:], q.stderr[-200:], t.stderr[-200:]))
        n, mj, mp = object_means(read_hdr(os.path.join(out, "frame_0000.hdr")),
                                 read_png(os.path.join(out, "preview", "frame_0000.png")),
                                 read_jpeg(os.path.join(out, "frame_0000.jpg")))
        ratio = [mj[c] / mp[c] if mp[c] > 0 else 0 for c in range(3)]
        print("%s: %d object pixels, -t mean %s, preview mean %s, ratio %s" % (
            name, n, ["%.1f" % v for v in mj], ["%.1f" % v for v in mp],
            ["%.3f" % v for v in ratio]))
        assert n > 1000 and all(0.75 <= r <= 1.33 for r in ratio), (
                "%s: -t against preview within x0.75..x1.33: %s" % (name, ratio))


def turning_cube(tmp, last=12):
    """a floor and a back wall, a fixed omni light and camera, a shiny cube
    that turns from showing an edge (frame 0) to showing a face to the
    light and the camera (frame `last`): its highlight raises the frame's
    maximum sixfold and its mean by three quarters"""
    sc = mk3ds.Scene("turn", 0, last)
    sc.add(mk3ds.Material("Floor", (0.7, 0.7, 0.7)), mk3ds.Material("Wall", (0.6, 0.55, 0.5)),
           mk3ds.Material("Cube", (0.8, 0.2, 0.1), specular=(1, 1, 1), shininess=60,
                          shin_strength=100))
    sc.add(mk3ds.quad_mesh("Floor", 20, 20, "Floor", (0, 0, 0), "+z"),
           mk3ds.quad_mesh("Wall", 20, 10, "Wall", (0, 6, 5), "-y"))
    v, f = mk3ds.box(4, 4, 4)
    sc.add(mk3ds.Mesh("Cube", v, f, "Cube", pos=[(0, (0, 0, 2))],
                      rot=[(0, (0, 0, 1), 45), (last, (0, 0, 1), -45)]))
    sc.add(mk3ds.Omni("Omni", [(0, (0, -9, 2.5))]))
    sc.add(mk3ds.Camera("Camera01", [(0, (0, -14, 4))], [(0, (0, 0, 2))], lens=35))
    path = os.path.join(tmp, "turn", "turn.3ds")
    sc.write(path)
    with open(os.path.join(tmp, "turn", "turn.cfg"), "w") as fp:
        fp.write("render_mode RM_DIRECT_LIGHT\nres_x 96\nres_y 72\n")
    return path


def first_last_difference(out, last):
    """mean |JPEG difference| (0..255) over the pixels whose HDR value is the
    same in the first and the last frame, and their number"""
    _, _, a = read_hdr(os.path.join(out, "frame_0000.hdr"))
    _, _, b = read_hdr(os.path.join(out, "frame_%04d.hdr" % last))
    w, h, ja = read_jpeg(os.path.join(out, "frame_0000.jpg"))
    _, _, jb = read_jpeg(os.path.join(out, "frame_%04d.jpg" % last))
    tot, n = 0, 0
    for y in range(h):
        for x in range(w):
            if a[y][x] == b[y][x] and max(a[y][x]) > 0:
                i = 3 * (y * w + x)
                tot += sum(abs(ja[i + c] - jb[i + c]) for c in range(3)) / 3.0
                n += 1
    return tot / max(n, 1), n


def test_sequence_curve(tmp):
    """pixels of equal HDR value in the first and last frame of an animation
    with fixed lights differ by at most 2/255 on average after the default
    -t (one curve for the sequence); a curve per frame changes them more"""
    last = 12
    path = turning_cube(tmp, last)
    out = os.path.join(tmp, "turn_out")
    p = run(["-o", out, path])
    assert p.returncode == 0, "the turning cube renders: %s" % p.stderr[-200:]
    if p.returncode:
        return
    means = []
    for f in (0, last):  # the frames do differ: the statistics change
        _, _, rows = read_hdr(os.path.join(out, "frame_%04d.hdr" % f))
        means.append(sum(sum(px) for row in rows for px in row))
    t = run(["-t", out])
    d, n = first_last_difference(out, last)
    print("turning cube: HDR sum changes by %.1f %%; %d pixels of equal HDR value, mean JPEG "
          "difference %.3f/255 (one curve)" % (100 * (means[1] / means[0] - 1), n, d))
    assert t.returncode == 0 and n > 1000 and d <= 2.0, (
            "one curve: equal HDR pixels differ by %.3f/255 on average (<= 2)" % d)
    # Drago's curve per frame pumps: the test can fail
    t = run(["-t", out, "--set", "tone_curve=frame", "--set", "tone_operator=drago03"])
    d2, n2 = first_last_difference(out, last)
    print("turning cube, Drago's curve per frame: mean JPEG difference %.3f/255" % d2)
    assert t.returncode == 0 and d2 > 5 * max(d, 1), ("Drago's curve per frame changes them "
            "more: %.3f" % d2)
    # and Drago's curve over the whole sequence holds them too
    t = run(["-t", out, "--set", "tone_operator=drago03"])
    d3, _ = first_last_difference(out, last)
    assert t.returncode == 0 and d3 <= 2.0, ("Drago's curve over the sequence: %.3f/255 (<= 2)"
            % d3)


def jpeg_means(d, n, w=8, h=8):
    """the mean byte of each of d/frame_0000.jpg .. frame_{n-1}.jpg (w x h),
    decoded by one ffmpeg"""
    raw = subprocess.run(["ffmpeg", "-v", "error", "-i", os.path.join(d, "frame_%04d.jpg"),
                          "-frames:v", str(n), "-f", "rawvideo", "-pix_fmt", "rgb24", "-"],
                         capture_output=True, check=True).stdout
    size = w * h * 3
    assert len(raw) == n * size, (len(raw), n * size)
    return [sum(raw[k * size:(k + 1) * size]) / size for k in range(n)]


def test_sequence_exposure_not_on_sky(tmp):
    """one exposure for a sequence, from the frames whose meter saw the
    lights: 40 frames metered at white 1 (R_WHITE_LIGHTS 0.8), then 60
    that see only surfaces the sky lights (R_WHITE 0.2, R_WHITE_LIGHTS 0:
    TargetCameraAnim's frames 78-300), every frame radiance 0.5 grey.  The
    median of all frames' whites was the sky's 0.2, every frame 2.5 times
    over white (JPEG 255); exposed at 1, 0.5 is sRGB 188 in every frame"""
    d = os.path.join(tmp, "sky_seq")
    os.makedirs(d)
    for k in range(100):
        meta = [("R_WHITE", "1"), ("R_WHITE_LIGHTS", "0.8")] if k < 40 else \
            [("R_WHITE", "0.2"), ("R_WHITE_LIGHTS", "0")]
        write_hdr(os.path.join(d, "frame_%04d.hdr" % k), 8, 8, [0.5] * 192, meta)
    p = run(["-t", d])
    assert p.returncode == 0, p.stderr
    want = 255 * (1.055 * 0.5 ** (1 / 2.4) - 0.055)
    means = jpeg_means(d, 100)
    for k in (0, 39, 40, 99):
        assert abs(means[k] - want) < 2, "frame %d: JPEG mean %.1f, exposed at white 1: %.1f" % (
            k, means[k], want)


def test_sequence_exposure_follows_slowly(tmp):
    """where the lit frames' whites differ by far (1 for frames 0-49, 8 for
    50-99) the exposure follows them over about a second, not in a jump:
    a grey of radiance 0.4 in every frame moves by at most 6/255 from one
    frame to the next (a curve per frame jumps by over 100), and 40 frames
    on each side of the change it is within 3 of its own frame's exposure"""
    d = os.path.join(tmp, "walk")
    os.makedirs(d)
    for k in range(100):
        w = 1 if k < 50 else 8
        write_hdr(os.path.join(d, "frame_%04d.hdr" % k), 8, 8, [0.4] * 192,
                  [("R_WHITE", "%g" % w), ("R_WHITE_LIGHTS", "%g" % (0.8 * w))])

    def enc(v):
        return 255 * (1.055 * min(v, 1) ** (1 / 2.4) - 0.055)
    for extra, most in (([], 6), (["--set", "tone_curve=frame"], None)):
        p = run(["-t", d] + extra)
        assert p.returncode == 0, p.stderr
        means = jpeg_means(d, 100)
        steps = [abs(means[k + 1] - means[k]) for k in range(99)]
        if most is None:  # the test can fail: a curve per frame jumps
            assert max(steps) > 100, max(steps)
            continue
        assert max(steps) <= most, "the largest step between frames: %.1f/255" % max(steps)
        assert abs(means[5] - enc(0.4)) < 3 and abs(means[94] - enc(0.05)) < 3, (
            "away from the change each frame is exposed by its own white: %.1f (%.1f), "
            "%.1f (%.1f)" % (means[5], enc(0.4), means[94], enc(0.05)))


def test_flicker_tool(tmp):
    """tools/flicker.py on written sequences: noise drawn afresh in every
    frame (standard deviation 0.05 of a grey of 1) reads about 0.05 of HDR
    flicker; the same noise held still in every frame, 0"""
    import random
    rng = random.Random(7)
    w = h = 16
    for kind in ("fresh", "still"):
        fixed = [[rng.gauss(0, 0.05) for _ in range(w * h)] for _ in range(2)]
        for seed in (0, 1):
            d = os.path.join(tmp, "%s%d" % (kind, seed))
            os.makedirs(d)
            for k in range(12):
                noise = fixed[seed] if kind == "still" else [rng.gauss(0, 0.05)
                                                            for _ in range(w * h)]
                px = [v for e in noise for v in (1 + e,) * 3]
                write_hdr(os.path.join(d, "frame_%04d.hdr" % k), w, h, px)
        p = subprocess.run([sys.executable, os.path.join(ROOT, "tools", "flicker.py"),
                            os.path.join(tmp, kind + "0"), os.path.join(tmp, kind + "1")],
                           capture_output=True, text=True)
        assert p.returncode == 0, p.stderr
        got = dict(zip(p.stdout.split()[::2], p.stdout.split()[1::2]))
        f = float(got["hdr_flicker"])
        if kind == "fresh":
            assert 0.04 < f < 0.06, "fresh noise of 0.05: flicker %.4f" % f
        else:
            assert f < 0.004, "a still pattern: flicker %.4f (RGBE rounding only)" % f


def test_flicker_oracle(tmp):
    """tools/flicker.py --oracle K: the still pixels' mean over 2K+1
    frames takes fresh noise's flicker down to a small part of itself (a
    running mean over 7 frames: about 0.12 of it away from the ends);
    where the --still render changes in every frame, nothing is averaged
    and the flicker stays as it was"""
    import random
    rng = random.Random(11)
    w = h = 16
    for seed in (0, 1):
        d = os.path.join(tmp, "r%d" % seed)
        os.makedirs(d)
        for k in range(16):
            px = [v for _ in range(w * h) for v in (1 + rng.gauss(0, 0.05),) * 3]
            write_hdr(os.path.join(d, "frame_%04d.hdr" % k), w, h, px)
    for kind in ("still", "moving"):
        d = os.path.join(tmp, kind)
        os.makedirs(d)
        for k in range(16):
            v = 1.0 if kind == "still" else 1.0 + 0.1 * k
            write_hdr(os.path.join(d, "frame_%04d.hdr" % k), w, h, [v] * (3 * w * h))
        p = subprocess.run([sys.executable, os.path.join(ROOT, "tools", "flicker.py"),
                            os.path.join(tmp, "r0"), os.path.join(tmp, "r1"), "--still", d,
                            "--oracle", "3", "--r", R], capture_output=True, text=True)
        assert p.returncode == 0, p.stderr
        lines = p.stdout.splitlines()
        raw, filt = (float(t[t.index("hdr_flicker") + 1]) for t in (ln.split() for ln in lines))
        if kind == "still":
            assert filt < 0.3 * raw, "the oracle's mean: flicker %.4f of %.4f" % (filt, raw)
        else:
            assert abs(filt - raw) < 0.05 * raw, "nothing still: %.4f against %.4f" % (filt, raw)
    # the oracle's frames keep their headers: R_WHITE sets -t's exposure, so
    # they are exposed as the frames they average (pfstools' writer alone
    # drops it, and -t then exposes by the 99th percentile, 1.0 here where
    # R_WHITE says 0.4: 2.5 times darker)
    for seed in (0, 1):
        d = os.path.join(tmp, "w%d" % seed)
        os.makedirs(d)
        for k in range(5):
            px = [v for i in range(w * h) for v in (0.1 + 0.9 * (i % 7 == 0),) * 3]
            write_hdr(os.path.join(d, "frame_%04d.hdr" % k), w, h, px, [("R_WHITE", "0.4")])
        assert run(["-q", "-t", d]).returncode == 0
    p = subprocess.run([sys.executable, os.path.join(ROOT, "tools", "flicker.py"),
                        os.path.join(tmp, "w0"), os.path.join(tmp, "w1"), "--still",
                        os.path.join(tmp, "still"), "--oracle", "1", "--r", R, "--keep",
                        os.path.join(tmp, "wo")], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    src = jpeg_means(os.path.join(tmp, "w0"), 5, w, h)
    orc = jpeg_means(os.path.join(tmp, "wo", "oracle1_1"), 5, w, h)
    assert all(abs(a - b) < 1 for a, b in zip(src, orc)), (src, orc)


def test_jpeg_hold(tmp):
    """-t's JPEGs of a sequence hold their quantization (jpeg_hold 0.5, the
    default): frames of a ramp whose noise barely changes (0.05 % of the
    value, a tenth of a level) keep their bits nearly everywhere, where
    plain rounding (jpeg_hold 0, profile thesis) flips some in every frame;
    a real change (a square 40 % brighter in frame 3) comes through as
    plainly; and each held JPEG is within a level, on average, of the
    plain one"""
    import random
    rng = random.Random(5)
    w, h = 48, 32
    base = [0.02 + 0.6 * ((i % w) + (i // w)) / (w + h) for i in range(w * h)]
    noise = [rng.gauss(0, 0.02) for _ in range(w * h)]
    square = [16 <= i % w < 32 and 8 <= i // w < 24 for i in range(w * h)]
    seq = []
    for k in range(6):
        px = []
        for i in range(w * h):
            v = base[i] * (1 + noise[i]) * (1 + 0.0005 * rng.gauss(0, 1))
            v *= 1.4 if (k >= 3 and square[i]) else 1
            px += [v, 0.9 * v, 0.7 * v]
        seq.append(px)
    dirs = {}
    thesis = ["--set", "profile=thesis", "--set", "tone_mapper=builtin"]
    for tag, sets in (("held", []), ("plain", ["--set", "jpeg_hold=0"]), ("thesis", thesis),
                      ("thesis_plain", thesis + ["--set", "jpeg_hold=0"]),
                      ("thesis_held", thesis + ["--set", "jpeg_hold=0.5"])):
        d = dirs[tag] = os.path.join(tmp, tag)
        os.makedirs(d)
        for k in range(6):
            write_hdr(os.path.join(d, "frame_%04d.hdr" % k), w, h, seq[k], [("R_WHITE", "1")])
        t = run(["-q", "-t", d] + sets)
        assert t.returncode == 0, t.stderr
    assert jpegs(dirs["thesis"]) == jpegs(dirs["thesis_plain"]) != jpegs(dirs["thesis_held"]), (
        "profile thesis: plain rounding")
    frames = {tag: [read_jpeg(os.path.join(d, "frame_%04d.jpg" % k))[2] for k in range(6)]
              for tag, d in dirs.items()}

    def moved(fs, k):
        """pixels of frame k unlike frame k - 1 away from the square's blocks"""
        return sum(1 for i in range(w * h)
                   if not (8 <= i % w < 40 and 0 <= i // w < 32)
                   and fs[k][3 * i:3 * i + 3] != fs[k - 1][3 * i:3 * i + 3])
    held = sum(moved(frames["held"], k) for k in (1, 2, 4, 5))
    plain = sum(moved(frames["plain"], k) for k in (1, 2, 4, 5))
    assert plain > 50 and held * 5 < plain, "still pixels moved: held %d, plain %d" % (held, plain)

    def rise(fs):
        return sum(fs[3][3 * i + 1] - fs[2][3 * i + 1] for i in range(w * h) if square[i]) / 256
    assert abs(rise(frames["held"]) - rise(frames["plain"])) < 2, (rise(frames["held"]),
                                                                    rise(frames["plain"]))
    assert rise(frames["plain"]) > 20
    # a held frame errs by little more than a plain one
    for k in range(6):
        a, b = frames["held"][k], frames["plain"][k]
        err = sum(abs(x - y) for x, y in zip(a, b)) / len(a)
        assert err < 1.0, "frame %d: held and plain differ by %.2f levels" % (k, err)


def flat_frames(d, n, meta=()):
    """n frames of a ramp, each with the header lines `meta`"""
    os.makedirs(d, exist_ok=True)
    w, h = 32, 16
    for k in range(n):
        px = []
        for y in range(h):
            for x in range(w):
                v = 0.01 * 10 ** (3.0 * (x + y + k) / (w + h))
                px += [v, 0.8 * v, 0.5 * v]
        write_hdr(os.path.join(d, "frame_%04d.hdr" % k), w, h, px, meta)


def jpegs(d):
    return [open(os.path.join(d, f), "rb").read() for f in sorted(os.listdir(d))
            if f.endswith(".jpg")]


def test_scene_cfg(tmp):
    """-t reads the scene's .cfg: the one beside R_SCENE of the first frame,
    or beside a scene named on the command line; default.cfg first, then
    the scene's, then --set"""
    scene_dir = os.path.join(tmp, "sc")
    sc = mk3ds.Scene("sc", 0, 0)
    sc.add(mk3ds.Material("M", (0.5, 0.5, 0.5)))
    v, f = mk3ds.box(1, 1, 1)
    sc.add(mk3ds.Mesh("B", v, f, "M"))
    scene = os.path.join(scene_dir, "sc.3ds")
    sc.write(scene)
    with open(os.path.join(scene_dir, "sc.cfg"), "w") as fp:
        fp.write("output_encoding gamma\ngamma_correction 1.0\nexposure -1\n")
    want = {}
    for tag, sets in (("plain", []),
                      ("cfg", ["output_encoding=gamma", "gamma_correction=1.0", "exposure=-1"]),
                      ("cfg_then_set", ["output_encoding=gamma", "gamma_correction=1.0",
                                        "exposure=0.5"])):
        d = os.path.join(tmp, "want_" + tag)
        flat_frames(d, 2)
        p = run(["-t", d] + sum([["--set", s] for s in sets], []))
        assert p.returncode == 0, "-t %s: %s" % (tag, p.stderr[-200:])
        want[tag] = jpegs(d)
    assert want["plain"] != want["cfg"] != want["cfg_then_set"], "the three settings differ"
    d = os.path.join(tmp, "meta")
    flat_frames(d, 2, [("R_SCENE", os.path.abspath(scene))])
    p = run(["-t", d])
    assert p.returncode == 0 and jpegs(d) == want["cfg"], (
            "-t DIR reads the .cfg beside the first frame's R_SCENE: %s" % p.stderr[-200:])
    p = run(["-t", d, "--set", "exposure=0.5"])
    assert p.returncode == 0 and jpegs(d) == want["cfg_then_set"], "--set comes after it"
    d = os.path.join(tmp, "named")
    flat_frames(d, 2)
    p = run(["-t", d, scene])
    assert p.returncode == 0 and jpegs(d) == want["cfg"], (
            "-t DIR SCENE.3ds reads the .cfg beside the scene: %s" % p.stderr[-200:])
    # default.cfg in the current directory comes first: the scene's .cfg
    # overrides its exposure
    cwd = os.path.join(tmp, "cwd")
    os.makedirs(cwd)
    with open(os.path.join(cwd, "default.cfg"), "w") as fp:
        fp.write("exposure 2\ntone_curve frame\n")
    flat_frames(os.path.join(cwd, "frames"), 2)
    p = run(["-t", "frames", scene], cwd=cwd)
    w2 = os.path.join(tmp, "want_order")
    flat_frames(w2, 2)
    run(["-t", w2, "--set", "tone_curve=frame", "--set", "output_encoding=gamma",
         "--set", "gamma_correction=1.0", "--set", "exposure=-1"])
    assert p.returncode == 0 and jpegs(os.path.join(cwd, "frames")) == jpegs(w2), (
            "default.cfg, then the scene's .cfg: %s" % p.stderr[-200:])
    p = run(["-t", d, os.path.join(tmp, "nothere.3ds")])
    assert p.returncode == 1 and "nothere.3ds" in p.stderr, ("a missing scene is an error: "
            + p.stderr)
    d = os.path.join(tmp, "gone")
    flat_frames(d, 1, [("R_SCENE", os.path.join(tmp, "moved", "sc.3ds"))])
    p = run(["-t", d])
    assert p.returncode == 0 and "not there" in p.stderr, ("a scene that moved is a note: "
            + p.stderr)


def test_animate_forwards(tmp):
    """tools/animate gives its options to the tone mapping too: its JPEGs
    are those of ./r -t with the same options, not of the defaults"""
    path = turning_cube(tmp, 2)
    out = os.path.join(tmp, "animate_out")
    opts = ["--set", "res_x=40", "--set", "res_y=30", "--set", "exposure=1.5",
            "--set", "output_encoding=gamma"]
    env = dict(os.environ, R=R)
    p = subprocess.run([os.path.join(ROOT, "tools", "animate"), path, out, "--"] + opts,
                       capture_output=True, text=True, env=env)
    assert p.returncode == 0, "animate runs: %s" % p.stderr[-300:]
    got = [open(os.path.join(out, "frame_%04d.jpg" % f), "rb").read() for f in range(3)]
    for tag, extra in (("same", opts), ("defaults", [])):
        d = os.path.join(tmp, "again_" + tag)
        os.makedirs(d)
        for f in range(3):
            shutil.copy(os.path.join(out, "frame_%04d.hdr" % f), d)
        run(["-t", d] + extra + [path])
        again = [open(os.path.join(d, "frame_%04d.jpg" % f), "rb").read() for f in range(3)]
        if tag == "same":
            assert again == got, "animate's JPEGs are those of -t with its options"
        else:
            assert again != got, "and not those of -t without them"


if __name__ == "__main__":
    import harness
    sys.exit(harness.main(__file__))
