#!/usr/bin/env python3
"""lying_maps.py — hostile photon-map files (issue 20) made from a valid .pmaps file: each lies
in one way and carries correct checksums (the format's checksum, pm_maps_checksum in
core/photon/photon_map_file.c, recomputed here), so only the reader's deeper checks can catch
it. Writes OUTDIR/NAME.pmaps and prints "NAME<TAB>expected message substring" per file.

  lying_maps.py VALID.pmaps OUTDIR
"""
import struct
import sys

M = (1 << 64) - 1


def rotl(x, r):
    return ((x << r) | (x >> (64 - r))) & M


def checksum(b):
    h = 0x27D4EB2F165667C5 ^ len(b)
    n8 = len(b) - len(b) % 8
    for (w,) in struct.iter_unpack("<Q", b[:n8]):
        h ^= (rotl((w * 0x9E3779B97F4A7C15) & M, 31) * 0xC2B2AE3D27D4EB4F) & M
        h = (rotl(h, 27) * 0x100000001B3 + 0x52DCE729) & M
    for c in b[n8:]:
        h = ((h ^ c) * 0x100000001B3) & M
    h ^= h >> 33
    h = (h * 0xFF51AFD7ED558CCD) & M
    h ^= h >> 33
    h = (h * 0xC4CEB9FE1A85EC53) & M
    h ^= h >> 33
    return h


def fix(b):
    b[240:248] = struct.pack("<Q", checksum(bytes(b[256:])))
    b[248:256] = struct.pack("<Q", checksum(bytes(b[:248])))
    return b


def main():
    src = bytearray(open(sys.argv[1], "rb").read())
    out = sys.argv[2]
    if checksum(bytes(src[:248])) != struct.unpack("<Q", src[248:256])[0]:
        sys.exit("lying_maps.py: the checksum here does not match the C one (or the input is not valid)")
    dlen = struct.unpack("<I", src[36:40])[0]
    rec = 256 + ((dlen + 7) & ~7)
    n = struct.unpack("<Q", src[128:136])[0]
    rows = []

    def emit(name, b, why):
        open("%s/%s.pmaps" % (out, name), "wb").write(fix(b))
        rows.append((name, why))

    b = bytearray(src); b[128:136] = struct.pack("<Q", n + 1000)
    emit("counts-larger-than-file", b, "truncated or lying counts")
    b = bytearray(src); b[128:136] = struct.pack("<Q", 1 << 62)
    emit("count-overflow", b, "at most")
    b = bytearray(src)  # swap the root with the last photon: a permutation, not the tree's order
    r0, rl = rec, rec + (n - 1) * 20
    b[r0:r0 + 20], b[rl:rl + 20] = src[rl:rl + 20], src[r0:r0 + 20]
    emit("kd-order-not-tree", b, "kd-tree order")
    b = bytearray(src)  # every record a copy of the root: not a permutation of the photons
    for i in range(1, n):
        b[rec + 20 * i:rec + 20 * i + 20] = src[rec:rec + 20]
    # all at one point is a valid tree: a forged but well-formed file loads (the checksum
    # catches accidents, not forgers; the reader's promise is no crash and no out-of-range
    # access, which the render with it then shows)
    emit("kd-order-duplicates", b, None)
    b = bytearray(src); b[200:204] = struct.pack("<f", float("nan"))
    emit("nan-radius", b, "radii")
    b = bytearray(src); b[204:208] = struct.pack("<f", float("inf"))
    emit("inf-caustic-radius", b, "radii")
    b = bytearray(src); b[rec + 4:rec + 8] = struct.pack("<f", float("nan"))
    emit("nan-position", b, "non-finite position")
    b = bytearray(src); b[8:12] = struct.pack("<I", 99)
    emit("future-version", b, "format version 99")
    b = bytearray(src); b[16:20] = struct.pack("<I", 2)
    emit("other-record-layout", b, "record layout")
    for name, why in rows:
        print("%s\t%s" % (name, why or ""))


main()
