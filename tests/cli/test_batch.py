#!/usr/bin/env python3
"""Output formats, batch animation and rendering spread over processes
(issue 8).

    python3 -m pytest tests/cli/test_batch.py [--r ./r] [-k NAME]   (tests/cli/conftest.py)

What is checked, against independent readers and single-process renders:
OpenEXR frames read back by pfstools' pfsinexr equal the RGBE frames within
RGBE's step; -t tone-maps .exr frames; --rows parts joined by ./r --join
are the same bits as the whole frame; an animation stopped by SIGINT exits
130 after writing whole frames only, one killed by SIGKILL leaves no
truncated frame, and --resume finishes either with the same bits as an
uninterrupted run; tools/farm-parallel (GNU parallel, two local workers)
renders an animation with temporal filtering to the same bits as one
process; tools/animate and tools/make-video give a video with one picture
per frame.  """
import os
import shutil
import signal
import struct
import subprocess
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
R = None  # the binary under test: conftest.py binds it (pytest --r PATH, default ./r)
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from harness import frame_pixels  # noqa: E402
from test_render import read_hdr  # noqa: E402

TF_CAUSTIC = os.path.join(ROOT, "scenes", "tf_caustic", "tf_caustic.3ds")
ANIM = os.path.join(ROOT, "scenes", "anim", "anim.3ds")
CORNELL = os.path.join(ROOT, "scenes", "cornell_area", "cornell_area.3ds")
SMALL = ["--set", "res_x=40", "--set", "res_y=30"]
# temporal filtering with small maps: frames depend on their neighbours' maps
TF = SMALL + ["--set", "max_photon_count=2000", "--set", "max_caustic_photon_count=1000",
              "--set", "temporal_filter_type=TEMPORAL_FILTER_SIMPLE",
              "--set", "temporal_filter_size=5"]


def run(args, **kw):
    return subprocess.run([R] + args, capture_output=True, text=True, **kw)


def frames(d, ext=".hdr"):
    return sorted(f for f in os.listdir(d) if f.endswith(ext) and not f.startswith("."))


def same_files(a, b, names):
    """the frames of the same names in a and b have the same pixels (their
    headers differ: render time, threads)"""
    return all(os.path.exists(os.path.join(b, n)) and
               frame_pixels(os.path.join(a, n)) == frame_pixels(os.path.join(b, n))
               for n in names)


def read_pfs(prog, path):
    """prog F | pfsoutpfm -: an independent reader, rows from the top"""
    p = subprocess.run("%s '%s' | pfsoutpfm -" % (prog, path), shell=True, capture_output=True)
    head, rest = p.stdout.split(b"\n", 1)
    dims, rest = rest.split(b"\n", 1)
    scale, data = rest.split(b"\n", 1)
    w, h = map(int, dims.split())
    fmt = "<" if float(scale) < 0 else ">"
    v = struct.unpack(fmt + "%df" % (w * h * 3), data[:w * h * 12])
    return w, h, [[v[((h - 1 - y) * w + x) * 3:((h - 1 - y) * w + x) * 3 + 3] for x in range(w)]
                  for y in range(h)]


