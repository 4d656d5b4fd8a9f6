#!/usr/bin/env python3
"""Memory blow-ups and input files (issue 22, item 6 and the byte-order
mark of item 8), through the command line.

    python3 -m pytest tests/cli/test_memory.py [--r ./r] [-k NAME]   (tests/cli/conftest.py)

A .cfg or .3de saved with a UTF-8 byte-order mark is read, and a mark
further down is escaped in the message that names it; an EXR whose data
window claims 65536 x 65536 pixels is refused from its chunk count as a
frame and from the texture budget as a texture; a JPEG texture whose
header claims 30000 x 30000 and one cut in half are refused as truncated,
within 100 MB of the scene without them; hide keys take under 40 bytes
each (14 measured; 358 before).  Each run's peak resident set is its own
(run()'s wrapper), and the release build runs the claims again under a
1 GB address-space limit (not ASan: its shadow needs terabytes of address
space).  Scenes are made with tools/mk3ds.py; every case is quick, the
ASan build leaves out nothing.
"""
import os
import shutil
import signal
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


# runs argv[3:] in a child of its own (under RLIMIT_AS argv[2] when not 0)
# and writes its peak resident set (KB) to argv[1]; a child of a fresh
# process, since Linux keeps the memory a process had before its exec in
# its peak (a child of pytest's would start at pytest's size)
MEASURE = r"""
import os, resource, signal, sys
pid = os.fork()
if pid == 0:
    if int(sys.argv[2]):
        resource.setrlimit(resource.RLIMIT_AS, (int(sys.argv[2]), int(sys.argv[2])))
    os.execv(sys.argv[3], sys.argv[3:])
_, status, usage = os.wait4(pid, 0)
with open(sys.argv[1], "w") as fp:
    fp.write(str(usage.ru_maxrss))
if os.WIFSIGNALED(status):
    signal.signal(os.WTERMSIG(status), signal.SIG_DFL)
    os.kill(os.getpid(), os.WTERMSIG(status))
sys.exit(os.WEXITSTATUS(status))
"""


def run(args, timeout=120, as_limit=None):
    """./r args, as subprocess.run gives it, with .rss_kb, the run's peak
    resident set; as_limit: an address-space limit (RLIMIT_AS, bytes) for
    the run alone.  A run past the timeout is a failed one (status -9),
    killed with its process group."""
    env = dict(os.environ)
    env.setdefault("ASAN_OPTIONS", "detect_leaks=1")
    fd, rss = tempfile.mkstemp(prefix="rss")
    os.close(fd)
    p = subprocess.Popen([sys.executable, "-c", MEASURE, rss, str(as_limit or 0), R] + args,
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env,
                         start_new_session=True)
    try:
        out, err = p.communicate(timeout=timeout)
        c = subprocess.CompletedProcess(args, p.returncode, out, err)
    except subprocess.TimeoutExpired:
        os.killpg(p.pid, signal.SIGKILL)
        out, err = p.communicate()
        c = subprocess.CompletedProcess(args, -9, out, err + "timed out after %d s" % timeout)
    with open(rss) as fp:
        c.rss_kb = int(fp.read() or 0)
    os.unlink(rss)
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
    """a 1 KB EXR whose window claims 65536 x 65536 pixels (48 GB of
    floats) was allocated before its chunks were read: as a frame to tone-map
    it is refused from its chunk count, at once, naming it; as a texture
    from its header, by the texture budget.  The release build also under
    a 1 GB address-space limit, where the allocation would fail instead
    (ASan's shadow needs terabytes)"""
    frames = os.path.join(tmp, "frames")
    os.mkdir(frames)
    exr = exr_claiming(frames, "frame_0000.exr", 65535, 65535)
    shutil.copy(exr, os.path.join(tmp, "huge.exr"))
    scene = tiny(os.path.join(tmp, "t.3ds"), texture="huge.exr")
    cases = [(["-t", frames], 1, "%s: its data window of 65536 x 65536 pixels needs 4096 chunks, "
                                 "more than its %d bytes can hold" % (exr, os.path.getsize(exr))),
             (["--info", scene], 0, "%s: 65536 x 65536 texels (49152 MiB) exceed the texture "
                                    "budget of 256 MiB" % os.path.join(tmp, "huge.exr"))]
    for args, status, message in cases:
        for limit in ([None] if ASAN else [None, GB]):
            t0 = time.time()
            p = run(args, as_limit=limit)
            t = time.time() - t0
            assert p.returncode == status and t < 5 and message in p.stderr, (
                    "%s, limit %s: %.2f s: %r" % (args[0], limit, t, p.stderr))


