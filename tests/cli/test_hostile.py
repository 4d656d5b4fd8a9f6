#!/usr/bin/env python3
"""Hostile input, second round (issue 22): what the driver writes and keeps.

    python3 -m pytest tests/cli/test_hostile.py [--r ./r] [-k NAME]   (tests/cli/conftest.py)

Output names that are the run's inputs or files of its sequence are
refused (--sheet, --stats, --reference); --resume, --photons-only
--resume, --load-photons and --join refuse what other settings made, by
the settings digest frames and photon files record (R_DIGEST), and the
digest leaves out exactly the options that change no pixel (or no photon):
changing one of those leaves the files' bytes as they were; --stats on a
full device fails.  Every case is quick: the ASan build runs them all.
"""
import os
import shutil
import struct
import subprocess
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
R = None  # the binary under test: conftest.py binds it (pytest --r PATH, default ./r)
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from harness import frame_metadata, frame_pixels  # noqa: E402

SCENES = os.path.join(ROOT, "scenes")
ANIM = os.path.join(SCENES, "anim", "anim.3ds")
DL = ["--set", "render_mode=RM_DIRECT_LIGHT"]
FAST = ["--set", "render_mode=RM_MONTE_CARLO_FAST", "--set", "max_photon_count=400",
        "--set", "max_caustic_photon_count=200"]
PHOTON_HEADER = 32  # photon.h: the bytes before the first map; the digest at 24..31


def res(w, h=None):
    return ["--set", "res_x=%d" % w, "--set", "res_y=%d" % (h or w)]


def run(args, timeout=120, cwd=None):
    env = dict(os.environ)
    env.setdefault("ASAN_OPTIONS", "detect_leaks=1")
    try:
        return subprocess.run([R] + args, capture_output=True, text=True, env=env,
                              timeout=timeout, cwd=cwd)
    except subprocess.TimeoutExpired:
        return subprocess.CompletedProcess(args, -9, "", "timed out after %d s" % timeout)


def copy_scene(tmp, name, dest=None):
    """scenes/NAME's .3ds, .3de and .cfg copied into tmp/DEST: the .3ds path"""
    d = os.path.join(tmp, dest or name)
    os.makedirs(d, exist_ok=True)
    for ext in (".3ds", ".3de", ".cfg"):
        src = os.path.join(SCENES, name, name + ext)
        if os.path.exists(src):
            shutil.copy(src, os.path.join(d, name + ext))
    return os.path.join(d, name + ".3ds")


def files(d):
    return sorted(f for f in os.listdir(d) if not f.startswith(".")) if os.path.isdir(d) else []


# ---- 1. output names that are inputs or frames -------------------------------------------

def test_sheet_refuses_frames(tmp):
    d = os.path.join(tmp, "a")
    assert run(DL + res(8) + ["-q", "-f", "0:1", "-o", d, ANIM]).returncode == 0
    before = {f: open(os.path.join(d, f), "rb").read() for f in files(d)}
    for sheet in ("a/frame_0000.hdr", "./a/frame_0001.jpg", "a/../a/frame_0000.jpg",
                  "elsewhere.hdr", "sheet.EXR", os.path.join(d, "frame_0001.hdr")):
        p = run(["-t", d, "--sheet", sheet], cwd=tmp)
        assert (p.returncode == 2 and "--sheet" in p.stderr and "would be overwritten" in p.stderr
                and {f: open(os.path.join(d, f), "rb").read() for f in files(d)} == before
                and (sheet.startswith(("a/", "./a/", d)) or
                     not os.path.exists(os.path.join(tmp, sheet)))), (
                "--sheet %s is refused before anything is written: %r" % (sheet, p.stderr))
    p = run(["-t", d, "--sheet", "a/sheet.jpg"], cwd=tmp)
    assert p.returncode == 0 and os.path.exists(os.path.join(d, "sheet.jpg")), (
            "a sheet beside the frames under another name is written: %r" % p.stderr)
    p = run(["-t", d], cwd=tmp)
    assert p.returncode == 0, "and the frames still tone-map: %r" % p.stderr
    # -t converts every .hdr and .exr, not only frame_*: stem.jpg is its picture
    shutil.copy(os.path.join(d, "frame_0000.hdr"), os.path.join(d, "shot.hdr"))
    shutil.copy(os.path.join(d, "frame_0000.hdr"), os.path.join(d, "pic.hdr"))
    for sheet in ("a/shot.jpg", "a/pic.jpg"):
        p = run(["-t", d, "--sheet", sheet], cwd=tmp)
        assert p.returncode == 2 and "would be overwritten" in p.stderr, (
                "--sheet %s is -t's picture of %s: %r" % (sheet, sheet[:-4] + ".hdr", p.stderr))
    assert not os.path.exists(os.path.join(d, "pic.jpg")), "refused before anything is written"


