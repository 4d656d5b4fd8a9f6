#!/usr/bin/env python3
"""Rendering beyond one process, under faults (issue 15).

    python3 -m pytest tests/cli/test_farm.py [--r ./r] [-k NAME]   (tests/cli/conftest.py)

An animation in a photon mode with temporal filtering (tf_caustic, 4
frames that read the maps of 5) is rendered by tools/farm-parallel (GNU
parallel) and tools/farm-slurm (a one-node Slurm cluster that the test
starts on localhost: munged, slurmctld and slurmd in a temporary
directory), and a worker is killed in the middle of a frame
(tests/cli/farm_fault.py: SIGKILL, or SIGSTOP then scancel).  Checked:
the failed run says so; every frame it left is whole (the pixels of one
./r process rendering the whole animation); a frame that misses rows is
never joined (./r --join); the same command again renders only what is
missing (the skipped and rendered jobs are counted) and then every frame
is the single process's bits; the frame array starts after every map is
written (afterok).

The Slurm part is skipped, with a message, when Slurm is not installed
(tools/install-deps installs it); R_SLURM=1 (make check-slurm) makes that
a failure, R_SLURM=0 skips it.  """
import os
import re
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
R = None  # the binary under test: conftest.py binds it (pytest --r PATH, default ./r)
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from harness import frame_pixels  # noqa: E402

TF_CAUSTIC = os.path.join(ROOT, "scenes", "tf_caustic", "tf_caustic.3ds")
FAULT = os.path.join(ROOT, "tests", "cli", "farm_fault.py")
FARM_PARALLEL = os.path.join(ROOT, "tools", "farm-parallel")
FARM_SLURM = os.path.join(ROOT, "tools", "farm-slurm")
# 24x18 pixels, small maps, a temporal window of 3: frames 0-3 read the
# maps of frames 0-4
OPTS = ["--set", "res_x=24", "--set", "res_y=18", "--set", "max_photon_count=2000",
        "--set", "max_caustic_photon_count=1000",
        "--set", "temporal_filter_type=TEMPORAL_FILTER_SIMPLE",
        "--set", "temporal_filter_size=3", "--seed", "7", "--threads", "1"]
RANGE = "0:3"
FRAMES = ["frame_%04d.hdr" % f for f in range(4)]
MAPS = ["photons_%04d.phm" % f for f in range(5)]
HEIGHT = 18
SINGLE = {}


@pytest.fixture(scope="module", autouse=True)
def single_folder(tmp_path_factory):
    """the folder of the one-process reference frames, rendered once for the
    module by the first test that compares with them"""
    SINGLE.clear()
    SINGLE["base"] = str(tmp_path_factory.mktemp("farm_single"))
    yield
    shutil.rmtree(SINGLE["base"], ignore_errors=True)


def single(tmp):
    """the frames of one ./r process rendering the whole range"""
    if "dir" not in SINGLE:
        d = os.path.join(SINGLE["base"], "single")
        p = subprocess.run([R, "-o", d, "-f", RANGE] + OPTS + [TF_CAUSTIC], capture_output=True,
                           text=True)
        assert p.returncode == 0 and frames(d) == FRAMES, ("one process renders frames %s: %s"
                % (RANGE, p.stderr[-300:]))
        SINGLE["dir"] = d
    return SINGLE["dir"]


def frames(d):
    """the frames and row parts in d (no hidden temporaries)"""
    return sorted(f for f in os.listdir(d) if f.startswith("frame_")) if os.path.isdir(d) else []


def whole(tmp, d, names=None):
    """the frames in d (or those named) are the single process's pixels"""
    ref = single(tmp)
    names = [n for n in frames(d) if ".rows_" not in n] if names is None else names
    return all(os.path.exists(os.path.join(d, n)) and
               frame_pixels(os.path.join(d, n)) == frame_pixels(os.path.join(ref, n))
               for n in names)


def rendered(log):
    """how many frames (or row parts) a log says were rendered and skipped"""
    return (len(re.findall(r"^frame -?\d+: [0-9.]+ s,", log, re.M)),
            log.count("skipped (--resume)"))


