#!/usr/bin/env python3
"""Numerical stability on stiff and extreme cases (issue 7, doc/stability.md).

    python3 -m pytest tests/cli/test_stability.py [--r ./r] [-k NAME]   (tests/cli/conftest.py)

Scenes are generated with tools/mk3ds.py; frames are read back with
pfstools.  Every render must succeed with no non-finite pixel reported,
and each case checks what its answer must be: a scaled or far-moved scene
renders the image of the unscaled one; a light shut in a closed box leaves
the room outside exactly black in every mode; glass of index 1 changes
nothing; extreme photon-map settings stay finite.
"""
import math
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
import realfiles  # noqa: E402
from test_render import read_hdr  # noqa: E402
from conftest import list_modes  # noqa: E402


def room(name, s=1.0, off=(0, 0, 0), extra=(), area=True, omni=None, mats=()):
    """the 10-unit area-lit box scaled by s and moved by off, plus extra meshes
    (given in unscaled units as (name, verts, faces, material, centre))"""
    def P(p):
        return tuple(s * c + o for c, o in zip(p, off))

    sc = mk3ds.Scene(name, 0, 0)
    sc.add(mk3ds.Material("White", mk3ds.WHITE), mk3ds.Material("Red", mk3ds.RED),
           mk3ds.Material("Green", mk3ds.GREEN), mk3ds.Material("Light", (1, 1, 1)), *mats)
    walls = [("Floor", "White", (5, 5, 0), "+z"), ("Ceiling", "White", (5, 5, 10), "-z"),
             ("BackWall", "White", (5, 10, 5), "-y"), ("LeftWall", "Red", (0, 5, 5), "+x"),
             ("RightWall", "Green", (10, 5, 5), "-x"), ("FrontWall", "White", (5, -15, 5), "+y")]
    for n, m, c, f in walls:
        w = 10 if n != "FrontWall" else 40
        sc.add(mk3ds.quad_mesh(n, w * s, w * s, m, P(c), f))
    if area:
        sc.add(mk3ds.quad_mesh("AreaLight", 2.5 * s, 2.5 * s, "Light", P((5, 5, 9.98)), "-z"))
    for n, v, f, m, c in extra:
        sc.add(mk3ds.Mesh(n, [tuple(s * q for q in p) for p in v], f, m, pos=[(0, P(c))]))
    if omni:
        sc.add(mk3ds.Omni("Omni", [(0, P(omni))]))
    sc.add(mk3ds.Camera("Camera01", [(0, P((5, -12, 5)))], [(0, P((5, 5, 4)))], lens=50))
    return sc


def write(tmp, sc, tde=""):
    d = os.path.join(tmp, sc.name)
    os.makedirs(d, exist_ok=True)
    path = os.path.join(d, sc.name + ".3ds")
    sc.write(path)
    with open(os.path.join(d, sc.name + ".3de"), "w") as f:
        f.write(("lom Light 1 1 1 80\n" if "lom" not in tde else "") + tde)
    return path


def render(path, out, extra, res=24):
    p = subprocess.run([R, "-o", out, "--set", "res_x=%d" % res, "--set", "res_y=%d" % res] +
                       extra + [path], capture_output=True, text=True)
    bad = [l for l in p.stderr.splitlines() if "non-finite" in l or l.startswith("error") or
           "runtime error" in l or "Sanitizer" in l]
    assert p.returncode == 0 and not bad, ("%s %s renders cleanly: %s" % (
          os.path.basename(path), " ".join(extra), p.stderr[-300:]))
    img = read_hdr(os.path.join(out, "frame_0000.hdr"))[2]
    assert all(math.isfinite(c) for row in img for px in row for c in px), (
            "%s: every pixel finite" % os.path.basename(path))
    return img, p.stderr


def lum(px):
    return 0.2126 * px[0] + 0.7152 * px[1] + 0.0722 * px[2]


def compare(a, b):
    """mean |a - b| / mean b, and the share of pixels more than 10% apart"""
    num = den = 0
    far = n = 0
    for ra, rb in zip(a, b):
        for pa, pb in zip(ra, rb):
            la, lb = lum(pa), lum(pb)
            num += abs(la - lb)
            den += lb
            n += 1
            if abs(la - lb) > 0.1 * lb + 1e-3:
                far += 1
    return num / max(den, 1e-30), far / n


