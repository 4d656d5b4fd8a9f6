#!/usr/bin/env python3
"""What a file that brings no camera or light gets, and the environment.

    python3 -m pytest tests/cli/test_stage.py [--r ./r] [-k NAME]   (tests/cli/conftest.py)

* The default camera frames every real test file without a camera: the
  object spans at least 70 % of the image in one direction and touches no
  border; a long thin object lies across the image.
* camera_* options place a camera on any file (checked against the file's
  own camera and against --info); an unknown --camera lists the names.
* The studio rig: key and fill fixed in the world (photon maps shared over
  a camera animation), shadows from the key.
* The environment, against analytic values: a Lambertian quad of
  reflectance 0.5 under a uniform sky of radiance 1 has radiance 0.5 in
  every mode, and the background shows the sky (or
  environment_background); inside a closed box the sky gives nothing; in an
  open box the photon modes agree with the path tracer.
* Photon emission aimed at the scene: an open scene far from its light
  fills its global map (and warns when it cannot), with the same mean
  image as unaimed emission.
"""
import json
import os
import re
import struct
import subprocess
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
R = None  # the binary under test: conftest.py binds it (pytest --r PATH, default ./r)

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "tools"))
from harness import frame_pixels  # noqa: E402
import mk3ds  # noqa: E402
import realfiles  # noqa: E402


def real_files():
    """the real .3ds test files, by name"""
    return {os.path.basename(p): p for p in realfiles.files("3DS")
            if p.lower().endswith(".3ds")}


def run(*args, cwd=None):
    p = subprocess.run([R] + [str(a) for a in args], capture_output=True, text=True, cwd=cwd)
    return p.returncode, p.stdout, p.stderr


def read_hdr(path):
    """(w, h, pixels as a flat list of (r, g, b)), rows from the top, read by
    pfstools (an independent RGBE reader)"""
    pfm = subprocess.run("pfsinrgbe '%s' | pfsoutpfm -" % path, shell=True, check=True,
                         capture_output=True).stdout
    _, rest = pfm.split(b"\n", 1)
    dims, rest = rest.split(b"\n", 1)
    scale, data = rest.split(b"\n", 1)
    w, h = map(int, dims.split())
    fmt = "<" if float(scale) < 0 else ">"
    v = struct.unpack(fmt + "%df" % (w * h * 3), data[:w * h * 12])
    px = [v[3 * i:3 * i + 3] for i in range(w * h)]
    rows = [px[y * w:(y + 1) * w] for y in range(h)][::-1]  # PFM: bottom row first
    return w, h, [p for row in rows for p in row]