def test_exr(tmp):
    """--format exr|both: frames as OpenEXR beside or instead of RGBE; read by
    pfsinexr they equal the RGBE frame within RGBE's step (2^-7 of a pixel's
    largest channel); -t tone-maps an .exr-only directory"""
    both, only = os.path.join(tmp, "both"), os.path.join(tmp, "only")
    p = run(["-o", both, "--format", "both"] + SMALL + [CORNELL])
    assert (p.returncode == 0 and frames(both) == ["frame_0000.hdr"] and
            frames(both, ".exr") == ["frame_0000.exr"]), ("--format both writes .hdr and .exr: %s"
            % p.stderr[-200:])
    p = run(["-o", only, "--set", "output_format=exr"] + SMALL + [CORNELL])
    assert p.returncode == 0 and frames(only) == [] and frames(only, ".exr") == ["frame_0000.exr"], (
            "output_format exr writes .exr only")
    assert (frame_pixels(os.path.join(both, "frame_0000.exr")) ==
            frame_pixels(os.path.join(only, "frame_0000.exr"))), ("--format and the cfg option agree")
    if shutil.which("pfsinexr"):
        w, h, e = read_pfs("pfsinexr", os.path.join(both, "frame_0000.exr"))
        hw, hh, hd = read_hdr(os.path.join(both, "frame_0000.hdr"))
        worst = max(abs(a - b) / (max(pa) + 1e-6) for ra, rb in zip(e, hd)
                    for pa, pb in zip(ra, rb) for a, b in zip(pa, pb))
        assert (w, h) == (hw, hh) == (40, 30) and worst <= 2 ** -7 + 1e-3, (
                "pfsinexr reads the .exr as the .hdr within RGBE's step: worst %.4g" % worst)
    p = run(["-t", only])
    assert p.returncode == 0 and os.path.exists(os.path.join(only, "frame_0000.jpg")), (
            "-t tone-maps .exr frames: %s" % p.stderr[-200:])
    p = run(["-o", only, "--format", "tiff", CORNELL])
    assert p.returncode == 2 and "--format tiff" in p.stderr, ("a bad --format is refused: "
            + p.stderr)


def test_rows_and_join(tmp):
    """three row ranges rendered by separate processes (one thread each) and
    joined are the same bits as the whole frames, in both formats; a missing
    range stops the join with the rows named and writes no frame"""
    whole, parts = os.path.join(tmp, "whole"), os.path.join(tmp, "parts")
    args = ["-f", "2:3", "--format", "both"] + TF
    run(["-o", whole] + args + [TF_CAUSTIC])
    for rows in ("0:9", "10:10", "11:29"):
        p = run(["-o", parts, "--rows", rows, "--threads", "1"] + args + [TF_CAUSTIC])
        assert p.returncode == 0, "--rows %s renders: %s" % (rows, p.stderr[-200:])
    assert len(os.listdir(parts)) == 12 and "frame_0002.rows_10-10_of_30.exr" in os.listdir(parts), (
            "each part is its own file: %s" % sorted(os.listdir(parts))[:3])
    p = run(["--join", parts])
    names = ["frame_0002.hdr", "frame_0003.hdr", "frame_0002.exr", "frame_0003.exr"]
    assert (p.returncode == 0 and sorted(os.listdir(parts)) == sorted(names) and
            same_files(whole, parts, names)), ("joined rows are the whole frames' bits: %s"
            % sorted(os.listdir(parts)))
    gap = os.path.join(tmp, "gap")
    for rows in ("0:9", "20:29"):
        run(["-o", gap, "--rows", rows, "-f", "2:2"] + TF + [TF_CAUSTIC])
    p = run(["--join", gap])
    assert (p.returncode == 1 and "rows 10-19 are missing" in p.stderr and
            not os.path.exists(os.path.join(gap, "frame_0002.hdr"))), (
            "a missing part stops the join: " + p.stderr)
    p = run(["-o", gap, "--rows", "25:30"] + TF + [TF_CAUSTIC])
    assert p.returncode == 2 and "rows 0 to 29" in p.stderr, ("rows beyond the frame are refused: "
            + p.stderr)
    # a frame that cannot be joined keeps its parts; the others are joined
    for rows in ("0:14", "15:29"):
        run(["-o", gap, "--rows", rows, "-f", "3:3"] + TF + [TF_CAUSTIC])
    p = run(["--join", gap])
    assert (p.returncode == 1 and os.path.exists(os.path.join(gap, "frame_0003.hdr")) and
            not os.path.exists(os.path.join(gap, "frame_0002.hdr")) and
            os.path.exists(os.path.join(gap, "frame_0002.rows_0-9_of_30.hdr"))), (
            "one broken frame does not stop the others: %s %s" % (p.stderr, sorted(os.listdir(gap))))
    over = os.path.join(tmp, "over")
    for rows in ("0:19", "10:29"):
        run(["-o", over, "--rows", rows, "-f", "2:2"] + TF + [TF_CAUSTIC])
    p = run(["--join", over])
    assert p.returncode == 1 and "rows 10-19 are in two parts" in p.stderr, (
            "doubled rows are named: " + p.stderr)
    # --resume knows a joined frame: its parts are not rendered again
    p = run(["-o", parts, "--rows", "0:9", "--resume", "-f", "2:3", "--format", "both"] + TF +
            [TF_CAUSTIC])
    assert (p.returncode == 0 and p.stderr.count("skipped (--resume)") == 2 and
            not [f for f in os.listdir(parts) if ".rows_" in f]), (
            "--resume --rows skips frames already joined: %s" % sorted(os.listdir(parts)))
    p = run(["-o", gap, "--rows", "0:9", "--reference", os.path.join(whole, "frame_0002.hdr")] +
            TF + [TF_CAUSTIC])
    assert p.returncode == 2 and "--reference" in p.stderr, ("--reference with --rows is refused: "
            + p.stderr)