def fault_env(tmp, name, kind, match):
    """R= the fault injector: the first job matching `match` gets `kind`"""
    mark = os.path.join(tmp, name + ".fault")
    return mark, dict(os.environ, R=FAULT, R_REAL=R, R_FAULT=kind, R_FAULT_MATCH=match,
                      R_FAULT_MARK=mark)


def read_mark(mark):
    try:
        return open(mark).read().split(None, 2)
    except OSError:
        return []


# ---- GNU parallel ----------------------------------------------------------

def test_parallel_kill(tmp):
    """farm-parallel -j 2: the job of frame 2's render is killed (SIGKILL)
    mid-frame; parallel stops (--halt now,fail=1) and fails; the frames
    there are whole and frame 2 is not there; the same command again
    renders exactly the missing frames, skips the maps and the rest, and
    every frame is the single process's bits"""
    if not shutil.which("parallel"):
        pytest.fail("GNU parallel is installed (tools/install-deps)")
    out = os.path.join(tmp, "par")
    mark, env = fault_env(tmp, "par", "kill", "--load-photons;-f 2:2")
    cmd = [FARM_PARALLEL, "-j", "2", "-f", RANGE, "-o", out, TF_CAUSTIC] + OPTS
    p = subprocess.run(cmd, capture_output=True, text=True, env=env)
    m = read_mark(mark)
    assert p.returncode != 0 and m[2:] == ["killed\n"], (
            "a worker killed mid-frame fails the run: rc %d, %r" % (p.returncode, m))
    left = frames(out)
    assert ("frame_0002.hdr" not in left and whole(tmp, out) and
            sorted(os.listdir(os.path.join(out, "photons"))) == MAPS), (
            "after the kill every frame there is whole, frame 2 is missing: %s" % left)
    p = subprocess.run(cmd, capture_output=True, text=True, env=env)
    done, skipped = rendered(p.stderr)
    assert (p.returncode == 0 and done == len(FRAMES) - len(left) and
            skipped == len(MAPS) + len(left)), (
            "the rerun renders only the %d missing frames: %d rendered, %d skipped: %s"
            % (len(FRAMES) - len(left), done, skipped, p.stderr[-300:]))
    assert frames(out) == FRAMES and whole(tmp, out), ("and then every frame is the single "
            "process's bits: %s" % frames(out))


def test_parallel_rows_kill(tmp):
    """farm-parallel -r 3 -j 1: the job of the last rows of frame 1 is
    killed mid-part; ./r --join then joins frame 0 and not frame 1, whose
    rows 12-17 are missing (issue 15, defect 1), and keeps its parts; the
    rerun renders only the missing parts and joins every frame to the
    single process's bits"""
    out = os.path.join(tmp, "rows")
    mark, env = fault_env(tmp, "rows", "kill", "--rows 12:17;-f 1:1")
    cmd = [FARM_PARALLEL, "-j", "1", "-r", "3", "-f", RANGE, "-o", out, TF_CAUSTIC] + OPTS
    p = subprocess.run(cmd, capture_output=True, text=True, env=env)
    parts = lambda f: ["frame_%04d.rows_%s_of_18.hdr" % (f, r) for r in ("0-5", "6-11", "12-17")]
    assert (p.returncode != 0 and read_mark(mark)[2:] == ["killed\n"] and
            frames(out) == sorted(parts(0) + parts(1)[:2])), (
            "the last part of frame 1 killed mid-part: the parts before it are there: %s"
            % frames(out))
    j = subprocess.run([R, "--join", out], capture_output=True, text=True)
    assert (j.returncode == 1 and "rows 12-17" in j.stderr and
            "frame_0001.hdr" not in frames(out) and set(parts(1)[:2]) <= set(frames(out))), (
            "--join does not join frame 1, which misses rows 12-17, and keeps its parts "
            "(defect 1): rc %d, %s, %s" % (j.returncode, j.stderr.strip(), frames(out)))
    assert "frame_0000.hdr" in frames(out) and whole(tmp, out, ["frame_0000.hdr"]), (
            "--join joins frame 0, whose parts are all there, to the single process's bits")
    p = subprocess.run(cmd, capture_output=True, text=True, env=env)
    done, skipped = rendered(p.stderr)
    # 5 maps, frame 0 joined (3 parts), frame 1's first 2 parts
    assert p.returncode == 0 and (done, skipped) == (1 + 2 * 3, 5 + 3 + 2), (
            "the rerun renders only the 7 missing parts: %d rendered, %d skipped: %s"
            % (done, skipped, p.stderr[-300:]))
    assert frames(out) == FRAMES and whole(tmp, out), (
            "and joins every frame to the single process's bits: %s" % frames(out))


