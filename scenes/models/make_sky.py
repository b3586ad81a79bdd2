#!/usr/bin/env python3
"""make_sky.py — writes the environment and mesh of scenes/sky-torus.json: sky.hdr (a 256 x 128
procedural lat-long sky in Radiance RGBE, run-length encoded, in photond's convention: row 0
looks at +Y, column u at phi = 2*pi*u from -Z toward +X) and torus.obj (a torus of major radius
0.5 and minor radius 0.2 about the y axis, 36 x 18 quads split into triangles, with smooth
normals). The sky: a blue gradient from the zenith to a pale horizon, a sun of angular radius 2.5
degrees at 35 degrees elevation toward phi = 120 degrees (radiance 800) with a glow around it, and a
dim brown ground below the horizon. Standard library only; the output is deterministic."""
import math
import os

HERE = os.path.dirname(os.path.abspath(__file__))
W, H = 256, 128
SUN_ELEV, SUN_PHI, SUN_RADIUS = math.radians(35.0), math.radians(120.0), math.radians(2.5)


def direction(u, v):
    th, ph = math.pi * v, 2.0 * math.pi * u
    return (math.sin(th) * math.sin(ph), math.cos(th), -math.sin(th) * math.cos(ph))


SUN = direction(SUN_PHI / (2.0 * math.pi), (math.pi / 2 - SUN_ELEV) / math.pi)


def sky(u, v):
    d = direction(u, v)
    if d[1] < 0.0:  # ground seen below the horizon
        return (0.12, 0.10, 0.08)
    t = d[1] ** 0.5  # 0 at the horizon, 1 at the zenith
    base = [0.85 * (1 - t) + 0.25 * t, 0.9 * (1 - t) + 0.45 * t, 0.95 * (1 - t) + 0.95 * t]
    cosg = sum(a * b for a, b in zip(d, SUN))
    gamma = math.acos(max(-1.0, min(1.0, cosg)))
    glow = 1.5 * math.exp(-gamma / 0.15)
    if gamma < SUN_RADIUS:
        return (800.0, 760.0, 680.0)
    return (base[0] + glow, base[1] + 0.9 * glow, base[2] + 0.6 * glow)


def rgbe(c):
    m = max(c)
    if m < 1e-32:
        return (0, 0, 0, 0)
    f, e = math.frexp(m)
    s = f * 256.0 / m
    return (int(c[0] * s), int(c[1] * s), int(c[2] * s), e + 128)


def rle(channel):
    out, i, n = bytearray(), 0, len(channel)
    while i < n:
        run = 1
        while i + run < n and run < 127 and channel[i + run] == channel[i]:
            run += 1
        if run >= 4:
            out += bytes((128 + run, channel[i]))
            i += run
            continue
        j = i  # literals up to the next run of 4 (or 128 bytes)
        while j < n and j - i < 128:
            if j + 3 < n and channel[j] == channel[j + 1] == channel[j + 2] == channel[j + 3]:
                break
            j += 1
        out += bytes((j - i,)) + bytes(channel[i:j])
        i = j
    return out


def write_hdr(path):
    data = bytearray(b"#?RADIANCE\n# sky.hdr - written by make_sky.py\nFORMAT=32-bit_rle_rgbe\n\n")
    data += b"-Y %d +X %d\n" % (H, W)
    for y in range(H):
        px = [rgbe(sky((x + 0.5) / W, (y + 0.5) / H)) for x in range(W)]
        data += bytes((2, 2, W >> 8, W & 255))
        for k in range(4):
            data += rle([p[k] for p in px])
    with open(path, "wb") as f:
        f.write(bytes(data))


def write_torus(path, R=0.5, r=0.2, nu=36, nv=18):
    lines = ["# torus.obj - written by make_sky.py", "o torus"]
    for i in range(nu):
        a = 2.0 * math.pi * i / nu
        for j in range(nv):
            b = 2.0 * math.pi * j / nv
            n = (math.cos(b) * math.cos(a), math.sin(b), math.cos(b) * math.sin(a))
            p = ((R + r * math.cos(b)) * math.cos(a), r * math.sin(b), (R + r * math.cos(b)) * math.sin(a))
            lines.append("v %.4f %.4f %.4f" % p)
            lines.append("vn %.4f %.4f %.4f" % n)
    for i in range(nu):
        for j in range(nv):
            a = i * nv + j + 1
            b = ((i + 1) % nu) * nv + j + 1
            c = ((i + 1) % nu) * nv + (j + 1) % nv + 1
            d = i * nv + (j + 1) % nv + 1
            lines.append("f %d//%d %d//%d %d//%d" % (a, a, d, d, c, c))
            lines.append("f %d//%d %d//%d %d//%d" % (a, a, c, c, b, b))
    with open(path, "w") as f:
        f.write("\n".join(lines) + "\n")


if __name__ == "__main__":
    write_hdr(os.path.join(HERE, "sky.hdr"))
    write_torus(os.path.join(HERE, "torus.obj"))