def interrupt(tmp, name, sig, args, after):
    """./r args, sent sig once `after` frame lines have been printed"""
    out = os.path.join(tmp, name)
    p = subprocess.Popen([R, "-o", out] + args, stderr=subprocess.PIPE, text=True)
    seen, log = 0, []
    for line in p.stderr:
        log.append(line)
        if line.startswith("frame "):
            seen += 1
            if seen == after:
                os.kill(p.pid, sig)
    log.append(p.stderr.read())
    p.wait()
    return out, p.returncode, "".join(log)


def test_interrupt_and_resume(tmp):
    """SIGINT: exit 130 after the frames already finished, the frame under
    way not written; SIGKILL: no truncated frame left; --resume then
    renders only what is missing, to the bits of an uninterrupted run"""
    args = ["--set", "res_x=80", "--set", "res_y=60", "--set", "render_mode=RM_PATH_TRACING",
            "--set", "path_samples=24", "--threads", "2", ANIM]
    ref = os.path.join(tmp, "ref")
    run(["-o", ref] + args)
    names = frames(ref)
    assert len(names) == 24, "the reference animation has 24 frames"
    out, rc, log = interrupt(tmp, "int", signal.SIGINT, args, 3)
    done = frames(out)
    assert (rc == 130 and "interrupted (SIGINT)" in log and "--resume" in log and
            3 <= len(done) < 24), ("SIGINT stops with status 130 after %d frames: %s"
            % (len(done), log[-200:]))
    assert same_files(ref, out, done), "the frames written before SIGINT are whole"
    assert not [f for f in os.listdir(out) if f.startswith(".")], (
            "SIGINT leaves no temporary file")
    p = run(["-o", out, "--resume"] + args)
    assert (p.returncode == 0 and p.stderr.count("skipped (--resume)") == len(done) and
            frames(out) == names and same_files(ref, out, names)), (
            "--resume renders the %d missing frames to the same bits" % (24 - len(done)))
    out, rc, log = interrupt(tmp, "kill", signal.SIGKILL, args, 2)
    done = frames(out)
    assert rc == -signal.SIGKILL and 2 <= len(done) < 24 and same_files(ref, out, done), (
            "after SIGKILL every frame there (%d) is whole: no truncated frame" % len(done))
    p = run(["-o", out, "--resume"] + args)
    assert p.returncode == 0 and same_files(ref, out, names), "--resume after SIGKILL finishes it"
    p = run(["-t", out])
    assert p.returncode == 0 and "24 frames" in p.stderr, ("-t skips any hidden temporary: "
            + p.stderr[-200:])