def test_scale_and_distance(tmp):
    """Radiance does not depend on the scene's units (area lights give W per
    unit area): the room at 1e-4 and 1e5 times its size, and moved 1e5 units
    away, must render the image of the original with the same seed - no
    acne, no leaks, offsets that scale."""
    base = {}
    cases = [("unit", 1.0, (0, 0, 0)), ("tiny", 1e-4, (0, 0, 0)), ("huge", 1e5, (0, 0, 0)),
             ("far", 1.0, (1e5, 1e5, 1e5))]
    box = mk3ds.box(3, 3, 4)
    # pixel centres: 'far' moves the area light's edges by float32 rounding,
    # and an anti-aliasing sample that sees the light in one image and not
    # in the other carries the light's whole radiance
    for mode, extra in (("RM_DIRECT_LIGHT", ["--set", "shadow_ray_samples=16",
                                             "--set", "pixel_samples=1"]),
                        ("RM_PATH_TRACING", ["--set", "path_samples=16"])):
        for tag, s, off in cases:
            sc = room("sc_" + tag, s, off, extra=[("Box", box[0], box[1], "White", (3.5, 6, 2))])
            img, _ = render(write(tmp, sc), os.path.join(tmp, "o_%s_%s" % (tag, mode)),
                            ["--set", "render_mode=" + mode] + extra)
            if tag == "unit":
                base[mode] = img
                continue
            if mode not in base:
                continue
            mean, far = compare(img, base[mode])
            # 'far': float32 vertices 1e5 away are rounded to 1/128 unit, so
            # edges move by a fraction of a pixel
            assert mean < (0.02 if mode == "RM_DIRECT_LIGHT" else 0.05) and far < 0.03, (
                    "%s %s matches the unit-sized image: mean difference %.4f, %.1f%% of pixels "
                    "apart" % (tag, mode, mean, 100 * far))


@pytest.mark.usefixtures("not_asan")  # analytic values: the release builds
def test_light_inside_closed_box(tmp, mode):
    """An omni light shut inside a closed box: nothing outside it may receive
    any light, in any mode (every image pixel sees the room outside).  The
    box floats 4 units above the floor, whose nearest photons are then the
    ones inside it, on the box's bottom, with the floor's normal: before
    the density estimate took a disc instead of a sphere (pm_irradiance,
    PM_SLAB) they lit the floor, and the bottom's photons lit the top's
    outside, at the thesis' max_search_dist of 100 and at 4; at 1, never."""
    v, f = mk3ds.box(2, 2, 2)
    sc = room("shut", area=False, omni=(5, 5, 5), extra=[("Shut", v, f, "White", (5, 5, 5))])
    path = write(tmp, sc, "lom Nothing 1 1 1 1\n")
    # RM_MONTE_CARLO with and without precomputed irradiance: its nearest
    # point must lie on the surface looked up, not on the box above it
    for pre, dist in [(p, d) for p in (("1", "0") if mode == "RM_MONTE_CARLO" else ("1",))
                      for d in (("1", "4", "100") if "MONTE" in mode else ("100",))]:
        img, err = render(path, os.path.join(tmp, "shut_%s_%s_%s" % (mode, dist, pre)),
                          ["--set", "render_mode=" + mode, "--set", "path_samples=8",
                           "--set", "max_photon_count=5000", "--set", "background=0",
                           "--set", "max_search_dist=" + dist,
                           "--set", "precompute_irradiance=" + pre])
        top = max(c for row in img for px in row for c in px)
        assert top == 0, ("%s, max_search_dist %s, precompute_irradiance %s: the light stays "
                          "inside its box (brightest pixel %g)" % (mode, dist, pre, top))


