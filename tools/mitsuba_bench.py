#!/usr/bin/env python3
"""make bench-mitsuba: the path tracer side by side with Mitsuba 3 (issue 17, item 3).

    python3 tools/mitsuba_bench.py [--res 256] [--ref-spp 2048] [--ladder 1,2,...,256]
                                   [--runs 3] [--boxes diffuse,mirror,glass] [--quick]
                                   [--out doc/mitsuba.md]

Three Cornell boxes, built from tools/mk3ds.py's cornell() (the area-lit box
of scenes/cornell_area) for both renderers from the same Python numbers:

  diffuse   the walls and the tall box, Lambertian (kd only), the area light
  mirror    the same and the mirror quad (kr 1)
  glass     the same and the glass sphere (kt 1, ri 1.5, smoothing group 1)

./r gets a .3ds/.3de/.cfg written by mk3ds; Mitsuba gets a scene dictionary
whose meshes are the same world-space vertices (as float32, as the .3ds
holds them) and faces, written as PLY (the sphere with the lib3ds
smoothing-group vertex normals ./r computes), the camera at ./r --info's
position, target and horizontal field of view, the area light with ./r
--info's exitance M as radiance M/pi from its front, and the materials ./r
--info reports: `diffuse` for kd, `conductor` (material none: a perfect
mirror) for kr 1, and for kt 1 a refractor that follows doc/conventions.md
(Snell with ri, no Fresnel reflection, a mirror at total internal
reflection, no 1/eta^2), a Python BSDF here, since Mitsuba's `dielectric`
adds Fresnel reflection (measured apart: --dielectric-check).  Every BSDF is
two-sided, as every surface is in ./r; the box filter; Mitsuba's `path`
integrator and `independent` sampler with their defaults.

For each box: a reference of --ref-spp paths per pixel from each renderer
(./r seed 1001, Mitsuba seed 1001); their relMSE against each other says
whether the two agree, their mean is the reference (its own relMSE about a
quarter of theirs).  Then both renderers at every sample count of the
ladder, --runs times each (other seeds), on all cores (./r --threads N,
drjit's thread count N), timed without scene loading (./r's frame line;
Mitsuba's mi.render() until the image is evaluated, after a warm-up render
at the same sample count so that kernel compilation is not timed), relMSE
against the reference as ./r's render_compare defines it (the mean over pixels
and channels of (x - ref)^2 / (ref^2 + 0.01)), on linear values (./r writes
OpenEXR half floats).  Writes doc/mitsuba.md (--out), doc/data/mitsuba_*.csv
and doc/images/mitsuba_*.png (gnuplot, log-log relMSE against seconds).

Needs Mitsuba 3 and numpy in the virtual environment tools/install-deps
bench makes ($R_MITSUBA_VENV, default ~/.cache/r-mitsuba) and a libLLVM of
version 17 or later for drjit's LLVM backend ($DRJIT_LIBLLVM_PATH, else the
newest /usr/lib/*/libLLVM*.so* found); run with any python3, it re-runs
itself under the environment's interpreter.
"""
import argparse
import glob
import math
import os
import re
import resource
import statistics
import struct
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "tools"))
import mk3ds  # noqa: E402

R = os.path.abspath(os.environ.get("R_BIN", os.path.join(ROOT, "r")))
VENV = os.environ.get("R_MITSUBA_VENV") or os.path.join(
    os.environ.get("XDG_CACHE_HOME") or os.path.expanduser("~/.cache"), "r-mitsuba")
MITSUBA_VERSION = "3.9.1"
VARIANT = "llvm_ad_rgb"
LINE = re.compile(r"^frame (-?\d+): ([0-9.]+) s, ")
BOXES = ("diffuse", "mirror", "glass")


# ---------------------------------------------------------------------------
# the environment

def libllvm():
    """the newest libLLVM of version 17 or later (LLVM 16's x86 back end
    cannot select the llvm.minimum intrinsic that drjit 1.5 emits)"""
    best = None
    for p in glob.glob("/usr/lib/*/libLLVM*.so*") + glob.glob("/usr/lib/llvm-*/lib/libLLVM*.so*"):
        m = re.search(r"libLLVM(?:-|\.so\.)(\d+)", os.path.basename(p))
        if m and int(m.group(1)) >= 17 and (best is None or int(m.group(1)) > best[0]):
            best = (int(m.group(1)), p)
    return best[1] if best else None


def cpu_name():
    """the machine's CPU model, for the docs' headers"""
    try:
        return [l.split(":", 1)[1].strip() for l in open("/proc/cpuinfo")
                if l.startswith("model name")][0]
    except (OSError, IndexError):
        return "unknown CPU"