# bits and the scripts' flow (36 s in ASan): the release build's; the paths
# it drives (--photons-only, --load-photons, --resume) are ASan-tested beside
@pytest.mark.usefixtures("not_asan")
def test_farm_parallel(tmp):
    """tools/farm-parallel with two local GNU parallel workers: photon maps
    traced once per frame in step 1 (the rendered frames and their windows),
    frames rendered from the maps of their windows in step 2, bit-identical
    to one ./r process with the same seed; rerun, it does nothing again; a
    mode without maps skips step 1"""
    if not shutil.which("parallel"):
        pytest.fail("GNU parallel is installed (tools/install-deps)")
    single, farm = os.path.join(tmp, "single"), os.path.join(tmp, "farm")
    args = TF + ["--seed", "7", "--threads", "1"]
    run(["-o", single, "-f", "0:7"] + args + [TF_CAUSTIC])
    p = run(["--photon-frames", "-f", "0:7"] + args + [TF_CAUSTIC])
    assert p.stdout.split() == ["0", "9"], ("--photon-frames: 0:7 with a window of 5 reads maps "
            "0 to 9: %r" % p.stdout)
    farm_cmd = [os.path.join(ROOT, "tools", "farm-parallel"), "-j", "2", "-f", "0:7", "-o", farm,
                TF_CAUSTIC] + args
    p = subprocess.run(farm_cmd, capture_output=True, text=True, env=dict(os.environ, R=R))
    names = frames(single)
    assert (p.returncode == 0 and frames(farm) == names and same_files(single, farm, names) and
            sorted(os.listdir(os.path.join(farm, "photons"))) ==
            ["photons_%04d.phm" % f for f in range(10)]), (
            "farm-parallel gives the single process's bits: %s" % p.stderr[-300:])
    p = subprocess.run(farm_cmd, capture_output=True, text=True, env=dict(os.environ, R=R))
    assert p.returncode == 0 and p.stderr.count("skipped (--resume)") == 18, (
            "run again, every map and frame is skipped: %d" % p.stderr.count("skipped"))
    dl = os.path.join(tmp, "dl")
    p = subprocess.run([os.path.join(ROOT, "tools", "farm-parallel"), "-j", "2", "-f", "0:3",
                        "-o", dl, ANIM, "--set", "render_mode=RM_DIRECT_LIGHT"] + SMALL,
                       capture_output=True, text=True, env=dict(os.environ, R=R))
    assert p.returncode == 0 and len(frames(dl)) == 4 and not os.path.exists(os.path.join(dl, "photons")), (
            "direct light: no photon step: %s" % p.stderr[-200:])


def test_scripts(tmp):
    """tools/render-range renders a range and, run again, skips it all;
    tools/animate renders, tone-maps and makes an .mp4 with one picture per
    frame; tools/make-video makes an .avi"""
    env = dict(os.environ, R=R)
    out = os.path.join(tmp, "range")
    cmd = [os.path.join(ROOT, "tools", "render-range"), ANIM, "3:6", out, "--"] + SMALL + [
        "--set", "render_mode=RM_DIRECT_LIGHT"]
    p = subprocess.run(cmd, capture_output=True, text=True, env=env)
    assert p.returncode == 0 and frames(out) == ["frame_%04d.hdr" % f for f in range(3, 7)], (
            "render-range renders frames 3 to 6: %s" % p.stderr[-200:])
    p = subprocess.run(cmd, capture_output=True, text=True, env=env)
    assert p.returncode == 0 and p.stderr.count("skipped (--resume)") == 4, "and resumes"
    if not shutil.which("ffmpeg"):
        pytest.fail("ffmpeg is installed (tools/install-deps)")
    anim = os.path.join(tmp, "anim")
    p = subprocess.run([os.path.join(ROOT, "tools", "animate"), ANIM, anim, "--"] + SMALL +
                       ["--set", "render_mode=RM_DIRECT_LIGHT"], capture_output=True, text=True,
                       env=env)
    movie = os.path.join(anim, "movie.mp4")
    assert p.returncode == 0 and len(frames(anim, ".jpg")) == 24 + 1 and os.path.exists(movie), (
            "animate: 24 JPEGs, a sheet and a movie: %s" % p.stderr[-300:])

    def count(path):
        q = subprocess.run(["ffprobe", "-v", "error", "-count_frames", "-select_streams", "v:0",
                            "-show_entries", "stream=nb_read_frames,width,height", "-of",
                            "csv=p=0", path], capture_output=True, text=True)
        return q.stdout.strip()
    c = count(movie)
    assert c == "40,30,24", "the .mp4 holds 24 pictures of 40x30: %r" % c
    avi = os.path.join(tmp, "movie.avi")
    p = subprocess.run([os.path.join(ROOT, "tools", "make-video"), out, avi, "10"],
                       capture_output=True, text=True, env=env)
    c = count(avi)
    assert p.returncode == 0 and c == "40,30,4", ("make-video: an .avi of the 4 frames: %r %s"
            % (c, p.stderr[-200:]))


if __name__ == "__main__":
    import harness
    sys.exit(harness.main(__file__))
