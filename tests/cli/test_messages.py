#!/usr/bin/env python3
"""What a run says and what its frames carry (issue 14, items 8 and 9).

    python3 -m pytest tests/cli/test_messages.py [--r ./r] [-k NAME]   (tests/cli/conftest.py)

The opening and closing lines and their contents; progress lines in a log
(stderr a pipe): about ten, rising, with a first estimate of the time left
that photon tracing does not inflate; -v, -q, --version, --help within 80
columns; .3de names of a material that ends in a space, quoted and not;
the unknown-material warning listing the names; the warnings for options
that do nothing in the chosen mode and for -f outside the animation; the
frames' metadata read back from .hdr and .exr headers by readers written
here from the formats' definitions and, for .exr, by a second reader
(exrheader, which tools/install-deps installs, or the OpenEXR module),
through --rows and --join; frame numbers on
contact sheets (-t --sheet and -p), decoded by ffmpeg.  An ASan build runs the
quick subset.
"""
import json
import os
import re
import shutil
import subprocess
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
R = None  # the binary under test: conftest.py binds it (pytest --r PATH, default ./r)
ASAN = False  # conftest.py: True for an ASan build (--r build/asan/r)
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "tools"))
from harness import exr_header, frame_metadata  # noqa: E402
import mk3ds  # noqa: E402

ANIM = os.path.join(ROOT, "scenes", "anim", "anim.3ds")
TF_CAUSTIC = os.path.join(ROOT, "scenes", "tf_caustic", "tf_caustic.3ds")
SMALL = ["--set", "res_x=40", "--set", "res_y=30"]
FRAME_LINE = re.compile(r"^frame (-?\d+): ([\d.]+) s, (\d+) rays, (\d+) rays/s")
PROGRESS = re.compile(r"^progress: +(\d+)% \(frame (-?\d+), (\d+) of (\d+)\), elapsed "
                      r"(\d+):(\d\d):(\d\d), remaining (?:about (\d+):(\d\d):(\d\d)|not known yet)$")
CORES = os.sysconf("SC_NPROCESSORS_ONLN")


def run(args, cwd=None):
    env = dict(os.environ)
    env.setdefault("ASAN_OPTIONS", "detect_leaks=1")
    return subprocess.run([R] + args, cwd=cwd, capture_output=True, text=True, env=env,
                          timeout=300)


def version():
    text = open(os.path.join(ROOT, "include", "render.h")).read()
    return re.search(r'#define RENDER_VERSION "([^"]+)"', text).group(1)


def defaults():
    out = run(["--print-defaults"]).stdout
    return dict(l.split(None, 1) for l in out.splitlines() if l.strip() and l[0] != "#")


def lines(err, prefix):
    return [l for l in err.splitlines() if l.startswith(prefix)]


def test_opening_and_closing(tmp):
    out = os.path.join(tmp, "oc")
    p = run(["-o", out, "-f", "0:5", "--threads", "2"] + SMALL + [ANIM])
    op, cl = lines(p.stderr, "render: "), lines(p.stderr, "done: ")
    assert p.returncode == 0 and len(op) == 1 and len(cl) == 1, (
            "one opening and one closing line: %s" % p.stderr[-400:])
    assert p.stderr.splitlines()[0] == op[0] and p.stderr.splitlines()[-1] == cl[0], (
            "the opening line comes first, the closing line last")
    o = op[0] if op else ""
    for want in (ANIM, "RM_DIRECT_LIGHT", "40x30", "4 samples per pixel", "frames 0..5 (6)",
                 "to %s/" % out, "threads: 2 threads"):
        assert want in o, "the opening line says %r: %r" % (want, o)
    c = cl[0] if cl else ""
    assert re.match(r"done: 6 frames written in [\d.]+ s \(\d+:\d\d:\d\d\), in %s/$" % re.escape(out), c), (
            "the closing line: frames, time, where: %r" % c)
    frames = [l for l in p.stderr.splitlines() if FRAME_LINE.match(l)]
    assert len(frames) == 6 and all(" samples per pixel" in l for l in frames), (
            "the per-frame lines stay, also when stderr is a pipe: %d" % len(frames))
    for extra, want in ((["--threads", "0"], "threads: all %d cores" % CORES),
                        ([], "threads: all %d cores" % CORES),
                        (["--set", "render_mode=RM_PATH_TRACING", "--set", "path_samples=3"],
                         "3 paths per pixel"),
                        (["--set", "render_mode=RM_MONTE_CARLO_FAST", "--set",
                          "max_photon_count=500", "--set", "max_caustic_photon_count=300"],
                         "photons 500 global + 300 caustic")):
        p = run(["-o", os.path.join(tmp, "oc2"), "-f", "1"] + SMALL + extra + [ANIM])
        assert p.returncode == 0 and want in "".join(lines(p.stderr, "render: ")), (
                "%s: the opening line says %r: %s" % (extra, want, lines(p.stderr, "render: ")))
    # --resume: the frames there already are counted in the closing line
    p = run(["-o", out, "-f", "4:7", "--resume", "--threads", "2"] + SMALL + [ANIM])
    assert (p.returncode == 0 and "frames 4..7 (4; 2 written before)" in p.stderr and
            "done: 2 frames written (the others were there)" in p.stderr), (
            "--resume: opening and closing lines count what was there: %s" % p.stderr[-300:])


