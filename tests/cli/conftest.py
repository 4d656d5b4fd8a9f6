"""pytest's fixtures for the command-line tests (tests/cli/test_*.py).

    python3 -m pytest tests/cli                          every file, on ./r
    python3 -m pytest tests/cli/test_stage.py -k environment
    python3 -m pytest tests/cli/test_faults.py --r build/asan/r
    python3 -m pytest tests/cli/test_stability.py --r-float build/float/r

--r PATH is the binary under test (default ./r of the repository root);
every test module's global R is bound to it for that module's tests, so the
modules' helpers (run(), info(), ...) call it.  --r-float names the
single-precision build that test_stability.py runs as well (default
$R_FLOAT).  A sanitizer build is recognised by its runtime's symbols: the
asan fixture (and each module's global ASAN) says the binary is an ASan
build, where the slow cases are left out, and the runs get the sanitizers'
environment: ASAN_OPTIONS=detect_leaks=1, LSAN_OPTIONS with
tests/lsan.supp (Mesa's own leak), TSAN_OPTIONS=halt_on_error=1; values
already in the environment win.  tmp is a fresh scratch folder per test
(pytest's tmp_path, as a string), removed when the test passes and kept,
under pytest's basetemp, when it fails.

A test that takes an argument `mode` runs once per render mode of the
binary under test (pytest_generate_tests below), in the order of
`./r --list-modes`: the renderer's one list of its modes (cfg.h), so a new
mode is tested wherever its peers are.  list_modes(R) gives the same list
to a test module.
"""
import os
import shutil
import subprocess

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
LSAN_SUPP = os.path.join(ROOT, "tests", "lsan.supp")


def pytest_addoption(parser):
    parser.addoption("--r", default=os.path.join(ROOT, "r"), metavar="PATH",
                     help="the ./r binary under test (default: the repository's ./r)")
    parser.addoption("--r-float", default=os.environ.get("R_FLOAT") or None, metavar="PATH",
                     help="the single-precision build (KD_FLOAT) that test_stability.py "
                          "also runs (default: $R_FLOAT, else none)")


def sanitizer(path):
    """'asan', 'tsan' or None: the sanitizer runtime linked into a binary"""
    with open(path, "rb") as f:
        data = f.read()
    if b"__asan_init" in data:
        return "asan"
    if b"__tsan_init" in data:
        return "tsan"
    return None


_modes = {}


def list_modes(binary):
    """the render modes of `binary`, one per line of its --list-modes"""
    binary = os.path.abspath(binary)
    if binary not in _modes:
        p = subprocess.run([binary, "--list-modes"], capture_output=True, text=True)
        modes = p.stdout.split()
        assert p.returncode == 0 and modes and all(m.startswith("RM_") for m in modes), (
                "%s --list-modes prints the modes: %r" % (binary, p.stdout + p.stderr))
        _modes[binary] = modes
    return list(_modes[binary])


def pytest_generate_tests(metafunc):
    """parametrizes a test's `mode` over the modes of the binary under test"""
    if "mode" in metafunc.fixturenames:
        path = os.path.abspath(metafunc.config.getoption("--r"))
        if not os.access(path, os.X_OK):
            pytest.exit("no binary to test at %s (make it, or give --r PATH)" % path,
                        returncode=2)
        metafunc.parametrize("mode", list_modes(path))


@pytest.fixture(scope="session")
def r(request):
    """the absolute path of the binary under test"""
    path = os.path.abspath(request.config.getoption("--r"))
    if not os.access(path, os.X_OK):
        pytest.exit("no binary to test at %s (make it, or give --r PATH)" % path, returncode=2)
    return path


@pytest.fixture(scope="session")
def r_float(request):
    """the single-precision build's path, or None"""
    p = request.config.getoption("--r-float")
    return os.path.abspath(p) if p else None


@pytest.fixture(scope="session")
def sanitized(r):
    return sanitizer(r)


@pytest.fixture(scope="session")
def asan(sanitized):
    """the binary under test is an AddressSanitizer build"""
    return sanitized == "asan"


@pytest.fixture(scope="session")
def sanitizer_env(sanitized):
    """the environment entries a sanitizer build runs with"""
    env = {"ASAN_OPTIONS": "detect_leaks=1", "LSAN_OPTIONS": "suppressions=" + LSAN_SUPP}
    if sanitized == "tsan":
        env = {"TSAN_OPTIONS": "halt_on_error=1"}
    return {k: v for k, v in env.items() if k not in os.environ}


@pytest.fixture(scope="module", autouse=True)
def _binary(request, r, r_float, asan, sanitizer_env):
    """binds the module's R (and ASAN, R_FLOAT) and sets the sanitizers'
    environment for its tests; both are undone after the module"""
    with pytest.MonkeyPatch.context() as mp:
        mod = request.module
        mp.setattr(mod, "R", r, raising=False)
        mp.setattr(mod, "ASAN", asan, raising=False)
        mp.setattr(mod, "R_FLOAT", r_float, raising=False)
        for k, v in sanitizer_env.items():
            mp.setenv(k, v)
        yield


@pytest.fixture
def not_asan(asan):
    """skips a test that the ASan build leaves out (too slow there)"""
    if asan:
        pytest.skip("left out under ASan (slow)")


@pytest.hookimpl(tryfirst=True, hookwrapper=True)
def pytest_runtest_makereport(item, call):
    """each phase's report on the item, for tmp to see whether it passed"""
    outcome = yield
    rep = outcome.get_result()
    setattr(item, "rep_" + rep.when, rep)


@pytest.fixture
def tmp(request, tmp_path):
    """a fresh scratch folder for one test (a str); kept when the test fails"""
    yield str(tmp_path)
    rep = getattr(request.node, "rep_call", None)
    if rep is not None and rep.passed:
        shutil.rmtree(str(tmp_path), ignore_errors=True)


# with -o enable_assertion_pass_hook=true: how many asserts passed, per test
# file (to set beside the "N passed" that the scripts these tests were
# printed); R_ASSERT_LOG=FILE also appends "binary<TAB>cwd<TAB>test<TAB>assert"
# lines
_passed = {}


def pytest_assertion_pass(item, lineno, orig, expl):
    f = os.path.basename(str(item.fspath))
    _passed[f] = _passed.get(f, 0) + 1
    log = os.environ.get("R_ASSERT_LOG")
    if log:
        with open(log, "a") as fh:
            fh.write("%s\t%s\t%s\t%s\n" % (item.config.getoption("--r"), os.getcwd(),
                                            item.nodeid, " ".join(orig.split())))


def pytest_terminal_summary(terminalreporter, exitstatus, config):
    if config.getini("enable_assertion_pass_hook"):
        for f, n in sorted(_passed.items()):
            terminalreporter.write_line("%s: %d asserts passed" % (f, n))