def test_stats_and_reference_refused(tmp):
    scene = copy_scene(tmp, "anim")
    out = os.path.join(tmp, "b")
    args = DL + res(8) + ["-q", "-f", "0:1"]
    assert run(args + ["-o", out, scene]).returncode == 0
    frame0 = open(os.path.join(out, "frame_0000.hdr"), "rb").read()
    ref = os.path.join(tmp, "ref.hdr")
    shutil.copy(os.path.join(out, "frame_0000.hdr"), ref)
    for stats, why in ((os.path.join(out, "frame_0000.hdr"), "sequence"),
                       (os.path.join(out, "frame_0000.csv"), "sequence"),
                       (os.path.join(tmp, "x", "y.exr"), "extension"),
                       (ref, "reads"),
                       (scene[:-4] + ".cfg", "reads"),
                       (os.path.join(tmp, "ph", "photons_0000.txt"), "sequence")):
        p = run(args + ["--resume", "--reference", ref, "--stats", stats, "-o", out,
                        "--save-photons", os.path.join(tmp, "ph"), scene])
        assert (p.returncode == 2 and "--stats" in p.stderr and why in p.stderr and
                open(os.path.join(out, "frame_0000.hdr"), "rb").read() == frame0 and
                open(ref, "rb").read() == frame0 and os.path.exists(scene[:-4] + ".cfg")), (
                "--stats %s is refused (%s), nothing touched: %r" % (stats, why, p.stderr))
    # --stats is opened for writing, through a link: a link to a frame is that frame
    os.symlink(os.path.join(out, "frame_0001.hdr"), os.path.join(tmp, "link.csv"))
    p = run(args + ["--stats", os.path.join(tmp, "link.csv"), "-o", out, scene])
    assert p.returncode == 2 and "sequence" in p.stderr, (
            "--stats through a link to a frame is refused: %r" % p.stderr)
    p = run(args + ["--reference", os.path.join(out, "frame_0000.hdr"), "-o", out, scene])
    assert p.returncode == 2 and "--reference" in p.stderr, (
            "a reference that the run would overwrite is refused: %r" % p.stderr)
    csv = os.path.join(tmp, "stats.csv")
    p = run(args + ["--reference", ref, "--stats", csv, "-o", os.path.join(tmp, "c"), scene])
    assert p.returncode == 0 and open(csv).read().count("\n") == 3, (
            "a stats file elsewhere is written: %r" % p.stderr)


def test_stats_on_a_full_device(tmp):
    if not os.path.exists("/dev/full"):
        pytest.skip("no /dev/full")
    out = os.path.join(tmp, "full")
    p = run(DL + res(8) + ["-q", "-f", "0:1", "--stats", "/dev/full", "-o", out, ANIM])
    assert (p.returncode == 1 and "/dev/full" in p.stderr and "No space left" in p.stderr and
            not os.path.exists(out)), (
            "--stats /dev/full fails before the first frame: %r" % p.stderr)


# ---- 5. what other settings made ---------------------------------------------------------