def coverage(w, h, px, bg=(0, 0, 0)):
    """bounding box of the pixels that differ from the background"""
    xs, ys = [], []
    for i, p in enumerate(px):
        if any(abs(p[c] - bg[c]) > 1e-6 for c in range(3)):
            xs.append(i % w)
            ys.append(i // w)
    if not xs:
        return None
    return min(xs), max(xs), min(ys), max(ys)


def info(path, *extra):
    rc, out, err = run("--info", "-f", "0:0", *(list(extra) + [path]))
    return json.loads(out) if rc == 0 else None


def test_default_camera_frames(tmp):
    """every real file without a camera, and two made ones: a thin rod long in
    y (seen end-on by the thesis' view along +y) and one long in x"""
    files = {n: p for n, p in real_files().items()}
    rod_y = os.path.join(tmp, "rod_y.3ds")
    rod_x = os.path.join(tmp, "rod_x.3ds")
    for path, size in ((rod_y, (7, 116, 9)), (rod_x, (116, 7, 9))):
        s = mk3ds.Scene("rod")
        s.add(mk3ds.Material("Grey", (0.6, 0.6, 0.6)))
        v, f = mk3ds.box(*size)
        s.add(mk3ds.Mesh("Rod", v, f, "Grey", pos=[(0, (3, 40, 5))]))
        s.write(path)
        files[os.path.basename(path)] = path
    tested = 0
    for name, path in sorted(files.items()):
        d = info(path)
        if d is None or d["cameras"]:
            continue
        out = os.path.join(tmp, "cam_" + name)
        # a black background and direct light only: the object is every pixel
        # that is not exactly 0 (the sky lights every surface a little)
        rc, _, err = run("--set", "render_mode=RM_DIRECT_LIGHT", "--set", "res_x=160",
                         "--set", "res_y=120", "--set", "environment_background=0",
                         "--set", "pixel_samples=1", "-f", "0:0", "-o", out, path)
        if rc:
            pytest.fail("%s renders: %s" % (name, err))
        w, h, px = read_hdr(os.path.join(out, "frame_0000.hdr"))
        box = coverage(w, h, px)
        if box is None:
            pytest.fail("%s: the default camera sees the object" % name)
        x0, x1, y0, y1 = box
        fx, fy = (x1 - x0 + 1) / w, (y1 - y0 + 1) / h
        tested += 1
        # a camera that follows what moves keeps one distance for all the
        # frames (test_default_camera_follows): frame 0 may be smaller
        least = 0.5 if d["frames_eval"][0]["camera"]["follows_objects"] else 0.7
        assert max(fx, fy) >= least, ("%s: the object spans %.0f %% x %.0f %% of the frame, "
                "at least %.0f %% in one direction" % (name, 100 * fx, 100 * fy, 100 * least))
        assert x0 > 0 and y0 > 0 and x1 < w - 1 and y1 < h - 1, (
                "%s: the object is not cut by the border (%s)" % (name, box))
        if name.startswith("rod"):
            assert x1 - x0 > 3 * (y1 - y0), ("%s: a thin object lies across the image "
                    "(%d x %d pixels)" % (name, x1 - x0 + 1, y1 - y0 + 1))
        # the thesis' view is kept behind profile thesis
        if name == "rod_y.3ds":
            rc, _, _ = run("--set", "render_mode=RM_DIRECT_LIGHT", "--set", "res_x=160",
                           "--set", "res_y=120", "--set", "profile=thesis", "-f", "0:0",
                           "-o", out + "_thesis", path)
            w2, h2, px2 = read_hdr(os.path.join(out + "_thesis", "frame_0000.hdr"))
            b2 = coverage(w2, h2, px2)
            assert rc == 0 and b2 and b2[1] - b2[0] < 0.3 * w2, (
                    "profile thesis: the rod is seen end-on along +y, as before (%s)" % (b2,))
    assert tested >= 8, "the camera framing was checked on %d files without a camera" % tested


def test_default_camera_follows(tmp):
    """RotatingCube.3DS (no camera): the cube swings round a far pivot, so
    a view of all it sweeps would leave it small; the default camera
    follows it instead: in the preview of all 301 frames no frame cuts it
    at the border, every frame shows it at half the image or more (the
    largest at three quarters), and the camera moves without a jump (its
    target's step from frame to frame at most twice the cube's own
    largest step; it was cut at frames 104-160 by a camera fixed at frame
    0's view)"""
    from test_preview import read_png
    path = real_files()["RotatingCube.3DS"]
    rc, out, err = run("--info", "-f", "0:300", path)
    assert rc == 0, err
    fe = json.loads(out)["frames_eval"]
    assert all(f["camera"]["follows_objects"] for f in fe), fe[0]["camera"]

    def step(a, b):
        return sum((x - y) ** 2 for x, y in zip(a, b)) ** 0.5
    cam = [f["camera"]["target"] for f in fe]
    box = [list(f["objects_bbox"].values())[0] for f in fe]
    mid = [[(lo + hi) / 2 for lo, hi in zip(b[0], b[1])] for b in box]
    cstep = max(step(cam[i], cam[i + 1]) for i in range(len(cam) - 1))
    ostep = max(step(mid[i], mid[i + 1]) for i in range(len(mid) - 1))
    assert cstep <= 2 * ostep, "the camera's largest step %.3g, the cube's %.3g" % (cstep, ostep)
    pv = os.path.join(tmp, "follow")
    rc, _, err = run("-q", "-p", "-o", pv, "--set", "res_x=96", "--set", "res_y=72", path)
    assert rc == 0, err
    d = os.path.join(pv, "preview")
    names = sorted(n for n in os.listdir(d) if n.startswith("frame_"))
    assert len(names) == 301, len(names)
    cut, fills = [], []
    for n in names:
        w, h, rows = read_png(os.path.join(d, n))
        xs = [x for y in range(h) for x in range(w) if max(rows[y][x]) > 12]
        ys = [y for y in range(h) for x in range(w) if max(rows[y][x]) > 12]
        assert xs, "%s: the cube is in view" % n
        if min(xs) == 0 or min(ys) == 0 or max(xs) == w - 1 or max(ys) == h - 1:
            cut.append(n)
        fills.append(max((max(xs) - min(xs) + 1) / w, (max(ys) - min(ys) + 1) / h))
    assert not cut, "%d frames cut the cube at the border: %s" % (len(cut), cut[:5])
    assert min(fills) >= 0.45 and max(fills) >= 0.75, (
        "the cube's share of the image %.2f to %.2f" % (min(fills), max(fills)))


def test_backdrop_sets_objects_apart(tmp):
    """the studio rig's backdrop (backdrop light): on every real file without
    lights, frame 0's object pixels along its silhouette differ from the
    background beside them by 30 levels or more on average (JPEG luminance),
    60 or more over the files (the sky's grey gave 6-71, median 19:
    TargetCameraAnim's object 143 on 137); backdrop sky keeps the grey"""
    def edge_contrast(name, path, extra):
        out = os.path.join(tmp, "bd_" + name + "_%d" % len(extra))
        common = ["-q", "-f", "0:0", "--set", "res_x=96", "--set", "res_y=72"] + extra
        rc, _, err = run(*(common + ["-o", out + "_mask", "--set", "render_mode=RM_DIRECT_LIGHT",
                                     "--set", "pixel_samples=1", "--set",
                                     "environment_background=0", path]))
        assert rc == 0, err
        w, h, px = read_hdr(os.path.join(out + "_mask", "frame_0000.hdr"))
        obj = [max(p) > 0 for p in px]
        rc, _, err = run(*(common + ["-o", out, path]))
        assert rc == 0, err
        rc, _, err = run("-q", "-t", out)
        assert rc == 0, err
        raw = subprocess.run(["ffmpeg", "-v", "error", "-i", os.path.join(out, "frame_0000.jpg"),
                              "-f", "rawvideo", "-pix_fmt", "gray", "-"], capture_output=True,
                             check=True).stdout
        diffs = []
        for y in range(1, h - 1):
            for x in range(1, w - 1):
                i = y * w + x
                if obj[i]:
                    for j in (i - 1, i + 1, i - w, i + w):
                        if not obj[j]:
                            diffs.append(abs(raw[i] - raw[j]))
                            break
        return sum(diffs) / len(diffs) if diffs else None
    got, sky = {}, {}
    for name, path in sorted(real_files().items()):
        d = info(path)
        if d is None or d["lights"]:
            continue
        c = edge_contrast(name, path, [])
        if c is None:
            continue
        got[name] = c
        if len(sky) < 2:
            sky[name] = edge_contrast(name, path, ["--set", "backdrop=sky"])
    assert len(got) >= 8, got
    low = {n: round(c, 1) for n, c in got.items() if c < 30}
    assert not low, "the silhouette against the backdrop: %s" % low
    med = sorted(got.values())[len(got) // 2]
    assert med >= 60, "median silhouette contrast %.1f levels: %s" % (med, got)
    assert all(sky[n] < got[n] for n in sky), (
        "backdrop sky: the grey sets them apart less: %s %s" % (sky, got))


def test_camera_options(tmp):
    cornell = os.path.join(ROOT, "scenes", "cornell", "cornell.3ds")
    d = info(cornell)
    cam = [c for c in d["cameras"] if c["selected"]][0]
    base = ["--set", "res_x=40", "--set", "res_y=40", "-f", "0:0"]
    rc1, _, _ = run(*(base + ["-o", os.path.join(tmp, "c0"), cornell]))
    same = ["--set", "camera_position=%.9g,%.9g,%.9g" % tuple(cam["position"]),
            "--set", "camera_target=%.9g,%.9g,%.9g" % tuple(cam["target"]),
            "--set", "camera_fov=%.17g" % cam["fov"], "--set", "camera_roll=%.17g" % cam["roll"]]
    rc2, _, _ = run(*(base + same + ["-o", os.path.join(tmp, "c1"), cornell]))
    a = frame_pixels(os.path.join(tmp, "c0", "frame_0000.hdr"))
    b = frame_pixels(os.path.join(tmp, "c1", "frame_0000.hdr"))
    assert rc1 == 0 and rc2 == 0 and a == b, (
            "camera_* set to the file's own camera renders the same bits")
    moved = ["--set", "camera_position=1,-20,8", "--set", "camera_target=5,5,3",
             "--set", "camera_lens=35", "--set", "camera_roll=10"]
    e = info(cornell, *moved)
    rc, out, _ = run("--info", "-f", "0:0", *(moved + [cornell]))
    c = json.loads(out)["frames_eval"][0]["camera"]
    assert (c["position"] == [1, -20, 8] and c["target"] == [5, 5, 3] and
            abs(c["fov"] - 2400 / 35) < 1e-6 and c["roll"] == 10), (
            "--info reports the camera the options place: %s" % c)
    c2 = json.loads(run("--info", "-f", "0:0", "--set", "camera_fov=30", "--set",
                        "camera_lens=35", cornell)[1])["frames_eval"][0]["camera"]
    assert c2["fov"] == 30, "camera_fov wins over camera_lens"
    # a file without a camera takes the options' camera too
    fels = real_files().get("fels.3ds")
    if fels:
        c3 = json.loads(run("--info", "-f", "0:0", "--set", "camera_position=0,-50,10",
                            fels)[1])["frames_eval"][0]["camera"]
        assert c3["position"] == [0, -50, 10] and c3["name"] == "(default)", (
                "camera_position moves the default camera, which keeps its target: %s" % c3)
    rc, _, err = run("--camera", "Nope", "--info", real_files()["CameraRollAnim.3ds"])
    assert (rc == 1 and "'Camera01'" in err and "no camera named 'Nope'" in err and
            len(err.strip().splitlines()) == 1), (
            "an unknown --camera lists the names the file has: %s" % err.strip())
    for bad in ("1,2", "x", "1,2,3,4"):
        rc, _, err = run("--set", "camera_position=" + bad, "--info", cornell)
        assert rc == 2 and "camera_position" in err, "camera_position=%s is refused" % bad


def quad_scene(path, closed=False, open_box=False):
    """a 2 x 2 quad facing the camera from -y (or, closed, inside a box that
    shuts out the sky; open_box: a box without its top, seen from above),
    reflectance 0.5 from the .3de (linear in both profiles)"""
    s = mk3ds.Scene("q")
    s.add(mk3ds.Material("Half", (0.5, 0.5, 0.5)))
    if open_box:
        for name, c, facing in (("Floor", (0, 0, -1), "+z"), ("W1", (-1, 0, 0), "+x"),
                                ("W2", (1, 0, 0), "-x"), ("W3", (0, -1, 0), "+y"),
                                ("W4", (0, 1, 0), "-y")):
            s.add(mk3ds.quad_mesh(name, 2, 2, "Half", c, facing))
        s.add(mk3ds.Camera("Cam", [(0, (0.3, -0.4, 6))], [(0, (0, 0, -1))], lens=60))
    else:
        s.add(mk3ds.quad_mesh("Quad", 2, 2, "Half", (0, 0, 0), "-y"))
        s.add(mk3ds.Camera("Cam", [(0, (0, -6, 0))], [(0, (0, 0, 0))], lens=50))
        if closed:  # a closed box round quad and camera, faces inward
            v, f = mk3ds.box(30, 30, 30)
            s.add(mk3ds.Material("Black", (0, 0, 0)))
            s.add(mk3ds.Mesh("Shut", v, [(a, c, b) for a, b, c in f], "Black"))
    s.write(path)
    with open(path[:-4] + ".3de", "w") as fp:
        fp.write("mat Half\nkd 0.5 0.5 0.5\nmat Black\nkd 0 0 0\n")


def test_environment(tmp, mode):
    """a uniform sky lights a Lambertian quad to its albedo and shows behind
    it; a closed box around the quad shuts it out (every mode)"""
    q = os.path.join(tmp, "quad.3ds")
    quad_scene(q)
    base = ["--set", "res_x=32", "--set", "res_y=32", "--set", "default_light=0",
            "--set", "environment=1", "--set", "path_samples=64", "-f", "0:0"]
    out = os.path.join(tmp, "env_" + mode)
    rc, _, err = run(*(base + ["--set", "render_mode=" + mode, "-o", out, q]))
    w, h, px = read_hdr(os.path.join(out, "frame_0000.hdr"))
    centre = px[(h // 2) * w + w // 2]
    corner = px[0]
    assert rc == 0 and all(abs(c - 0.5) < 0.01 for c in centre), (
            "%s: a Lambertian quad of 0.5 under a sky of 1 has radiance 0.5: %s" % (mode, centre))
    assert all(abs(c - 1) < 0.01 for c in corner), (
            "%s: the background shows the sky: %s" % (mode, corner))
    # shut in: no sky light reaches the quad
    c = os.path.join(tmp, "shut.3ds")
    quad_scene(c, closed=True)
    out = os.path.join(tmp, "shut_" + mode)
    rc, _, err = run(*(base + ["--set", "render_mode=" + mode, "-o", out, c]))
    w, h, px = read_hdr(os.path.join(out, "frame_0000.hdr"))
    assert rc == 0 and max(max(p) for p in px) == 0, (
            "%s: inside a closed box the sky gives no light (%s)" % (mode, err.strip()[-200:]))


def test_environment_background(tmp):
    q = os.path.join(tmp, "quad.3ds")
    quad_scene(q)
    base = ["--set", "res_x=32", "--set", "res_y=32", "--set", "default_light=0",
            "--set", "environment=1", "--set", "path_samples=64", "-f", "0:0"]
    out = os.path.join(tmp, "env_bg")
    run(*(base + ["--set", "render_mode=RM_DIRECT_LIGHT", "--set",
                  "environment_background=0.25,0,0", "-o", out, q]))
    w, h, px = read_hdr(os.path.join(out, "frame_0000.hdr"))
    assert (all(abs(a - b) < 0.003 for a, b in zip(px[0], (0.25, 0, 0))) and
            abs(px[(h // 2) * w + w // 2][0] - 0.5) < 0.01), (
            "environment_background is what camera rays see, the sky still lights: %s" % (px[0],))


def mean(px):
    return sum(sum(p) for p in px) / (3.0 * len(px))


@pytest.mark.usefixtures("not_asan")  # values against a reference: the release builds' (10 s in ASan)
def test_environment_open_box(tmp):
    """interreflection of sky light: the photon modes' sky photons against a
    path-traced reference"""
    b = os.path.join(tmp, "bowl.3ds")
    quad_scene(b, open_box=True)
    base = ["--set", "res_x=24", "--set", "res_y=24", "--set", "default_light=0",
            "--set", "environment=1", "--set", "environment_background=0", "-f", "0:0"]
    ref_out = os.path.join(tmp, "bowl_pt")
    run(*(base + ["--set", "render_mode=RM_PATH_TRACING", "--set", "path_samples=1024",
                  "-o", ref_out, b]))
    ref = mean(read_hdr(os.path.join(ref_out, "frame_0000.hdr"))[2])
    direct = os.path.join(tmp, "bowl_dl")
    run(*(base + ["--set", "render_mode=RM_DIRECT_LIGHT", "--set", "shadow_ray_samples=256",
                  "-o", direct, b]))
    dl = mean(read_hdr(os.path.join(direct, "frame_0000.hdr"))[2])
    assert dl < 0.95 * ref, ("the open box has indirect sky light: direct %.4f, path traced %.4f"
            % (dl, ref))
    for m in ("RM_MONTE_CARLO_FAST", "RM_MONTE_CARLO"):
        out = os.path.join(tmp, "bowl_" + m)
        # enough photons that the kernel's bias at the box's edges stays small
        rc, _, err = run(*(base + ["--set", "render_mode=" + m, "--set",
                                   "shadow_ray_samples=64", "--set", "max_photon_count=100000",
                                   "--set", "estimate_photon_count=100", "-o", out, b]))
        v = mean(read_hdr(os.path.join(out, "frame_0000.hdr"))[2])
        assert rc == 0 and abs(v - ref) < 0.05 * ref, (
                "%s: the open box's mean radiance %.4f is the path tracer's %.4f within 5 %%"
                % (m, v, ref))


def test_studio_rig(tmp):
    files = real_files()
    d = info(files["RotatingCube.3DS"])
    kinds = [l["kind"] for l in d["default_lights"]]
    assert kinds == ["key", "fill"] and d["environment"][0] > 0, (
            "a file without lights gets key, fill and sky: %s %s" % (kinds, d["environment"]))
    t = info(files["RotatingCube.3DS"], "--set", "profile=thesis")
    assert [l["kind"] for l in t["default_lights"]] == ["camera"] and t["environment"] == [0, 0, 0], (
            "profile thesis: one light at the camera, no sky")
    t = info(os.path.join(ROOT, "scenes", "cornell", "cornell.3ds"))
    assert t["default_lights"] == [] and t["environment"] == [0, 0, 0], (
            "a file with a light gets no rig")
    # the rig is fixed in the world: a camera animation's photon maps serve
    # every frame (the thesis' light at the camera moves with it)
    tca = files["TargetCameraAnim.3ds"]
    base = ["--set", "res_x=16", "--set", "res_y=16", "--set", "max_photon_count=500",
            "--set", "render_mode=RM_MONTE_CARLO_FAST", "-f", "0:3"]
    rc, _, err = run(*(base + ["-o", os.path.join(tmp, "tca"), tca]))
    rc, _, err = run(*(base + ["-v", "-o", os.path.join(tmp, "tca"), tca]))
    assert rc == 0 and err.count("whose maps serve") == 3, (
            "the studio rig does not move with the camera: frames 1-3 reuse frame 0's maps")
    rc, _, err = run(*(base + ["-v", "--set", "default_light_rig=camera", "-o",
                               os.path.join(tmp, "tca2"), tca]))
    assert rc == 0 and err.count("whose maps serve") == 0, (
            "the light at the camera moves with it: every frame traces its maps")
    # shadows: a box on a floor, lit by the rig: the floor behind the box,
    # away from the key (above left of the camera), is darker than in front
    s = mk3ds.Scene("shadow")
    s.add(mk3ds.Material("Grey", (0.7, 0.7, 0.7)))
    s.add(mk3ds.quad_mesh("Floor", 20, 20, "Grey", (0, 0, 0), "+z"))
    v, f = mk3ds.box(3, 3, 3)
    s.add(mk3ds.Mesh("Box", v, f, "Grey", pos=[(0, (0, 0, 1.5))]))
    s.add(mk3ds.Camera("Cam", [(0, (0, -25, 12))], [(0, (0, 0, 0))], lens=35))
    p = os.path.join(tmp, "shadow.3ds")
    s.write(p)
    d = info(p)
    key = [l for l in d["default_lights"] if l["kind"] == "key"][0]["position"]
    assert key[0] < 0 and key[2] > 12, "the key is above the camera and to its left: %s" % key
    out = os.path.join(tmp, "shadow")
    run("--set", "render_mode=RM_DIRECT_LIGHT", "--set", "res_x=64", "--set", "res_y=64",
        "-o", out, p)
    w, h, px = read_hdr(os.path.join(out, "frame_0000.hdr"))
    # project two floor points beside the box: (+3, 0) lies in the key's
    # shadow (the key is at -x), (-3, 0) in its light
    cam = info(p)["frames_eval"][0]["camera"] if "frames_eval" in info(p) else None
    rc, o2, _ = run("--info", "-f", "0:0", p)
    cam = json.loads(o2)["frames_eval"][0]["camera"]
    sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

    def at(pt):
        import math
        f = [cam["target"][i] - cam["position"][i] for i in range(3)]
        n = math.sqrt(sum(c * c for c in f))
        f = [c / n for c in f]
        r = [f[1], -f[0], 0]
        n = math.sqrt(sum(c * c for c in r))
        r = [c / n for c in r]
        u = [r[1] * f[2] - r[2] * f[1], r[2] * f[0] - r[0] * f[2], r[0] * f[1] - r[1] * f[0]]
        q = [pt[i] - cam["position"][i] for i in range(3)]
        z = sum(q[i] * f[i] for i in range(3))
        t = math.tan(math.radians(cam["fov"]) / 2)
        x = (sum(q[i] * r[i] for i in range(3)) / (z * t) + 1) * w / 2
        y = (1 - sum(q[i] * u[i] for i in range(3)) / (z * t * h / w)) * h / 2
        return px[int(y) * w + int(x)]
    lit, shade = at((-2.6, 0, 0)), at((2.6, 0, 0))
    assert sum(shade) < 0.6 * sum(lit), (
            "the key casts a shadow to the right of the box: %s in it, %s beside it" % (shade, lit))


def test_photon_aim(tmp):
    """an open scene far from its light: two quads at a right angle (light
    comes back from one to the other) 200 units from an omni light"""
    s = mk3ds.Scene("open")
    s.add(mk3ds.Material("Grey", (0.7, 0.7, 0.7)))
    s.add(mk3ds.quad_mesh("Floor", 4, 4, "Grey", (0, 0, 0), "+z"))
    s.add(mk3ds.quad_mesh("Wall", 4, 4, "Grey", (0, 2, 2), "-y"))
    s.add(mk3ds.Camera("Cam", [(0, (3, -9, 5))], [(0, (0, 0, 1))], lens=40))
    s.add(mk3ds.Omni("Sun", [(0, (60, -120, 150))], multiplier=400))
    p = os.path.join(tmp, "open.3ds")
    s.write(p)
    base = ["--set", "render_mode=RM_MONTE_CARLO_FAST", "--set", "res_x=32", "--set",
            "res_y=32", "--set", "max_photon_count=4000", "--set", "estimate_photon_count=100",
            "--set", "max_search_dist=100", "-f", "0:0"]
    rc, _, err = run(*(base + ["-o", os.path.join(tmp, "aim"), p]))
    m = re.search(r"\((\d+) global, \d+ caustic photons; (\d+) and", err)
    assert rc == 0 and m and int(m.group(1)) >= 2000 and "holds" not in err, (
            "aimed emission fills the open scene's global map: %s" % (str(m.groups()) if m else err))
    rc2, _, err2 = run(*(base + ["--set", "photon_aim=0", "-o", os.path.join(tmp, "noaim"), p]))
    m2 = re.search(r"\((\d+) global, \d+ caustic photons; (\d+) and", err2)
    assert rc2 == 0 and m2 and int(m2.group(1)) < int(m.group(1)) and "photon map holds" in err2, (
            "without aiming it ends short and says so: %s" % (str(m2.groups()) if m2 else err2))
    a = mean(read_hdr(os.path.join(tmp, "aim", "frame_0000.hdr"))[2])
    b = mean(read_hdr(os.path.join(tmp, "noaim", "frame_0000.hdr"))[2])
    # the same expected image: only the photons' number and noise differ
    ref_out = os.path.join(tmp, "open_pt")
    run("--set", "render_mode=RM_PATH_TRACING", "--set", "path_samples=256", "--set",
        "res_x=32", "--set", "res_y=32", "-o", ref_out, p)
    ref = mean(read_hdr(os.path.join(ref_out, "frame_0000.hdr"))[2])
    assert abs(a - ref) < 0.05 * ref, ("aimed photons give the path tracer's mean: %.5f vs %.5f"
            % (a, ref))
    assert abs(b - ref) < 0.1 * ref, ("unaimed ones too, with fewer photons: %.5f vs %.5f"
            % (b, ref))


def open_model(path):
    """a jeep-like open model, as a game model brings it: a tub 40 x 20 x 8
    (floor and walls, both sides) on four box wheels; no camera, no light"""
    s = mk3ds.Scene("jeep")
    s.add(mk3ds.Material("Camo", (0.35, 0.42, 0.25)), mk3ds.Material("Tyre", (0.1, 0.1, 0.1)))
    for name, w, h, c, facing in (("Floor", 40, 20, (0, 0, 4), "z"), ("Left", 40, 8, (0, -10, 8), "y"),
                                  ("Right", 40, 8, (0, 10, 8), "y"), ("Front", 8, 20, (20, 0, 8), "x"),
                                  ("Back", 8, 20, (-20, 0, 8), "x")):
        for sign in "+-":
            s.add(mk3ds.quad_mesh(name + sign, w, h, "Camo", c, sign + facing))
    v, f = mk3ds.box(8, 3, 8)
    for i, (x, y) in enumerate(((-13, -12), (13, -12), (-13, 12), (13, 12))):
        s.add(mk3ds.Mesh("Wheel%d" % i, v, f, "Tyre", pos=[(0, (x, y, 4))]))
    s.write(path)


def test_open_model_fills_its_map(tmp):
    """the issue's criterion: an open-scene model stores at least half its
    global photon target (the thesis' emission from a light at the camera
    keeps a tenth of it, as the issue measured on a jeep: 528 of 20000)"""
    p = os.path.join(tmp, "jeep.3ds")
    open_model(p)
    base = ["--set", "render_mode=RM_MONTE_CARLO_FAST", "--set", "res_x=24", "--set", "res_y=18"]
    got = {}
    for tag, extra in (("default", []), ("thesis", ["--set", "profile=thesis"])):
        rc, _, err = run(*(base + extra + ["-o", os.path.join(tmp, "jeep_" + tag), p]))
        m = re.search(r"\((\d+) global, \d+ caustic photons; (\d+) and", err)
        got[tag] = (int(m.group(1)), int(m.group(2))) if rc == 0 and m else None
    assert got["default"] and got["default"][0] >= 10000, (
            "the open model stores at least half of its 20000 global photons: %s" % (got,))
    assert got["thesis"] and got["thesis"][0] < 5000, (
            "profile thesis (one light at the camera, unaimed) starves it: %s" % (got,))


if __name__ == "__main__":
    import harness
    sys.exit(harness.main(__file__))
