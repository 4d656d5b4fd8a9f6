#!/usr/bin/env python3
"""A stand-in for ./r that the farm tools run as R=tests/cli/farm_fault.py
(tests/cli/test_farm.py): it runs the real renderer, R_REAL, and injects
one fault into the first job whose arguments match R_FAULT_MATCH, once
per R_FAULT_MARK (a file it creates; later matching jobs run untouched).
R_FAULT_MATCH is a list of argument sequences separated by ";", each of
which must be in the arguments in that order, in any place: e.g.
"--load-photons;-f 2:2" is frame 2's render from the saved maps.

    R_FAULT=kill   SIGKILL the renderer at its first "progress:" line, in
                   the middle of its frame (a worker or node dying)
    R_FAULT=stop   SIGSTOP it there and leave it stopped, for the test to
                   cancel (scancel) while it is mid-frame

R_FAULT_MARK then holds "JOBID PID EVENT": the Slurm job (ARRAYJOB_TASK
for an array task, which is what scancel takes; - outside Slurm),
the renderer's pid and what was done ("killed", "stopped", or "no
progress line" when it ended before any).  The renderer's stderr is
passed on line by line; the exit status is the renderer's (128 + signal
when a signal ended it).
"""
import os
import signal
import subprocess
import sys

real = os.environ["R_REAL"]
args = sys.argv[1:]
mark = os.environ.get("R_FAULT_MARK", "")
fault = os.environ.get("R_FAULT", "kill")


def has(seq):
    n = len(seq)
    return any(args[i:i + n] == seq for i in range(len(args) - n + 1))


match = [m.split() for m in os.environ.get("R_FAULT_MATCH", "").split(";") if m.split()]
victim = False
if mark and match and all(has(m) for m in match):
    try:
        os.close(os.open(mark, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644))
        victim = True
    except FileExistsError:
        pass
if not victim:
    os.execv(real, [real] + args)

p = subprocess.Popen([real] + args, stderr=subprocess.PIPE)


def note(event):
    tmp = mark + ".tmp"
    with open(tmp, "w") as f:
        e = os.environ
        job = e.get("SLURM_JOB_ID", "-")
        if "SLURM_ARRAY_TASK_ID" in e:
            job = "%s_%s" % (e["SLURM_ARRAY_JOB_ID"], e["SLURM_ARRAY_TASK_ID"])
        f.write("%s %d %s\n" % (job, p.pid, event))
    os.rename(tmp, mark)


done = False
for line in p.stderr:
    sys.stderr.buffer.write(line)
    sys.stderr.flush()
    if not done and line.startswith(b"progress:"):
        done = True
        if fault == "stop":
            os.kill(p.pid, signal.SIGSTOP)
            note("stopped")
        else:
            os.kill(p.pid, signal.SIGKILL)
            note("killed")
rc = p.wait()
if not done:
    note("no progress line")
sys.exit(128 - rc if rc < 0 else rc)