def ensure_env():
    """re-run under the virtual environment's python when mitsuba is not
    importable here; point drjit at a libLLVM that works"""
    if not os.environ.get("DRJIT_LIBLLVM_PATH"):
        lib = libllvm()
        if lib:
            os.environ["DRJIT_LIBLLVM_PATH"] = lib
    try:
        import mitsuba  # noqa: F401
        import numpy  # noqa: F401
        return
    except ImportError:
        pass
    py = os.path.join(VENV, "bin", "python")
    if os.path.exists(py) and os.path.realpath(sys.executable) != os.path.realpath(py) \
            and not os.environ.get("R_MITSUBA_REEXEC"):
        os.environ["R_MITSUBA_REEXEC"] = "1"
        os.execv(py, [py] + sys.argv)
    sys.exit("tools/mitsuba_bench.py: no mitsuba and numpy in %s (run tools/install-deps bench)"
             % VENV)


# ---------------------------------------------------------------------------
# the scenes, from mk3ds' numbers

def box_scene(kind):
    """(mk3ds Scene, .3de text, .cfg text) of one benchmark box"""
    name = "mb_" + kind
    sc, tde, cfg = mk3ds.cornell(True, name, "RM_PATH_TRACING")
    keep = {"Floor", "Ceiling", "BackWall", "LeftWall", "RightWall", "TallBox", "AreaLight"}
    keep |= {"mirror": {"Mirror"}, "glass": {"Sphere"}, "diffuse": set()}[kind]
    sc.meshes = [m for m in sc.meshes if m.name in keep]
    for m in sc.materials:
        if m.name == "Box":  # Lambertian only: no Phong highlight
            m.specular, m.shininess, m.shin_strength = (0, 0, 0), 0, 0
    return sc, tde, cfg


def write_box(sc, tde, cfg, d, res):
    os.makedirs(d, exist_ok=True)
    path = os.path.join(d, sc.name + ".3ds")
    sc.write(path)
    with open(os.path.join(d, sc.name + ".3de"), "w") as f:
        f.write(tde)
    with open(os.path.join(d, sc.name + ".cfg"), "w") as f:
        f.write(cfg + "res_x %d\nres_y %d\n" % (res, res))
    return path


def info(path):
    import json
    p = subprocess.run([R, "--info", path], capture_output=True, text=True, check=True)
    return json.loads(p.stdout)


def world_mesh(m):
    """world-space vertices at frame 0 as the .3ds stores them (float32) and
    faces; vertex normals by the lib3ds rule where the mesh is smoothed"""
    lm = m.local_matrix()
    v = [tuple(mk3ds.as_f32(c) for c in mk3ds.apply(lm, p)) for p in m.verts]
    normals = None
    if any(m.smoothing):
        # every face here shares the one group: the normalised sum of the
        # distinct unit face normals at each vertex (conventions.md)
        acc = [[] for _ in v]
        for fi, (a, b, c) in enumerate(m.faces):
            fn = mk3ds.normalize(mk3ds.cross(mk3ds.sub(v[b], v[a]), mk3ds.sub(v[c], v[a])))
            for i in (a, b, c):
                if all(sum(x * y for x, y in zip(fn, g)) < 1 - 1e-5 for g in acc[i]):
                    acc[i].append(fn)
        assert len(set(m.smoothing)) == 1
        normals = [mk3ds.normalize(tuple(sum(g[k] for g in gs) for k in range(3))) for gs in acc]
    return v, m.faces, normals


def write_ply(path, v, faces, normals):
    props = ["x", "y", "z"] + (["nx", "ny", "nz"] if normals else [])
    head = ("ply\nformat binary_little_endian 1.0\nelement vertex %d\n" % len(v) +
            "".join("property float %s\n" % p for p in props) +
            "element face %d\nproperty list uchar int vertex_indices\nend_header\n" % len(faces))
    with open(path, "wb") as f:
        f.write(head.encode("ascii"))
        for i, p in enumerate(v):
            f.write(struct.pack("<3f", *p))
            if normals:
                f.write(struct.pack("<3f", *normals[i]))
        for a, b, c in faces:
            f.write(struct.pack("<B3i", 3, a, b, c))


