#!/usr/bin/env python3
"""Tiny images of the texture and frame formats, as seeds of the fuzzers'
corpora (tools/fuzz-all; doc/fuzzing.md): BMP (8, 16, 24 and 32 bits),
TGA (paletted, grey, true colour, run-length encoded), PNG (grey, grey and
alpha, RGB, RGBA, paletted, 16 bits), Radiance RGBE (flat with old-style
runs, new-style run-length encoded, EXPOSURE, "#?RGBE", metadata lines)
and OpenEXR (uncompressed scanlines of half, float and uint channels, an
extra channel, a data window away from the origin, string attributes).
The renderer's own writers give the rest (JPEG, ZIP-compressed half EXR,
frames with its metadata): tools/fuzz-all renders them.  Only the
standard library, so that it runs where PIL does not.

    tests/fuzz/mkseeds.py DIR      writes the files into DIR
"""
import os
import struct
import sys
import zlib

W, H = 5, 3


def pixel(x, y):
    """an 8-bit RGB test pattern"""
    return (40 * x + 20) % 256, (70 * y + 10) % 256, (x * y * 30 + 90) % 256


def bmp(bits):
    rows = []
    palette = b""
    if bits == 8:
        palette = b"".join(bytes((i, 255 - i, (7 * i) % 256, 0)) for i in range(256))
    for y in reversed(range(H)):  # bottom row first
        row = b""
        for x in range(W):
            r, g, b = pixel(x, y)
            if bits == 8:
                row += bytes(((x + 3 * y) * 17 % 256,))
            elif bits == 16:  # 5-5-5
                row += struct.pack("<H", (r >> 3) << 10 | (g >> 3) << 5 | b >> 3)
            elif bits == 24:
                row += bytes((b, g, r))
            else:
                row += bytes((b, g, r, 255))
        row += b"\0" * (-len(row) % 4)
        rows.append(row)
    data = b"".join(rows)
    off = 14 + 40 + len(palette)
    info = struct.pack("<IiiHHIIiiII", 40, W, H, 1, bits, 0, len(data), 2835, 2835,
                       256 if bits == 8 else 0, 0)
    return b"BM" + struct.pack("<IHHI", off + len(data), 0, 0, off) + info + palette + data


def tga(kind):
    """kind 1 paletted, 2 true colour, 3 grey, 10 true colour RLE"""
    cmap = kind == 1
    depth = 8 if kind in (1, 3) else 24
    head = struct.pack("<BBBHHBHHHHBB", 0, 1 if cmap else 0, kind, 0, 256 if cmap else 0,
                       24 if cmap else 0, 0, 0, W, H, depth, 0x20)  # top-left origin
    body = b""
    if cmap:
        body += b"".join(bytes((i, (3 * i) % 256, 255 - i)) for i in range(256))
    pix = []
    for y in range(H):
        for x in range(W):
            r, g, b = pixel(x, y)
            pix.append(bytes(((x + y) * 40 % 256,)) if depth == 8 else bytes((b, g, r)))
    if kind == 10:  # a run of 3 equal pixels, then raw packets of one
        body += bytes((0x80 | 2,)) + pix[0]
        for p in pix[3:]:
            body += b"\0" + p
    else:
        body += b"".join(pix)
    return head + body + b"\0" * 8 + b"TRUEVISION-XFILE.\0"


def png_chunk(tag, data):
    return struct.pack(">I", len(data)) + tag + data + struct.pack(
        ">I", zlib.crc32(tag + data) & 0xFFFFFFFF)


def png(colour, depth=8):
    """colour 0 grey, 2 RGB, 3 paletted, 4 grey and alpha, 6 RGBA"""
    raw = b""
    for y in range(H):
        raw += b"\0"  # filter none
        for x in range(W):
            r, g, b = pixel(x, y)
            vals = {0: (g,), 2: (r, g, b), 3: ((x + y) % 4,), 4: (g, 200), 6: (r, g, b, 128)}
            for v in vals[colour]:
                raw += bytes((v, v)) if depth == 16 else bytes((v,))
    out = b"\x89PNG\r\n\x1a\n" + png_chunk(b"IHDR", struct.pack(">IIBBBBB", W, H, depth, colour,
                                                                0, 0, 0))
    if colour == 3:
        out += png_chunk(b"PLTE", bytes((255, 0, 0, 0, 255, 0, 0, 0, 255, 90, 90, 90)))
    return out + png_chunk(b"IDAT", zlib.compress(raw)) + png_chunk(b"IEND", b"")


def rgbe(r, g, b):
    import math
    v = max(r, g, b)
    if v < 1e-32:
        return bytes((0, 0, 0, 0))
    m, e = math.frexp(v)
    s = m * 256 / v
    return bytes((int(r * s), int(g * s), int(b * s), e + 128))