def progress_lines(err):
    got = []
    for l in err.splitlines():
        if l.startswith("progress"):
            m = PROGRESS.match(l)
            assert m is not None, "a progress line of the documented form: %r" % l
            if m:
                g = m.groups()
                el = int(g[4]) * 3600 + int(g[5]) * 60 + int(g[6])
                rem = None if g[7] is None else int(g[7]) * 3600 + int(g[8]) * 60 + int(g[9])
                got.append((int(g[0]), int(g[2]), int(g[3]), el, rem))
    return got


def test_progress(tmp):
    # frames x passes: 10 frames of 12 paths each
    p = run(["-o", os.path.join(tmp, "pg"), "-f", "0:9", "--set", "render_mode=RM_PATH_TRACING",
             "--set", "path_samples=12"] + SMALL + [ANIM])
    got = progress_lines(p.stderr)
    assert p.returncode == 0 and 9 <= len(got) <= 11, "about 10 progress lines: %d" % len(got)
    assert all(b[0] > a[0] and b[1] >= a[1] and b[3] >= a[3] for a, b in zip(got, got[1:])), (
            "progress rises, frames and elapsed time never go back: %s" % got)
    assert got and got[-1][0] == 100 and all(g[2] == 10 for g in got), ("it ends at 100 %% of 10 "
            "frames: %s" % got[-1:])
    assert got and all(g[4] is not None for g in got), "each line estimates the time left"
    if ASAN:
        return
    # one frame whose photon maps take most of its time: the first estimate
    # must not scale the photon tracing by the rows still to render
    p = run(["-o", os.path.join(tmp, "pg2"), "-f", "3", "--set", "res_x=20", "--set", "res_y=20",
             "--set", "max_photon_count=400000", "--set", "max_caustic_photon_count=100000",
             TF_CAUSTIC])
    got = progress_lines(p.stderr)
    total = float(re.search(r"done: 1 frame written in ([\d.]+) s", p.stderr).group(1))
    maps = float(re.search(r"photon maps ([\d.]+) s", p.stderr).group(1))
    first = got[0] if got else (0, 0, 0, 0, None)
    assert maps > 0.5 * total, "the photon maps take most of the time: %g of %g s" % (maps, total)
    assert (p.returncode == 0 and first[4] is not None and
            abs(first[3] + first[4] - total) <= 0.5 * total + 1), (
            "the first estimate is sane: %d s elapsed + %s s left against %.1f s in all" %
            (first[3], first[4], total))


def test_verbose_quiet_version_help(tmp):
    out = os.path.join(tmp, "vq")
    base = ["-o", out, "-f", "0:1"] + SMALL + [ANIM]
    p = run(base)
    assert p.returncode == 0 and not lines(p.stderr, "left out:"), ("no 'left out:' lines by "
            "default: %s" % lines(p.stderr, "left out:"))
    p = run(["-v"] + base)
    assert p.returncode == 0 and len(lines(p.stderr, "left out: ")) >= 1, (
            "-v gives the 'left out:' lines")
    p = run(["--verbose"] + base)
    assert len(lines(p.stderr, "left out: ")) >= 1, "--verbose too"
    p = run(["--info", ANIM])
    assert p.returncode == 0 and '"left_out":[' in p.stdout and '"what"' in p.stdout, (
            "--info still lists left_out")
    for q in ("-q", "--quiet"):
        p = run([q] + base)
        assert p.returncode == 0 and p.stderr == "", "%s: nothing on stderr: %r" % (q, p.stderr)
    p = run(["-q", "--set", "path_samples=9"] + base)
    assert (p.returncode == 0 and p.stderr and
            all(l.startswith("warning: ") for l in p.stderr.splitlines())), (
            "-q keeps the warnings, and only them: %r" % p.stderr)
    p = run(["-q", "-o", out, SMALL[0], SMALL[1], os.path.join(tmp, "missing.3ds")])
    assert p.returncode == 1 and p.stderr.startswith("error: "), "-q keeps the errors"
    p = run(["-q", "-v"] + base)
    assert p.returncode == 2, "-q with -v is refused"
    p = run(["--version"])
    assert p.returncode == 0 and p.stdout == "r %s\n" % version() and p.stderr == "", (
            "--version prints the name and RENDER_VERSION: %r" % p.stdout)
    p = run(["--help"])
    long_lines = [l for l in p.stdout.splitlines() if len(l) > 80]
    assert p.returncode == 0 and not long_lines, "--help within 80 columns: %s" % long_lines[:3]
    for o in ("-p ", "-t DIR", "--sheet F.jpg", "--join DIR", "-v, --verbose", "-q, --quiet",
              "--version", "r %s" % version()):
        assert o in p.stdout, "--help lists %r" % o
    names = [l.split()[0] for l in run(["--print-defaults"]).stdout.splitlines()
             if l.strip() and l[0] != "#"]
    for n in names:
        assert re.search(r"^  %s +\S" % n, p.stdout, re.M), "--help gives %s its default" % n