def test_resume_refuses_other_settings(tmp):
    out = os.path.join(tmp, "mix")
    assert run(DL + res(16) + ["-q", "-f", "0:3", "-o", out, ANIM]).returncode == 0
    before = {f: open(os.path.join(out, f), "rb").read() for f in files(out)}
    pt = ["--set", "render_mode=RM_PATH_TRACING", "--set", "path_samples=2"]
    p = run(pt + res(32) + ["-f", "0:5", "--resume", "-o", out, ANIM])
    assert (p.returncode == 1 and "frame_0000.hdr: rendered with other settings" in p.stderr and
            "R_MODE RM_DIRECT_LIGHT, this run's RM_PATH_TRACING" in p.stderr and
            "R_RESOLUTION 16x16, this run's 32x32" in p.stderr and
            {f: open(os.path.join(out, f), "rb").read() for f in files(out)} == before), (
            "--resume refuses frames of another mode and size, before rendering any: %r"
            % p.stderr)
    # an option the digest alone tells (no key of its own)
    p = run(DL + res(16) + ["--set", "shadow_ray_samples=3", "-f", "0:5", "--resume",
                            "-o", out, ANIM])
    assert p.returncode == 1 and "R_DIGEST" in p.stderr and "R_MODE" not in p.stderr, (
            "another shadow_ray_samples: refused by the digest: %r" % p.stderr)
    # the same settings go on, and tone mapping's options are not settings of the frames
    p = run(DL + res(16) + ["--set", "exposure=2", "-f", "0:5", "--resume", "-o", out, ANIM])
    assert (p.returncode == 0 and p.stderr.count("already written") == 4 and
            files(out) == ["frame_%04d.hdr" % f for f in range(6)]), (
            "the same settings resume: %r" % p.stderr)
    # a frame without a digest (an earlier r's) is not taken for this run's
    with open(os.path.join(out, "frame_0001.hdr"), "rb") as fp:
        data = fp.read()
    head, rest = data.split(b"\n\n", 1)
    head = b"\n".join(l for l in head.split(b"\n") if not l.startswith(b"R_DIGEST="))
    with open(os.path.join(out, "frame_0001.hdr"), "wb") as fp:
        fp.write(head + b"\n\n" + rest)
    p = run(DL + res(16) + ["-f", "0:5", "--resume", "-o", out, ANIM])
    assert p.returncode == 1 and "R_DIGEST (none)" in p.stderr, (
            "a frame without R_DIGEST is refused: %r" % p.stderr)


def test_resume_refuses_another_scene_or_light(tmp):
    scene = copy_scene(tmp, "cornell_area")
    out = os.path.join(tmp, "o")
    args = DL + res(12) + ["-q", "-o", out]
    assert run(args + [scene]).returncode == 0
    digest = frame_metadata(os.path.join(out, "frame_0000.hdr"))["R_DIGEST"]
    assert len(digest) == 16, "frames record R_DIGEST: %r" % digest
    tde = scene[:-4] + ".3de"
    text = open(tde).read()
    open(tde, "w").write(text.replace("lom Light 1 1 1 80", "lom Light 1 1 1 800"))
    p = run(args + ["--resume", scene])
    assert p.returncode == 1 and "R_DIGEST" in p.stderr, (
            "an area light 10x brighter: the frame is another render's: %r" % p.stderr)
    open(tde, "w").write(text)
    p = run(args + ["--resume", scene])
    assert p.returncode == 0 and "skipped" not in p.stderr, "-q: %r" % p.stderr
    # the same scene copied elsewhere (another path, the same bytes) keeps its digest
    other = copy_scene(tmp, "cornell_area", "moved")
    p = run(args + ["--resume", other])
    assert p.returncode == 0, "the same files elsewhere: the same settings: %r" % p.stderr
    # another scene into the same folder
    p = run(args + ["--resume", "-f", "0:0", copy_scene(tmp, "cornell")])
    assert p.returncode == 1 and "rendered with other settings" in p.stderr, (
            "another scene's frames are not resumed: %r" % p.stderr)


