"""What every tests/cli script shares: check() counts, summary() ends the
run with "N passed, N failed" and gives the exit status."""

counts = {"passed": 0, "failed": 0}


def check(cond, what):
    if cond:
        counts["passed"] += 1
    else:
        counts["failed"] += 1
        print("FAIL:", what)


def summary():
    print("%d passed, %d failed" % (counts["passed"], counts["failed"]))
    return 1 if counts["failed"] else 0


def run_all(prefix, tests):
    """each test(tmp) in a fresh temporary directory, removed afterwards"""
    import shutil
    import tempfile
    tmp = tempfile.mkdtemp(prefix=prefix)
    try:
        for t in tests:
            t(tmp)
    finally:
        shutil.rmtree(tmp)
    return summary()
