#!/usr/bin/env python3
"""tools/flicker.py: the noise flicker of an animation, from two renders
that differ only in their seed.

    python3 tools/flicker.py DIR_SEED1 DIR_SEED2 [--ref REFDIR] [--still DIR] [--map F.pgm] [--oracle K]
    python3 tools/flicker.py --render SCENE.3ds [--r ./r] [--res 64] [-f A:B] [--set k=v ...]
                             [--keep DIR] [--map F.pgm] [--oracle K]

Each directory holds one render of the same frames (frame_NNNN.hdr and,
after ./r -t, frame_NNNN.jpg; --render makes both, seeds 1 and 2, and tone
maps each).  What the two renders share -- the picture, its real changes
from frame to frame, any bias -- cancels in their difference D_t = J1_t -
J2_t; what is left is noise.  Its second temporal difference D_{t+1} -
2 D_t + D_{t-1} keeps the part of the noise that changes from frame to
frame (flicker) and removes a pattern that stays still: for noise drawn
afresh in every frame with a standard deviation s per render, the RMS of
the second difference is s sqrt(12), so

  JPEG noise flicker = RMS over pixels and frames of the second difference
                       of D, in 8-bit levels, / sqrt(12)

is the frame-to-frame noise of one render in levels (0 for a noise pattern
that holds still).  Where things move, the two renders' anti-aliasing
differs along the moving edges, and that counts too; "still" gives the
same over the still pixels alone, as tools/tf_measure.py takes them:
those whose direct light (a render in RM_DIRECT_LIGHT at one sample a
pixel, --still DIR, which --render makes) stays within 5 % in every
frame.  The HDR noise flicker is the same on luminance,
relative to the mean luminance.  With --ref (per-frame references,
frame_NNNN.hdr) it also reports each render's relMSE against them and the
ratio of the mean luminances.  Reads JPEGs with ffmpeg, .hdr with pfstools.

--oracle K (with --render, or with --still) measures the same again after
an oracle's temporal filter: each still pixel of each render replaced by
its own mean over frames t-K..t+K (cut at the ends), the others as they
are, written as .hdr and tone-mapped with ./r -t.  The oracle knows which
pixels are still, which a real filter must guess, so this is a bound on
what filtering the still pixels across frames can reach; what it leaves
is the noise of the pixels where something moves.
"""
import argparse
import math
import os
import struct
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import pm_measure  # noqa: E402  (read_hdr: pfstools)


def frames(d, ext):
    return sorted(f for f in os.listdir(d) if f.startswith("frame_") and f.endswith(ext))


def jpeg_lum(path):
    raw = subprocess.run(["ffmpeg", "-v", "error", "-i", path, "-f", "rawvideo", "-pix_fmt",
                          "gray", "-"], capture_output=True, check=True).stdout
    return list(raw)


def hdr_lum(path):
    rows = pm_measure.read_hdr(path)[2]
    return [0.2126 * p[0] + 0.7152 * p[1] + 0.0722 * p[2] for row in rows for p in row]


def second_diff_rms(a, b, mask=None):
    """RMS of the second temporal difference of a_t - b_t, / sqrt(12), over
    the pixels mask keeps (all without one)"""
    d = [[x - y for x, y in zip(fa, fb)] for fa, fb in zip(a, b)]
    s, n = 0.0, 0
    for t in range(1, len(d) - 1):
        for i, (p, q, r) in enumerate(zip(d[t - 1], d[t], d[t + 1])):
            if mask is None or mask[i]:
                s += (r - 2 * q + p) ** 2
                n += 1
    return math.sqrt(s / n / 12) if n else float("nan")