def test_photon_files_carry_settings(tmp):
    scene = copy_scene(tmp, "cornell_area")
    ph = os.path.join(tmp, "ph")
    p = run(FAST + ["-q", "-f", "0:0", "--photons-only", "--save-photons", ph, scene])
    assert p.returncode == 0 and files(ph) == ["photons_0000.phm"], p.stderr
    # --photons-only --resume with other counts: refused, the map kept
    data = open(os.path.join(ph, "photons_0000.phm"), "rb").read()
    p = run(FAST + ["--set", "max_photon_count=800", "-f", "0:0", "--photons-only", "--resume",
                    "--save-photons", ph, scene])
    assert (p.returncode == 1 and "traced with other settings" in p.stderr and
            open(os.path.join(ph, "photons_0000.phm"), "rb").read() == data), (
            "--photons-only --resume refuses maps of another photon count: %r" % p.stderr)
    p = run(FAST + ["-f", "0:0", "--photons-only", "--resume", "--save-photons", ph, scene])
    assert p.returncode == 0 and "skipped" in p.stderr, "the same settings: %r" % p.stderr
    # maps traced before the area light became 10x brighter
    tde = scene[:-4] + ".3de"
    text = open(tde).read()
    open(tde, "w").write(text.replace("lom Light 1 1 1 80", "lom Light 1 1 1 800"))
    p = run(FAST + res(8) + ["-f", "0:0", "--load-photons", ph, "-o", os.path.join(tmp, "f1"),
                             scene])
    assert (p.returncode == 1 and "traced with other settings" in p.stderr and
            not os.path.exists(os.path.join(tmp, "f1"))), (
            "maps of the dimmer light are refused: %r" % p.stderr)
    open(tde, "w").write(text)
    # another scene's maps
    p = run(FAST + res(8) + ["-f", "0:0", "--load-photons", ph, "-o", os.path.join(tmp, "f2"),
                             ANIM])
    assert p.returncode == 1 and "traced with other settings" in p.stderr, (
            "anim.3ds does not render from cornell_area's maps: %r" % p.stderr)
    # the maps serve renders of another size and sampling (the file's own lights)
    p = run(FAST + res(8) + ["--set", "pixel_samples=1", "-f", "0:0", "--load-photons", ph,
                             "-o", os.path.join(tmp, "f3"), scene])
    assert p.returncode == 0, "maps serve another resolution and sampling: %r" % p.stderr
    # a version-1 file (no digest) says so
    v1 = bytearray(data[:24] + data[PHOTON_HEADER:])
    struct.pack_into("<I", v1, 8, 1)
    open(os.path.join(ph, "photons_0000.phm"), "wb").write(v1)
    p = run(FAST + res(8) + ["-f", "0:0", "--load-photons", ph, "-o", os.path.join(tmp, "f4"),
                             scene])
    assert p.returncode == 1 and "version 1" in p.stderr, "version 1 refused: %r" % p.stderr


def test_join_refuses_two_renders(tmp):
    a = copy_scene(tmp, "cornell_area", "one")
    b = copy_scene(tmp, "cornell", "two")
    d = os.path.join(tmp, "parts")
    # the two scenes' parts, the same mode, size, seed and camera name
    for scene, rows in ((a, "0:5"), (b, "6:11")):
        p = run(DL + res(12) + ["-q", "--rows", rows, "-o", d, scene])
        assert p.returncode == 0, p.stderr
    before = files(d)
    p = run(["--join", d])
    assert p.returncode == 1 and "two renders" in p.stderr and files(d) == before, (
            "rows of two scenes are not joined, the parts are kept: %r" % p.stderr)
    # an option no other key records: the digest tells
    d1 = os.path.join(tmp, "parts1")
    for sets, rows in (([], "0:5"), (["--set", "recursion=2"], "6:11")):
        assert run(DL + res(12) + sets + ["-q", "--rows", rows, "-o", d1, a]).returncode == 0
    p = run(["--join", d1])
    assert (p.returncode == 1 and "R_DIGEST" in p.stderr and "two renders" in p.stderr and
            len(files(d1)) == 2), ("rows of another recursion depth are not joined: %r"
                                   % p.stderr)
    # the same scene's two parts from two folders (another path, the same bytes) join
    d2 = os.path.join(tmp, "parts2")
    for scene, rows in ((a, "0:5"), (copy_scene(tmp, "cornell_area", "three"), "6:11")):
        assert run(DL + res(12) + ["-q", "--rows", rows, "-o", d2, scene]).returncode == 0
    p = run(["--join", d2])
    whole = os.path.join(tmp, "whole")
    assert run(DL + res(12) + ["-q", "-o", whole, a]).returncode == 0
    assert (p.returncode == 0 and files(d2) == ["frame_0000.hdr"] and
            frame_pixels(os.path.join(d2, "frame_0000.hdr")) ==
            frame_pixels(os.path.join(whole, "frame_0000.hdr"))), (
            "parts of the same files join to the whole frame's bits: %r" % p.stderr)