def register_refractor():
    """doc/conventions.md's glass for Mitsuba: kt refracts by Snell's law
    with ri, no Fresnel reflection, a mirror at total internal reflection,
    no 1/eta^2 (./r's surface_transmit and pt_radiance)"""
    import drjit as dr
    import mitsuba as mi

    class Refractor(mi.BSDF):
        def __init__(self, props):
            mi.BSDF.__init__(self, props)
            self.ri = props.get("ri", 1.5)
            self.kt = props.get("kt", 1.0)
            both = mi.BSDFFlags.FrontSide | mi.BSDFFlags.BackSide
            refl = mi.BSDFFlags.DeltaReflection | both
            tran = mi.BSDFFlags.DeltaTransmission | both | mi.BSDFFlags.NonSymmetric
            self.m_components = [refl, tran]
            self.m_flags = refl | tran

        def sample(self, ctx, si, sample1, sample2, active=True):
            cos_i = mi.Frame3f.cos_theta(si.wi)
            _, cos_t, _, eta_ti = mi.fresnel(cos_i, dr.opaque(mi.Float, self.ri))
            # total internal reflection where 1 - eta^2 (1 - cos_i^2) < 0
            tir = dr.square(eta_ti) * (1 - dr.square(cos_i)) >= 1
            bs = dr.zeros(mi.BSDFSample3f)
            bs.wo = dr.select(tir, mi.reflect(si.wi), mi.refract(si.wi, cos_t, eta_ti))
            bs.pdf = mi.Float(1)
            # the throughput is not scaled by 1/eta^2, so Mitsuba's
            # roulette (throughput * eta^2) sees no eta either
            bs.eta = mi.Float(1)
            bs.sampled_component = dr.select(tir, mi.UInt32(0), mi.UInt32(1))
            bs.sampled_type = dr.select(tir, mi.UInt32(+mi.BSDFFlags.DeltaReflection),
                                        mi.UInt32(+mi.BSDFFlags.DeltaTransmission))
            return bs, dr.select(active, mi.Color3f(self.kt), mi.Color3f(0))

        def eval(self, ctx, si, wo, active=True):
            return mi.Color3f(0)

        def pdf(self, ctx, si, wo, active=True):
            return mi.Float(0)

        def eval_pdf(self, ctx, si, wo, active=True):
            return mi.Color3f(0), mi.Float(0)

        def to_string(self):
            return "Refractor[ri=%g]" % self.ri

    mi.register_bsdf("r_refractor", lambda props: Refractor(props))


def bsdf_of(mat, dielectric):
    """the Mitsuba BSDF of an ./r material (its --info kd, ks, kr, kt, ri)"""
    kd, ks, kr, kt = (mat[k] for k in ("kd", "ks", "kr", "kt"))
    if any(ks):
        raise SystemExit("tools/mitsuba_bench.py: %s has a Phong part (ks)" % mat["name"])
    z = lambda v: not any(v)  # noqa: E731
    if z(kr) and z(kt):
        inner = {"type": "diffuse", "reflectance": {"type": "rgb", "value": list(kd)}}
    elif z(kd) and z(kt) and min(kr) == max(kr) == 1:
        inner = {"type": "conductor", "material": "none"}
    elif z(kd) and z(kr) and min(kt) == max(kt) == 1:
        if dielectric:  # Mitsuba's own, with Fresnel and 1/eta^2
            return {"type": "dielectric", "int_ior": mat["ri"], "ext_ior": 1.0}
        return {"type": "r_refractor", "ri": float(mat["ri"])}
    else:
        raise SystemExit("tools/mitsuba_bench.py: no Mitsuba BSDF for %s" % mat["name"])
    return {"type": "twosided", "bsdf": inner}


def mitsuba_scene(sc, path, tmp, res, dielectric=False):
    """the same box as a Mitsuba scene dictionary, from the numbers ./r reads"""
    import mitsuba as mi
    d = info(path)
    mats = {m["name"]: m for m in d["materials"]}
    lights = {a["material"]: a["exitance"] for a in d["area_lights"]}
    cam = d["cameras"][0]
    assert not cam["roll"] and not any(d["environment"]) and not any(d["background"])
    scene = {"type": "scene",
             "integrator": {"type": "path"},
             "sensor": {"type": "perspective", "fov_axis": "x", "fov": float(cam["fov"]),
                        "to_world": mi.ScalarTransform4f().look_at(
                            origin=cam["position"], target=cam["target"], up=[0, 0, 1]),
                        "sampler": {"type": "independent"},
                        "film": {"type": "hdrfilm", "width": res, "height": res,
                                 "pixel_format": "rgb", "rfilter": {"type": "box"},
                                 "sample_border": False}}}
    for m in sc.meshes:
        names = set(m.materials)
        assert len(names) == 1, m.name
        mat = mats[m.materials[0]]
        v, faces, normals = world_mesh(m)
        ply = os.path.join(tmp, m.name + ".ply")
        write_ply(ply, v, faces, normals)
        shape = {"type": "ply", "filename": ply, "face_normals": normals is None,
                 "bsdf": bsdf_of(mat, dielectric)}
        if mat["name"] in lights:  # Lambertian emitter, its front only: Le = M / pi
            shape["emitter"] = {"type": "area", "radiance": {
                "type": "rgb", "value": [x / math.pi for x in lights[mat["name"]]]}}
        scene[m.name] = shape
    return mi.load_dict(scene)


# ---------------------------------------------------------------------------
# rendering and error

