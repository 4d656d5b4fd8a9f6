#!/usr/bin/env python3
"""What the fuzzers found (issue 22, doc/fuzzing.md), through the command
line: a texture loader's warnings reach stderr (an OpenEXR texture's
negative and NaN texels are black, with a warning naming the file).

    python3 -m pytest tests/cli/test_fuzzed.py [--r ./r] [-k NAME]   (tests/cli/conftest.py)

Scenes are made with tools/mk3ds.py, the texture with tests/fuzz/mkseeds.py.
Every case is quick: the ASan build runs them all.
"""
import os
import struct
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
R = None  # the binary under test: conftest.py binds it (pytest --r PATH, default ./r)
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "tools"))
sys.path.insert(0, os.path.join(ROOT, "tests", "fuzz"))
import mk3ds  # noqa: E402
import mkseeds  # noqa: E402


def run(args, timeout=120):
    """./r args; a run past the timeout is a failed one (status -9), not a hang"""
    env = dict(os.environ)
    env.setdefault("ASAN_OPTIONS", "detect_leaks=1")
    try:
        return subprocess.run([R] + args, capture_output=True, text=True, env=env,
                              timeout=timeout)
    except subprocess.TimeoutExpired as t:
        return subprocess.CompletedProcess(t.cmd, -9, "", "timeout")


def test_bad_exr_texels_warned(tmp):
    # the Cornell box and a poster material with a float EXR texture whose
    # first texel is negative and last NaN; --no-leave-out decodes it
    # although no face uses it (test_render.py's unused-texture case)
    sc, tde, _ = mk3ds.cornell(False)
    sc.name = "bad_tex"
    sc.add(mk3ds.Material("Poster", mk3ds.WHITE, texture="poster.exr"))
    d = os.path.join(tmp, "bad_tex")
    os.makedirs(d)
    sc.write(os.path.join(d, "bad_tex.3ds"))
    with open(os.path.join(d, "bad_tex.3de"), "w") as f:
        f.write(tde.replace("cornell", "bad_tex"))
    exr = bytearray(mkseeds.exr([(b"R", 2), (b"G", 2), (b"B", 2)]))
    struct.pack_into("<f", exr, len(exr) - 4, float("nan"))  # the last line's last R
    first = exr.index(struct.pack("<ii", 0, 60))  # line 0: its y and size (3 x 5 floats)
    struct.pack_into("<f", exr, first + 8, -2.0)  # line 0's first B
    with open(os.path.join(d, "poster.exr"), "wb") as f:
        f.write(exr)
    out = os.path.join(tmp, "out")
    p = run(["-o", out, "--no-leave-out", "--set", "res_x=8", "--set", "res_y=8",
             "--set", "render_mode=RM_DIRECT_LIGHT", os.path.join(d, "bad_tex.3ds")])
    lines = [l for l in p.stderr.splitlines() if "poster.exr" in l]
    assert p.returncode == 0 and any(
        "2 texels negative or not finite; they are black" in l and l.startswith("warning: ")
        for l in lines) and os.path.exists(os.path.join(out, "frame_0000.hdr")), (
        "the bad texels are said, naming the file: %r" % p.stderr)