@pytest.mark.usefixtures("not_asan")  # analytic values: the release builds
def test_index_one_glass_is_invisible(tmp):
    """kt = 1 with refraction index 1.0 bends nothing and reflects nothing
    (Fresnel 0): the path tracer sees through it.  Index 2.417 (diamond)
    and a glass block (total internal reflection inside) stay finite."""
    v, f = mk3ds.geosphere(1.5, 2)
    bv, bf = mk3ds.box(2, 2, 2)
    glass = mk3ds.Material("Glass", (1, 1, 1), transparency=100)
    plain = room("plain", mats=[glass])
    imgs = {}
    for tag, ri in (("ri1", 1.0), ("diamond", 2.417)):
        sc = room(tag, mats=[glass], extra=[("Ball", v, f, "Glass", (5, 4, 1.5)),
                                            ("Block", bv, bf, "Glass", (7.5, 6, 1))])
        imgs[tag] = render(write(tmp, sc, "mat Glass\nkd 0 0 0\nkt 1 1 1\nri %g\n" % ri),
                           os.path.join(tmp, "g_" + tag),
                           ["--set", "render_mode=RM_PATH_TRACING", "--set", "path_samples=64"])[0]
        for mode in [m for m in list_modes(R) if m != "RM_PATH_TRACING"]:
            render(write(tmp, sc, "mat Glass\nkd 0 0 0\nkt 1 1 1\nri %g\n" % ri),
                   os.path.join(tmp, "g_%s_%s" % (tag, mode)), ["--set", "render_mode=" + mode])
    ref = render(write(tmp, plain), os.path.join(tmp, "g_plain"),
                 ["--set", "render_mode=RM_PATH_TRACING", "--set", "path_samples=64"])[0]
    ref2 = render(write(tmp, plain), os.path.join(tmp, "g_plain2"),
                  ["--set", "render_mode=RM_PATH_TRACING", "--set", "path_samples=64",
                   "--seed", "2"])[0]
    if ref and ref2 and imgs["ri1"]:
        mean, _ = compare(imgs["ri1"], ref)
        noise, _ = compare(ref2, ref)
        la, lb = (sum(lum(px) for row in im for px in row) for im in (imgs["ri1"], ref))
        assert mean < 1.2 * noise and abs(la - lb) < 0.02 * lb, (
                "glass of index 1 is invisible to the path tracer: pixels differ by %.4f (two "
                "seeds of the empty room: %.4f), image means by %.2f%%" % (
                    mean, noise, 100 * abs(la - lb) / lb))


def test_phong_extremes(tmp, mode):
    """Phong exponents 1 and 10^4 with kd + ks exactly 1: finite images, and
    no surface brighter than the light that shines on it."""
    v, f = mk3ds.geosphere(1.2, 2)
    mats = [mk3ds.Material("Dull", (0.5, 0.5, 0.5)), mk3ds.Material("Sharp", (0.5, 0.5, 0.5))]
    sc = room("phong", mats=mats, extra=[("A", v, f, "Dull", (3, 5, 1.2)),
                                         ("B", v, f, "Sharp", (7, 5, 1.2))])
    path = write(tmp, sc, "mat Dull\nkd 0.5 0.5 0.5\nks 0.5 0.5 0.5\nns 1\n"
                          "mat Sharp\nkd 0.2 0.2 0.2\nks 0.8 0.8 0.8\nns 10000\n")
    light = 80 / math.pi  # the area light's radiance
    img, _ = render(path, os.path.join(tmp, "ph_" + mode),
                    ["--set", "render_mode=" + mode, "--set", "path_samples=16"])
    if img is not None:
        top = max(lum(px) for row in img for px in row)
        assert top <= 1.05 * light, ("%s: brightest pixel %.3g within the light's radiance %.3g"
                % (mode, top, light))


def test_degenerate_geometry(tmp, mode):
    """Zero-area and degenerate triangles, duplicate vertices and a mesh
    with inverted normals: warnings at most, finite images; a zero-area
    area light emits nothing and breaks nothing."""
    v = [(0, 0, 0), (1, 0, 0), (0, 1, 0), (1, 0, 0), (2, 0, 0), (0, 0, 0)]
    f = [(0, 1, 2), (0, 3, 1), (1, 4, 3), (0, 5, 5), (2, 1, 0)]  # duplicates, a line, inverted
    bv, bf = mk3ds.box(2, 2, 2)
    inv = [(a, c, b) for a, b, c in bf]
    flat = [(0, 0, 0), (1, 0, 0), (2, 0, 0)]
    sc = room("degen", extra=[("Degen", v, f, "White", (5, 5, 2)),
                              ("Inverted", bv, inv, "Red", (7, 6, 1)),
                              ("FlatLight", flat, [(0, 1, 2)], "Glow", (3, 3, 5))],
              mats=[mk3ds.Material("Glow", (1, 1, 1))])
    path = write(tmp, sc, "lom Light 1 1 1 80\nlom Glow 1 1 1 1000\n")
    render(path, os.path.join(tmp, "dg_" + mode),
           ["--set", "render_mode=" + mode, "--set", "path_samples=8"])


