#!/usr/bin/env python3
"""A .3ds material's maps beside its diffuse texture (issue 26, item 3).

    python3 -m pytest tests/cli/test_maps.py [--r ./r] [-k NAME]   (tests/cli/conftest.py)

What is checked, on scenes written here with tools/mk3ds.py and on the
real cube_with_specular_texture.3DS:
* a specular map (0xA204) is read, found and shown: the real file's black
  cube gets its map's colours in the highlight (it was grey: the map was
  ignored without a word);
* an opacity map (0xA210) cuts holes: through its black half the camera
  sees the wall behind, lit by the light through the hole (shadow rays
  pass the same holes), while its white half is the plane's colour;
* a bump map (0xA230) tilts the normal as the height's gradient says: a
  ramp of 1/3 a texel lit by a distant light at 45 degrees from either
  side gives cos(45 +- 18.43 degrees) / cos(45 degrees) of the flat
  plane's radiance (0.632 and 1.265);
* self-illumination (0xA084, and its map 0xA33D) is seen and lights
  nothing: a glowing square of kd 0.5 facing away from the only light has
  radiance glow x kd x light_power / 1000 in RM_DIRECT_LIGHT,
  RM_MONTE_CARLO_FAST and RM_PATH_TRACING, and the white square facing it
  stays black;
* maps the renderer has no place for (shininess, a second texture, masks)
  are named in one warning each; a map that is not beside the scene is a
  warning, and the frame is rendered.
"""
import json
import os
import struct
import subprocess
import sys
import zlib

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
R = None  # the binary under test: conftest.py binds it (pytest --r PATH, default ./r)
sys.path.insert(0, os.path.join(ROOT, "tools"))
import mk3ds  # noqa: E402
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from test_render import read_hdr  # noqa: E402

SPEC_CUBE = os.path.join(ROOT, "scenes", "assimp", "3DS", "cube_with_specular_texture.3DS")


def write_png(path, rows):
    """an 8-bit grey PNG, rows of values 0-255 from the top"""
    def part(tag, data):
        return (struct.pack(">I", len(data)) + tag + data +
                struct.pack(">I", zlib.crc32(tag + data) & 0xFFFFFFFF))
    h, w = len(rows), len(rows[0])
    raw = b"".join(b"\0" + bytes(r) for r in rows)
    with open(path, "wb") as f:
        f.write(b"\x89PNG\r\n\x1a\n" +
                part(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 0, 0, 0, 0)) +
                part(b"IDAT", zlib.compress(raw)) + part(b"IEND", b""))


def run(args):
    return subprocess.run([R] + args, capture_output=True, text=True)


def render(path, out, *extra):
    p = run(["-o", out, "--set", "render_mode=RM_DIRECT_LIGHT", "--set", "pixel_samples=1"] +
            list(extra) + [path])
    assert p.returncode == 0, p.stderr
    return read_hdr(os.path.join(out, "frame_0000.hdr")), p.stderr


def plane(size, z=0.0):
    """a size x size square at height z facing +z, texture coordinates 0..1"""
    s = 0.5 * size
    v = [(-s, -s, z), (s, -s, z), (s, s, z), (-s, s, z)]
    return v, [(0, 1, 2), (0, 2, 3)], [(0, 0), (1, 0), (1, 1), (0, 1)]


def test_specular_map_shown(tmp):
    """cube_with_specular_texture: black diffuse, white specular at 20 %,
    its map TEST.PNG (six coloured squares) in the specular slot: found,
    and the highlight takes the map's colours"""
    p = run(["--info", SPEC_CUBE])
    assert p.returncode == 0, p.stderr
    m = json.loads(p.stdout)["materials"][0]
    assert m["maps"]["specular"] and m["maps"]["specular"]["found"], m["maps"]
    (w, h, rows), _ = render(SPEC_CUBE, os.path.join(tmp, "spec"), "--set", "res_x=64",
                             "--set", "res_y=64")
    # the studio sky behind is grey, and so was the cube without its map
    coloured = [v for row in rows for v in row if max(v) > 1e-3 and
                max(v) - min(v) > 0.4 * max(v)]
    assert len(coloured) > 0.1 * w * h, (
        "the highlight shows the map's colours: %d of %d pixels coloured" %
        (len(coloured), w * h))