def hdr(width, height, rle, magic=b"#?RADIANCE", extra=b""):
    head = magic + b"\nFORMAT=32-bit_rle_rgbe\n" + extra + b"\n-Y %d +X %d\n" % (height, width)
    body = b""
    for y in range(height):
        px = [rgbe(*(c / 97.0 for c in pixel(x, y))) for x in range(width)]
        if not rle:
            # old-style: pixel, then (1,1,1,n) repeating it n times
            body += px[0] + (b"\1\1\1" + bytes((width - 1,)) if width > 1 else b"")
            continue
        body += bytes((2, 2, width >> 8, width & 255))
        for ch in range(4):
            vals = bytes(p[ch] for p in px)
            half = width // 2  # a run of the first value, then literals
            body += bytes((128 + half, vals[0])) + bytes((width - half,)) + vals[half:]
    return head + body


def exr_attr(name, kind, value):
    return name + b"\0" + kind + b"\0" + struct.pack("<i", len(value)) + value


def exr(channels, window=(0, 0, W - 1, H - 1), strings=()):
    """uncompressed scanline OpenEXR; channels: [(name, type)], type 0 uint,
    1 half, 2 float (sorted by name, as OpenEXR stores them)"""
    channels = sorted(channels)
    chl = b"".join(n + b"\0" + struct.pack("<iB3xii", t, 0, 1, 1) for n, t in channels) + b"\0"
    x0, y0, x1, y1 = window
    head = b"\x76\x2f\x31\x01" + struct.pack("<I", 2)
    head += exr_attr(b"channels", b"chlist", chl)
    head += exr_attr(b"compression", b"compression", b"\0")
    head += exr_attr(b"dataWindow", b"box2i", struct.pack("<4i", *window))
    head += exr_attr(b"displayWindow", b"box2i", struct.pack("<4i", *window))
    head += exr_attr(b"lineOrder", b"lineOrder", b"\0")
    head += exr_attr(b"pixelAspectRatio", b"float", struct.pack("<f", 1))
    head += exr_attr(b"screenWindowCenter", b"v2f", struct.pack("<2f", 0, 0))
    head += exr_attr(b"screenWindowWidth", b"float", struct.pack("<f", 1))
    for k, v in strings:
        head += exr_attr(k, b"string", v)
    head += b"\0"
    lines = []
    for y in range(y0, y1 + 1):
        data = b""
        for name, t in channels:
            for x in range(x0, x1 + 1):
                v = pixel(x - x0, y - y0)["BGR".find(name.decode()[:1]) % 3] / 51.0
                data += (struct.pack("<I", int(v * 1000)) if t == 0 else
                         struct.pack("<e", v) if t == 1 else struct.pack("<f", v))
        lines.append(struct.pack("<ii", y, len(data)) + data)
    offsets, at = [], len(head) + 8 * len(lines)
    for line in lines:
        offsets.append(at)
        at += len(line)
    return head + b"".join(struct.pack("<Q", o) for o in offsets) + b"".join(lines)


def main():
    out = sys.argv[1]
    os.makedirs(out, exist_ok=True)
    files = {
        "bmp8.bmp": bmp(8), "bmp16.bmp": bmp(16), "bmp24.bmp": bmp(24), "bmp32.bmp": bmp(32),
        "tga_palette.tga": tga(1), "tga_rgb.tga": tga(2), "tga_grey.tga": tga(3),
        "tga_rle.tga": tga(10),
        "png_grey.png": png(0), "png_rgb.png": png(2), "png_palette.png": png(3),
        "png_grey_alpha.png": png(4), "png_rgba.png": png(6), "png_rgb16.png": png(2, 16),
        "flat.hdr": hdr(W, H, False),
        "rle.hdr": hdr(9, 2, True, extra=b"EXPOSURE=2.5\nR_MODE=RM_DIRECT_LIGHT\n"),
        "rgbe.hdr": hdr(3, 1, False, magic=b"#?RGBE"),
        "half.exr": exr([(b"R", 1), (b"G", 1), (b"B", 1)]),
        "float_alpha.exr": exr([(b"R", 2), (b"G", 2), (b"B", 2), (b"A", 2)],
                               strings=((b"R_MODE", b"RM_PATH_TRACING"), (b"R_SEED", b"7"))),
        "uint_window.exr": exr([(b"R", 0), (b"G", 0), (b"B", 0)], window=(-2, 3, 1, 4)),
    }
    for name, data in files.items():
        with open(os.path.join(out, name), "wb") as f:
            f.write(data)


if __name__ == "__main__":
    main()