# ---- the digest leaves out exactly what changes nothing ----------------------------------

# options that change no photon (render_digest.c's photon_free), each with
# a value away from its default
PHOTON_FREE = {"pixel_samples": "2", "path_samples": "3", "sampler": "independent",
               "pt_mirror_nee": "0", "pt_split": "2", "max_radiance": "5", "background": "1",
               "environment_background": "0.5", "shadow_ray_samples": "3",
               "final_gather_diffuse_samples": "3", "final_gather_specular_samples": "4",
               "temporal_filter_type": "TEMPORAL_FILTER_SIMPLE", "temporal_filter_size": "3",
               "temporal_filter_alpha": "0.5", "temporal_filter_back": "1",
               "temporal_filter_forward": "1", "temporal_filter_noise": "2", "bilateral": "1",
               "bilateral_weight": "linear", "recursion": "5", "ray_weight_cutoff": "0.01"}
# ... and, without precomputed irradiance, the density estimate's options
ESTIMATE = {"estimate_photon_count": "100", "estimate_caustic_photon_count": "30",
            "kernel_type": "KERNEL_GAUSS", "max_search_dist": "2"}
# ... and no pixel (frame_free)
FRAME_FREE = {"gamma_correction": "1.8", "tone_mapper": "pfstools", "output_format": "both",
              "tone_curve": "frame", "tone_adaptation": "all", "exposure": "1",
              "tone_max_percentile": "90", "output_encoding": "gamma", "tone_operator": "drago03"}


def photon_file(tmp, scene, name, sets, mode="RM_MONTE_CARLO"):
    ph = os.path.join(tmp, name)
    args = ["--set", "render_mode=" + mode, "--set", "max_photon_count=300",
            "--set", "max_caustic_photon_count=100"]
    for k, v in sets.items():
        args += ["--set", "%s=%s" % (k, v)]
    p = run(args + ["-q", "-f", "0:0", "--photons-only", "--save-photons", ph, scene])
    assert p.returncode == 0, "%s: %s" % (sets, p.stderr)
    data = open(os.path.join(ph, "photons_0000.phm"), "rb").read()
    return data[24:PHOTON_HEADER], data[:24] + data[PHOTON_HEADER:]