def cutout_scene(tmp, with_map=True):
    """a green 2x2 plane at z = 0 whose opacity map is black (transparent)
    for u < 1/2, over a red wall at z = -1; an omni light above the
    plane's centre, the camera above"""
    d = os.path.join(tmp, "cut%d" % with_map)
    os.makedirs(d, exist_ok=True)
    write_png(os.path.join(d, "holes.png"), [[0, 0, 255, 255]] * 4)
    sc = mk3ds.Scene("cut", 0, 0)
    sc.add(mk3ds.Material("Leaf", (0.1, 0.8, 0.1),
                          maps=[(0xA210, "holes.png", 100)] if with_map else []))
    sc.add(mk3ds.Material("Wall", (0.8, 0.1, 0.1)))
    v, f, uv = plane(2)
    sc.add(mk3ds.Mesh("Leaf", v, f, "Leaf", uv=uv))
    v, f, _ = plane(8, -1)
    sc.add(mk3ds.Mesh("Wall", v, f, "Wall"))
    sc.add(mk3ds.Omni("Omni", [(0, (0, 0, 3))]))
    sc.add(mk3ds.Camera("Camera01", [(0, (0, -0.5, 6))], [(0, (0, 0, 0))], lens=35))
    path = os.path.join(d, "cut.3ds")
    sc.write(path)
    return path


def pixel_at(rows, w, h, fx, fy):
    """the mean of the 3x3 pixels around the fraction (fx, fy) of the frame"""
    x, y = int(fx * w), int(fy * h)
    px = [rows[j][i] for j in range(y - 1, y + 2) for i in range(x - 1, x + 2)]
    return [sum(p[c] for p in px) / len(px) for c in range(3)]


def test_opacity_map_cuts_holes(tmp):
    """through the map's black half the wall (red), lit through the hole;
    its white half the plane (green); without the map green everywhere"""
    path = cutout_scene(tmp)
    p = run(["--info", path])
    m = [x for x in json.loads(p.stdout)["materials"] if x["name"] == "Leaf"][0]
    assert m["maps"]["opacity"]["found"], m["maps"]
    (w, h, rows), err = render(path, os.path.join(tmp, "cut_out"), "--set", "res_x=64",
                               "--set", "res_y=64")
    # the plane spans the frame's middle quarter, 0.375-0.625; its map's
    # edges (u 0 and 1) blend black with white (tiled bilinear filtering),
    # so the middles of its halves
    hole, leaf = pixel_at(rows, w, h, 0.44, 0.5), pixel_at(rows, w, h, 0.58, 0.5)
    wall = pixel_at(rows, w, h, 0.10, 0.5)
    assert hole[0] > 3 * hole[1], "the wall is seen through the hole: %s" % hole
    assert leaf[1] > 3 * leaf[0], "the opaque half is the plane's green: %s" % leaf
    # lit through the hole: about as bright as the wall beside the plane
    # (farther from the light: its radiance is lower, not 0)
    assert hole[0] > 0.5 * wall[0], (
        "the wall behind the hole is lit through it: %s against %s outside" % (hole, wall))
    (w, h, rows), _ = render(cutout_scene(tmp, False), os.path.join(tmp, "cut_none"), "--set",
                             "res_x=64", "--set", "res_y=64")
    none = pixel_at(rows, w, h, 0.44, 0.5)
    assert none[1] > 3 * none[0], "without the map the plane is whole: %s" % none


def bump_scene(tmp, light_x, with_map):
    d = os.path.join(tmp, "bump%d%d" % (light_x > 0, with_map))
    os.makedirs(d, exist_ok=True)
    write_png(os.path.join(d, "ramp.png"), [[0, 85, 170, 255]] * 4)
    sc = mk3ds.Scene("bump", 0, 0)
    sc.add(mk3ds.Material("Floor", (0.5, 0.5, 0.5),
                          maps=[(0xA230, "ramp.png", 100)] if with_map else []))
    v, f, uv = plane(2)
    sc.add(mk3ds.Mesh("Floor", v, f, "Floor", uv=uv))
    # a distant light at 45 degrees in the xz plane: nearly parallel rays
    sc.add(mk3ds.Omni("Omni", [(0, (light_x * 1000, 0, 1000))], multiplier=1e4))
    sc.add(mk3ds.Camera("Camera01", [(0, (0, -1, 5))], [(0, (0, 0, 0))], lens=50))
    path = os.path.join(d, "bump.3ds")
    sc.write(path)
    return path


def test_bump_map_tilts_the_normal(tmp):
    """height 0, 1/3, 2/3, 1 across four texels in u: at the centre a slope
    of 1/3 per texel, the normal tilted 18.43 degrees towards -u; lit from
    +u at 45 degrees the plane darkens to cos(63.43)/cos(45), from -u it
    brightens to cos(26.57)/cos(45)"""
    for light_x, want in ((1, 0.6325), (-1, 1.2649)):
        vals = []
        for with_map in (True, False):
            (w, h, rows), _ = render(bump_scene(tmp, light_x, with_map),
                                     os.path.join(tmp, "b%d%d" % (light_x, with_map)),
                                     "--set", "res_x=33", "--set", "res_y=33")
            vals.append(pixel_at(rows, w, h, 16.5 / 33, 16.5 / 33)[1])
        assert vals[1] > 0, vals
        ratio = vals[0] / vals[1]
        assert abs(ratio - want) < 0.03 * want, (
            "light at x %+d: bumped / flat radiance %.4f, the tilt predicts %.4f" %
            (light_x, ratio, want))