# ---- Slurm -----------------------------------------------------------------

def sbin(name):
    return shutil.which(name) or shutil.which(name, path="/usr/sbin:/sbin")


def free_ports(n):
    """n TCP ports free on 127.0.0.1 (held together while chosen)"""
    socks = [socket.socket() for _ in range(n)]
    for s in socks:
        s.bind(("127.0.0.1", 0))
    ports = [s.getsockname()[1] for s in socks]
    for s in socks:
        s.close()
    return ports


class Slurm:
    """munged, slurmctld and slurmd of a one-node cluster on localhost,
    all files in a temporary directory, run as the current user (SlurmUser
    = SlurmdUser = that user) without cgroups or accounting"""

    def __init__(self):
        self.dir = tempfile.mkdtemp(prefix="r_slurm_")
        os.chmod(self.dir, 0o755)   # munged: the socket's folders must be searchable by all
        self.procs = []
        self.conf = os.path.join(self.dir, "slurm.conf")
        self.env = {k: v for k, v in os.environ.items() if not k.startswith("SLURM_")}
        self.env["SLURM_CONF"] = self.conf
        self.node = socket.gethostname().split(".")[0]
        self.why = ""

    def path(self, *p):
        return os.path.join(self.dir, *p)

    def daemon(self, name, args):
        log = open(self.path(name + ".out"), "w")
        self.procs.append(subprocess.Popen(args, stdout=log, stderr=subprocess.STDOUT,
                                           env=self.env, stdin=subprocess.DEVNULL))

    def wait(self, what, cond, timeout=30):
        end = time.time() + timeout
        while time.time() < end:
            if any(p.poll() is not None for p in self.procs):
                break
            if cond():
                return True
            time.sleep(0.2)
        self.why = "%s: not within %d s; %s" % (what, timeout, self.logs())
        return False

    def logs(self):
        out = []
        for f in sorted(os.listdir(self.dir)):
            if f.endswith((".log", ".out")):
                text = open(self.path(f), errors="replace").read()
                out.append("%s: %s" % (f, text[-600:]))
        return "\n".join(out)

    def start(self):
        """True when the node is idle; else self.why says what failed"""
        os.makedirs(self.path("munge"), mode=0o700)
        os.makedirs(self.path("run"), mode=0o755)
        key = self.path("munge", "munge.key")
        with open(key, "wb") as f:
            f.write(os.urandom(128))
        os.chmod(key, 0o600)
        sock = self.path("run", "munge.sock")
        self.daemon("munged", [sbin("munged"), "-F", "-S", sock, "--key-file", key,
                               "--log-file", self.path("munged.log"),
                               "--pid-file", self.path("munge", "munged.pid"),
                               "--seed-file", self.path("munge", "munged.seed")])

        def munge_ok():
            c = subprocess.run("munge -n -S '%s' | unmunge -S '%s'" % (sock, sock), shell=True,
                               capture_output=True, text=True)
            return c.returncode == 0 and "Success" in c.stdout
        if not self.wait("munged answers", munge_ok):
            return False
        import pwd
        user = pwd.getpwuid(os.getuid()).pw_name
        for d in ("state", "spool"):
            os.makedirs(self.path(d))
        ctld_port, d_port = free_ports(2)
        with open(self.conf, "w") as f:
            f.write("\n".join([
                "ClusterName=rtest",
                "SlurmctldHost=%s(127.0.0.1)" % self.node,
                "SlurmctldPort=%d" % ctld_port,
                "SlurmdPort=%d" % d_port,
                "SlurmUser=%s" % user, "SlurmdUser=%s" % user,
                "AuthType=auth/munge", "CredType=cred/munge",
                "AuthInfo=socket=%s" % sock,
                "StateSaveLocation=%s" % self.path("state"),
                "SlurmdSpoolDir=%s" % self.path("spool"),
                "SlurmctldPidFile=%s" % self.path("slurmctld.pid"),
                "SlurmdPidFile=%s" % self.path("slurmd.pid"),
                "SlurmctldLogFile=%s" % self.path("slurmctld.log"),
                "SlurmdLogFile=%s" % self.path("slurmd.log"),
                # no cgroups, no accounting: nothing outside this directory
                "ProctrackType=proctrack/linuxproc", "TaskPlugin=task/none",
                "JobAcctGatherType=jobacct_gather/none",
                "AccountingStorageType=accounting_storage/none", "JobCompType=jobcomp/none",
                "SwitchType=switch/none", "MpiDefault=none", "MailProg=/bin/true",
                "SchedulerType=sched/builtin",
                # the main scheduler every second instead of every minute
                "SchedulerParameters=sched_interval=1,batch_sched_delay=0",
                "SelectType=select/cons_tres", "SelectTypeParameters=CR_Core",
                "ReturnToService=2", "MinJobAge=600", "KillWait=2",
                "SlurmctldDebug=info", "SlurmdDebug=info",
                "NodeName=%s NodeAddr=127.0.0.1 CPUs=2 RealMemory=1000 State=UNKNOWN" % self.node,
                "PartitionName=rtest Nodes=%s Default=YES MaxTime=INFINITE State=UP" % self.node,
                ""]))
        self.daemon("slurmctld", [sbin("slurmctld"), "-D", "-f", self.conf])
        self.daemon("slurmd", [sbin("slurmd"), "-D", "-f", self.conf, "-N", self.node])

        def idle():
            c = subprocess.run(["sinfo", "-h", "-o", "%T"], capture_output=True, text=True,
                               env=self.env)
            return c.stdout.strip() == "idle"
        return self.wait("the node is idle (sinfo)", idle)

    def stop(self):
        import pwd
        subprocess.run(["scancel", "--quiet", "-u", pwd.getpwuid(os.getuid()).pw_name],
                       env=self.env,
                       capture_output=True, timeout=30)
        for p in reversed(self.procs):
            if p.poll() is None:
                p.terminate()
                try:
                    p.wait(15)
                except subprocess.TimeoutExpired:
                    p.kill()
                    p.wait()
        shutil.rmtree(self.dir, ignore_errors=True)

    def jobs(self, jid):
        """{(array task id): {field: value}} of a job, from scontrol"""
        c = subprocess.run(["scontrol", "-o", "show", "job", jid], capture_output=True,
                           text=True, env=self.env)
        res = {}
        for line in c.stdout.splitlines():
            d = dict(w.split("=", 1) for w in line.split() if "=" in w)
            res[d.get("ArrayTaskId", "")] = d
        return res