def test_digest_leaves_out_only_what_changes_nothing(tmp):
    # gathering with precomputed irradiance: the mode whose maps read the most options
    scene = os.path.join(SCENES, "demo", "demo.3ds")
    digest, maps = photon_file(tmp, scene, "base", {})
    for k, v in PHOTON_FREE.items():
        d, m = photon_file(tmp, scene, "p_" + k, {k: v})
        assert d == digest and m == maps, (
                "%s %s: the same photons and the same digest (%s, %s)" % (k, v, d == digest,
                                                                         m == maps))
    for k, v in (("max_photon_count", "301"), ("light_power", "999"), ("photon_aim", "0"),
                 ("estimate_photon_count", "100"), ("refraction_index", "1.4")):
        d, m = photon_file(tmp, scene, "c_" + k, {k: v})
        assert d != digest, "%s %s changes the photon digest" % (k, v)
    # the frames: tone mapping's options change no pixel and no digest
    out = os.path.join(tmp, "fr")
    base = DL + res(8) + ["-q", "-f", "0:0"]
    assert run(base + ["-o", out, scene]).returncode == 0
    want = frame_metadata(os.path.join(out, "frame_0000.hdr"))["R_DIGEST"]
    pixels = frame_pixels(os.path.join(out, "frame_0000.hdr"))
    for k, v in FRAME_FREE.items():
        o = os.path.join(tmp, "fr_" + k)
        p = run(base + ["--set", "%s=%s" % (k, v), "-o", o, scene])
        path = os.path.join(o, "frame_0000.hdr")
        assert (p.returncode == 0 and frame_metadata(path)["R_DIGEST"] == want and
                frame_pixels(path) == pixels), "%s %s: the same frame and digest" % (k, v)
    o = os.path.join(tmp, "fr_seed")
    assert run(base + ["--seed", "2", "-o", o, scene]).returncode == 0
    assert frame_metadata(os.path.join(o, "frame_0000.hdr"))["R_DIGEST"] != want, (
            "the seed is in the digest")


def test_estimate_tuned_on_kept_maps(tmp):
    # RM_MONTE_CARLO_FAST precomputes nothing: the maps are the same for
    # any estimate, so kept maps serve a render that tunes it
    scene = os.path.join(SCENES, "cornell_area", "cornell_area.3ds")
    digest, maps = photon_file(tmp, scene, "base", {}, "RM_MONTE_CARLO_FAST")
    for k, v in ESTIMATE.items():
        d, m = photon_file(tmp, scene, "e_" + k, {k: v}, "RM_MONTE_CARLO_FAST")
        assert d == digest and m == maps, "%s %s: the same photons and digest" % (k, v)
    args = ["--set", "render_mode=RM_MONTE_CARLO_FAST", "--set", "max_photon_count=300",
            "--set", "max_caustic_photon_count=100", "-q", "-f", "0:0"] + res(8)
    tuned = ["--set", "estimate_photon_count=100", "--set", "recursion=5"]
    p = run(args + tuned + ["--load-photons", os.path.join(tmp, "base"), "-o",
                            os.path.join(tmp, "out"), scene])
    assert p.returncode == 0, "kept maps, another estimate: %s" % p.stderr
    p = run(args + ["--set", "light_power=99", "--load-photons", os.path.join(tmp, "base"),
                    "-o", os.path.join(tmp, "out2"), scene])
    assert p.returncode != 0 and "other settings" in p.stderr, (
            "another light power: other photons, refused (%s)" % p.stderr)


# options a mode may not read, each away from BASE's value
IDLE_CANDIDATES = [("max_photon_count", "500"), ("estimate_photon_count", "30"),
                   ("max_caustic_photon_count", "300"), ("kernel_type", "KERNEL_GAUSS"),
                   ("path_samples", "3"), ("pixel_samples", "2"), ("sampler", "independent"),
                   ("pt_split", "2"), ("final_gather_diffuse_samples", "3"),
                   ("precompute_irradiance", "0"), ("temporal_filter_size", "3"),
                   ("bilateral_weight", "linear")]


