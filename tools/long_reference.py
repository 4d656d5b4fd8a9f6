#!/usr/bin/env python3
"""Long references for the Mitsuba-compared boxes (issue 24, item 2).

    python3 tools/long_reference.py [--res 256] [--boxes diffuse,mirror,glass]
                                    [--spp diffuse=1024,mirror=2560,glass=6144]
                                    [--chunk 512] [--cache DIR]

Each box of tools/mitsuba_bench.py is rendered by ./r's path tracer in
chunks of --chunk paths per pixel, each chunk with its own seed (5001,
5002, ...); the reference is their mean and its own relMSE is measured
from their spread: the variance between the chunks over their number, per
pixel and channel, over (ref^2 + 0.01) and averaged, as render_compare
weights an error.  Written to DIR/ref_<box>_<res>.npy (the mean image,
float64) and DIR/ref_<box>_<res>.json (spp, seconds, own relMSE); DIR
defaults to $R_REF_CACHE or ~/.cache/r-refs.  A cached reference of at
least the asked samples is kept.  Runs under Mitsuba's virtual
environment (numpy, and mitsuba to read the EXR frames), as
tools/mitsuba_bench.py does.
"""
import argparse
import json
import os
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "tools"))
import mitsuba_bench as mb  # noqa: E402

DEFAULT_SPP = {"diffuse": 1024, "mirror": 2560, "glass": 2048}


def cache_dir(a):
    return a.cache or os.environ.get("R_REF_CACHE") or os.path.join(
        os.environ.get("XDG_CACHE_HOME") or os.path.expanduser("~/.cache"), "r-refs")


def reference(kind, res, spp, chunk, cache, threads, log=print):
    """(image, info) of box `kind`, from the cache or rendered"""
    import numpy as np
    base = os.path.join(cache, "ref_%s_%d" % (kind, res))
    if os.path.exists(base + ".json") and os.path.exists(base + ".npy"):
        with open(base + ".json") as f:
            info = json.load(f)
        if info["spp"] >= spp:
            return np.load(base + ".npy"), info
    os.makedirs(cache, exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        sc, tde, cfg = mb.box_scene(kind)
        path = mb.write_box(sc, tde, cfg, os.path.join(tmp, kind), res)
        imgs, t = [], 0.0
        for i in range((spp + chunk - 1) // chunk):
            # each chunk kept as it is made, so that a stopped run goes on
            part = "%s.chunk%d_%d.npy" % (base, chunk, i)
            if os.path.exists(part):
                img = np.load(part)
                with open(part + ".s") as f:
                    dt = float(f.read())
            else:
                dt, img = mb.render_r(path, chunk, 5001 + i, threads, tmp)
                np.save(part, img)
                with open(part + ".s", "w") as f:
                    f.write("%r" % dt)
            imgs.append(img)
            t += dt
            log("%s: chunk %d of %d spp, %.1f s" % (kind, i + 1, chunk, dt))
    a = np.stack(imgs)
    ref = a.mean(axis=0)
    own = float(np.mean(a.var(axis=0, ddof=1) / len(imgs) / (ref * ref + 0.01)))
    info = {"spp": chunk * len(imgs), "seconds": t, "own_relmse": own, "chunks": len(imgs),
            "res": res, "box": kind}
    np.save(base + ".npy", ref)
    with open(base + ".json", "w") as f:
        json.dump(info, f)
    log("%s: reference %d spp in %.0f s, its own relMSE %.3g" % (kind, info["spp"], t, own))
    return ref, info


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--res", type=int, default=256)
    ap.add_argument("--boxes", default=",".join(mb.BOXES))
    ap.add_argument("--spp", default=",".join("%s=%d" % kv for kv in DEFAULT_SPP.items()))
    ap.add_argument("--chunk", type=int, default=512)
    ap.add_argument("--cache")
    ap.add_argument("--threads", type=int, default=os.cpu_count() or 1)
    a = ap.parse_args()
    mb.ensure_env()
    spp = dict(DEFAULT_SPP)
    for kv in a.spp.split(","):
        k, v = kv.split("=")
        spp[k] = int(v)
    for kind in a.boxes.split(","):
        reference(kind, a.res, spp[kind], min(a.chunk, spp[kind]), cache_dir(a), a.threads)


if __name__ == "__main__":
    main()
