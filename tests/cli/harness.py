"""What the tests/cli scripts share: frames' pixels and metadata read
independently of the renderer (also imported by tools/leave_out_measure.py),
and main(), which runs one test file through pytest as its own script did."""
import sys


def main(test_file):
    """python3 tests/cli/test_X.py [./r] [pytest arguments]: the file's
    tests through pytest with --r (the old scripts' command line)"""
    import pytest
    args = sys.argv[1:]
    if args and not args[0].startswith("-"):
        args = ["--r", args[0]] + args[1:]
    return pytest.main([test_file] + args)


# ---- frames: pixels apart from their metadata ---------------------------

def exr_header(data):
    """(attributes, end): an OpenEXR file's header attributes as
    {name: (type, raw bytes)} and the offset after the header, read here
    from the file format's definition (magic, version, then name\\0 type\\0
    size value ... up to an empty name), independently of the renderer"""
    import struct
    if data[:4] != b"\x76\x2f\x31\x01":
        raise ValueError("not an OpenEXR file")
    pos, attrs = 8, {}
    while data[pos] != 0:
        name_end = data.index(b"\0", pos)
        type_end = data.index(b"\0", name_end + 1)
        size = struct.unpack_from("<i", data, type_end + 1)[0]
        value = data[type_end + 5:type_end + 5 + size]
        attrs[data[pos:name_end].decode()] = (data[name_end + 1:type_end].decode(), value)
        pos = type_end + 5 + size
    return attrs, pos + 1


def frame_metadata(path):
    """a frame's metadata: NAME=value lines of a .hdr header, string
    attributes of an .exr header"""
    data = open(path, "rb").read()
    if path.endswith(".exr"):
        attrs, _ = exr_header(data)
        return {k: v.decode("ascii") for k, (t, v) in attrs.items() if t == "string"}
    head = data[:data.index(b"\n\n")].decode("ascii").split("\n")
    return dict(l.split("=", 1) for l in head[1:] if "=" in l)


def frame_pixels(path):
    """the bytes that hold a frame's pixels: after the header of a .hdr
    (its resolution line and scanlines), after the offset table of an .exr
    (its chunks); the headers differ between runs of one frame (render time,
    threads), the pixels must not"""
    import struct
    data = open(path, "rb").read()
    if path.endswith(".exr"):
        _, end = exr_header(data)
        return data[struct.unpack_from("<Q", data, end)[0]:]
    return data[data.index(b"\n\n"):]
