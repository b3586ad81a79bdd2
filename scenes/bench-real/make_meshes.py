#!/usr/bin/env python3
"""make_meshes.py — writes the meshes of the real-geometry benchmark scenes (scenes/bench-real/,
tests/bench/README.md) into scenes/bench-real/meshes/ as binary little-endian PLY (float x y z
nx ny nz per vertex, area-weighted vertex normals; uchar-int index lists), which core/mesh_load.c
reads through assimp. Standard library only; the output is deterministic, so re-running it
reproduces the committed files byte for byte.

  bunny.ply         the Stanford bunny as the npm package `bunny` 1.0.1 ships it (public domain;
                    Stanford 3D Scanning Repository, via Mikola Lysenko's package): 1,839
                    vertices, 3,674 triangles, a closed surface; y up, feet at y = 0, about 9.9
                    units wide and 9.65 tall. Its winding is checked to face outwards (positive
                    signed volume) so that it can be glass.
  bunny-smooth.ply  the same bunny after one step of Loop subdivision (Loop 1987): 14,696
                    triangles, same size and place (a smooth closed solid for the glass scene).
  blob.ply          an icosphere (5 subdivisions of the icosahedron: 20,480 triangles) of radius
                    1 displaced radially by a sum of low-frequency waves (about ±18 %), centred
                    at the origin.
  torusknot.ply     a (2, 3) torus knot tube: 400 rings of 20 vertices, 16,000 triangles, the
                    knot's centre line on a torus of radii 1 and 0.4, tube radius 0.18.

Total: 54,850 triangles. The bunny comes from the npm registry:
  python3 scenes/bench-real/make_meshes.py [--bunny DIR]
where DIR holds the package (its index.js); without --bunny the script runs
`npm install --no-save --prefix TMP bunny@1.0.1` in a temporary directory (never in the repository)."""
import argparse
import json
import math
import os
import re
import struct
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
OUT = os.path.join(HERE, "meshes")


def load_bunny(pkg_dir):
    text = open(os.path.join(pkg_dir, "index.js")).read()
    pos = re.search(r"exports\.positions\s*=\s*(\[.*?\]\])", text, re.S).group(1)
    cells = re.search(r"exports\.cells\s*=\s*(\[.*?\]\])", text, re.S).group(1)
    return [tuple(map(float, p)) for p in json.loads(pos)], [tuple(map(int, c)) for c in json.loads(cells)]


def fetch_bunny():
    tmp = tempfile.mkdtemp(prefix="bunny-npm-")
    subprocess.run(["npm", "install", "--no-save", "--silent", "--prefix", tmp, "bunny@1.0.1"], check=True)
    return os.path.join(tmp, "node_modules", "bunny")


def sub(a, b):
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def signed_volume(v, f):
    s = 0.0
    for a, b, c in f:
        s += sum(x * y for x, y in zip(v[a], cross(v[b], v[c])))
    return s / 6.0


def normals(v, f):
    n = [[0.0, 0.0, 0.0] for _ in v]
    for tri in f:
        a, b, c = (v[i] for i in tri)
        fn = cross(sub(b, a), sub(c, a))  # length = 2 x area: area weighting
        for i in tri:
            for k in range(3):
                n[i][k] += fn[k]
    out = []
    for x in n:
        L = math.sqrt(x[0] ** 2 + x[1] ** 2 + x[2] ** 2) or 1.0
        out.append((x[0] / L, x[1] / L, x[2] / L))
    return out


def write_ply(name, v, f, comment):
    n = normals(v, f)
    head = ["ply", "format binary_little_endian 1.0", f"comment {comment}", "comment written by scenes/bench-real/make_meshes.py",
            f"element vertex {len(v)}", "property float x", "property float y", "property float z",
            "property float nx", "property float ny", "property float nz",
            f"element face {len(f)}", "property list uchar int vertex_indices", "end_header"]
    body = bytearray()
    for p, q in zip(v, n):
        body += struct.pack("<6f", *p, *q)
    for t in f:
        body += struct.pack("<B3i", 3, *t)
    path = os.path.join(OUT, name)
    with open(path, "wb") as fh:
        fh.write(("\n".join(head) + "\n").encode() + bytes(body))
    print(f"make_meshes: {path}: {len(v)} vertices, {len(f)} triangles, {os.path.getsize(path)} bytes")
    return len(f)


def loop_subdivide(v, f):
    """One step of Loop subdivision (boundary edges and vertices use the boundary rules)."""
    edge_faces = {}
    for fi, (a, b, c) in enumerate(f):
        for x, y, z in ((a, b, c), (b, c, a), (c, a, b)):
            edge_faces.setdefault((min(x, y), max(x, y)), []).append(z)
    nbrs = [set() for _ in v]
    boundary_nbrs = [[] for _ in v]
    for (x, y), opp in edge_faces.items():
        nbrs[x].add(y)
        nbrs[y].add(x)
        if len(opp) == 1:
            boundary_nbrs[x].append(y)
            boundary_nbrs[y].append(x)
    nv = []
    for i, p in enumerate(v):
        if boundary_nbrs[i]:
            a, b = boundary_nbrs[i][0], boundary_nbrs[i][-1]
            nv.append(tuple(0.75 * p[k] + 0.125 * (v[a][k] + v[b][k]) for k in range(3)))
            continue
        n = len(nbrs[i])
        beta = (0.625 - (0.375 + 0.25 * math.cos(2 * math.pi / n)) ** 2) / n
        s = [sum(v[j][k] for j in sorted(nbrs[i])) for k in range(3)]
        nv.append(tuple((1 - n * beta) * p[k] + beta * s[k] for k in range(3)))
    index = {}
    for (x, y), opp in sorted(edge_faces.items()):
        if len(opp) == 2:
            p = tuple(0.375 * (v[x][k] + v[y][k]) + 0.125 * (v[opp[0]][k] + v[opp[1]][k]) for k in range(3))
        else:
            p = tuple(0.5 * (v[x][k] + v[y][k]) for k in range(3))
        index[(x, y)] = len(nv)
        nv.append(p)
    nf = []
    for a, b, c in f:
        ab, bc, ca = (index[(min(x, y), max(x, y))] for x, y in ((a, b), (b, c), (c, a)))
        nf += [(a, ab, ca), (b, bc, ab), (c, ca, bc), (ab, bc, ca)]
    return nv, nf