def read_image(path):
    import mitsuba as mi
    import numpy as np
    return np.array(mi.Bitmap(path), dtype=np.float64)[:, :, :3]


def relmse(x, ref):
    """./r's render_compare: mean over pixels and channels of (x-ref)^2/(ref^2+0.01)"""
    import numpy as np
    return float(np.mean((x - ref) ** 2 / (ref * ref + 0.01)))


def child_cpu():
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def render_r(path, spp, seed, threads, tmp, cpu=None):
    """(seconds, image): the frame's line's wall-clock seconds; with cpu a
    list, the process's CPU seconds (all threads, its loading too) are
    appended to it"""
    out = os.path.join(tmp, "r_out")
    c0 = child_cpu()
    p = subprocess.run([R, "--set", "path_samples=%d" % spp, "--seed", str(seed),
                        "--threads", str(threads), "--format", "exr", "-f", "0:0", "-o", out, path],
                       cwd=ROOT, capture_output=True, text=True)
    if cpu is not None:
        cpu.append(child_cpu() - c0)
    if p.returncode:
        sys.exit("tools/mitsuba_bench.py: ./r failed: %s" % p.stderr.strip()[-400:])
    t = [float(m.group(2)) for m in map(LINE.match, p.stderr.splitlines()) if m][-1]
    return t, read_image(os.path.join(out, "frame_0000.exr"))


def render_mi(scene, spp, seed, cpu=None):
    """(seconds, image) of mi.render, wall clock; with cpu a list, this
    process's CPU seconds over the render (drjit's threads are its own)
    appended to it"""
    import drjit as dr
    import mitsuba as mi
    import numpy as np
    dr.sync_thread()
    t0, c0 = time.perf_counter(), time.process_time()
    img = mi.render(scene, spp=spp, seed=seed)
    dr.eval(img)
    dr.sync_thread()
    t = time.perf_counter() - t0
    if cpu is not None:
        cpu.append(time.process_time() - c0)
    return t, np.array(img, dtype=np.float64)


def render_mi_long(scene, spp, seed, chunk=256):
    """a long render in passes of `chunk` samples (memory), averaged"""
    import numpy as np
    acc, n, t = None, 0, 0.0
    while n < spp:
        k = min(chunk, spp - n)
        dt, img = render_mi(scene, k, seed * 1000003 + n)
        acc = img * k if acc is None else acc + img * k
        n += k
        t += dt
    return t, acc / spp


# ---------------------------------------------------------------------------
# the measurement

def interp_time(rows, target):
    """seconds to reach relMSE `target`, log-log between the ladder's rungs
    (None outside it)"""
    pts = sorted((r[1], r[2]) for r in rows)  # (seconds, relmse) by time
    for (t0, e0), (t1, e1) in zip(pts, pts[1:]):
        if (e0 - target) * (e1 - target) <= 0 and e0 != e1:
            a = (math.log(target) - math.log(e0)) / (math.log(e1) - math.log(e0))
            return math.exp(math.log(t0) + a * (math.log(t1) - math.log(t0)))
    return None