def gold_scene(tmp, name, materials, tde):
    """a box of material "Gold " (a trailing space, as pyramob.3DS's only
    material) among `materials`, with the given .3de"""
    d = os.path.join(tmp, name)
    os.makedirs(d, exist_ok=True)
    s = mk3ds.Scene(name[:12], 0, 0)
    for m in materials:
        s.add(mk3ds.Material(m, (0.8, 0.6, 0.2)))
    v, f = mk3ds.box(1, 1, 1)
    s.add(mk3ds.Mesh("Box", v, f, materials[0]))
    s.add(mk3ds.Camera("Cam", [(0, (0, -5, 1))], [(0, (0, 0, 0))]))
    s.add(mk3ds.Omni("Lamp", [(0, (2, -3, 3))]))
    path = os.path.join(d, name + ".3ds")
    s.write(path)
    with open(os.path.join(d, name + ".3de"), "w") as fh:
        fh.write(tde)
    return path


def info_of(path):
    import json
    p = run(["--info", path])
    return p.returncode, (json.loads(p.stdout) if p.returncode == 0 else None), p.stderr


def test_3de_names(tmp):
    for tag, tde in (("quoted", 'mat "Gold "\nkd 0.1 0.2 0.3\nlom "Gold " 1 0.5 0.25 80\n'),
                     ("unquoted", "mat Gold\nkd 0.1 0.2 0.3\nlom Gold 1 0.5 0.25 80\n")):
        path = gold_scene(tmp, "gold_" + tag, ["Gold ", "Red"], tde)
        rc, d, err = info_of(path)
        m = [x for x in d["materials"] if x["name"] == "Gold "] if d else []
        assert rc == 0 and "warning" not in err, ("%s: the .3de loads without warnings: %r"
                % (tag, err))
        assert m and m[0]["kd"] == [0.1, 0.2, 0.3], "%s: 'mat' reaches \"Gold \"" % tag
        assert d and d["area_lights"] == [{"material": "Gold ", "exitance": [80, 40, 20]}], (
                "%s: 'lom' reaches \"Gold \": %s" % (tag, d and d["area_lights"]))
        # direct light: a lone box keeps no indirect photons, which warns
        p = run(["-o", os.path.join(tmp, "gold_out_" + tag), "--set",
                 "render_mode=RM_DIRECT_LIGHT"] + SMALL + [path])
        assert p.returncode == 0 and "warning" not in p.stderr, "%s: it renders" % tag
    # quoted names match exactly; unquoted ones only one material
    path = gold_scene(tmp, "gold_strict", ["Gold ", " Gold", "Red"],
                      'mat "Gold"\nkd 0 0 0\nmat Gold\nkd 0 0 0\nmat Red \nkd 0 0 0\n')
    rc, d, err = info_of(path)
    w = lines(err, "warning: ")
    assert (rc == 0 and len(w) == 2 and "gold_strict.3de:1: material 'Gold'" in w[0] and
            "gold_strict.3de:3: material 'Gold'" in w[1]), (
            "a quoted name matches exactly, an unquoted one that two materials fit matches none: %s"
            % w)
    assert w and '(its materials: "Gold ", " Gold", "Red")' in w[0], (
            "the warning lists the file's names, quoted: %s" % w[:1])
    assert d and [x["kd"] for x in d["materials"] if x["name"] == "Red"][0] == [0, 0, 0], (
            "an unquoted name with a trailing space still finds its material")
    many = ["Gold "] + ["M%02d" % i for i in range(11)]
    path = gold_scene(tmp, "gold_many", many, "lom Silver 1 1 1 1\n")
    rc, d, err = info_of(path)
    assert (rc == 0 and '"Gold ", "M00", "M01", "M02", "M03", "M04", "M05", "M06" and 4 more)'
            in err and "its 'lom' light is ignored" in err), (
            "a long list is cut after 8 names: %r" % err)