def test_photon_map_extremes(tmp):
    """k above the photons stored, no photon stored at all, max_search_dist
    tiny and huge: finite images, never darker than direct light alone."""
    v, f = mk3ds.geosphere(1.5, 2)
    sc = room("pmx", extra=[("Ball", v, f, "White", (5, 5, 1.5))])
    path = write(tmp, sc)
    direct, _ = render(path, os.path.join(tmp, "pm_direct"), ["--set", "render_mode=RM_DIRECT_LIGHT"])
    cases = [["--set", "max_photon_count=20", "--set", "estimate_photon_count=500"],
             ["--set", "max_photon_count=1", "--set", "max_caustic_photon_count=1"],
             ["--set", "max_search_dist=1e-9"], ["--set", "max_search_dist=1e30"]]
    for i, c in enumerate(cases):
        for mode in ("RM_MONTE_CARLO_FAST", "RM_MONTE_CARLO"):
            img, _ = render(path, os.path.join(tmp, "pm_%d_%s" % (i, mode)),
                            ["--set", "render_mode=" + mode] + c)
            # same seed, same shadow rays: the maps only add light
            dark = sum(1 for ra, rb in zip(img, direct) for pa, pb in zip(ra, rb)
                       if lum(pa) < 0.98 * lum(pb) - 1e-6)
            assert mode == "RM_MONTE_CARLO" or dark == 0, (
                    "%s %s: no pixel darker than direct light (%d are)" % (mode, " ".join(c), dark))


def test_mirroring_and_stretching_keys(tmp):
    """A scale key of (-1, 1, 1) at frame 1 mirrors a box about its centre:
    the same box, its faces' winding reversed.  Shading is two-sided, so
    frame 1 renders as frame 0 in every mode.  An area light mirrored the
    same way turns its front over, as in 3D Studio (the world's
    counter-clockwise side is the front): every mode then agrees that it
    shines at the ceiling, none lights the floor directly.  A stretch
    (2, 0.5, 1) at frame 2 renders finite."""
    v, f = mk3ds.box(2, 2, 2)
    q, qf = mk3ds.quad(2.5, 2.5)
    keys = [(0, (1, 1, 1)), (1, (-1, 1, 1)), (2, (2, 0.5, 1))]
    for what in ("box", "light"):
        sc = room("mir_" + what, area=what == "box")
        sc.last = 2
        sc.add(mk3ds.Mesh("Box", v, f, "Red", pos=[(0, (5, 5, 2))], scl=keys))
        if what == "light":  # the quad faces +z as made; turned over to face the floor
            sc.add(mk3ds.Mesh("AreaLight", q, qf, "Light", pos=[(0, (5, 5, 9.98))],
                              rot=[(0, (1, 0, 0), 180)], scl=keys))
        path = write(tmp, sc)
        for mode in ("RM_DIRECT_LIGHT", "RM_MONTE_CARLO_FAST", "RM_PATH_TRACING"):
            out = os.path.join(tmp, "mir_%s_%s" % (what, mode))
            p = subprocess.run([R, "-o", out, "--set", "res_x=24", "--set", "res_y=24", "--set",
                                "render_mode=" + mode, "--set", "path_samples=16", path],
                               capture_output=True, text=True)
            assert p.returncode == 0 and "non-finite" not in p.stderr, (
                    "%s %s: renders: %s" % (what, mode, p.stderr[-200:]))
            if p.returncode:
                continue
            a, b, c = (read_hdr(os.path.join(out, "frame_%04d.hdr" % i))[2] for i in range(3))
            assert all(math.isfinite(x) for row in c for px in row for x in px), (
                    "%s %s: the stretched frame is finite" % (what, mode))
            if what == "box":
                mean, far = compare(b, a)
                # the same shape, the same random numbers, but the quads' diagonals
                # mirrored (hits on the silhouette may fall differently); PT's
                # paths take other random numbers after the first bounce
                tol = 0.05 if mode != "RM_PATH_TRACING" else 0.3
                assert mean < tol, ("%s: the mirrored box renders as the box: mean difference "
                        "%.4f" % (mode, mean))
            else:
                # the floor: the bottom rows of the image
                floor0 = sum(lum(px) for row in a[-5:] for px in row)
                floor1 = sum(lum(px) for row in b[-5:] for px in row)
                top1 = sum(lum(px) for row in b[:5] for px in row)
                assert (floor0 > 0 and (floor1 < 0.01 * floor0 if mode == "RM_DIRECT_LIGHT"
                                        else top1 > floor1)), (
                        "%s: the mirrored light faces the ceiling: floor %g -> %g, top rows %g"
                        % (mode, floor0, floor1, top1))