def jpeg(tmp, name):
    """a 16 x 16 JPEG: a frame of ./r's tone-mapped by ./r -t"""
    scene = tiny(os.path.join(tmp, "j.3ds"))
    out = os.path.join(tmp, "j")
    p = run(["-o", out, "--set", "res_x=16", "--set", "res_y=16", "--set",
             "render_mode=RM_DIRECT_LIGHT", scene])
    assert p.returncode == 0, p.stderr
    assert run(["-t", out]).returncode == 0
    with open(os.path.join(out, "frame_0000.jpg"), "rb") as fp:
        return fp.read()


def test_jpeg_claims_and_cuts(tmp):
    """a JPEG texture whose frame header says 30000 x 30000 (24 bytes of
    data: libjpeg filled 2.7 GB with grey, resident, without a word) is
    refused at the first sign that its data ends early, within 100 MB
    more than a scene without it (the release build also under a 1 GB
    address-space limit); one cut in half is refused as truncated rather
    than used half grey"""
    data = jpeg(tmp, "t.jpg")
    sof = data.index(b"\xff\xc0")
    big = data[:sof + 5] + struct.pack(">HH", 30000, 30000) + data[sof + 9:]
    cases = [("big.jpg", big, "truncated (libjpeg: Corrupt JPEG data: premature end of data "
                              "segment)"),
             ("cut.jpg", data[:len(data) // 2], "truncated (libjpeg: Premature end of JPEG "
                                                 "file)")]
    base = run(["--info", tiny(os.path.join(tmp, "plain.3ds"))])
    for name, body, why in cases:
        path = write(os.path.join(tmp, name), body)
        scene = tiny(os.path.join(tmp, "s_" + name + ".3ds"), texture=name)
        for limit in ([None] if ASAN else [None, GB]):
            t0 = time.time()
            p = run(["--info", scene], as_limit=limit)
            t = time.time() - t0
            assert p.returncode == 0 and t < 5 and (
                    "unusable (%s: %s; the rest of the image would be grey); its diffuse colour "
                    "is used" % (path, why) in p.stderr), (
                    "%s, limit %s: %.2f s: %r" % (name, limit, t, p.stderr))
            assert p.rss_kb < base.rss_kb + 100 * 1024, (
                    "%s: %d KB resident, %d KB without the texture" % (name, p.rss_kb,
                                                                         base.rss_kb))


# ---- keyframer keys (item 6) ---------------------------------------------------------

def with_hide_track(path, frames):
    """tiny()'s scene with a hide track (0xB029) of those frames in the
    floor's node: 6 bytes a key (frame, no spline flags), put in by
    lengthening the node chunk and the chunks that hold it"""
    n = len(frames)
    keys = struct.pack("<" + "IH" * n, *[v for f in frames for v in (f, 0)])
    hide = mk3ds.chunk(0xB029, struct.pack("<HIII", 0, 0, 0, n) + keys)
    data = bytearray(open(tiny(path), "rb").read())
    node = data.index(struct.pack("<H", 0xB002))
    end = node + struct.unpack_from("<I", data, node + 2)[0]
    data[end:end] = hide
    for at in (0, data.index(struct.pack("<H", 0xB000)), node):  # 0x4D4D, 0xB000, the node
        struct.pack_into("<I", data, at + 2, struct.unpack_from("<I", data, at + 2)[0] + len(hide))
    return write(path, bytes(data))


def test_hide_keys_compact(tmp):
    """a hide key is its frame alone: 3 million of them (an 18 MB file)
    took 1.1 GB (176 bytes a key, and as much again to sort them).  The
    peak resident set of --info on n and 4n keys in reverse order: under
    40 bytes a key between them (6 in the file's bytes, 4 a frame, 4 to
    sort; ASan's shadow and quarantine included).  What the keys do is
    test_corrupt's hide_keys_are_frames."""
    rss = []
    for n in (200000, 800000):
        path = with_hide_track(os.path.join(tmp, "h%d.3ds" % n), range(n - 1, -1, -1))
        p = run(["--info", path])
        assert p.returncode == 0 and '"Floor"' in p.stdout, (
                "%d hide keys: %r" % (n, p.stderr[-300:]))
        rss.append(p.rss_kb)
    per_key = (rss[1] - rss[0]) * 1024.0 / 600000
    print("hide keys: %d KB, %d KB peak: %.1f bytes a key" % (rss[0], rss[1], per_key))
    assert per_key < 40, "%.1f bytes a hide key (%d KB, %d KB)" % (per_key, rss[0], rss[1])