def farm_slurm(cluster, env, args, timeout=180):
    """tools/farm-slurm -w args: (returncode, stderr, {kind: job id})"""
    p = subprocess.run([FARM_SLURM, "-w"] + args, capture_output=True, text=True,
                       env=dict(env, SLURM_CONF=cluster.conf), timeout=timeout)
    ids = dict(l.split() for l in p.stdout.splitlines() if len(l.split()) == 2)
    return p.returncode, p.stderr, ids


def slurm_logs(out, jid):
    d = os.path.join(out, "slurm")
    return "".join(open(os.path.join(d, f)).read() for f in sorted(os.listdir(d))
                   if "_%s_" % jid in f)


def slurm_run(tmp, cluster):
    """farm-slurm -w: the photon array, then the frame array (afterok: it
    starts after every map is written), to the single process's bits"""
    out = os.path.join(tmp, "slurm")
    env = dict(cluster.env, R=R)
    rc, err, ids = farm_slurm(cluster, env, ["-f", RANGE, "-o", out, TF_CAUSTIC] + OPTS)
    assert rc == 0 and "every task completed" in err and sorted(ids) == ["frames", "photons"], (
            "farm-slurm runs the two arrays: rc %d %s %s" % (rc, ids, err[-300:] +
                                                            cluster.logs()[-1500:]))
    assert (frames(out) == FRAMES and whole(tmp, out) and
            sorted(os.listdir(os.path.join(out, "photons"))) == MAPS), (
            "and the frames are the single process's bits: %s" % frames(out))
    if sorted(ids) != ["frames", "photons"]:
        return
    ph, fr = cluster.jobs(ids["photons"]), cluster.jobs(ids["frames"])
    ends = [t["EndTime"] for t in ph.values()]
    starts = [t["StartTime"] for t in fr.values()]
    assert (len(ph) == 5 and len(fr) == 4 and max(ends) <= min(starts) and
            all(t["JobState"] == "COMPLETED" for t in list(ph.values()) + list(fr.values()))), (
            "5 photon tasks, then 4 frame tasks after the last map: %s <= %s" % (ends, starts))


