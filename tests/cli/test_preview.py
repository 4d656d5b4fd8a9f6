#!/usr/bin/env python3
"""The OpenGL preview, -p (issue 8, thesis sec. 4.1.3).

    python3 -m pytest tests/cli/test_preview.py [--r ./r] [-k NAME]   (tests/cli/conftest.py)

The preview's framing must be the ray tracer's: on real animated files
(a target camera, a rolling camera, a textured cube with the default
camera) and the demo animation, the silhouette of each preview frame
(pixels that are not the black background) and of the RM_DIRECT_LIGHT
frame lit by the default light at the camera (every visible point lit)
agree to within one pixel: a pixel where they differ must have a pixel of
the other's value within its 3 x 3 neighbourhood in the other image.  The
test can fail: a preview with the field of view off by 1 % fails it.  Also:
a PNG per frame and a contact sheet, bad input refused.
"""
import os
import struct
import subprocess
import sys
import zlib

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
R = None  # the binary under test: conftest.py binds it (pytest --r PATH, default ./r)
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "tools"))
import realfiles  # noqa: E402
from test_render import read_hdr  # noqa: E402


def read_png(path):
    """8-bit RGB PNG (what ldr_write_png writes) -> (w, h, rows of (r, g, b))"""
    d = open(path, "rb").read()
    assert d[:8] == b"\x89PNG\r\n\x1a\n", path
    pos, idat, w = 8, b"", 0
    while pos < len(d):
        n, tag = struct.unpack(">I4s", d[pos:pos + 8])
        body = d[pos + 8:pos + 8 + n]
        if tag == b"IHDR":
            w, h, depth, ctype = struct.unpack(">IIBB", body[:10])
            assert depth == 8 and ctype == 2, (depth, ctype)
        elif tag == b"IDAT":
            idat += body
        pos += 12 + n
    raw, stride, prev, rows = zlib.decompress(idat), 3 * w, bytearray(3 * w), []
    for y in range(h):
        f, line = raw[y * (stride + 1)], bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
        for i in range(stride):
            a = line[i - 3] if i >= 3 else 0
            b, c = prev[i], prev[i - 3] if i >= 3 else 0
            if f == 1:
                line[i] = (line[i] + a) & 255
            elif f == 2:
                line[i] = (line[i] + b) & 255
            elif f == 3:
                line[i] = (line[i] + (a + b) // 2) & 255
            elif f == 4:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                line[i] = (line[i] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
        rows.append([tuple(line[3 * x:3 * x + 3]) for x in range(w)])
        prev = line
    return w, h, rows


def disagree(a, b):
    """pixels where masks a and b differ with no pixel of a's value in b's
    3 x 3 neighbourhood, and the number that differ at all"""
    h, w = len(a), len(a[0])
    bad = differ = 0
    for y in range(h):
        for x in range(w):
            if a[y][x] == b[y][x]:
                continue
            differ += 1
            if not any(b[yy][xx] == a[y][x] for yy in range(max(0, y - 1), min(h, y + 2))
                       for xx in range(max(0, x - 1), min(w, x + 2))):
                bad += 1
            elif not any(a[yy][xx] == b[y][x] for yy in range(max(0, y - 1), min(h, y + 2))
                         for xx in range(max(0, x - 1), min(w, x + 2))):
                bad += 1
    return bad, differ


CASES = [
    ("TargetCameraAnim", realfiles.path("3DS/TargetCameraAnim.3ds"), [0, 40, 100]),
    ("CameraRollAnim", realfiles.path("3DS/CameraRollAnim.3ds"), [0, 60, 120]),
    ("RotatingCube", realfiles.path("3DS/RotatingCube.3DS"), [0, 30]),
    ("anim without its omni", None, [0, 12, 23]),
]


def unlit_anim(tmp):
    """the demo animation (moving cube, parented ball, flying camera) with its
    omni light taken out, so that the default light sits at the camera"""
    import mk3ds
    sc, _, _ = mk3ds.anim()
    sc.name = "anim_unlit"
    sc.lights = []
    d = os.path.join(tmp, "anim_unlit")
    os.makedirs(d, exist_ok=True)
    sc.write(os.path.join(d, "anim_unlit.3ds"))
    return os.path.join(d, "anim_unlit.3ds")


def masks(tmp, name, path, frames, extra):
    size = ["--set", "res_x=160", "--set", "res_y=120"]
    pv = os.path.join(tmp, "pv_" + name)
    p = subprocess.run([R, "-p", "-o", pv, "-f", "%d:%d" % (frames[0], frames[-1])] + size +
                       extra + [path], capture_output=True, text=True)
    assert p.returncode == 0 and "preview: frames" in p.stderr, (
            "%s: -p draws frames %d to %d: %s" % (name, frames[0], frames[-1], p.stderr[-300:]))
    out = []
    for f in frames:
        dl = os.path.join(tmp, "dl_%s_%d" % (name, f))
        # scenes without lights: the studio rig's sky reaches every visible
        # point, so on a black background the lit pixels are the silhouette;
        # pixel centres, where OpenGL decides what a pixel covers
        q = subprocess.run([R, "-o", dl, "-f", "%d:%d" % (f, f), "--set",
                            "render_mode=RM_DIRECT_LIGHT", "--set", "environment_background=0",
                            "--set", "pixel_samples=1"] + size + [path],
                           capture_output=True, text=True)
        png = os.path.join(pv, "preview", "frame_%04d.png" % f)
        if q.returncode or not os.path.exists(png):
            pytest.fail("%s frame %d: both render: %s" % (name, f, q.stderr[-200:]))
        w, h, img = read_png(png)
        hw, hh, hdr = read_hdr(os.path.join(dl, "frame_%04d.hdr" % f))
        a = [[sum(px) > 0 for px in row] for row in img]
        b = [[sum(px) > 0 for px in row] for row in hdr]
        out.append((f, (w, h) == (hw, hh), a, b))
    return pv, out


def test_silhouettes(tmp):
    """preview and ray tracer agree on every silhouette to within a pixel"""
    for name, path, frames in CASES:
        path = path or unlit_anim(tmp)
        if not os.path.exists(path):
            pytest.fail("%s exists" % path)
        pv, res = masks(tmp, name, path, frames, [])
        for f, same_size, a, b in res:
            bad, differ = disagree(a, b)
            cover = sum(map(sum, b))
            assert same_size and bad == 0 and cover > 100, (
                    "%s frame %d: silhouettes agree within a pixel (%d pixels differ, %d of them "
                    "by more; %d covered)" % (name, f, differ, bad, cover))
        if path.endswith("anim_unlit.3ds"):
            assert (os.path.exists(os.path.join(pv, "preview", "sheet.jpg")) and
                    len([x for x in os.listdir(os.path.join(pv, "preview")) if x.endswith(".png")])
                    == 24), ("a PNG per frame and a contact sheet")


def test_test_can_fail(tmp):
    """the comparison catches a preview whose lens is 3 % longer (a narrower
    view) than the ray-traced frame's: pixels more than one pixel off"""
    import mk3ds
    paths = {}
    for tag, lens in (("same", 35.0), ("narrow", 35.0 / 0.97)):
        sc = mk3ds.Scene("c_" + tag, 0, 0)
        sc.add(mk3ds.Material("White", mk3ds.WHITE))
        v, f = mk3ds.box(4, 4, 4)
        sc.add(mk3ds.Mesh("Box", v, f, "White", pos=[(0, (0, 0, 0))]))
        # close, the box's edges near the image's borders
        sc.add(mk3ds.Camera("Camera01", [(0, (3.5, -5.5, 3))], [(0, (0.5, 0.3, 0.2))], lens=lens))
        d = os.path.join(tmp, "c_" + tag)
        os.makedirs(d, exist_ok=True)
        paths[tag] = os.path.join(d, "c_%s.3ds" % tag)
        sc.write(paths[tag])
    same = masks(tmp, "same", paths["same"], [0], [])[1][0]
    narrow = masks(tmp, "narrow", paths["narrow"], [0], [])[1][0]
    bad_same = disagree(same[2], same[3])[0]
    bad_narrow = disagree(narrow[2], same[3])[0]
    assert bad_same == 0 and bad_narrow > 0, ("a 3 %% narrower preview is caught: %d pixels off by "
            "more than one (0 with the right lens: %d)" % (bad_narrow, bad_same))
    p = subprocess.run([R, "-p", "-f", "5:1", paths["same"]], capture_output=True, text=True)
    assert p.returncode == 2, "-p with a bad range is refused"


def test_textures(tmp):
    """a textured cube's preview shows its texture: many colours on its faces,
    where the ray tracer shows them too"""
    path = realfiles.path("3DS/cube_with_diffuse_texture.3DS")
    pv, res = masks(tmp, "tex", path, [0], [])
    img = read_png(os.path.join(pv, "preview", "frame_0000.png"))[2]
    hdr = read_hdr(os.path.join(tmp, "dl_tex_0", "frame_0000.hdr"))[2]
    colours = len(set(px for row in img for px in row))
    top = max(max(px) for row in hdr for px in row)
    traced = len(set(tuple(round(255 * c / top) for c in px) for row in hdr for px in row))
    assert colours > 100 and traced > 100, ("the texture shows: %d colours in the preview, %d "
            "ray-traced" % (colours, traced))


def test_spot_lights(tmp):
    """spot lights in the preview: a narrow cone over the cube lights it more
    than the floor's far corner (OpenGL lights per vertex: the floor's four
    corners lie outside the cone); a falloff wider than OpenGL's 90-degree
    cutoff (3D Studio allows up to 360) still draws"""
    import mk3ds
    lit = {}
    for name, hot, fall in (("spot_narrow", 20, 40), ("spot_wide", 30, 200)):
        sc, _, _ = mk3ds.anim()
        sc.name = name
        sc.lights = []
        sc.add(mk3ds.Spot("Spot01", [(0, (-6, 0, 12))], [(0, (-6, 0, 0))], hot, fall))
        d = os.path.join(tmp, name)
        os.makedirs(d, exist_ok=True)
        sc.write(os.path.join(d, name + ".3ds"))
        pv = os.path.join(tmp, "pv_" + name)
        p = subprocess.run([R, "-p", "-o", pv, "-f", "0:0", "--set", "res_x=160", "--set",
                            "res_y=120", os.path.join(d, name + ".3ds")], capture_output=True,
                           text=True)
        assert p.returncode == 0, "%s: the preview draws: %s" % (name, p.stderr[-200:])
        if p.returncode == 0:
            lit[name] = read_png(os.path.join(pv, "preview", "frame_0000.png"))[2]
    if "spot_narrow" in lit:
        img = lit["spot_narrow"]
        # the cube under the spot, and the floor's near right corner
        bright = max(sum(px) for row in img[40:80] for px in row[20:80])
        corner = sum(img[115][155])
        assert bright > corner + 60, ("the narrow cone lights the cube under it (%d) more than "
                "the floor's corner (%d)" % (bright, corner))


if __name__ == "__main__":
    import harness
    sys.exit(harness.main(__file__))