def flicker_map(a, b, path, width):
    """a PGM of each pixel's JPEG noise flicker (second_diff_rms's, per
    pixel), 1 level of flicker a tenth of white: where the flicker is"""
    d = [[x - y for x, y in zip(fa, fb)] for fa, fb in zip(a, b)]
    n = len(d[0])
    px = []
    for i in range(n):
        s = sum((d[t + 1][i] - 2 * d[t][i] + d[t - 1][i]) ** 2 for t in range(1, len(d) - 1))
        px.append(min(255, int(25.5 * math.sqrt(s / (len(d) - 2) / 12) + 0.5)))
    with open(path, "wb") as f:
        f.write(b"P5\n%d %d\n255\n" % (width, n // width) + bytes(px))


def still_mask(d, names):
    """pixels whose luminance in render d stays within 5 % in every frame"""
    ls = [hdr_lum(os.path.join(d, n)) for n in names]
    return [all(abs(f[i] - ls[0][i]) <= 0.05 * max(ls[0][i], 1e-6) for f in ls)
            for i in range(len(ls[0]))]


def measure(d1, d2, ref=None, still=None, map_path=None):
    names = [f for f in frames(d1, ".hdr") if os.path.exists(os.path.join(d2, f))]
    if len(names) < 3:
        raise SystemExit("flicker: need three frames or more in both %s and %s" % (d1, d2))
    out = {"frames": len(names)}
    mask = still_mask(still, names) if still else None
    if mask:
        out["still_pixels"] = "%d/%d" % (sum(mask), len(mask))
    jn = [n[:-4] + ".jpg" for n in names]
    if all(os.path.exists(os.path.join(d, j)) for d in (d1, d2) for j in jn):
        j1 = [jpeg_lum(os.path.join(d1, j)) for j in jn]
        j2 = [jpeg_lum(os.path.join(d2, j)) for j in jn]
        out["jpeg_flicker"] = second_diff_rms(j1, j2)
        if map_path:
            flicker_map(j1, j2, map_path, pm_measure.read_hdr(os.path.join(d1, names[0]))[0])
        if mask:
            out["jpeg_flicker_still"] = second_diff_rms(j1, j2, mask)
    h1 = [hdr_lum(os.path.join(d1, n)) for n in names]
    h2 = [hdr_lum(os.path.join(d2, n)) for n in names]
    mean = sum(sum(f) for f in h1) / sum(len(f) for f in h1)
    out["hdr_flicker"] = second_diff_rms(h1, h2) / mean if mean > 0 else float("nan")
    if ref:
        rl = [hdr_lum(os.path.join(ref, n)) for n in names]
        for tag, h in (("seed1", h1), ("seed2", h2)):
            rel = [sum((x - y) ** 2 / (y * y + 0.01) for x, y in zip(f, r)) / len(f)
                   for f, r in zip(h, rl)]
            out["relmse_" + tag] = sum(rel) / len(rel)
        out["mean_ratio"] = mean / (sum(sum(f) for f in rl) / sum(len(f) for f in rl))
    return out


def write_hdr(path, w, h, px, like):
    """px (rows from the top, RGB) to a Radiance .hdr through pfstools,
    with the header of frame `like` (its R_WHITE sets -t's exposure: a
    frame without it would be exposed by its 99th percentile instead)"""
    data = b"".join(struct.pack("<3f", *p) for row in px[::-1] for p in row)
    pfm = path[:-4] + ".pfm"
    with open(pfm, "wb") as f:
        f.write(b"PF\n%d %d\n-1.0\n" % (w, h) + data)
    subprocess.run("pfsinpfm '%s' | pfsoutrgbe '%s'" % (pfm, path), shell=True, check=True)
    os.remove(pfm)
    with open(like, "rb") as f:
        head = f.read().split(b"\n\n", 1)[0]
    with open(path, "rb") as f:
        body = f.read().split(b"\n\n", 1)[1]
    with open(path, "wb") as f:
        f.write(head + b"\n\n" + body)


def oracle(src, dst, k, still, r):
    """src's frames with each still pixel its mean over frames t-k..t+k
    (see --oracle), into dst, tone-mapped"""
    names = frames(src, ".hdr")
    imgs = [pm_measure.read_hdr(os.path.join(src, n)) for n in names]
    w, h = imgs[0][0], imgs[0][1]
    mask = still_mask(still, names)
    os.makedirs(dst, exist_ok=True)
    for t, n in enumerate(names):
        lo, hi = max(0, t - k), min(len(imgs) - 1, t + k)
        px = [[tuple(sum(imgs[u][2][y][x][c] for u in range(lo, hi + 1)) / (hi - lo + 1)
                     for c in range(3)) if mask[y * w + x] else imgs[t][2][y][x]
               for x in range(w)] for y in range(h)]
        write_hdr(os.path.join(dst, n), w, h, px, os.path.join(src, n))
    subprocess.run([r, "-q", "-t", dst], check=True)
    return dst


def render(a, tmp):
    """seeds 1 and 2 (tone-mapped), and the still pixels' direct light"""
    dirs = []
    for seed in (1, 2, 0):
        d = os.path.join(tmp, "seed%d" % seed)
        cmd = [a.r, "-q", "-o", d, "--seed", str(max(seed, 1)), "--set", "res_x=%d" % a.res,
               "--set", "res_y=%d" % a.res] + (["-f", a.f] if a.f else [])
        for kv in a.set or []:
            cmd += ["--set", kv]
        if seed == 0:
            cmd += ["--set", "render_mode=RM_DIRECT_LIGHT", "--set", "pixel_samples=1"]
        subprocess.run(cmd + [a.render], check=True)
        if seed:
            subprocess.run([a.r, "-q", "-t", d], check=True)
        dirs.append(d)
    return dirs


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("dirs", nargs="*")
    ap.add_argument("--ref")
    ap.add_argument("--still", help="a direct-light render: the still pixels")
    ap.add_argument("--render", help="a scene: render it twice (seeds 1, 2) and measure")
    ap.add_argument("--r", default=os.path.join(os.path.dirname(HERE), "r"))
    ap.add_argument("--res", type=int, default=64)
    ap.add_argument("-f")
    ap.add_argument("--set", action="append")
    ap.add_argument("--map", help="write each pixel's JPEG flicker here (PGM, 25.5 per level)")
    ap.add_argument("--keep", help="with --render: render into this folder and keep it; "
                                   "with --oracle: keep the oracle's frames there")
    ap.add_argument("--oracle", type=int, metavar="K",
                    help="also measure after an oracle's filter of the still pixels over "
                         "frames t-K..t+K: a bound (see above)")
    a = ap.parse_args()
    if a.render and a.keep:
        os.makedirs(a.keep, exist_ok=True)
        d1, d2, still = render(a, a.keep)
        m = measure(d1, d2, a.ref, still, a.map)
    elif a.render:
        with tempfile.TemporaryDirectory() as tmp:
            d1, d2, still = render(a, tmp)
            m = measure(d1, d2, a.ref, still, a.map)
    elif len(a.dirs) == 2:
        m = measure(a.dirs[0], a.dirs[1], a.ref, a.still, a.map)
    else:
        ap.error("two directories, or --render SCENE")
    show(m)
    if a.oracle is not None:
        if a.render and not a.keep:
            ap.error("--oracle with --render needs --keep DIR")
        if a.render:
            d1, d2 = os.path.join(a.keep, "seed1"), os.path.join(a.keep, "seed2")
            still = os.path.join(a.keep, "seed0")
        elif not a.still:
            ap.error("--oracle needs --still DIR (or --render)")
        else:
            (d1, d2), still = a.dirs, a.still
        with tempfile.TemporaryDirectory() as tmp:
            base = a.keep or tmp
            o1 = oracle(d1, os.path.join(base, "oracle%d_1" % a.oracle), a.oracle, still, a.r)
            o2 = oracle(d2, os.path.join(base, "oracle%d_2" % a.oracle), a.oracle, still, a.r)
            print("oracle K=%d: " % a.oracle, end="")
            show(measure(o1, o2, a.ref, still))


def show(m):
    print(" ".join("%s %s" % (k, ("%.4g" % v) if isinstance(v, float) else v)
                   for k, v in m.items()))


if __name__ == "__main__":
    main()
