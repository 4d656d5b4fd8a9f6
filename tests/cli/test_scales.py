#!/usr/bin/env python3
"""Geometry at every scale the reader accepts (issue 22, item 4).

    python3 -m pytest tests/cli/test_scales.py [--r ./r] [--r-float build/float/r] [-k NAME]

One triangle, an omni light and a camera, every coordinate scaled by s,
from 1e-18 to 1e15 (src/input/tds_read.c's MAX_COORD: the largest
coordinate of the scene is s), rendered in direct light with each
structure (`accel bvh`, `bvh_objects`, `kdtree`; the float build's kd-tree
too when --r-float names it).  Before the fix, at 1e13 and above and at
1e-18 the BVH's float triangle test overflowed or underflowed (its T grew
as the cube of the size) and the frame came out black under `bvh` and
`bvh_objects`, while `kdtree` (double) rendered it; the float build's
kd-tree lost it the same way.

The light's power is scaled by s^2, so that the irradiance, and every
pixel, is the unscaled scene's: what each render must show.  Where s^2
times the power would pass the 1e30 W a light may have (s = 1e15), it is
1e-4 of that and the image is compared after dividing by 1e-4.  Scenes
are made with tools/mk3ds.py; frames are read back with pfstools.  Each
case is quick: the ASan build runs them all.
"""
import os
import subprocess
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
R = None  # the binary under test: conftest.py binds it (pytest --r PATH, default ./r)
R_FLOAT = None  # the float build (KD_FLOAT), bound by conftest.py: --r-float PATH or $R_FLOAT
sys.path.insert(0, os.path.join(ROOT, "tools"))
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import mk3ds  # noqa: E402
from harness import frame_pixels  # noqa: E402
from test_render import read_hdr  # noqa: E402

ACCELS = ["bvh", "bvh_objects", "kdtree"]
# the sweep, and two powers of two, at which nothing may change at
# all (a power of two changes no rounding anywhere in the renderer)
SCALES = [1e-18, 1e-9, 1e9, 1e13, 1e15]
EXACT = [2.0 ** -60, 2.0 ** 43]
RES = 24
# A pixel is one ray through its centre (pixel_samples 1), so a scale of
# 10^k changes a pixel only through the float32 rounding of the scaled
# coordinates (relative 6e-8) and double rounding after it: its radiance
# moves by about 1e-7 relative, and RGBE (an 8-bit mantissa of at least
# 128 in the largest channel) may then round it to the neighbouring step,
# at most 1/128 of the largest channel.  The triangle's edges move by
# 1e-7 of a pixel: no pixel centre changes sides.
TOL = 1.0 / 128