def slurm_negative(tmp, cluster):
    """frames before 0: the photon files of frames -2 and -1 are named as
    the renderer names them (photons_-0002.phm), so that a rerun finds them
    written and submits no photon task (issue 22: printf %04d made
    photons_-002.phm, and every rerun traced them again)"""
    out = os.path.join(tmp, "slurm_negative")
    env = dict(cluster.env, R=R)
    args = ["-f", "-2:-1", "-o", out, TF_CAUSTIC] + OPTS
    rc, err, ids = farm_slurm(cluster, env, args)
    maps = sorted(os.listdir(os.path.join(out, "photons"))) if rc == 0 else []
    assert rc == 0 and "photons_-0002.phm" in maps and "photons_-0001.phm" in maps, (
            "farm-slurm renders frames -2 and -1: rc %d %s %s" % (rc, maps, err[-300:]))
    rc, err, ids = farm_slurm(cluster, env, args)
    assert rc == 0 and sorted(ids) == ["frames"] and "are all written" in err, (
            "the rerun submits no photon task: %s %s" % (ids, err[-300:]))


def slurm_cancel(tmp, cluster):
    """scancel of the task rendering frame 2, while it is stopped in the
    middle of the frame: farm-slurm -w fails naming it; the other frames
    are whole; the same command again submits no photon task (every map is
    there), renders frame 2 only and skips the others"""
    out = os.path.join(tmp, "slurm_cancel")
    mark, env = fault_env(tmp, "slurm_cancel", "stop", "--load-photons;-f 2:2")
    env = dict(cluster.env, **{k: env[k] for k in ("R", "R_REAL", "R_FAULT", "R_FAULT_MATCH",
                                                   "R_FAULT_MARK")})
    args = ["-f", RANGE, "-o", out, TF_CAUSTIC] + OPTS
    p = subprocess.Popen([FARM_SLURM, "-w"] + args, stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True, env=env)
    end = time.time() + 120
    while time.time() < end and len(read_mark(mark)) < 3 and p.poll() is None:
        time.sleep(0.2)
    m = read_mark(mark)
    assert m[2:] == ["stopped\n"] and "frame_0002.hdr" not in frames(out), (
            "the task of frame 2 is stopped mid-frame: %r" % m)
    if m[2:] == ["stopped\n"]:
        subprocess.run(["scancel", m[0]], env=cluster.env)
    try:
        stdout, err = p.communicate(timeout=120)
    except subprocess.TimeoutExpired:
        p.kill()
        stdout, err = p.communicate()
    ids = dict(l.split() for l in stdout.splitlines() if len(l.split()) == 2)
    assert (p.returncode == 1 and re.search(r"r-frames %s_2 (CANCELLED|FAILED)" % ids.get("frames"),
                                            err)), (
            "farm-slurm -w fails, naming the cancelled task: rc %s %s" % (p.returncode, err[-300:]))
    left = frames(out)
    assert "frame_0002.hdr" not in left and len(left) == 3 and whole(tmp, out), (
            "the other frames are whole, frame 2 is not there: %s" % left)
    rc, err, ids = farm_slurm(cluster, env, args)
    done, skipped = rendered(slurm_logs(out, ids.get("frames")))
    assert (rc == 0 and sorted(ids) == ["frames"] and "are all written" in err and
            (done, skipped) == (1, 3)), (
            "the rerun submits no photon task and renders frame 2 only: %s, %d rendered, "
            "%d skipped: %s" % (ids, done, skipped, err[-300:]))
    assert frames(out) == FRAMES and whole(tmp, out), (
            "and then every frame is the single process's bits: %s" % frames(out))