def test_idle_options_change_no_frame(tmp, mode):
    # an option the mode says does nothing changes neither a pixel nor the
    # frames' digest (so --resume takes frames made without it); one it
    # reads changes the digest
    scene = os.path.join(SCENES, "cornell_area", "cornell_area.3ds")
    base = ["--set", "render_mode=" + mode, "--set", "max_photon_count=400",
            "--set", "max_caustic_photon_count=200", "--set", "path_samples=2",
            "--set", "pixel_samples=1", "--set", "final_gather_diffuse_samples=2",
            "--set", "estimate_photon_count=20"] + res(10) + ["-f", "0:0"]
    assert run(base + ["-q", "-o", os.path.join(tmp, "base"), scene]).returncode == 0
    frame = os.path.join(tmp, "base", "frame_0000.hdr")
    want, pixels = frame_metadata(frame)["R_DIGEST"], frame_pixels(frame)
    idle = []
    for k, v in IDLE_CANDIDATES:
        o = os.path.join(tmp, k)
        p = run(base + ["--set", "%s=%s" % (k, v), "-o", o, scene])
        assert p.returncode == 0, "%s %s: %s" % (k, v, p.stderr)
        path = os.path.join(o, "frame_0000.hdr")
        if "%s %s does nothing" % (k, v) in p.stderr:
            idle += ["--set", "%s=%s" % (k, v)]
            assert frame_pixels(path) == pixels, "%s %s does nothing in %s, yet pixels differ" % (
                    k, v, mode)
            assert frame_metadata(path)["R_DIGEST"] == want, (
                    "%s %s does nothing in %s: the same digest" % (k, v, mode))
        else:
            assert frame_metadata(path)["R_DIGEST"] != want, (
                    "%s %s is read in %s: it changes the digest" % (k, v, mode))
    assert idle, "%s reads every candidate: the test checks nothing idle" % mode
    p = run(base + idle + ["--resume", "-o", os.path.join(tmp, "base"), scene])
    assert p.returncode == 0, "--resume with an idle option takes the frame: %s" % p.stderr


def test_camera_named_as_chosen(tmp):
    # --camera naming the camera a run takes anyway is the same render
    scene = os.path.join(SCENES, "anim", "anim.3ds")
    base = DL + res(8) + ["-q", "-f", "0:0"]
    a, b = os.path.join(tmp, "a"), os.path.join(tmp, "b")
    assert run(base + ["-o", a, scene]).returncode == 0
    cam = frame_metadata(os.path.join(a, "frame_0000.hdr"))["R_CAMERA"]
    assert cam != "(default)", "anim.3ds has a camera"
    assert run(base + ["--camera", cam, "-o", b, scene]).returncode == 0
    assert (frame_metadata(os.path.join(a, "frame_0000.hdr"))["R_DIGEST"] ==
            frame_metadata(os.path.join(b, "frame_0000.hdr"))["R_DIGEST"]), (
            "--camera %s is the camera taken without it" % cam)


def test_camera_reaches_photons_only_through_its_lights(tmp):
    # a file without lights: the studio rig is placed from the default
    # camera, which the aspect frames: the resolution changes the photons
    import mk3ds  # noqa: E402 (tools/)
    s = mk3ds.Scene("nolight", 0, 0)
    s.add(mk3ds.Material("Grey", (0.5, 0.5, 0.5)))
    v, fc = mk3ds.box(1, 1, 1)
    s.add(mk3ds.Mesh("Box", v, fc, "Grey"))
    s.add(mk3ds.quad_mesh("Floor", 10, 10, "Grey", (0, 0, -0.5), "+z"))
    path = os.path.join(tmp, "nolight.3ds")
    s.write(path)
    d1, m1 = photon_file(tmp, path, "n1", {"res_x": "64", "res_y": "32"}, "RM_MONTE_CARLO_FAST")
    d2, m2 = photon_file(tmp, path, "n2", {"res_x": "32", "res_y": "64"}, "RM_MONTE_CARLO_FAST")
    assert m1 != m2 and d1 != d2, (
            "lit from the camera: another aspect, other photons, another digest")
    scene = os.path.join(SCENES, "cornell_area", "cornell_area.3ds")
    d1, m1 = photon_file(tmp, scene, "c1", {"res_x": "64", "res_y": "32"}, "RM_MONTE_CARLO_FAST")
    d2, m2 = photon_file(tmp, scene, "c2", {"res_x": "32", "res_y": "64",
                                            "camera_position": "0,-5,2"}, "RM_MONTE_CARLO_FAST")
    assert m1 == m2 and d1 == d2, "its own lights: the camera changes no photon, no digest"


sys.path.insert(0, os.path.join(ROOT, "tools"))

if __name__ == "__main__":
    import harness
    sys.exit(harness.main(__file__))
