#!/usr/bin/env python3
"""Command-line tests of ./r, the way a user runs it.

    python3 -m pytest tests/cli/test_cli.py [--r ./r] [-k NAME]   (tests/cli/conftest.py)

--info is compared with an independent reference computed by lib3ds
(build/release/l3ds_info, see tests/ref/), never with values printed by
./r itself; corrupted copies of the real files must give one error line
naming the file and the byte offset, a non-zero status and no output.
An ASan build runs the quick subset.  The real files
are the assimp test models of scenes/assimp/ (tools/realfiles.py says how
R_SHARED or ../shared can add to them).
"""
import json
import os
import shutil
import subprocess
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
R = None  # the binary under test: conftest.py binds it (pytest --r PATH, default ./r)
REF = os.path.join(ROOT, "build", "release", "l3ds_info")
ASAN = False  # conftest.py: True for an ASan build (--r build/asan/r)

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "tools"))
import realfiles  # noqa: E402


def run(args, cwd=None):
    env = dict(os.environ)
    env.setdefault("ASAN_OPTIONS", "detect_leaks=1")
    p = subprocess.run([R] + args, cwd=cwd, capture_output=True, text=True, env=env,
                       timeout=120)
    return p.returncode, p.stdout, p.stderr


def is_3ds(path):
    with open(path, "rb") as f:
        return f.read(2) == b"MM"


def real_files():
    """every file of the assimp test models (scenes/assimp/, tools/realfiles.py):
    3DS/ with its textures, invalid/, LICENSE; fails when none of them is a
    .3ds file (scenes/assimp/ missing), so that the loops over them cannot
    pass by testing nothing"""
    files = realfiles.files()
    assert any(is_3ds(p) for p in files), (
        "no real .3ds files in %s (or the shared folder, tools/realfiles.py)" % realfiles.OWN)
    return files


def info(path, frames=None, extra=()):
    args = ["--info"] + list(extra)
    if frames:
        args += ["-f", "%d:%d" % frames]
    rc, out, err = run(args + [path])
    return rc, (json.loads(out) if rc == 0 else None), err


def reference(path, frames=None):
    args = [REF, path] + ([str(frames[0]), str(frames[1])] if frames else [])
    return json.loads(subprocess.run(args, capture_output=True, text=True, check=True).stdout)


def close(a, b, tol):
    return all(abs(x - y) <= tol * max(1.0, abs(y)) for x, y in zip(a, b))


def test_help():
    rc, out, _ = run(["--help"])
    assert rc == 0, "--help exits 0"
    with open(os.path.join(ROOT, "cfg", "default.cfg")) as f:
        names = [l.split()[0] for l in f if l.strip() and not l.startswith("#")]
    assert len(names) >= 20, "cfg/default.cfg lists the options"
    for n in names:
        assert n in out, "--help lists option %s" % n
    for o in ("--info", "-f A:B", "--set", "-o DIR", "--camera", "--threads", "--seed",
              "--no-leave-out"):
        assert o in out, "--help lists %s" % o


@pytest.mark.usefixtures("not_asan")
def test_real_files_against_lib3ds():
    for path in real_files():
        if not is_3ds(path):
            rc, _, err = run(["--info", path])
            lines = err.strip().splitlines()
            assert rc == 1 and len(lines) == 1 and lines[0].startswith("error: " + path + ": "), (
                    "%s: one error line, status 1 (got %d, %r)" % (path, rc, err))
            continue
        ref = reference(path)
        rc, d, err = info(path)
        assert rc == 0, "%s loads (%s)" % (path, err.strip())
        if rc:
            continue
        # lib3ds makes up a segment 0..100 for a file without keyframer;
        # doc/conventions.md: such a file is one frame, number 0
        assert d["frames"] == (ref["frames"] if d["keyframer"] else [0, 0]), (
                "%s frames %s vs lib3ds %s" % (path, d["frames"], ref["frames"]))
        ours = {o["name"]: o for o in d["objects"]}
        assert len(ours) == len(ref["objects"]), "%s object count" % path
        for o in ref["objects"]:
            m = ours.get(o["name"])
            assert m is not None, "%s has object %s" % (path, o["name"])
            if m is None:
                continue
            assert m["vertices"] == o["vertices"] and m["faces"] == o["faces"], (
                    "%s %s vertex/face counts" % (path, o["name"]))
            mats = sorted(x if x else "(default)" for x in o["materials"])
            assert sorted(m["materials"]) == mats, ("%s %s materials %s vs %s" %
                    (path, o["name"], m["materials"], mats))
        assert sorted(c["name"] for c in d["cameras"]) == sorted(ref["cameras"]), (
                "%s cameras" % path)
        assert sorted(l["name"] for l in d["lights"]) == sorted(ref["lights"]), "%s lights" % path
        assert sorted(m["name"] for m in d["materials"]) == sorted(ref["materials"]), (
                "%s materials" % path)


