"""The real .3ds files that the tests and tools use: files nobody here wrote.

    import realfiles
    realfiles.path("3DS/TargetCameraAnim.3ds")   # one file
    realfiles.files()                            # every file, sorted
    realfiles.files("3DS")                       # the files of one folder

They are the assimp project's test models, kept unmodified in
scenes/assimp/ (3DS/, invalid/, LICENSE: BSD; scenes/assimp/README.md).  A
shared folder may add more: $R_SHARED/scenes/assimp, or, when R_SHARED is
not set, ../shared/scenes/assimp beside the repository if it is there
(R_SHARED= , empty, uses the project's files only).  Files are matched by
their path below assimp/ (3DS/test1.3ds): one that both hold is the
project's, unless R_SHARED is set, whose files then override the
project's.  scenes/assimp/README.md is the project's note, not a test file.
The unit tests follow the same rule (tests/unit/util.c).
"""
import os

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
OWN = os.path.join(ROOT, "scenes", "assimp")
NOTE = "README.md"


def shared():
    """the shared assimp folder, or None"""
    s = os.environ.get("R_SHARED")
    if s is None:
        s = os.path.join(ROOT, "..", "shared")
    d = os.path.join(s, "scenes", "assimp") if s else None
    return d if d and os.path.isdir(d) else None


def _table():
    """{path below assimp/: full path}, the override's files winning"""
    roots = [OWN] + ([shared()] if shared() else [])
    if os.environ.get("R_SHARED"):
        roots.reverse()
    out = {}
    for top in roots:
        for d, _, names in os.walk(top):
            for n in names:
                rel = os.path.relpath(os.path.join(d, n), top).replace(os.sep, "/")
                if top == OWN and rel == NOTE:
                    continue
                out.setdefault(rel, os.path.join(d, n))
    return out


def files(folder=None):
    """full paths, sorted by their path below assimp/; only those in folder
    (e.g. "3DS") when it is given"""
    t = _table()
    return [t[k] for k in sorted(t) if folder is None or k.startswith(folder + "/")]


def path(rel):
    """the full path of one file, e.g. path("3DS/test1.3ds"); the project's
    path when no folder holds it (so that opening it fails with its name)"""
    return _table().get(rel, os.path.join(OWN, rel))


if __name__ == "__main__":
    for p in files():
        print(p)