def test_unused_maps_named(tmp):
    """a shininess map and a mask: one warning each naming the map and the
    material; a self-illumination map and a specular map that are not
    beside the scene: a warning each, the frame rendered"""
    d = os.path.join(tmp, "unused")
    os.makedirs(d)
    write_png(os.path.join(d, "shine.png"), [[128] * 4] * 4)
    sc = mk3ds.Scene("unused", 0, 0)
    sc.add(mk3ds.Material("Odd", (0.5, 0.5, 0.5),
                          maps=[(0xA33C, "shine.png", 100), (0xA33D, "glow.png", 50),
                                (0xA204, "missing.png", 100), (0xA342, "mask.png", 100)]))
    v, f, uv = plane(2)
    sc.add(mk3ds.Mesh("Floor", v, f, "Odd", uv=uv))
    sc.add(mk3ds.Omni("Omni", [(0, (0, 0, 3))]))
    sc.add(mk3ds.Camera("Camera01", [(0, (0, -1, 5))], [(0, (0, 0, 0))], lens=50))
    path = os.path.join(d, "unused.3ds")
    sc.write(path)
    (_, _, rows), err = render(path, os.path.join(tmp, "unused_out"), "--set", "res_x=16",
                               "--set", "res_y=16")
    lines = [ln for ln in err.splitlines() if "Odd" in ln]
    assert any("shininess map 'shine.png'" in ln for ln in lines), err
    assert any("self-illumination map 'glow.png'" in ln and "not found" in ln
               for ln in lines), err
    assert any("specular map 'missing.png'" in ln and "not found" in ln for ln in lines), err
    assert any("mask map" in ln for ln in lines), err
    assert len(lines) == 4, "one warning each: %s" % lines
    assert any(max(v) > 0 for row in rows for v in row), "the frame is rendered"


def test_self_illumination_seen_not_lighting(tmp):
    """a square of kd 0.5 (linear 0.214) at 60 % self-illumination faces
    up, a white wall stands beyond it facing it and the camera; the only
    light is under a black floor that hides it from both.  The glowing
    square's radiance is 0.6 x 0.214 x light_power / 1000 in three modes,
    and the wall stays black (it lights nothing: no light sampling, no
    photons, no path that bounces off the wall counts it)"""
    def scene(name, wall_glow):
        sc = mk3ds.Scene(name, 0, 0)
        sc.add(mk3ds.Material("Glow", (0.5, 0.5, 0.5), self_illum=60))
        sc.add(mk3ds.Material("White", (1, 1, 1), self_illum=wall_glow))
        sc.add(mk3ds.Material("Black", (0, 0, 0)))
        v, f, uv = plane(2)
        sc.add(mk3ds.Mesh("Glow", v, f, "Glow", uv=uv))
        w = [(-1, 1.5, 0), (1, 1.5, 0), (1, 1.5, 2), (-1, 1.5, 2)]
        sc.add(mk3ds.Mesh("Wall", w, [(0, 1, 2), (0, 2, 3)], "White"))  # faces -y
        v, f, _ = plane(20, -1)
        sc.add(mk3ds.Mesh("Floor", v, f, "Black"))
        sc.add(mk3ds.Omni("Omni", [(0, (0, 0, -5))]))
        sc.add(mk3ds.Camera("Camera01", [(0, (0, -6, 4))], [(0, (0, 0, 0.5))], lens=35))
        path = os.path.join(tmp, name, name + ".3ds")
        sc.write(path)
        return path
    sets = ["--set", "res_x=48", "--set", "res_y=48", "--set", "path_samples=16"]
    (w, h, rows), _ = render(scene("wallmask", 100), os.path.join(tmp, "mask"), *sets)
    (_, _, flat), _ = render(scene("nowall", 0), os.path.join(tmp, "nomask"), *sets)
    # the wall's pixels: where the glowing wall differs from the dark one
    wall = [(x, y) for y in range(h) for x in range(w) if rows[y][x][0] > flat[y][x][0] + 0.1]
    assert len(wall) > 50, len(wall)
    path = scene("glow", 0)
    want = 0.6 * ((0.5 + 0.055) / 1.055) ** 2.4
    for mode in ("RM_DIRECT_LIGHT", "RM_MONTE_CARLO_FAST", "RM_PATH_TRACING"):
        (w, h, rows), _ = render(path, os.path.join(tmp, "g_" + mode), "--set",
                                 "render_mode=" + mode, *sets)
        top = max(max(p) for row in rows for p in row)
        assert abs(top - want) < 0.02 * want, (
            "%s: the glow's radiance %.4f, glow x kd = %.4f" % (mode, top, want))
        lit = max(max(rows[y][x]) for x, y in wall)
        assert lit < 1e-6, "%s: the glow lights nothing: the wall reaches %g" % (mode, lit)