@pytest.mark.usefixtures("not_asan")
def test_matrices_against_lib3ds():
    compared = 0
    for path in real_files():
        if not is_3ds(path):
            continue
        rc, d, _ = info(path)
        a, b = d["frames"]
        frames = sorted(set([a, b, (a + b) // 2, a + (b - a) // 3]))
        for fr in frames:
            rc, ours, _ = info(path, (fr, fr))
            ref = reference(path, (fr, fr))["frames_eval"][0]
            oe = ours["frames_eval"][0]
            for name, m in ref["objects"].items():
                if name in ref["under_camera"]:
                    continue
                assert close(oe["objects"][name], m, 2e-5), (
                        "%s frame %d %s matrix vs lib3ds" % (path, fr, name))
                assert (close(sum(oe["objects_bbox"][name], []), sum(ref["objects_bbox"][name], []),
                              2e-5)), ("%s frame %d %s bounding box vs lib3ds" % (path, fr, name))
                compared += 1
            for name, c in ref["cameras"].items():
                if c["parented"] or oe["camera"]["name"] != name:
                    continue
                assert (close(oe["camera"]["position"], c["position"], 1e-5) and
                        close(oe["camera"]["target"], c["target"], 1e-5) and
                        abs(oe["camera"]["fov"] - c["fov"]) < 1e-4 and
                        abs(oe["camera"]["roll"] - c["roll"]) < 1e-3), (
                        "%s frame %d camera vs lib3ds" % (path, fr))
                compared += 1
    assert compared >= 40, "matrices compared with lib3ds (%d)" % compared


def corrupt_copies(tmp):
    """(name, bytes) of damaged copies of a real file."""
    src = open(realfiles.path("3DS/TargetCameraAnim.3ds"), "rb").read()
    cases = []
    for cut in (3, 6, 100, 700, len(src) - 1):
        cases.append(("cut%d" % cut, src[:cut]))
    b = bytearray(src)
    i = b.find(b"\x20\x41")          # the face list chunk
    z = bytearray(b)
    z[i + 2:i + 6] = (0).to_bytes(4, "little")
    cases.append(("zerolen", bytes(z)))
    p = bytearray(b)
    p[i + 2:i + 6] = (0x7FFFFFF0).to_bytes(4, "little")
    cases.append(("pastend", bytes(p)))
    f = bytearray(b)
    f[i + 8:i + 10] = (999).to_bytes(2, "little")  # first face, first vertex
    cases.append(("faceindex", bytes(f)))
    n = bytearray(b)
    j = n.find(b"\x10\x41")          # the vertex list
    n[j + 8:j + 12] = b"\x00\x00\xc0\x7f"
    cases.append(("nan", bytes(n)))
    out = []
    for name, data in cases:
        path = os.path.join(tmp, name + ".3ds")
        with open(path, "wb") as fh:
            fh.write(data)
        out.append(path)
    return out


def test_malformed(tmp):
    for path in corrupt_copies(tmp) + [realfiles.path("invalid/empty.3ds"),
                                        os.path.join(tmp, "missing.3ds")]:
        rc, out, err = run(["--info", path])
        lines = err.strip().splitlines()
        assert rc == 1, "%s: status 1 (got %d)" % (path, rc)
        assert out == "", "%s: no partial output" % path
        assert len(lines) == 1 and lines[0].startswith("error: " + path + ": "), (
                "%s: one error line naming the file: %r" % (path, err))
        if "missing" not in path:
            assert "byte " in err, "%s: the message gives the byte offset: %r" % (path, err)


def test_cfg_order(tmp):
    d = os.path.join(tmp, "cfgorder")
    os.makedirs(os.path.join(d, "sc"))
    shutil.copy(realfiles.path("3DS/test1.3ds"), os.path.join(d, "sc", "s.3ds"))
    with open(os.path.join(d, "default.cfg"), "w") as f:
        f.write("res_x 100\nres_y 50\nrecursion 7\n")
    with open(os.path.join(d, "sc", "s.cfg"), "w") as f:
        f.write("# scene options\nres_x 200\nres_y 60\n")
    rc, out, err = run(["--info", "--set", "res_x=300", "sc/s.3ds"], cwd=d)
    o = json.loads(out)["options"] if rc == 0 else {}
    assert (rc == 0 and o.get("res_x") == 300 and o.get("res_y") == 60 and
            o.get("recursion") == 7 and o.get("shadow_ray_samples") == 10), (
            "default.cfg < scene.cfg < --set (%s)" % err)
    with open(os.path.join(d, "sc", "s.cfg"), "w") as f:
        f.write("res_x 200\n\nrender_mod RM_DIRECT_LIGHT\n")
    rc, out, err = run(["--info", "sc/s.3ds"], cwd=d)
    assert rc != 0 and out == "" and "sc/s.cfg:3: unknown option 'render_mod'" in err, (
            "unknown cfg key names file and line: %r" % err)
    with open(os.path.join(d, "sc", "s.cfg"), "w") as f:
        f.write("kernel_type KERNEL_BOX\n")
    rc, out, err = run(["--info", "sc/s.3ds"], cwd=d)
    assert rc != 0 and "sc/s.cfg:1: bad value 'KERNEL_BOX'" in err, "bad cfg value: %r" % err
    os.remove(os.path.join(d, "sc", "s.cfg"))
    rc, out, err = run(["--info", "--set", "res_x=-3", "sc/s.3ds"], cwd=d)
    assert rc != 0 and "res_x" in err, "bad --set value: %r" % err
    rc, out, err = run(["--info", "--bogus", "sc/s.3ds"], cwd=d)
    assert rc != 0 and "--bogus" in err, "unknown command-line option"


def test_3de(tmp):
    d = os.path.join(tmp, "tde")
    os.makedirs(d)
    shutil.copy(realfiles.path("3DS/test1.3ds"), os.path.join(d, "s.3ds"))
    rc, base, _ = info(os.path.join(d, "s.3ds"))
    mat = base["materials"][0]["name"]
    with open(os.path.join(d, "s.3de"), "w") as f:
        f.write("lom %s 1 0.5 0.25 4\nmat %s\nkd 0.2 0.3 0.4\nks 0 0 0\nns 77\n"
                "mat NoSuchMaterial\nkd 1 1 1\n" % (mat, mat))
    rc, d1, err = info(os.path.join(d, "s.3ds"))
    assert rc == 0, "scene with .3de loads"
    m = [x for x in d1["materials"] if x["name"] == mat][0]
    assert m["kd"] == [0.2, 0.3, 0.4] and m["ns"] == 77, ".3de mat overrides kd and ns"
    assert d1["area_lights"] == [{"material": mat, "exitance": [4, 2, 1]}], ".3de lom light"
    assert "s.3de:6: material 'NoSuchMaterial'" in err, "unknown material warned with line: %r" % err
    assert not any(x["what"] == "area-light sampling" for x in d1["left_out"]), (
            "area lights keep their sampling")
    with open(os.path.join(d, "s.3de"), "w") as f:
        f.write("mat %s\nkd 0.2 0.3\n" % mat)
    rc, out, err = run(["--info", os.path.join(d, "s.3ds")])
    assert rc == 1 and out == "" and "s.3de:2:" in err, "bad .3de line is an error: %r" % err


def test_demo_scenes():
    for name in ("cornell", "cornell_area", "anim", "demo", "tf_move", "tf_caustic"):
        path = os.path.join(ROOT, "scenes", name, name + ".3ds")
        if not os.path.exists(path):
            pytest.fail("demo scene %s exists" % path)
        rc, d, err = info(path, (0, 0))
        assert rc == 0 and err == "", "%s loads without warnings: %r" % (name, err)
        if rc:
            continue
        for k, m in d["frames_eval"][0]["objects"].items():
            assert close(m, [1 if i % 5 == 0 else 0 for i in range(16)], 1e-5), (
                    "%s: %s is in its stored pose at the saved frame" % (name, k))


@pytest.mark.usefixtures("not_asan")
def test_scenes_are_generated(tmp):
    # the committed demo scenes are what tools/mk3ds.py writes
    out = os.path.join(tmp, "gen")
    subprocess.run([sys.executable, os.path.join(ROOT, "tools", "mk3ds.py"), "scenes", out],
                   check=True, capture_output=True)
    for name in ("cornell", "cornell_area", "anim", "demo", "tf_move", "tf_caustic"):
        for ext in (".3ds", ".3de", ".cfg"):
            a = os.path.join(ROOT, "scenes", name, name + ext)
            b = os.path.join(out, name, name + ext)
            if os.path.exists(a) or os.path.exists(b):
                assert (os.path.exists(a) and os.path.exists(b) and
                        open(a, "rb").read() == open(b, "rb").read()), (
                        "scenes/%s/%s%s matches tools/mk3ds.py" % (name, name, ext))


def test_real_files_under_asan(asan):
    """the quick subset of the real files' checks that the ASan build runs
    instead of the three above: every .3ds file loads, frames 0..2"""
    if not asan:
        pytest.skip("the ASan build's subset")
    for path in real_files():
        if is_3ds(path):
            rc, _, err = info(path, (0, 2))
            assert rc == 0, "asan: %s (%s)" % (path, err[-300:])


if __name__ == "__main__":
    import harness
    sys.exit(harness.main(__file__))