def test_mode_warnings(tmp):
    dflt = defaults()
    cases = [  # (option=value, mode, warns)
        ("pixel_samples=%d" % (int(dflt["pixel_samples"]) + 3), "RM_PATH_TRACING", True),
        ("pixel_samples=%d" % (int(dflt["pixel_samples"]) + 3), "RM_DIRECT_LIGHT", False),
        ("path_samples=%d" % (int(dflt["path_samples"]) + 3), "RM_DIRECT_LIGHT", True),
        ("path_samples=%d" % (int(dflt["path_samples"]) + 3), "RM_PATH_TRACING", False),
        ("path_samples=%s" % dflt["path_samples"], "RM_DIRECT_LIGHT", False),
        ("max_photon_count=123", "RM_DIRECT_LIGHT", True),
        ("max_photon_count=123", "RM_PATH_TRACING", True),
        ("max_photon_count=123", "RM_MONTE_CARLO_FAST", False),
        ("estimate_caustic_photon_count=12", "RM_PATH_TRACING", True),
        ("kernel_type=KERNEL_CONE", "RM_DIRECT_LIGHT", True),
        ("max_search_dist=3", "RM_PATH_TRACING", True),
        ("caustic_reflection=CR_BRDF", "RM_DIRECT_LIGHT", True),
        ("temporal_filter_type=TEMPORAL_FILTER_CONE", "RM_DIRECT_LIGHT", True),
        ("temporal_filter_type=TEMPORAL_FILTER_CONE", "RM_MONTE_CARLO", False),
        ("bilateral=1", "RM_PATH_TRACING", True),
        ("final_gather_diffuse_samples=3", "RM_MONTE_CARLO_FAST", True),
        ("final_gather_specular_samples=3", "RM_DIRECT_LIGHT", True),
        ("final_gather_diffuse_samples=3", "RM_MONTE_CARLO", False),
        ("precompute_irradiance=%d" % (1 - int(dflt["precompute_irradiance"])), "RM_PATH_TRACING",
         True),
    ]
    for opt, mode, warns in cases:
        p = run(["--info", "--set", "render_mode=" + mode, "--set", opt, ANIM])
        name, value = opt.split("=")
        w = [l for l in lines(p.stderr, "warning: ") if name in l]
        if warns:
            assert (p.returncode == 0 and len(w) == 1 and
                    w[0].startswith("warning: %s %s does nothing in %s: " % (name, value, mode))), (
                    "%s in %s: warned: %r" % (opt, mode, p.stderr))
        else:
            assert p.returncode == 0 and not w, "%s in %s: no warning: %r" % (opt, mode, p.stderr)
    # inside a photon mode: the filter's options without a filter
    p = run(["--info", "--set", "render_mode=RM_MONTE_CARLO_FAST", "--set",
             "temporal_filter_size=3", ANIM])
    assert ("warning: temporal_filter_size 3 does nothing with temporal_filter_type "
            "TEMPORAL_FILTER_NONE" in p.stderr), ("a filter size without a filter: %r" % p.stderr)
    p = run(["--info", "--set", "render_mode=RM_MONTE_CARLO_FAST", "--set",
             "temporal_filter_type=TEMPORAL_FILTER_CONE", "--set", "bilateral_weight=linear",
             ANIM])
    assert "warning: bilateral_weight linear does nothing with bilateral 0" in p.stderr, (
            "a bilateral weight without bilateral: %r" % p.stderr)
    # "away from its default" is the profile's default
    p = run(["--info", "--set", "profile=thesis", "--set", "render_mode=RM_DIRECT_LIGHT", ANIM])
    assert p.returncode == 0 and "warning" not in p.stderr, (
            "profile thesis alone warns of nothing: %r" % p.stderr)
    # and rendering says it too
    p = run(["-o", os.path.join(tmp, "mw"), "-f", "0", "--set", "render_mode=RM_PATH_TRACING",
             "--set", "path_samples=2", "--set", "pixel_samples=%d" % (int(dflt["pixel_samples"]) + 3)]
            + SMALL + [ANIM])
    assert (p.returncode == 0 and "warning: pixel_samples" in p.stderr and
            "path_samples paths" in p.stderr), ("a render warns as --info does: %r" % p.stderr[:300])