def run(args, timeout=120):
    """args through the binary; a run past the timeout is a failed one"""
    try:
        return subprocess.run(args, capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        return subprocess.CompletedProcess(args, -9, "", "timed out after %d s" % timeout)


def power(s):
    """(light_power, the factor c): the light's multiplier is s and its
    power s x light_power = 1000 s^2 c, c = 1 unless that passes 1e30 W"""
    c = 1.0 if 1000 * s * s <= 1e30 else 1e-4
    return 1000 * s * c, c


def scene(tmp, s):
    """the one-triangle scene at scale s; the largest coordinate is s"""
    sc = mk3ds.Scene("tri", 0, 0)
    sc.add(mk3ds.Material("White", mk3ds.WHITE))
    sc.add(mk3ds.Mesh("Tri", [(-0.4 * s, -0.4 * s, 0), (0.4 * s, -0.4 * s, 0), (0, 0.4 * s, 0)],
                      [(0, 1, 2)], "White"))
    sc.add(mk3ds.Omni("Omni", [(0, (0.15 * s, -0.1 * s, s))], (1, 1, 1), s))
    sc.add(mk3ds.Camera("Cam", [(0, (0.05 * s, -0.7 * s, 0.7 * s))], [(0, (0, 0, 0))], lens=35))
    path = os.path.join(tmp, "s%r" % s, "tri.3ds")
    sc.write(path)
    return path


def render(tmp, s, accel, binary=None):
    """(pixels divided by the power's factor, the frame's path)"""
    lp, c = power(s)
    out = os.path.join(tmp, "s%r_%s_%s" % (s, accel, "float" if binary else "r"))
    p = run([binary or R, "-q", "-o", out, "--set", "render_mode=RM_DIRECT_LIGHT",
             "--set", "res_x=%d" % RES, "--set", "res_y=%d" % RES, "--set", "pixel_samples=1",
             "--set", "light_power=%r" % lp, "--set", "accel=" + accel, scene(tmp, s)])
    assert p.returncode == 0 and not p.stderr, "scale %g, accel %s renders: %s" % (
        s, accel, p.stderr[-300:])
    frame = os.path.join(out, "frame_0000.hdr")
    img = read_hdr(frame)[2]
    return [[tuple(v / c for v in px) for px in row] for row in img], frame


def differences(img, ref):
    """(pixels lit in one and not the other, the largest difference of a
    channel relative to the reference pixel's largest channel)"""
    assert len(img) == len(ref) == RES and all(len(a) == len(b) == RES for a, b in zip(img, ref)), (
            "both frames %d x %d" % (RES, RES))
    lit, worst = 0, 0.0
    for row, rrow in zip(img, ref):
        for px, rp in zip(row, rrow):
            m = max(rp)
            lit += (max(px) > 0) != (m > 0)
            if m > 0:
                worst = max(worst, max(abs(a - b) for a, b in zip(px, rp)) / m)
    return lit, worst


@pytest.fixture(scope="module")
def unit_scale(tmp_path_factory):
    """the scene at scale 1 through each structure: the reference"""
    tmp = str(tmp_path_factory.mktemp("unit"))
    return {a: render(tmp, 1.0, a) for a in ACCELS}


def test_unit_scale_is_lit(unit_scale):
    """at scale 1 every structure renders the triangle, the same pixels:
    what the other scales are held to"""
    ref = unit_scale["kdtree"][0]
    lit = sum(1 for row in ref for px in row if max(px) > 0)
    assert lit > RES * RES // 8, "the triangle covers %d of %d pixels" % (lit, RES * RES)
    for a in ACCELS:
        assert differences(unit_scale[a][0], ref) == (0, 0.0), (
            "accel %s renders what kdtree renders, bit for bit" % a)


@pytest.mark.parametrize("s", SCALES)
def test_every_structure_at_scale(tmp, unit_scale, s):
    """each structure renders the scene at scale s as at scale 1: not black,
    the same pixels lit, each within one RGBE step (TOL)"""
    ref = unit_scale["kdtree"][0]
    for a in ACCELS:
        img, _ = render(tmp, s, a)
        lit, worst = differences(img, ref)
        assert lit == 0 and worst <= TOL, (
            "scale %g, accel %s: %d pixels lit otherwise than at scale 1 (%d lit of %d), "
            "largest difference %.4f of a pixel (at most %.4f)" % (
                s, a, lit, sum(1 for row in img for px in row if max(px) > 0), RES * RES,
                worst, TOL))


@pytest.mark.parametrize("s", EXACT)
def test_powers_of_two_change_nothing(tmp, unit_scale, s):
    """at 2^-60 and 2^43 every structure's frame has the pixels of scale 1
    bit for bit: the structures' scaling is exact, so is the renderer's"""
    for a in ACCELS:
        _, frame = render(tmp, s, a)
        assert frame_pixels(frame) == frame_pixels(unit_scale[a][1]), (
            "scale %g, accel %s: the frame's pixels are those of scale 1" % (s, a))


def test_float_build_kdtree(tmp, unit_scale):
    """the float build (KD_FLOAT: the kd-tree's triangles and test in single
    precision) at the issue's extremes, 1e-18 and 1e13 (black before the
    fix), and at 1e15"""
    if not R_FLOAT:
        pytest.skip("no float build given (--r-float)")
    ref = render(tmp, 1.0, "kdtree", R_FLOAT)[0]
    for s in (1e-18, 1e13, 1e15):
        img, _ = render(tmp, s, "kdtree", R_FLOAT)
        lit, worst = differences(img, ref)
        assert lit == 0 and worst <= TOL, (
            "float build, scale %g: %d pixels lit otherwise than at scale 1, largest "
            "difference %.4f" % (s, lit, worst))


if __name__ == "__main__":
    import harness
    sys.exit(harness.main(__file__))