def measure_box(kind, a, tmp, log):
    import numpy as np
    sc, tde, cfg = box_scene(kind)
    d = os.path.join(tmp, sc.name)
    path = write_box(sc, tde, cfg, d, a.res)
    scene = mitsuba_scene(sc, path, d, a.res)
    th = a.threads
    res = {"kind": kind, "triangles": sum(len(m.faces) for m in sc.meshes),
           "load": [os.getloadavg()[0]]}
    # references: both renderers, same sample count
    t_r, ref_r = render_r(path, a.ref_spp, 1001, th, d)
    render_mi(scene, min(a.ref_spp, 256), 1)  # compile
    t_m, ref_m = render_mi_long(scene, a.ref_spp, 1001)
    res["ref_time"] = (t_r, t_m)
    res["agree"] = relmse(ref_r, ref_m)        # each against the other
    res["agree_r"] = relmse(ref_m, ref_r)
    res["mean"] = (float(ref_r.mean()), float(ref_m.mean()))
    ref = 0.5 * (ref_r + ref_m)
    res["ref_err"] = res["agree"] / 4
    log("%-8s references %d spp: ./r %.1f s, Mitsuba %.1f s; mean %.5f / %.5f; relMSE "
        "between them %.3g (the reference's own about %.3g)" %
        (kind, a.ref_spp, t_r, t_m, res["mean"][0], res["mean"][1], res["agree"],
         res["ref_err"]))
    rows = []  # (renderer, spp, seconds, relmse) medians
    raw = []
    for spp in a.ladder:
        render_mi(scene, spp, 2)  # warm-up: the kernel for this sample count
        got = {"r": ([], [], []), "mitsuba": ([], [], [])}
        # the two renderers alternate, so that whatever else loads the
        # machine meets both alike
        for run in range(a.runs):
            seed = 7 + 100 * run
            for who in ("r", "mitsuba"):
                if who == "r":
                    t, img = render_r(path, spp, seed, th, d, got[who][2])
                else:
                    t, img = render_mi(scene, spp, seed, got[who][2])
                e = relmse(img, ref)
                got[who][0].append(t)
                got[who][1].append(e)
                raw.append((who, spp, run, t, e, got[who][2][-1]))
        for who in ("r", "mitsuba"):
            secs = got[who][2] if a.clock == "cpu" else got[who][0]
            rows.append((who, spp, statistics.median(secs), statistics.median(got[who][1])))
        r1, m1 = rows[-2], rows[-1]
        cw = (statistics.median(got["r"][0]) / statistics.median(got["mitsuba"][0]),
              statistics.median(got["r"][2]) / statistics.median(got["mitsuba"][2]))
        log("%-8s %5d spp: ./r %.3f s relMSE %.4g | Mitsuba %.3f s relMSE %.4g | "
            "relMSE x time ./r/Mitsuba %.2f (time ./r/Mitsuba: wall %.2f, CPU %.2f)" %
            (kind, spp, r1[2], r1[3], m1[2], m1[3], r1[2] * r1[3] / (m1[2] * m1[3]), cw[0],
             cw[1]))
    res["rows"] = rows
    res["load"].append(os.getloadavg()[0])
    with open(os.path.join(a.data, "mitsuba_%s.csv" % kind), "w") as f:
        f.write("renderer,spp,run,seconds,relmse,cpu_seconds\n")
        for who, spp, run, t, e, c in raw:
            f.write("%s,%d,%d,%.6f,%.6g,%.6f\n" % (who, spp, run, t, e, c))
    if kind == "glass" and a.dielectric_check:
        dscene = mitsuba_scene(sc, path, d, a.res, dielectric=True)
        render_mi(dscene, 64, 1)
        t_d, ref_d = render_mi_long(dscene, a.ref_spp // 2, 2002)
        res["dielectric"] = (relmse(ref_d, ref), float(ref_d.mean()),
                             relmse(ref_m, ref), t_d)
        log("glass    Mitsuba's dielectric (Fresnel) %d spp: relMSE against the reference %.3g "
            "(the refractor's own reference: %.3g), mean %.5f" %
            (a.ref_spp // 2, res["dielectric"][0], res["dielectric"][2], res["dielectric"][1]))
    return res


def plot(res, a, title_extra):
    png = os.path.join(a.images, "mitsuba_%s.png" % res["kind"])
    csv = os.path.join(a.data, "mitsuba_%s.dat" % res["kind"])
    with open(csv, "w") as f:
        for who in ("r", "mitsuba"):
            f.write("# %s\n" % who)
            for w, spp, t, e in res["rows"]:
                if w == who:
                    f.write("%g %g %d\n" % (t, e, spp))
            f.write("\n\n")
    term = "pngcairo size 720,520" if "pngcairo" in subprocess.run(
        ["gnuplot", "-e", "set terminal"], capture_output=True, text=True).stderr else \
        "png size 720,520"
    gp = ["set terminal " + term, "set output '%s'" % png, "set termoption noenhanced",
          "set logscale xy", "set grid", "set key top right",
          "set xlabel 'seconds (%d threads each)'" % a.threads, "set ylabel 'relMSE'",
          "set title '%s box, %dx%d: relMSE against render time%s'" %
          (res["kind"], a.res, a.res, title_extra),
          "plot '%s' index 0 using 1:2 with linespoints lw 2 pt 7 title './r RM_PATH_TRACING', "
          "'%s' index 1 using 1:2 with linespoints lw 2 pt 5 title 'Mitsuba %s %s path', "
          "%g with lines dt 2 lc rgb 'gray' title 'the reference''s own relMSE'" %
          (csv, csv, MITSUBA_VERSION, VARIANT, res["ref_err"])]
    subprocess.run(["gnuplot"], input="\n".join(gp), text=True, check=True)
    return png


def ratios(res):
    """relMSE x time, ./r over Mitsuba: at equal samples per rung, and at
    equal error (Mitsuba's time to the same relMSE, interpolated)"""
    r = [x for x in res["rows"] if x[0] == "r"]
    m = [x for x in res["rows"] if x[0] == "mitsuba"]
    eq_spp = [(a[1], a[2] * a[3] / (b[2] * b[3])) for a, b in zip(r, m)]
    eq_err = []
    for _, spp, t, e in r:
        tm = interp_time([(x[0], x[2], x[3]) for x in m], e)
        if tm:
            eq_err.append((spp, e, t, tm, t / tm))
    return eq_spp, eq_err


def lo_hi(v):
    return "%.2f-%.2f" % (min(v), max(v)) if v else "n/a"


def write_doc(results, a, cpu):
    import drjit as dr
    with open(a.out, "w") as f:
        f.write("# The path tracer against Mitsuba 3\n\n")
        f.write("Measured by `make bench-mitsuba` (`tools/mitsuba_bench.py --res %d --ref-spp %d "
                "--runs %d`, also run by `make bench`) on %s, %s, %d cores (%s); Mitsuba %s "
                "(`%s`, drjit %s, %s), its `path` integrator with its defaults and the "
                "`independent` sampler, against `./r` `RM_PATH_TRACING` with its defaults "
                "(`accel bvh`, `sampler sobol`, `pt_mirror_nee 1`: next events through "
                "planar mirrors, so that the mirror box's light by way of the mirror is "
                "sampled rather than met by chance, and `pt_split 0`: each frame's pilot "
                "chooses how many ways a path branches at its first diffuse point, 2-4 on "
                "the diffuse and mirror boxes, 5-8 on the glass box; `path_samples`, the "
                "ladder's spp, counts camera paths; doc/pathtracing.md).  Both on all %d "
                "cores, in the same run; medians of %d runs per point (relMSE and seconds "
                "each the median; seconds %s).  Read the ratios: absolute times on this "
                "shared machine are noisy.\n\n" %
                (a.res, a.ref_spp, a.runs, a.date, os.uname().machine,
                 a.threads, cpu, MITSUBA_VERSION, VARIANT, dr.__version__,
                 os.path.basename(a.llvm or "libLLVM"),
                 a.threads, a.runs,
                 "the CPU seconds of all the renderer's threads (`--clock cpu`)"
                 if a.clock == "cpu" else "by the wall clock"))
        f.write("The renderers take turns at every rung (./r, Mitsuba, ./r, ...), so that "
                "other work on the machine meets both alike; the 1-minute load average at the "
                "start and the end of each box was %s (%d cores).\n\n" %
                (", ".join("%s %.1f / %.1f" % (r["kind"], r["load"][0], r["load"][-1])
                           for r in results), a.threads))
        f.write("**The scenes** are the project's area-lit Cornell box (`tools/mk3ds.py`'s "
                "`cornell(True)`, as in `scenes/cornell_area`), %dx%d, built for both "
                "renderers from the same Python numbers: *diffuse* is the walls and the tall "
                "box, Lambertian (the box's Phong highlight taken off), lit by the 2.5 x 2.5 "
                "area light of exitance 80; *mirror* adds the mirror quad (kr 1); *glass* adds "
                "the glass sphere (kt 1, ri 1.5, 320 smoothed triangles).  Mitsuba gets the "
                "same world-space vertices (float32, as the .3ds holds them) and faces as PLY "
                "meshes (the sphere with the vertex normals of its smoothing group, by "
                "`doc/conventions.md`'s rule), the camera at the position, target and "
                "horizontal field of view (48 degrees) that `./r --info` reports, the light as "
                "an `area` emitter of radiance M/pi from its front, `diffuse` for kd (the "
                "light's own kd 1 too), `conductor` with material `none` for the mirror, every "
                "BSDF `twosided` as every surface is in `./r`, and a box pixel filter.  "
                "The glass is a Python BSDF that does what `doc/conventions.md` says `./r` "
                "does: Snell's law, no Fresnel reflection, a mirror at total internal "
                "reflection, no 1/eta^2; Mitsuba's own `dielectric` reflects by Fresnel, "
                "which is different physics (below).\n\n" % (a.res, a.res))
        f.write("**The reference** of each box is the mean of a %d-path-per-pixel render of "
                "each renderer (seed 1001); the relMSE of the one against the other says how "
                "well they agree (for two independent unbiased renders of the same image it "
                "is the sum of their own errors, so the reference's own is about a quarter "
                "of it).  The ladder then renders %s paths per pixel with other seeds.  "
                "Timed: `./r`'s frame time (its `frame N: T s` line, without loading the "
                "scene and building its trees, or writing the image); Mitsuba's "
                "`mi.render()` until the image is evaluated, after an untimed render at the "
                "same sample count (kernel compilation, and `mi.load_dict`, are not timed; "
                "tracing the Python-side integrator on each call is).  relMSE is `./r`'s "
                "(`render_compare`): the mean over pixels and channels of (x - ref)^2 / (ref^2 "
                "+ 0.01), on linear values (`./r` writes OpenEXR half floats here).\n\n" %
                (a.ref_spp, ", ".join(str(s) for s in a.ladder)))
        f.write("## Do they render the same image?\n\n"
                "If both renderers converge to the same image, the relMSE of the one "
                "reference against the other is the sum of their own errors, noise alone; "
                "*from noise alone* is that sum as the ladder predicts it (each renderer's "
                "relMSE at its top rung, less the reference's own, times the top rung's "
                "samples over the reference's).  A relMSE between the two well above it "
                "would be a difference in what they render.\n\n"
                "| box | triangles | reference s: ./r | Mitsuba | image mean: ./r | Mitsuba | "
                "relMSE between the two | from noise alone | the reference's own (a quarter) "
                "|\n|---|---|---|---|---|---|---|---|---|\n")
        for r in results:
            top = max(x[1] for x in r["rows"])
            noise = sum(max(0.0, x[3] - r["ref_err"]) * top / a.ref_spp
                        for x in r["rows"] if x[1] == top)
            f.write("| %s | %d | %.1f | %.1f | %.5f | %.5f | %.3g | %.3g | %.3g |\n" %
                    (r["kind"], r["triangles"], r["ref_time"][0], r["ref_time"][1],
                     r["mean"][0], r["mean"][1], r["agree"], noise, r["ref_err"]))
        g = [r for r in results if "dielectric" in r]
        if g:
            r = g[0]
            e, mean, _, _ = r["dielectric"]
            top = max(x[1] for x in r["rows"])
            em = [x[3] for x in r["rows"] if x[0] == "mitsuba" and x[1] == top][0]
            # what a render of the refractor would show at that sample count
            noise = (em - r["ref_err"]) * top / (a.ref_spp // 2) + r["ref_err"]
            f.write("\nWith Mitsuba's own `dielectric` (int_ior 1.5: Fresnel reflection, and "
                    "the 1/eta^2 of radiance) instead of the refractor, %d paths per pixel: "
                    "relMSE %.3g against the glass box's reference, where noise alone would "
                    "give about %.3g; image mean %.5f against %.5f.  So the two glasses differ "
                    "measurably: `./r` reflects nothing at a glass surface (kt 1 refracts all "
                    "of it), Mitsuba's reflects 4 %% at normal incidence and all of it at "
                    "grazing angles.  The 1/eta^2 itself cancels here: every path that enters "
                    "the sphere leaves it again.  The other conventions checked agree "
                    "(the tables above): the area light's radiance M/pi from its front only, "
                    "the light's own kd 1, two-sided surfaces, the camera's horizontal field "
                    "of view, linear values.\n" %
                    (a.ref_spp // 2, e, noise, mean, 0.5 * sum(r["mean"])))
        f.write("\n## relMSE x time\n\n"
                "Per box and rung: seconds and relMSE of each renderer, and the ratio of "
                "their relMSE x time (`./r` over Mitsuba; below 1 is `./r` ahead: for an "
                "unbiased renderer relMSE x time is about constant, its inverse is the "
                "efficiency).  *At equal error*: the time Mitsuba needs for `./r`'s relMSE "
                "at that rung, interpolated log-log on its own ladder; the ratio of times is "
                "then the ratio of relMSE x time at matched error.\n\n")
        summary = []
        for r in results:
            eq_spp, eq_err = ratios(r)
            err = {spp: x for spp, *x in eq_err}
            f.write("### %s\n\n![relMSE against time, %s box](images/mitsuba_%s.png)\n\n" %
                    (r["kind"], r["kind"], r["kind"]))
            f.write("| spp | ./r s | ./r relMSE | Mitsuba s | Mitsuba relMSE | time ./r / "
                    "Mitsuba | relMSE ./r / Mitsuba | relMSE x time ./r / Mitsuba | at equal "
                    "error: Mitsuba s | ratio |\n|---|---|---|---|---|---|---|---|---|---|\n")
            rr = [x for x in r["rows"] if x[0] == "r"]
            mm = [x for x in r["rows"] if x[0] == "mitsuba"]
            for (_, spp, t, e), (_, _, tm, em), (_, q) in zip(rr, mm, eq_spp):
                x = err.get(spp)
                f.write("| %d | %.3f | %.4g | %.3f | %.4g | %.2f | %.2f | **%.2f** | %s | %s |\n"
                        % (spp, t, e, tm, em, t / tm, e / em, q,
                           "%.3f" % x[2] if x else "outside its ladder",
                           "**%.2f**" % x[3] if x else ""))
            f.write("\n")
            # the rungs where both are past their fixed costs and above the
            # reference's floor: relMSE at least 3x the reference's own
            good = [q for (spp, q), (_, _, _, e) in zip(eq_spp, rr) if e > 3 * r["ref_err"]
                    and spp >= 4]
            gerr = [x[3] for spp, *x in eq_err if x[0] > 3 * r["ref_err"] and spp >= 4]
            tr = [x[2] / y[2] for x, y in zip(rr, mm) if x[1] >= 4]
            er = [x[3] / y[3] for x, y in zip(rr, mm) if x[1] >= 4]
            summary.append((r["kind"], lo_hi(good), lo_hi(gerr),
                            statistics.median(good) if good else float("nan"),
                            statistics.median(gerr) if gerr else float("nan"),
                            statistics.median(tr), statistics.median(er)))
        f.write("## Summary\n\n"
                "relMSE x time, `./r` over Mitsuba, over the rungs from 4 paths per pixel "
                "whose relMSE is at least 3x the reference's own (below that the reference's "
                "noise, not the renderer's, is measured; at 1-2 paths fixed costs per frame "
                "weigh most); the issue's goal is 1 or less on every box.\n\n"
                "| box | at equal samples | median | at equal error | median | time at equal "
                "samples (median) | relMSE at equal samples (median) |\n"
                "|---|---|---|---|---|---|---|\n")
        for kind, s1, s2, m1, m2, tr, er in summary:
            f.write("| %s | %s | %.2f | %s | %.2f | %.2fx | %.2fx |\n" %
                    (kind, s1, m1, s2, m2, tr, er))
        f.write("\nThe data: `doc/data/mitsuba_<box>.csv` (every run: renderer, spp, run, "
                "seconds, relMSE, CPU seconds) and `.dat` (the medians the plots show).\n")
    return summary


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--res", type=int, default=256)
    ap.add_argument("--ref-spp", type=int, default=2048)
    ap.add_argument("--ladder", default="1,2,4,8,16,32,64,128,256")
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--boxes", default=",".join(BOXES))
    ap.add_argument("--threads", type=int, default=os.cpu_count())
    ap.add_argument("--clock", choices=("wall", "cpu"), default="wall",
                    help="time the renders by the wall clock (the default), or by the CPU "
                         "seconds of all their threads (./r's loading included); a core's "
                         "load moved both alike (doc/pathtracing.md)")
    ap.add_argument("--out", default=os.path.join(ROOT, "doc", "mitsuba.md"))
    ap.add_argument("--data", default=os.path.join(ROOT, "doc", "data"))
    ap.add_argument("--images", default=os.path.join(ROOT, "doc", "images"))
    ap.add_argument("--no-dielectric-check", dest="dielectric_check", action="store_false",
                    help="skip the render with Mitsuba's own dielectric")
    ap.add_argument("--doc-only", action="store_true",
                    help="rewrite the doc and plots from DATA/mitsuba.json, render nothing")
    ap.add_argument("--quick", action="store_true",
                    help="64x64, 256-spp references, ladder 1-16, 1 run, into build/mitsuba-quick "
                    "(a smoke test, not for the doc)")
    a = ap.parse_args()
    ensure_env()
    import drjit as dr
    import mitsuba as mi
    if mi.__version__ != MITSUBA_VERSION:
        print("note: Mitsuba %s, not %s" % (mi.__version__, MITSUBA_VERSION), file=sys.stderr)
    mi.set_variant(VARIANT)
    dr.set_thread_count(a.threads)
    register_refractor()
    if a.quick:
        a.res, a.ref_spp, a.ladder, a.runs = 64, 256, "1,4,16", 1
        q = os.path.join(ROOT, "build", "mitsuba-quick")
        a.out, a.data, a.images = os.path.join(q, "mitsuba.md"), q, q
    a.ladder = [int(x) for x in a.ladder.split(",")]
    for d in (a.data, a.images, os.path.dirname(a.out)):
        os.makedirs(d, exist_ok=True)
    if not os.path.exists(R):
        sys.exit("tools/mitsuba_bench.py: no %s (make r)" % R)
    cpu = cpu_name()

    def log(s):
        print(s, flush=True)

    import json
    saved = os.path.join(a.data, "mitsuba.json")
    keys = ("res", "ref_spp", "ladder", "runs", "threads", "clock")
    if a.doc_only:
        d = json.load(open(saved))
        results, cpu = d["results"], d["cpu"]
        for k in keys:  # a file from before --clock was timed by the wall clock
            setattr(a, k, d["args"].get(k, "wall" if k == "clock" else None))
        a.date, a.llvm = d["date"], d["llvm"]
    else:
        results = []
        a.date, a.llvm = time.strftime("%Y-%m-%d"), os.environ.get("DRJIT_LIBLLVM_PATH", "")
        with tempfile.TemporaryDirectory() as tmp:
            for kind in a.boxes.split(","):
                results.append(measure_box(kind, a, tmp, log))
                with open(saved, "w") as f:  # what the doc is written from
                    json.dump({"args": {k: getattr(a, k) for k in keys}, "cpu": cpu,
                               "date": a.date, "llvm": a.llvm, "results": results}, f, indent=1)
    for r in results:
        plot(r, a, "")
    for kind, s1, s2, m1, m2, _, _ in write_doc(results, a, cpu):
        log("%-8s relMSE x time ./r / Mitsuba: equal samples %s (median %.2f), equal error %s "
            "(median %.2f)" % (kind, s1, m1, s2, m2))
    log("wrote %s" % a.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