def test_list_modes(mode):
    """./r --list-modes (one mode a line, the parametrization of every
    test that takes `mode`, conftest.py) names values render_mode takes,
    that --help lists and --info reports back"""
    p = run(["--help"])
    assert p.returncode == 0 and "--list-modes" in p.stdout and mode in p.stdout, (
            "--help names --list-modes and the mode %s" % mode)
    p = run(["--info", "--set", "render_mode=" + mode, ANIM])
    d = json.loads(p.stdout) if p.returncode == 0 else {}
    if mode == "RM_AUTO":  # --info reports the mode its pilot chose, and the pilot
        assert d.get("auto") and d["render_mode"] == d["auto"]["mode"] != mode, (
                "RM_AUTO picks a mode: %r" % p.stderr[-300:])
    else:
        assert d.get("render_mode") == mode and d["auto"] is None, (
                "%s is a mode: %r" % (mode, p.stderr[-300:]))
    p = run(["--list-modes"])
    assert p.returncode == 0 and p.stdout.splitlines().count(mode) == 1 and not p.stderr, (
            "--list-modes prints each mode on a line of its own, nothing else: %r" % p.stdout)


def test_frames_outside(tmp):
    out = os.path.join(tmp, "past")
    p = run(["-o", out, "-f", "21:26"] + SMALL + [ANIM])
    w = lines(p.stderr, "warning: ")
    assert (p.returncode == 0 and len(w) == 1 and
            "-f 21:26 goes past the animation's last frame, 23 (it has frames 0 to 23); frames 24 "
            "to 26 are rendered" in w[0]), ("-f past the end is warned: %s" % w)
    assert sorted(os.listdir(out)) == ["frame_%04d.hdr" % f for f in range(21, 27)], (
            "... and rendered as before")
    p = run(["-o", out, "-f", "-2:1"] + SMALL + [ANIM])
    assert (p.returncode == 0 and "-f -2:1 starts before the animation's first frame, 0" in p.stderr
            and "frames -2 to -1 are rendered" in p.stderr), ("-f before the start: %r" % p.stderr)
    p = run(["-o", out, "-f", "0:23"] + SMALL + [ANIM])
    assert p.returncode == 0 and "warning" not in p.stderr, "the whole range: no warning"
    p = run(["-p", "-o", out, "-f", "22:24"] + SMALL + [ANIM])
    assert p.returncode == 0 and "goes past the animation's last frame" in p.stderr, (
            "the preview warns too")


def check_meta(m, want, what):
    for k, v in want.items():
        got = m.get(k)
        ok = v(got) if callable(v) else got == v
        assert ok, "%s: %s is %r (%r)" % (what, k, got, v if not callable(v) else "test")


def exr_strings_elsewhere(path):
    """the .exr's string attributes by a second reader where one is
    installed: the OpenEXR module, or exrheader; None when neither is"""
    try:
        import OpenEXR  # noqa: F401
        h = OpenEXR.InputFile(path).header()
        return {k: (v.decode() if isinstance(v, bytes) else str(v)) for k, v in h.items()
                if isinstance(v, (bytes, str))}
    except ImportError:
        pass
    if shutil.which("exrheader"):
        out = subprocess.run(["exrheader", path], capture_output=True, text=True).stdout
        return dict(re.findall(r'^(\w+) \(type string\): "(.*)"$', out, re.M))
    return None