def slurm_rows_kill(tmp, cluster):
    """farm-slurm -r 2: the task of frame 1's rows 9-17 is killed (SIGKILL)
    mid-part; the join job never runs (afterok); ./r --join does not join
    frame 1 (defect 1); the rerun renders that part only and joins every
    frame to the single process's bits"""
    out = os.path.join(tmp, "slurm_rows")
    os.makedirs(out)
    # the maps of the first run: only the frame and join steps run here
    shutil.copytree(os.path.join(tmp, "slurm", "photons"), os.path.join(out, "photons"))
    mark, env = fault_env(tmp, "slurm_rows", "kill", "--rows 9:17;-f 1:1")
    env = dict(cluster.env, **{k: env[k] for k in ("R", "R_REAL", "R_FAULT", "R_FAULT_MATCH",
                                                   "R_FAULT_MARK")})
    args = ["-r", "2", "-f", RANGE, "-o", out, TF_CAUSTIC] + OPTS
    rc, err, ids = farm_slurm(cluster, env, args)
    assert (rc == 1 and read_mark(mark)[2:] == ["killed\n"] and
            re.search(r"r-frames %s_3 FAILED" % ids.get("frames"), err) and
            re.search(r"r-join %s CANCELLED" % ids.get("join"), err)), (
            "a part killed mid-part: its task failed and the join never ran: rc %d %s"
            % (rc, err[-400:]))
    parts = [f for f in frames(out) if ".rows_" in f]
    assert len(parts) == 7 and "frame_0001.rows_9-17_of_18.hdr" not in parts, (
            "7 parts of 8 are there: %s" % parts)
    j = subprocess.run([R, "--join", out], capture_output=True, text=True)
    assert (j.returncode == 1 and "rows 9-17" in j.stderr and
            "frame_0001.hdr" not in frames(out) and
            "frame_0001.rows_0-8_of_18.hdr" in frames(out) and
            whole(tmp, out, ["frame_0000.hdr", "frame_0002.hdr", "frame_0003.hdr"])), (
            "--join joins the 3 whole frames, not frame 1, which misses rows 9-17 (defect 1): "
            "rc %d, %s, %s" % (j.returncode, j.stderr.strip(), frames(out)))
    rc, err, ids = farm_slurm(cluster, env, args)
    done, skipped = rendered(slurm_logs(out, ids.get("frames")))
    assert rc == 0 and (done, skipped) == (1, 7), (
            "the rerun renders only the missing part: %d rendered, %d skipped: %s"
            % (done, skipped, err[-300:]))
    assert frames(out) == FRAMES and whole(tmp, out), (
            "and joins every frame to the single process's bits: %s" % frames(out))


def test_slurm(tmp):
    flag = os.environ.get("R_SLURM", "")
    if flag == "0":
        pytest.skip("the Slurm tests (R_SLURM=0)")
    missing = [n for n in ("munged", "slurmctld", "slurmd") if not sbin(n)] + \
              [n for n in ("munge", "sbatch", "squeue", "scontrol", "scancel") if not shutil.which(n)]
    if missing:
        if flag == "1":
            pytest.fail("Slurm is installed (tools/install-deps): missing %s" % missing)
        else:
            pytest.skip("the Slurm tests: %s not installed (tools/install-deps installs them; "
                        "R_SLURM=1 makes this a failure)" % " ".join(missing))
    cluster = Slurm()
    try:
        ok = cluster.start()
        assert ok, "a one-node Slurm starts on localhost: " + cluster.why
        if ok:
            slurm_run(tmp, cluster)
            slurm_negative(tmp, cluster)
            slurm_cancel(tmp, cluster)
            slurm_rows_kill(tmp, cluster)
    finally:
        cluster.stop()


if __name__ == "__main__":
    import harness
    sys.exit(harness.main(__file__))
