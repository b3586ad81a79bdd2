#!/usr/bin/env python3
"""make_models.py — writes the small textured model of scenes/cornell-textured.json: crate.obj (a
unit cube, 24 vertices with per-face UVs covering [0,1]^2 on every face, v = 0 at the bottom) and
crate.png (64 x 64 sRGB: planks with grain and a dark frame). Standard library only; the output is
deterministic, so re-running it reproduces the committed files byte for byte."""
import math
import os
import struct
import zlib

HERE = os.path.dirname(os.path.abspath(__file__))


def write_obj(path):
    # Each face: (normal, u axis, v axis); corners at centre ± u ± v, with the cube spanning [-0.5, 0.5]^3.
    faces = [((1, 0, 0), (0, 0, -1), (0, 1, 0)), ((-1, 0, 0), (0, 0, 1), (0, 1, 0)),
             ((0, 1, 0), (1, 0, 0), (0, 0, -1)), ((0, -1, 0), (1, 0, 0), (0, 0, 1)),
             ((0, 0, 1), (1, 0, 0), (0, 1, 0)), ((0, 0, -1), (-1, 0, 0), (0, 1, 0))]
    lines = ["# crate.obj - unit cube with per-face UVs, written by make_models.py", "o crate"]
    vt = [(0, 0), (1, 0), (1, 1), (0, 1)]
    for n, u, v in faces:
        for su, sv in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
            p = [0.5 * n[i] + 0.5 * su * u[i] + 0.5 * sv * v[i] for i in range(3)]
            lines.append("v %g %g %g" % tuple(p))
    for _ in faces:
        for t in vt:
            lines.append("vt %g %g" % t)
    for n, _, _ in faces:
        lines.append("vn %g %g %g" % n)
    for f in range(6):
        a = 4 * f + 1
        lines.append("f %d/%d/%d %d/%d/%d %d/%d/%d" % (a, a, f + 1, a + 1, a + 1, f + 1, a + 2, a + 2, f + 1))
        lines.append("f %d/%d/%d %d/%d/%d %d/%d/%d" % (a, a, f + 1, a + 2, a + 2, f + 1, a + 3, a + 3, f + 1))
    with open(path, "w") as fh:
        fh.write("\n".join(lines) + "\n")


def crate_pixel(x, y, n):
    # Frame 6 px wide, dark; inside four horizontal planks with grain and gaps.
    fr = 6
    if x < fr or y < fr or x >= n - fr or y >= n - fr:
        return (70, 45, 25)
    plank = (y - fr) * 4 // (n - 2 * fr)
    if (y - fr) % ((n - 2 * fr) // 4) == 0:
        return (40, 25, 15)
    g = 0.5 + 0.5 * math.sin(x * 0.45 + plank * 1.7 + 2.0 * math.sin(y * 0.3 + plank))
    base = [(190, 140, 80), (175, 125, 70), (200, 150, 90), (180, 130, 75)][plank % 4]
    return tuple(int(c * (0.8 + 0.2 * g)) for c in base)


def write_png(path, n=64):
    raw = b"".join(b"\x00" + bytes(c for x in range(n) for c in crate_pixel(x, y, n)) for y in range(n))

    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xffffffff)

    png = b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", n, n, 8, 2, 0, 0, 0))
    png += chunk(b"sRGB", b"\x00") + chunk(b"IDAT", zlib.compress(raw, 9)) + chunk(b"IEND", b"")
    with open(path, "wb") as fh:
        fh.write(png)


if __name__ == "__main__":
    write_obj(os.path.join(HERE, "crate.obj"))
    write_png(os.path.join(HERE, "crate.png"))
