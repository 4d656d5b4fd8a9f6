#!/usr/bin/env python3
"""make fireflies: what a very bright small light does to the path tracer's
error, and what the optional clamp (max_radiance) buys.

    python3 tools/firefly_measure.py [--res 48] [--ref-spp 8192]

The area-lit room of tests/cli/test_stability.py with a glass ball, its
light shrunk from 2.5 x 2.5 to 0.25 x 0.25 at 100 times the exitance (the
same power).  Paths that reach so small and bright a light through the
glass (caustic paths, which next-event estimation cannot take) carry 100
times the radiance: fireflies.  For both lights, RM_PATH_TRACING at 16 to
1024 paths per pixel against a reference of --ref-spp, with max_radiance
off and at 100 and 20 (W/m^2 sr per path sample; the big light's radiance
is 80/pi = 25).  relMSE, and the mean luminance's bias that clamping
brings, over the pixels that do not see the light itself.  Prints a Markdown table (doc/stability.md quotes it).
"""
import argparse
import importlib.machinery
import os
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
R = os.path.join(ROOT, "r")
sys.path.insert(0, os.path.join(ROOT, "tools"))
import mk3ds  # noqa: E402

conv = importlib.machinery.SourceFileLoader("conv", os.path.join(ROOT, "tools",
                                                                 "convergence")).load_module()


def scene(tmp, size, intensity):
    name = "ff%d" % int(size * 100)
    sc = mk3ds.Scene(name, 0, 0)
    sc.add(mk3ds.Material("White", mk3ds.WHITE), mk3ds.Material("Red", mk3ds.RED),
           mk3ds.Material("Green", mk3ds.GREEN), mk3ds.Material("Light", (1, 1, 1)),
           mk3ds.Material("Glass", (1, 1, 1), transparency=100))
    for n, m, c, f in [("Floor", "White", (5, 5, 0), "+z"), ("Ceiling", "White", (5, 5, 10), "-z"),
                       ("BackWall", "White", (5, 10, 5), "-y"), ("LeftWall", "Red", (0, 5, 5), "+x"),
                       ("RightWall", "Green", (10, 5, 5), "-x")]:
        sc.add(mk3ds.quad_mesh(n, 10, 10, m, c, f))
    sc.add(mk3ds.quad_mesh("AreaLight", size, size, "Light", (5, 5, 9.98), "-z"))
    v, f = mk3ds.geosphere(1.5, 2)
    sc.add(mk3ds.Mesh("Ball", v, f, "Glass", smoothing=1, pos=[(0, (5, 4, 1.5))]))
    # looking down at the ball, the light above the picture: what is
    # measured is the light it throws, not its own image (which a clamp cuts)
    sc.add(mk3ds.Camera("Camera01", [(0, (5, -12, 5))], [(0, (5, 5, 1))], lens=50))
    d = os.path.join(tmp, name)
    os.makedirs(d, exist_ok=True)
    sc.write(os.path.join(d, name + ".3ds"))
    with open(os.path.join(d, name + ".3de"), "w") as fh:
        fh.write("lom Light 1 1 1 %g\nmat Glass\nkd 0 0 0\nkt 1 1 1\nri 1.5\n" % intensity)
    return os.path.join(d, name + ".3ds")


def render(path, out, res, extra):
    p = subprocess.run([R, "-o", out, "--set", "res_x=%d" % res, "--set", "res_y=%d" % res,
                        "--set", "render_mode=RM_PATH_TRACING"] + extra + [path],
                       capture_output=True, text=True, check=True)
    secs = float(p.stderr.split("frame 0: ")[1].split(" s")[0])
    return conv.read_hdr(os.path.join(out, "frame_0000.hdr"))[2], secs


def lum(p):
    return 0.2126 * p[0] + 0.7152 * p[1] + 0.0722 * p[2]


def masked(img, ref):
    """relMSE and mean luminance over the pixels that do not see the light
    itself (whose radiance a clamp would cut: that is not the question)"""
    s = n = 0
    la = lb = 0
    for ra, rb in zip(img, ref):
        for pa, pb in zip(ra, rb):
            if lum(pb) > 50:
                continue
            for c in range(3):
                s += (pa[c] - pb[c]) ** 2 / (pb[c] ** 2 + 0.01)
                n += 1
            la += lum(pa)
            lb += lum(pb)
    return s / max(n, 1), la / max(lb, 1e-30)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--res", type=int, default=48)
    ap.add_argument("--ref-spp", type=int, default=8192)
    a = ap.parse_args()
    rows = ["| light | max_radiance | paths/pixel | s | relMSE | mean luminance vs reference |\n"
            "|---|---|---|---|---|---|\n"]
    with tempfile.TemporaryDirectory() as tmp:
        for label, size, intensity in (("2.5 x 2.5, M = 80", 2.5, 80),
                                       ("0.25 x 0.25, M = 8000", 0.25, 8000)):
            path = scene(tmp, size, intensity)
            ref, _ = render(path, os.path.join(tmp, "ref"), a.res,
                            ["--set", "path_samples=%d" % a.ref_spp, "--seed", "1001"])
            for clamp in (0, 100, 20):
                for spp in (16, 64, 256, 1024):
                    img, secs = render(path, os.path.join(tmp, "i"), a.res,
                                       ["--set", "path_samples=%d" % spp,
                                        "--set", "max_radiance=%g" % clamp])
                    rel, ratio = masked(img, ref)
                    rows.append("| %s | %s | %d | %.2f | %.4g | %+.1f%% |\n" % (
                        label, clamp or "off", spp, secs, rel, 100 * (ratio - 1)))
                    print(rows[-1], end="", flush=True)
    print("\n`tools/firefly_measure.py --res %d --ref-spp %d`:\n\n%s" % (a.res, a.ref_spp,
                                                                          "".join(rows)))


if __name__ == "__main__":
    sys.exit(main())