def test_metadata(tmp):
    floats = re.compile(r"^(\S+) (\S+) (\S+)$")
    out = os.path.join(tmp, "meta")
    rel = os.path.relpath(TF_CAUSTIC, ROOT)
    p = run(["-o", out, "-f", "2:3", "--format", "both", "--seed", "5", "--threads", "2",
             "--set", "pixel_samples=2", "--set", "max_photon_count=2000", "--set",
             "max_caustic_photon_count=1000"] + SMALL + [rel], cwd=ROOT)
    assert p.returncode == 0, "the photon-mode frames render: %s" % p.stderr[-300:]
    flines = {int(FRAME_LINE.match(l).group(1)): l for l in p.stderr.splitlines()
              if FRAME_LINE.match(l)}
    for f in (2, 3):
        fl = flines.get(f, "")
        ph = re.search(r"\((\d+) global, (\d+) caustic photons; (\d+) and (\d+) emitted", fl)
        secs = re.search(r": ([\d.]+) s,", fl)
        for ext in ("hdr", "exr"):
            path = os.path.join(out, "frame_%04d.%s" % (f, ext))
            m = frame_metadata(path)
            check_meta(m, {
                "SOFTWARE": "r " + version(),
                "R_SCENE": os.path.join(ROOT, rel),
                "R_FRAME": str(f),
                "R_MODE": "RM_MONTE_CARLO_FAST",
                "R_PROFILE": "default",
                "R_RESOLUTION": "40x30",
                "R_SAMPLES": "2",
                "R_PHOTONS": ph and "global %s stored, %s emitted; caustic %s stored, %s emitted"
                % (ph.group(1), ph.group(3), ph.group(2), ph.group(4)),
                "R_SEED": "5",
                "R_RENDER_SECONDS": lambda v: secs and v and abs(float(v) - float(secs.group(1)))
                <= 0.0015,
                "R_THREADS": "2",
                "R_CAMERA": "Camera01",
                "R_BACKGROUND": lambda v: v and floats.match(v) and
                all(float(x) == 0 for x in v.split()),
            }, "frame %d .%s" % (f, ext))
            if ext == "exr":
                other = exr_strings_elsewhere(path)
                # tools/install-deps installs exrheader (Debian's openexr):
                # without a second reader this check would pass unseen
                assert other is not None, ("a second EXR reader: exrheader (Debian's openexr, "
                                           "tools/install-deps) or Python's OpenEXR module")
                assert all(other.get(k) == v for k, v in m.items() if k.startswith("R_")), (
                        "a second EXR reader agrees: %s" % other)
                assert any(k.startswith("R_") for k in other), (
                        "the second reader sees the R_ attributes: %s" % other)
    # the .exr header holds them as string attributes
    attrs, _ = exr_header(open(os.path.join(out, "frame_0002.exr"), "rb").read())
    assert attrs.get("R_SEED", ("", b""))[0] == "string", "EXR attributes of type string"
    # the path tracer: paths per pixel, no photons; a file without a camera
    d = os.path.join(tmp, "nocam")
    os.makedirs(d)
    s = mk3ds.Scene("nocam", 0, 0)
    s.add(mk3ds.Material("Grey", (0.5, 0.5, 0.5)))
    v, fc = mk3ds.box(1, 1, 1)
    s.add(mk3ds.Mesh("Box", v, fc, "Grey"))
    s.write(os.path.join(d, "nocam.3ds"))
    p = run(["-o", os.path.join(d, "out"), "--set", "render_mode=RM_PATH_TRACING", "--set",
             "path_samples=3"] + SMALL + [os.path.join(d, "nocam.3ds")])
    m = frame_metadata(os.path.join(d, "out", "frame_0000.hdr"))
    check_meta(m, {"R_SAMPLES": "3", "R_CAMERA": "(default)", "R_MODE": "RM_PATH_TRACING",
                   "R_PHOTONS": None, "R_SEED": "1", "R_FRAME": "0",
                   "R_THREADS": str(CORES)}, "path-traced frame")
    # --rows parts carry the same, and --join keeps it
    parts = os.path.join(tmp, "meta_rows")
    args = ["-f", "3", "--format", "both", "--seed", "5", "--set", "max_photon_count=2000",
            "--set", "max_caustic_photon_count=1000"] + SMALL
    for rows in ("0:9", "10:29"):
        p = run(["-o", parts, "--rows", rows] + args + [TF_CAUSTIC])
    before = {}
    for ext in ("hdr", "exr"):
        for rows in ("0-9", "10-29"):
            before[ext, rows] = frame_metadata(os.path.join(parts, "frame_0003.rows_%s_of_30.%s"
                                                            % (rows, ext)))
        assert (before[ext, "0-9"].get("R_SEED") == "5" and
                before[ext, "0-9"].get("R_FRAME") == "3"), ("a .%s part carries the metadata" % ext)
    p = run(["--join", parts])
    assert p.returncode == 0 and "warning" not in p.stderr, "the parts join: %s" % p.stderr
    for ext in ("hdr", "exr"):
        m = frame_metadata(os.path.join(parts, "frame_0003.%s" % ext))
        a, b = before[ext, "0-9"], before[ext, "10-29"]
        keys = [k for k in a if k.startswith("R_") and k != "R_RENDER_SECONDS"] + ["SOFTWARE"]
        assert len(keys) >= 10 and all(m.get(k) == a[k] for k in keys), (
                ".%s: the joined frame keeps the parts' metadata" % ext)
        assert (abs(float(m.get("R_RENDER_SECONDS", -1)) - float(a["R_RENDER_SECONDS"]) -
                    float(b["R_RENDER_SECONDS"])) < 0.0015), (
                ".%s: its render time is the parts' sum" % ext)
    head = open(os.path.join(parts, "frame_0003.hdr"), "rb").read(300)
    assert head.count(b"FORMAT=") == 1, "the joined .hdr has one FORMAT line"
    for rows, seed in (("0:9", "5"), ("10:29", "6")):
        run(["-o", os.path.join(tmp, "mixed"), "--rows", rows, "-f", "3", "--seed", seed,
             "--set", "max_photon_count=2000", "--set", "max_caustic_photon_count=1000"]
            + SMALL + [TF_CAUSTIC])
    p = run(["--join", os.path.join(tmp, "mixed")])
    assert (p.returncode == 1 and "R_SEED 6, but" in p.stderr and "of two renders" in p.stderr
            and len(os.listdir(os.path.join(tmp, "mixed"))) == 2), (
            "parts of two seeds are not joined, and are kept: %r" % p.stderr)