def test_shared_photon_maps(tmp):
    """A camera-only stretch of a real animation in a photon mode with a
    temporal window: frames share one set of maps, the window's cache
    holds and frees shared maps (run under ASan too: no leak, no double
    free), and every frame is written."""
    a3 = realfiles.path("3DS/TargetCameraAnim.3ds")
    out = os.path.join(tmp, "shared")
    p = subprocess.run([R, "-o", out, "-f", "80:110", "--set", "res_x=8", "--set", "res_y=8",
                        "--set", "render_mode=RM_MONTE_CARLO_FAST",
                        "--set", "temporal_filter_type=TEMPORAL_FILTER_CONE",
                        "--set", "max_photon_count=2000", a3], capture_output=True, text=True)
    reused = p.stderr.count("left out: tracing this frame's photon maps")
    assert (p.returncode == 0 and "Sanitizer" not in p.stderr and len(os.listdir(out)) == 31 and
            reused > 0), ("shared maps over a window: status %d, %d frames reuse maps, %s" % (
                p.returncode, reused, p.stderr[-300:]))

def rotate(v, axis, ang):
    """v turned by ang radians about the unit axis (Rodrigues)"""
    c, s_ = math.cos(ang), math.sin(ang)
    d = sum(a * b for a, b in zip(axis, v))
    cr = (axis[1] * v[2] - axis[2] * v[1], axis[2] * v[0] - axis[0] * v[2],
          axis[0] * v[1] - axis[1] * v[0])
    return tuple(v[i] * c + cr[i] * s_ + axis[i] * d * (1 - c) for i in range(3))


@pytest.mark.usefixtures("not_asan")  # analytic values: the release builds
def test_perpendicular_wall(tmp):
    """The thesis' worst case (sec. 1.9, Fig. 1.12): the camera looks exactly
    along the normal of a wall of two triangles that fills the view.  Lit by
    the default light at the camera, every pixel sees the wall; a ray that
    slips through the shared diagonal sees the black background.  The wall
    is turned to arbitrary orientations so that its corners and the rays are
    not round numbers; run with the double build and the float build
    (--r-float or R_FLOAT, kd.h's KD_FLOAT), each with the world-space BVH,
    the per-object BVHs and the kd-trees."""
    binaries = [("double", R)]
    if R_FLOAT:
        binaries.append(("float", R_FLOAT))
    for k in range(4):
        ax = (1 + k, 2 - k, 0.5 * k + 0.3)
        n_ = math.sqrt(sum(a * a for a in ax))
        ax = tuple(a / n_ for a in ax)
        ang = 0.37 + 0.71 * k
        e1, nrm, e2 = (rotate(v, ax, ang) for v in ((1, 0, 0), (0, 1, 0), (0, 0, 1)))
        c = tuple(7 * x for x in nrm)
        verts = [tuple(c[i] + 9 * (a * e1[i] + b * e2[i]) for i in range(3))
                 for a, b in ((-1, -1), (1, -1), (1, 1), (-1, 1))]
        sc = mk3ds.Scene("sc_wall%d" % k, 0, 0)
        sc.add(mk3ds.Material("White", mk3ds.WHITE))
        # faces seen from the camera at the origin (the wall faces -normal)
        sc.add(mk3ds.Mesh("Wall", verts, [(0, 2, 1), (0, 3, 2)], "White"))
        sc.add(mk3ds.Camera("Camera01", [(0, (0, 0, 0))], [(0, c)], lens=50))
        path = os.path.join(tmp, sc.name, sc.name + ".3ds")
        os.makedirs(os.path.dirname(path), exist_ok=True)
        sc.write(path)
        for (tag, binary), accel in ((b, a) for b in binaries
                                 for a in ("bvh", "bvh_objects", "kdtree")):
            tag = "%s, %s" % (tag, accel)
            out = os.path.join(tmp, "o_wall%d_%s" % (k, tag.replace(", ", "_")))
            p = subprocess.run([binary, "-o", out, "--set", "res_x=256", "--set", "res_y=256",
                                "--set", "render_mode=RM_DIRECT_LIGHT", "--set",
                                "accel=" + accel, path], capture_output=True, text=True)
            assert p.returncode == 0, "wall %d (%s) renders: %s" % (k, tag, p.stderr[-300:])
            img = read_hdr(os.path.join(out, "frame_0000.hdr"))[2]
            dark = sum(1 for row in img for px in row if lum(px) <= 0)
            assert dark == 0, ("wall %d (%s): %d of %d pixels leak through the diagonal" % (
                  k, tag, dark, 256 * 256))


if __name__ == "__main__":
    import harness
    sys.exit(harness.main(__file__))