def icosphere(levels):
    t = (1 + 5 ** 0.5) / 2
    v = [(-1, t, 0), (1, t, 0), (-1, -t, 0), (1, -t, 0), (0, -1, t), (0, 1, t), (0, -1, -t), (0, 1, -t),
         (t, 0, -1), (t, 0, 1), (-t, 0, -1), (-t, 0, 1)]
    v = [tuple(x / math.sqrt(1 + t * t) for x in p) for p in v]
    f = [(0, 11, 5), (0, 5, 1), (0, 1, 7), (0, 7, 10), (0, 10, 11), (1, 5, 9), (5, 11, 4), (11, 10, 2), (10, 7, 6),
         (7, 1, 8), (3, 9, 4), (3, 4, 2), (3, 2, 6), (3, 6, 8), (3, 8, 9), (4, 9, 5), (2, 4, 11), (6, 2, 10),
         (8, 6, 7), (9, 8, 1)]
    for _ in range(levels):
        mid = {}

        def m(a, b):
            k = (min(a, b), max(a, b))
            if k not in mid:
                p = tuple((v[a][i] + v[b][i]) / 2 for i in range(3))
                L = math.sqrt(sum(x * x for x in p))
                mid[k] = len(v)
                v.append(tuple(x / L for x in p))
            return mid[k]

        nf = []
        for a, b, c in f:
            ab, bc, ca = m(a, b), m(b, c), m(c, a)
            nf += [(a, ab, ca), (b, bc, ab), (c, ca, bc), (ab, bc, ca)]
        f = nf
    return v, f


def blob():
    v, f = icosphere(5)
    out = []
    for x, y, z in v:
        d = 1 + 0.10 * math.sin(3.1 * x + 1.3) * math.sin(2.7 * y + 0.4) + 0.06 * math.sin(5.3 * z + 2.1 * x) \
            + 0.04 * math.cos(7.1 * y - 3.3 * z)
        out.append((x * d, y * d, z * d))
    return out, f


def torus_knot(p=2, q=3, rings=400, sides=20, R=1.0, r=0.4, tube=0.18):
    def c(t):
        return ((R + r * math.cos(q * t)) * math.cos(p * t), r * math.sin(q * t), (R + r * math.cos(q * t)) * math.sin(p * t))

    v = []
    for i in range(rings):
        t = 2 * math.pi * i / rings
        p0, p1 = c(t), c(t + 1e-4)
        T = sub(p1, p0)
        L = math.sqrt(sum(x * x for x in T))
        T = tuple(x / L for x in T)
        N = cross(T, (0.0, 1.0, 0.0))  # the knot never runs vertically, so this is never zero
        L = math.sqrt(sum(x * x for x in N))
        N = tuple(x / L for x in N)
        B = cross(T, N)
        for j in range(sides):
            a = 2 * math.pi * j / sides
            v.append(tuple(p0[k] + tube * (math.cos(a) * N[k] + math.sin(a) * B[k]) for k in range(3)))
    f = []
    for i in range(rings):
        for j in range(sides):
            a, b = i * sides + j, i * sides + (j + 1) % sides
            c2, d = ((i + 1) % rings) * sides + j, ((i + 1) % rings) * sides + (j + 1) % sides
            f += [(a, c2, b), (b, c2, d)]
    if signed_volume(v, f) < 0:
        f = [(a, c, b) for a, b, c in f]
    return v, f


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--bunny", help="directory of the npm package bunny (default: npm install it in a temp dir)")
    args = ap.parse_args()
    os.makedirs(OUT, exist_ok=True)
    v, f = load_bunny(args.bunny or fetch_bunny())
    if len(v) != 1839 or len(f) != 3674:
        sys.exit(f"make_meshes: the bunny has {len(v)} vertices and {len(f)} cells, expected 1839 and 3674 (bunny@1.0.1)")
    if signed_volume(v, f) < 0:
        f = [(a, c, b) for a, b, c in f]
    total = write_ply("bunny.ply", v, f, "Stanford bunny (Stanford 3D Scanning Repository) from npm bunny@1.0.1, public domain")
    sv, sf = loop_subdivide(v, f)
    total += write_ply("bunny-smooth.ply", sv, sf, "Stanford bunny from npm bunny@1.0.1, one step of Loop subdivision")
    total += write_ply("blob.ply", *blob(), "displaced icosphere (5 subdivisions)")
    total += write_ply("torusknot.ply", *torus_knot(), "(2,3) torus knot tube")
    print(f"make_meshes: {total} triangles in all")


if __name__ == "__main__":
    main()