def read_jpeg(path):
    """(w, h, bytes of RGB) decoded by ffmpeg"""
    probe = subprocess.run(["ffprobe", "-v", "error", "-show_entries", "stream=width,height",
                            "-of", "csv=p=0", path], capture_output=True, text=True).stdout
    w, h = map(int, probe.strip().split(","))
    rgb = subprocess.run(["ffmpeg", "-v", "error", "-i", path, "-f", "rawvideo", "-pix_fmt",
                          "rgb24", "-"], capture_output=True, check=True).stdout
    return w, h, rgb


def region_diff(a, aw, ax, ay, b, bw, bx, by, w, h):
    """mean absolute difference of two w x h regions of two RGB images"""
    t = 0
    for y in range(h):
        for x in range(w):
            i, j = ((ay + y) * aw + ax + x) * 3, ((by + y) * bw + bx + x) * 3
            t += sum(abs(a[i + c] - b[j + c]) for c in range(3))
    return t / (3.0 * w * h)


@pytest.mark.usefixtures("not_asan")
def test_sheet_labels(tmp):
    if not shutil.which("ffmpeg"):
        pytest.fail("ffmpeg is installed (tools/install-deps)")
    gap = 2
    # two copies of one frame: "a.hdr" gets no number, frame_0007.hdr its 7
    out = os.path.join(tmp, "sheet_src")
    p = run(["-o", out, "-f", "7", "--set", "res_x=96", "--set", "res_y=72", ANIM])
    assert p.returncode == 0, "a frame to tone-map"
    d = os.path.join(tmp, "sheet")
    os.makedirs(d)
    shutil.copy(os.path.join(out, "frame_0007.hdr"), os.path.join(d, "a.hdr"))
    shutil.copy(os.path.join(out, "frame_0007.hdr"), os.path.join(d, "frame_0007.hdr"))
    sheet = os.path.join(tmp, "sheet.jpg")
    p = run(["-t", d, "--sheet", sheet])
    assert p.returncode == 0 and os.path.exists(sheet), "-t --sheet writes the sheet: %s" % p.stderr
    w, h, rgb = read_jpeg(sheet)
    tw, th = 96, 72
    assert w == 2 * tw + 3 * gap and h == th + 2 * gap, "the sheet's size: %dx%d" % (w, h)
    x0, x1 = gap, 2 * gap + tw
    lab = region_diff(rgb, w, x0, gap, rgb, w, x1, gap, 14, 14)
    rest = region_diff(rgb, w, x0 + 40, gap + 30, rgb, w, x1 + 40, gap + 30, 50, 40)
    assert lab > 20 and rest < 2, ("the labelled thumbnail differs in its corner (%.1f) and "
            "nowhere else (%.1f)" % (lab, rest))
    corner = [rgb[((gap + y) * w + x1 + x) * 3] for y in range(18) for x in range(14)]
    assert min(corner) < 60 and max(corner) > 190, ("light digits on a dark box: %d..%d"
            % (min(corner), max(corner)))
    # the preview's sheet: every thumbnail is its frame (no shrinking at
    # 96 px) but for the number in its corner
    from test_preview import read_png
    pv = os.path.join(tmp, "pv")
    p = run(["-p", "-o", pv, "-f", "3:4", "--set", "res_x=96", "--set", "res_y=72", ANIM])
    w, h, rgb = read_jpeg(os.path.join(pv, "preview", "sheet.jpg"))
    assert p.returncode == 0 and w == 2 * tw + 3 * gap, "the preview writes its sheet"
    for i, f in enumerate((3, 4)):
        fw, fh, rows = read_png(os.path.join(pv, "preview", "frame_%04d.png" % f))
        flat = bytes(c for row in rows for px in row for c in px)
        xs = gap + i * (tw + gap)
        lab = region_diff(rgb, w, xs, gap, flat, fw, 0, 0, 12, 14)
        rest = region_diff(rgb, w, xs + 30, gap + 20, flat, fw, 30, 20, 60, 50)
        assert lab > 20 and rest < 6, ("preview frame %d: its number in the corner (%.1f), the "
                "rest its frame (%.1f)" % (f, lab, rest))



