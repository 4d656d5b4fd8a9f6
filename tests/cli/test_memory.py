#!/usr/bin/env python3
"""Memory blow-ups and input files (issue 22, item 6 and the byte-order
mark of item 8), through the command line.

    python3 -m pytest tests/cli/test_memory.py [--r ./r] [-k NAME]   (tests/cli/conftest.py)

A .cfg or .3de saved with a UTF-8 byte-order mark is read, and a mark
further down is escaped in the message that names it.  Scenes are made
with tools/mk3ds.py.
"""
import os
import resource
import struct
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
R = None  # the binary under test: conftest.py binds it (pytest --r PATH, default ./r)
ASAN = False
sys.path.insert(0, os.path.join(ROOT, "tools"))
import mk3ds  # noqa: E402

BOM = b"\xef\xbb\xbf"


def run(args, timeout=120, as_limit=None):
    """./r args, as subprocess.run would give it, with .rss_kb: the run's
    own peak resident set (its rusage, from wait4, not that of earlier
    children); as_limit: an address-space limit (RLIMIT_AS, bytes) for
    the run alone.  A run past the timeout is a failed one (status -9)."""
    env = dict(os.environ)
    env.setdefault("ASAN_OPTIONS", "detect_leaks=1")

    def limit():
        resource.setrlimit(resource.RLIMIT_AS, (as_limit, as_limit))

    with tempfile.TemporaryFile() as out, tempfile.TemporaryFile() as err:
        p = subprocess.Popen([R] + args, stdout=out, stderr=err, env=env,
                             preexec_fn=limit if as_limit else None)
        end = time.time() + timeout
        while True:
            pid, status, usage = os.wait4(p.pid, os.WNOHANG)
            if pid or time.time() > end:
                break
            time.sleep(0.01)
        if not pid:
            p.kill()
            _, status, usage = os.wait4(p.pid, 0)
        p.returncode = os.waitstatus_to_exitcode(status) if pid else -9
        out.seek(0)
        err.seek(0)
        c = subprocess.CompletedProcess(args, p.returncode, out.read().decode(errors="replace"),
                                        err.read().decode(errors="replace"))
    if not pid:
        c.stderr += "timed out after %d s" % timeout
    c.rss_kb = usage.ru_maxrss
    return c


def tiny(path, mat="White", texture=None):
    """one quad (with texture coordinates when it has a texture), an omni
    light and a camera"""
    sc = mk3ds.Scene("x", 0, 0)
    sc.add(mk3ds.Material(mat, mk3ds.WHITE, texture=texture))
    sc.add(mk3ds.quad_mesh("Floor", 10, 10, mat, (0, 0, 0), "+z"))
    sc.add(mk3ds.Omni("Omni", [(0, (0, 0, 5))]))
    sc.add(mk3ds.Camera("Cam", [(0, (0, -10, 6))], [(0, (0, 0, 0))], lens=35))
    sc.write(path)
    return path


def write(path, data):
    with open(path, "wb") as fp:
        fp.write(data)
    return path


# ---- the byte-order mark (item 8) ------------------------------------------------

def test_cfg_byte_order_mark(tmp):
    """Notepad's UTF-8 .cfg is read; a mark inside the file is escaped in
    the message, not printed as an invisible character"""
    scene = tiny(os.path.join(tmp, "s.3ds"))
    write(os.path.join(tmp, "s.cfg"), BOM + b"res_x 24\r\nres_y 16\r\n")
    write(os.path.join(tmp, "s.3de"), BOM + b"mat White\r\nkd 0.5 0.5 0.5\r\n")
    p = run(["--info", scene])
    assert p.returncode == 0 and '"res_x":24' in p.stdout and '"kd":[0.5,0.5,0.5]' in p.stdout, (
            "a .cfg and .3de with a byte-order mark: %r" % p.stderr)
    write(os.path.join(tmp, "s.cfg"), b"res_x 24\n" + BOM + b"res_y 16\n")
    p = run(["--info", scene])
    assert p.returncode != 0 and "s.cfg:2: unknown option '\\xef\\xbb\\xbfres_y'" in p.stderr, (
            "a mark on line 2, escaped: %r" % p.stderr)


# ---- images that claim more than they hold (item 6) ---------------------------------

GB = 1 << 30


def exr_claiming(tmp, name, x1, y1):
    """a 16 x 16 frame of ./r's as .exr (ZIP, one chunk of 16 lines), its data
    and display windows' corner (15, 15) set to (x1, y1)"""
    scene = tiny(os.path.join(tmp, "f.3ds"))
    p = run(["--format", "exr", "-o", os.path.join(tmp, "f"), "--set", "res_x=16", "--set",
             "res_y=16", "--set", "render_mode=RM_DIRECT_LIGHT", scene])
    assert p.returncode == 0, p.stderr
    with open(os.path.join(tmp, "f", "frame_0000.exr"), "rb") as fp:
        data = fp.read()
    box = struct.pack("<4i", 0, 0, 15, 15)
    assert data.count(box) == 2
    return write(os.path.join(tmp, name), data.replace(box, struct.pack("<4i", 0, 0, x1, y1)))


def test_exr_claim_refused_before_allocating(tmp):
    """a 0.8 KB EXR texture whose window claims 65536 x 65536 (48 GB of
    floats): refused from its chunk count, at once, with a message naming
    it; the release build also under a 1 GB address-space limit, where the
    allocation would fail instead (ASan's shadow needs terabytes)"""
    exr = exr_claiming(tmp, "huge.exr", 65535, 65535)
    scene = tiny(os.path.join(tmp, "t.3ds"), texture="huge.exr")
    for limit in ([None] if ASAN else [None, GB]):
        t0 = time.time()
        p = run(["--info", scene], as_limit=limit)
        t = time.time() - t0
        assert p.returncode == 0 and t < 5 and (
                "%s: its data window of 65536 x 65536 pixels needs 4096 chunks" % exr
                in p.stderr and "its diffuse colour is used" in p.stderr), (
                "limit %s: %.2f s: %r" % (limit, t, p.stderr))