def test_sheet_every(tmp):
    """a long sequence's sheet holds at most 64 frames (every n-th, the
    first included); --sheet-every N chooses n, for -t and -p alike"""
    if not shutil.which("ffmpeg"):
        pytest.fail("ffmpeg is installed (tools/install-deps)")
    out = os.path.join(tmp, "long")
    p = run(["-q", "-o", out, "-f", "0:69", "--set", "res_x=8", "--set", "res_y=8", "--set",
             "render_mode=RM_DIRECT_LIGHT", ANIM])
    assert p.returncode == 0, p.stderr
    gap, tw = 2, 8

    def size(path):
        w, h, _ = read_jpeg(path)
        return w, h
    for extra, shown in (([], 35), (["--sheet-every", "10"], 7)):
        sheet = os.path.join(tmp, "s%d.jpg" % shown)
        p = run(["-t", out, "--sheet", sheet] + extra)
        assert p.returncode == 0, p.stderr
        cols, rows = min(shown, 8), (shown + 7) // 8
        assert size(sheet) == (cols * tw + (cols + 1) * gap, rows * tw + (rows + 1) * gap), (
            "%s: %d of 70 frames on the sheet: %s" % (extra, shown, size(sheet)))
    pv = os.path.join(tmp, "pv")
    p = run(["-q", "-p", "-o", pv, "-f", "0:69", "--sheet-every", "35", "--set", "res_x=8",
             "--set", "res_y=8", ANIM])
    assert p.returncode == 0, p.stderr
    assert size(os.path.join(pv, "preview", "sheet.jpg")) == (2 * tw + 3 * gap, tw + 2 * gap)
    p = run(["--sheet-every", "0", "-t", out, "--sheet", os.path.join(tmp, "x.jpg")])
    assert p.returncode == 2 and "--sheet-every 0" in p.stderr, p.stderr


def test_warning_kinds_said_once(tmp):
    """RotatingCube in RM_MONTE_CARLO_FAST: every frame's global map stays
    empty (an open scene).  The warning is said once, for its first
    frame, and a closing line counts the frames; a warning of another
    kind after it is still shown.  -f 500 (past the last frame, a still
    run from frame 180): its warning names frame 500 and the frame whose
    maps serve it."""
    cube = os.path.join(ROOT, "scenes", "assimp", "3DS", "RotatingCube.3DS")
    args = ["-o", os.path.join(tmp, "rc"), "--set", "res_x=8", "--set", "res_y=8", "--set",
            "render_mode=RM_MONTE_CARLO_FAST", "--set", "max_photon_count=500",
            "--set", "max_caustic_photon_count=500"]
    p = run(args + ["-f", "0:54", cube])
    assert p.returncode == 0, p.stderr
    warn = [ln for ln in p.stderr.splitlines() if ln.startswith("warning:")]
    empty = [ln for ln in warn if ln.startswith("warning: frame ")]
    assert len(empty) == 1 and empty[0].startswith("warning: frame 0:"), warn
    assert any("in 55 frames in all, said above for frame 0 only: the global photon map" in ln
               for ln in warn), warn
    assert not any("not shown" in ln for ln in warn), "55 of one kind hide nothing: %s" % warn
    p = run(args + ["-f", "500", cube])
    warn = [ln for ln in p.stderr.splitlines() if "photon map holds" in ln]
    assert p.returncode == 0 and len(warn) == 1, p.stderr
    assert "frame 500, whose photon maps are frame 180's" in warn[0], warn


def test_caustic_warning_names_glossy(tmp):
    """a glossy box (ks, no mirror, no glass) alone under the sky: its
    caustic map stays short, and the warning says the light comes off
    glossy surfaces, not through mirrors or glass (cart_wheel.3DS)"""
    sc = mk3ds.Scene("gloss", 0, 0)
    sc.add(mk3ds.Material("Gloss", (0.5, 0.5, 0.5), specular=(1, 1, 1), shininess=50,
                          shin_strength=100))
    v, f = mk3ds.box(1, 1, 1)
    sc.add(mk3ds.Mesh("Box", v, f, "Gloss"))
    path = os.path.join(tmp, "gloss", "gloss.3ds")
    sc.write(path)
    p = run(["-o", os.path.join(tmp, "g"), "--set", "res_x=8", "--set", "res_y=8", "--set",
             "render_mode=RM_MONTE_CARLO_FAST", "--set", "max_caustic_photon_count=2000", path])
    assert p.returncode == 0, p.stderr
    warn = [ln for ln in p.stderr.splitlines() if "caustic photon map holds" in ln]
    assert len(warn) == 1 and "glossy" in warn[0] and "mirrors or glass" not in warn[0], (
        p.stderr)

if __name__ == "__main__":
    import harness
    sys.exit(harness.main(__file__))
