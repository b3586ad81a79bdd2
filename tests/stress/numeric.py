#!/usr/bin/env python3
"""numeric.py — numerical-stability cases of issue 9 (docs/ROBUSTNESS.md).

Generates each case's scene (a unit-sized Cornell-like box, scaled, translated or altered),
renders it with `path`, `direct` and `photonmap` through tests/stress/pm_stress (in-process,
the same path as `photon render`), and checks: every pixel of every layer finite and
non-negative, the render's NaN/Inf and negative-sample counters 0, the render time bounded,
and where a comparison exists the expected image (same image after scaling or translating,
linear in radiance, black when the light is enclosed, rejected with the right field when the
input is degenerate).

  numeric.py [--quick|--full] [--tool build/stress/pm_stress] [--table OUT.md] [--only NAME]

Prints one line per check and "N passed, M failed" last; exits 1 on any failure.
"""
import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time

INTEGRATORS = ["path", "direct", "photonmap"]


# ---------------------------------------------------------------- scene building
def quad(o, e1, e2, mat):
    return {"type": "quad", "origin": o, "edge1": e1, "edge2": e2, "material": mat}


def base_scene(closed=False, albedo=None, light="area", radiance=(10, 10, 10), spheres=("diffuse",),
               ior=1.5, glass_shape="sphere"):
    """The unit box [0,1]^3, open at z=0 (camera outside at z=-1.4) unless closed."""
    a = albedo
    mats = {
        "white": {"type": "lambert", "albedo": [a, a, a] if a is not None else [0.73, 0.71, 0.68]},
        "red": {"type": "lambert", "albedo": [a, a, a] if a is not None else [0.63, 0.07, 0.05]},
        "green": {"type": "lambert", "albedo": [a, a, a] if a is not None else [0.14, 0.45, 0.09]},
        "ball": {"type": "lambert", "albedo": [a, a, a] if a is not None else [0.3, 0.5, 0.3]},
        "glass": {"type": "dielectric", "ior": ior},
        "mirror": {"type": "mirror", "reflectance": [0.9, 0.9, 0.9]},
    }
    shapes = [
        quad([0, 0, 0], [0, 0, 1], [1, 0, 0], "white"),   # floor
        quad([0, 1, 0], [1, 0, 0], [0, 0, 1], "white"),   # ceiling
        quad([0, 0, 1], [0, 1, 0], [1, 0, 0], "white"),   # back
        quad([1, 0, 0], [0, 0, 1], [0, 1, 0], "red"),     # x = 1
        quad([0, 0, 0], [0, 1, 0], [0, 0, 1], "green"),   # x = 0
    ]
    if closed:
        shapes.append(quad([0, 0, 0], [1, 0, 0], [0, 1, 0], "white"))  # front wall z = 0
    for s in spheres:
        if s == "diffuse":
            shapes.append({"type": "sphere", "center": [0.68, 0.18, 0.62], "radius": 0.18, "material": "ball"})
        elif s == "glass":
            if glass_shape == "sphere":
                shapes.append({"type": "sphere", "center": [0.35, 0.22, 0.35], "radius": 0.2, "material": "glass"})
            else:
                shapes.append({"type": "box", "min": [0.2, 0.0, 0.25], "max": [0.55, 0.45, 0.55], "material": "glass",
                               "transform": {"rotate_deg": [0, 30, 0]}})
        elif s == "mirror":
            shapes.append({"type": "sphere", "center": [0.3, 0.2, 0.7], "radius": 0.18, "material": "mirror"})
    lights = []
    if light == "area":
        lights.append({"type": "area", "shape": {"type": "quad", "origin": [0.6, 0.999, 0.4], "edge1": [0, 0, 0.2],
                                                 "edge2": [-0.2, 0, 0]}, "radiance": list(radiance)})
    elif light == "point":
        lights.append({"type": "point", "position": [0.5, 0.9, 0.5], "intensity": list(radiance)})
    cam_z = 0.5 if closed else -1.4
    scene = {
        "camera": {"position": [0.5, 0.5, cam_z], "look_at": [0.5, 0.5, 1.0], "up": [0, 1, 0],
                   "fov_y_deg": 39.3 if not closed else 80},
        "image": {"width": 16, "height": 16},
        "materials": mats,
        "shapes": shapes,
        "lights": lights,
        "render": {"seed": 5},
    }
    return scene


def xform_scene(scene, s=1.0, t=(0.0, 0.0, 0.0)):
    """Scale every length by s and translate by t (positions only)."""
    pos_keys = {"origin", "center", "position", "look_at", "min", "max", "p0", "p1"}
    vec_keys = {"edge1", "edge2"}
    len_keys = {"radius", "focus_distance", "aperture_radius"}

    def walk(o):
        if isinstance(o, dict):
            for k, v in list(o.items()):
                if k in pos_keys and isinstance(v, list):
                    o[k] = [v[i] * s + t[i] for i in range(3)]
                elif k in vec_keys and isinstance(v, list):
                    o[k] = [x * s for x in v]
                elif k in len_keys and isinstance(v, (int, float)):
                    o[k] = v * s
                elif k == "translate" and isinstance(v, list):
                    o[k] = [x * s for x in v]
                else:
                    walk(v)
        elif isinstance(o, list):
            for v in o:
                walk(v)

    sc = json.loads(json.dumps(scene))
    for part in ("camera", "shapes", "lights"):
        walk(sc[part])
    # box transforms rotate about the origin: keep boxes centred by moving min/max only (done above)
    return sc


def write_obj(path, tris):
    with open(path, "w") as f:
        n = 0
        for t in tris:
            for v in t:
                f.write("v %.9g %.9g %.9g\n" % tuple(v))
            f.write("f %d %d %d\n" % (n + 1, n + 2, n + 3))
            n += 3


# ---------------------------------------------------------------- cases
def cases(full):
    """Yields (name, scene, sets, expectation, extra_files). expectation is a dict:
    kind: finite | same | linear | black | rejected; ref: case name; tol; k; field."""
    C = []

    def add(name, scene, exp=None, sets=(), files=None, ints=None, quick=True):
        if full or quick:
            C.append({"name": name, "scene": scene, "exp": exp or {"kind": "finite"}, "sets": list(sets),
                      "files": files or {}, "ints": ints or INTEGRATORS})

    base = base_scene(spheres=("diffuse", "glass"))
    add("base", base)
    # scale 1e-4 ... 1e5: the same image
    for s in (1e-4, 1e-2, 1e2, 1e5):
        add("scale %g" % s, xform_scene(base, s=s), {"kind": "same", "ref": "base", "tol": 0.02}, quick=s in (1e-4, 1e5))
    # the mm-sized box 1e5 from the origin: the same image as at the origin
    mm = xform_scene(base, s=556.0)
    add("mm box", mm)
    add("mm box translated 1e5", xform_scene(mm, t=(1e5, 1e5, 1e5)), {"kind": "same", "ref": "mm box", "tol": 0.03})
    # float32 geometry: a 1-unit box at 1e5 has its coordinates quantised to 1/128 of a unit,
    # so only finiteness is asked there (the measured difference is reported in the table)
    add("unit box translated 1e5 (float32 limit: finite only)", xform_scene(base, t=(1e5, -1e5, 1e5)))
    # degenerate geometry
    tris = [
        [[0.2, 0.3, 0.5], [0.4, 0.3, 0.5], [0.3, 0.6, 0.5]],          # a normal triangle
        [[0.5, 0.3, 0.5], [0.5, 0.3, 0.5], [0.6, 0.6, 0.5]],          # two equal vertices
        [[0.5, 0.3, 0.5], [0.6, 0.4, 0.5], [0.7, 0.5, 0.5]],          # collinear
        [[0.6, 0.3, 0.5], [0.6, 0.3, 0.5], [0.6, 0.3, 0.5]],          # a point
        [[0.6, 0.2, 0.4], [0.9, 0.2, 0.4], [0.75, 0.2 + 1e-7, 0.4]],  # sliver (height 1e-7)
        [[0.1, 0.7, 0.6], [0.9, 0.7, 0.6], [0.9, 0.7 + 1e-5, 0.6 + 1e-9]],  # long sliver
    ]
    deg = base_scene(spheres=())
    deg["shapes"].append({"type": "mesh", "file": "degenerate.obj", "material": "ball"})
    add("degenerate and sliver triangles", deg, {"kind": "skipped", "min": 2},
        files={"degenerate.obj": ("obj", tris)})
    allbad = base_scene(spheres=())
    allbad["shapes"].append({"type": "mesh", "file": "alldegenerate.obj", "material": "ball"})
    add("mesh of only degenerate triangles", allbad, {"kind": "skipped", "min": 1},
        files={"alldegenerate.obj": ("obj", [tris[1], tris[2], tris[3]])})
    zq = base_scene()
    zq["shapes"].append(quad([0.2, 0.2, 0.2], [0.3, 0, 0], [0.6, 0, 0], "white"))
    add("zero-area quad (parallel edges)", zq, {"kind": "rejected", "field": "shapes[6]"})
    zq2 = base_scene()
    zq2["shapes"].append(quad([0.2, 0.2, 0.2], [0, 0, 0], [0.1, 0, 0], "white"))
    add("zero-area quad (zero edge)", zq2, {"kind": "rejected", "field": "shapes[6]"}, quick=False)
    zl = base_scene()
    zl["lights"][0]["shape"]["edge2"] = [0, 0, 0.3]
    add("zero-area area light", zl, {"kind": "rejected", "field": "lights[0].shape"})
    zl2 = base_scene()
    zl2["lights"][0]["shape"]["edge1"] = [0, 0, 1e-30]
    add("area light of area 1e-31", zl2, {"kind": "rejected_or_finite"})
    # grazing incidence: eye and light at 1e-4 of the floor's plane
    gr = base_scene()
    gr["camera"] = {"position": [0.5, 1e-4, -0.5], "look_at": [0.5, 1e-4, 1.0], "up": [0, 1, 0], "fov_y_deg": 20}
    add("grazing view of the floor", gr)
    gl = base_scene()
    gl["lights"] = [{"type": "area", "shape": {"type": "quad", "origin": [0.0, 1e-4, 0.01], "edge1": [0, 0.0, 0.98],
                                               "edge2": [0, 1e-4, 0]}, "radiance": [10, 10, 10]}]
    add("grazing light (edge-on to the floor)", gl)
    # index of refraction
    for ior in (1.0, 1.0001, 1.33, 2.4, 3.5):
        add("glass ior %g" % ior, base_scene(spheres=("diffuse", "glass"), ior=ior), quick=ior in (1.0, 1.0001, 3.5))
    # (path only: direct light is blocked by any glass, ior 1 too, by design)
    # with a ceiling-sized light, so the light seen through the glass (only reachable by BSDF
    # sampling: glass blocks shadow rays) is found often enough to compare means
    g1 = base_scene(spheres=("diffuse", "glass"), ior=1.0)
    ng = base_scene(spheres=("diffuse",))
    for sc in (g1, ng):
        sc["lights"][0]["shape"] = {"type": "quad", "origin": [1, 0.999, 0], "edge1": [0, 0, 1], "edge2": [-1, 0, 0]}
    add("glass ior 1 is invisible (path)", g1, {"kind": "same", "ref": "no glass", "tol": 0.05}, ints=["path"],
        sets=["render.spp=16"])
    add("no glass", ng, ints=["path"], sets=["render.spp=16"])
    for ior in (1.5, 3.5):
        add("glass box ior %g (total internal reflection)" % ior,
            base_scene(spheres=("glass",), ior=ior, glass_shape="box"), quick=ior == 3.5)
    tir = base_scene(spheres=(), ior=2.4)
    tir["shapes"].append({"type": "box", "min": [0.1, 0.1, 0.1], "max": [0.9, 0.9, 0.9], "material": "glass"})
    tir["camera"]["position"] = [0.5, 0.5, 0.5]
    tir["camera"]["look_at"] = [0.5, 0.95, 0.98]
    add("camera inside glass, total internal reflection", tir)
    # lights of radius 1e-4 and of the room's size
    for r in (1e-4, 0.45):
        sl = base_scene(light="none")
        sl["lights"] = [{"type": "sphere", "center": [0.5, 0.5, 0.5], "radius": r, "radiance": [1.0 / (r * r) * 0.01] * 3}]
        add("sphere light radius %g" % r, sl)
    tl = base_scene()
    tl["lights"][0]["shape"] = {"type": "quad", "origin": [0.5, 0.999, 0.5], "edge1": [0, 0, 1e-4], "edge2": [-1e-4, 0, 0]}
    tl["lights"][0]["radiance"] = [1e6, 1e6, 1e6]
    add("area light 1e-4 x 1e-4", tl)
    cl = base_scene()
    cl["lights"][0]["shape"] = {"type": "quad", "origin": [1, 0.999, 0], "edge1": [0, 0, 1], "edge2": [-1, 0, 0]}
    add("area light the size of the ceiling", cl)
    # radiance 1e-6 ... 1e8: linear
    for k in (1e-6, 1e-3, 1e3, 1e8):
        add("radiance x %g" % k, base_scene(spheres=("diffuse", "glass"), radiance=(10 * k,) * 3),
            {"kind": "linear", "ref": "base", "k": k, "tol": 1e-3, "tol_photonmap": 0.01}, quick=k in (1e-6, 1e8))
    add("point light intensity 1e15", base_scene(light="point", radiance=(1e15,) * 3))
    add("point light intensity 1e-12", base_scene(light="point", radiance=(1e-12,) * 3), quick=False)
    # albedo 0 and 1 in a closed box: paths and photons terminate. Russian roulette survives with
    # the throughput, at most 0.99 (issue 15), so a lossless path ends after ~100 bounces on
    # average (before: max_depth 16 cut it): ~3x the work of the old cut at albedo 1, ~3 s idle
    # for path at --full; 60 s leaves room for a machine loaded 10x.
    for a in (0.0, 1.0):
        add("closed box albedo %g" % a, base_scene(closed=True, albedo=a, spheres=("diffuse",)),
            {"kind": "finite", "max_s": 60})
    cm = base_scene(closed=True, albedo=1.0, spheres=("mirror",))
    cm["materials"]["mirror"]["reflectance"] = [1, 1, 1]
    add("closed box albedo 1 with a perfect mirror", cm, {"kind": "finite", "max_s": 60})
    # a light inside a closed object: black, for every integrator. The photon-map ones reject
    # photons whose stored surface normal or tangent plane disagrees with the query's (issue 15:
    # before, photons on the inner faces leaked out at the edges, mean 0.02-0.57). What is left
    # is the limit of any density estimate: surfaces closer than ~r/5 (r the lookup radius) cannot
    # be told apart. Here the diffuse ball passes 0.04 below the box and the small sphere sits 0.05
    # below the ceiling, so these cases trace enough photons to bring the automatic radius below
    # that (80000: r = 0.095; 20000: r = 0.19; the quick mode's 1500 would give r = 0.43, wider
    # than the objects themselves). docs/ROBUSTNESS.md, "Photon leak".
    ENCLOSED = INTEGRATORS + ["photonmap-direct", "sppm"]
    SPPM_LIGHT = "render.sppm.photons_per_pass=20000"  # sppm: 20000 photons a pass keep these cases quick
    li = base_scene()
    li["lights"] = [{"type": "sphere", "center": [0.5, 0.5, 0.5], "radius": 0.05, "radiance": [100, 100, 100]}]
    li["shapes"].append({"type": "box", "min": [0.4, 0.4, 0.4], "max": [0.6, 0.6, 0.6], "material": "white"})
    add("light inside a closed box", li, {"kind": "black"}, sets=["render.photons.global=80000", SPPM_LIGHT], ints=ENCLOSED)
    lp = base_scene(light="point", radiance=(1, 1, 1))
    lp["shapes"].append({"type": "sphere", "center": [0.5, 0.9, 0.5], "radius": 0.05, "material": "white"})
    add("point light inside a closed sphere", lp, {"kind": "black"}, sets=["render.photons.global=20000", SPPM_LIGHT],
        ints=ENCLOSED)
    # the camera inside an object
    ci = base_scene()
    ci["shapes"].append({"type": "sphere", "center": [0.5, 0.5, -1.4], "radius": 0.1, "material": "white"})
    add("camera inside a diffuse sphere", ci, {"kind": "black"}, sets=[SPPM_LIGHT], ints=ENCLOSED)
    cg = base_scene()
    cg["shapes"].append({"type": "sphere", "center": [0.5, 0.5, -1.4], "radius": 0.1, "material": "glass"})
    add("camera inside a glass sphere", cg)
    # sampling extremes
    add("spp 1", base, sets=["render.spp=1"])
    add("one photon", base_scene(spheres=("diffuse", "glass")),
        sets=["render.photons.global=1", "render.photons.caustic=1"], ints=["photonmap"])
    add("estimate > stored photons", base_scene(spheres=("diffuse", "glass")),
        sets=["render.photons.global=50", "render.photons.caustic=20", "render.photons.estimate=100000",
              "render.photons.caustic_estimate=100000"], ints=["photonmap"])
    add("no photon can be stored (caustic map, no specular)", base_scene(spheres=("diffuse",)),
        sets=["render.photons.global=0", "render.photons.caustic=1000"], ints=["photonmap"])
    add("lookup radius 1e-9", base_scene(spheres=("diffuse", "glass")),
        sets=["render.photons.max_radius=1e-9", "render.photons.caustic_max_radius=1e-9"], ints=["photonmap"])
    add("lookup radius 1e9", base_scene(spheres=("diffuse", "glass")),
        sets=["render.photons.max_radius=1e9", "render.photons.caustic_max_radius=1e9"], ints=["photonmap"])
    add("max_depth 1", base, sets=["render.max_depth=1", "render.photons.max_depth=1"])
    return C


# ---------------------------------------------------------------- running
def quality_sets(full):
    if full:
        return ["image.width=48", "image.height=48", "render.spp=16", "render.photons.global=20000",
                "render.photons.caustic=10000", "render.final_gather.rays=32", "render.irradiance_cache.rays=64",
                "render.threads=0"]
    return ["image.width=16", "image.height=16", "render.spp=4", "render.photons.global=1500",
            "render.photons.caustic=600", "render.final_gather.rays=8", "render.irradiance_cache.rays=16",
            "render.threads=2"]


def run_case(tool, tmp, case, full, timeout):
    d = os.path.join(tmp, case["name"].replace(" ", "_").replace("/", "_"))
    os.makedirs(d, exist_ok=True)
    for fname, (kind, data) in case["files"].items():
        if kind == "obj":
            write_obj(os.path.join(d, fname), data)
    path = os.path.join(d, "scene.json")
    with open(path, "w") as f:
        json.dump(case["scene"], f)
    cmd = [tool, path, "--integrators", ",".join(case["ints"]), "--out", os.path.join(d, "img")]
    for s in quality_sets(full) + case["sets"]:
        cmd += ["--set", s]
    t0 = time.time()
    try:
        p = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        return None, time.time() - t0, "timeout after %ds" % timeout, d
    res = {}
    for line in p.stdout.splitlines():
        try:
            j = json.loads(line)
        except ValueError:
            continue
        res[j.get("integrator")] = j
    err = None if p.returncode == 0 else "exit %d: %s" % (p.returncode, p.stderr.strip()[-400:])
    return res, time.time() - t0, err, d


def compare(tool, a, b):
    p = subprocess.run([tool, "--compare", a, b], capture_output=True, text=True, timeout=60)
    try:
        return json.loads(p.stdout.strip().splitlines()[-1])
    except (ValueError, IndexError):
        return {"status": "error", "message": p.stderr}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--full", action="store_true")
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--tool", default="build/stress/pm_stress")
    ap.add_argument("--table", default=None)
    ap.add_argument("--only", default=None)
    ap.add_argument("--keep", action="store_true")
    a = ap.parse_args()
    full = a.full
    tool = os.path.abspath(a.tool)
    if not os.access(tool, os.X_OK):
        print("numeric: %s is not built (make %s)" % (tool, a.tool))
        print("0 passed, 1 failed")
        return 1
    timeout = 600 if full else 120
    max_s_default = 120.0 if full else 20.0
    tmp = tempfile.mkdtemp(prefix="photond-numeric.")
    passed = failed = 0
    rows = []
    done = {}  # name -> (results, dir, dir of the other-seed twin)
    all_cases = cases(full)
    # references first
    names = [c["name"] for c in all_cases]
    order = sorted(all_cases, key=lambda c: 0 if any(o["exp"].get("ref") == c["name"] for o in all_cases) else 1)
    t_start = time.time()
    noise_refs = {c["exp"]["ref"] for c in all_cases if c["exp"]["kind"] == "same"}
    for case in order:
        if a.only and a.only not in case["name"] and not any(
                o["exp"].get("ref") == case["name"] and a.only in o["name"] for o in all_cases):
            continue
        res, wall, err, d = run_case(tool, tmp, case, full, timeout)
        twin = None
        if case["name"] in noise_refs:
            # the same scene with another seed: the noise level "the same image" is judged against
            tc = dict(case, name=case["name"] + " (seed 6)", sets=case["sets"] + ["render.seed=6"])
            twin = run_case(tool, tmp, tc, full, timeout)[3]
        done[case["name"]] = (res, d, twin)
        exp = case["exp"]
        kind = exp["kind"]
        notes = []
        ok = True
        if err:
            ok = False
            notes.append(err)
        res = res or {}
        if kind == "rejected":
            r = res.get("*")
            if not r or r.get("status") != "rejected" or not r.get("field", "").startswith(exp["field"]):
                ok = False
                notes.append("expected rejection at %s, got %s" % (exp["field"], json.dumps(r)[:200]))
            else:
                notes.append("rejected: %s" % r["message"])
        elif kind == "rejected_or_finite" and res.get("*", {}).get("status") == "rejected":
            notes.append("rejected: %s" % res["*"]["message"])
        else:
            max_s = exp.get("max_s", max_s_default)
            for it in case["ints"]:
                r = res.get(it)
                xfail = exp.get("xfail", {}).get(it)
                if not r:
                    ok = False
                    notes.append("%s: no result" % it)
                    continue
                if r.get("status") != "ok":
                    ok = False
                    notes.append("%s: %s %s" % (it, r.get("status"), r.get("message")))
                    continue
                bad = [k for k in ("nan_samples", "negative_samples", "nonfinite_px", "negative_px") if r[k]]
                if bad:
                    ok = False
                    notes.append("%s: %s" % (it, ", ".join("%s=%s" % (k, r[k]) for k in bad)))
                if r["time_s"] > max_s:
                    ok = False
                    notes.append("%s: %.1f s > %.0f s" % (it, r["time_s"], max_s))
                mean = sum(r["mean"]) / 3
                if kind == "black":
                    if mean != 0.0 and xfail:
                        notes.append("%s: mean %.3g instead of black (XFAIL, %s)" % (it, mean, xfail.split(":")[0]))
                    elif mean != 0.0:
                        ok = False
                        notes.append("%s: mean %.3g, expected black" % (it, mean))
                    else:
                        notes.append("%s black" % it)
                if kind == "skipped" and r["skipped_primitives"] < exp["min"]:
                    ok = False
                    notes.append("%s: %d skipped primitives, expected >= %d" % (it, r["skipped_primitives"], exp["min"]))
                if kind in ("same", "linear"):
                    ref, refdir, twindir = done.get(exp["ref"], (None, None, None))
                    rr = (ref or {}).get(it)
                    if not rr or rr.get("status") != "ok":
                        ok = False
                        notes.append("%s: reference %s missing" % (it, exp["ref"]))
                        continue
                    rmean = sum(rr["mean"]) / 3
                    if kind == "linear":
                        tol = exp.get("tol_" + it, exp["tol"])
                        ratio = mean / (exp["k"] * rmean) if rmean > 0 else float("nan")
                        if not (abs(ratio - 1) <= tol):
                            ok = False
                            notes.append("%s: mean/k / reference = %.6g (tolerance %g)" % (it, ratio, tol))
                        else:
                            notes.append("%s mean/k/ref-1 = %.1e" % (it, ratio - 1))
                    else:
                        img = os.path.join(d, "img.%s.exr" % it)
                        c = compare(tool, img, os.path.join(refdir, "img.%s.exr" % it))
                        nz = compare(tool, os.path.join(twindir, "img.%s.exr" % it), os.path.join(refdir, "img.%s.exr" % it)) \
                            if twindir else {"rmse": 0.0}
                        rmse, noise = c.get("rmse", float("nan")), nz.get("rmse", float("nan"))
                        dmean = abs(mean - rmean) / rmean if rmean > 0 else float("nan")
                        # the same image: no further from the reference than a re-render with
                        # another seed is, and the same mean (bias) within tol
                        good = c.get("status") == "ok" and rmse <= 1.25 * noise + 1e-6 * rmean and dmean <= exp["tol"]
                        if not good:
                            ok = False
                            notes.append("%s: rmse %.3g vs seed noise %.3g, mean off %.2g%% (tol %g%%)" %
                                         (it, rmse, noise, 100 * dmean, 100 * exp["tol"]))
                        else:
                            notes.append("%s rmse %.2g (seed noise %.2g), mean %+.2g%%" % (it, rmse, noise,
                                                                                          100 * (mean - rmean) / rmean))
            if kind == "skipped" and case["ints"][0] in res and res[case["ints"][0]].get("status") == "ok":
                notes.append("%d degenerate primitives skipped" % res[case["ints"][0]]["skipped_primitives"])
        times = ", ".join("%s %.2fs" % (it, res[it]["time_s"]) for it in case["ints"]
                          if it in res and res[it].get("status") == "ok")
        nan_total = sum(res[it].get("nan_samples", 0) for it in res if isinstance(res[it], dict))
        status = "ok" if ok else "FAIL"
        print("%-4s %s (%s; nan %d) %s" % (status, case["name"], times or "-", nan_total, "; ".join(notes)))
        sys.stdout.flush()
        rows.append((case["name"], kind, times or "-", nan_total, status, "; ".join(notes)))
        if ok:
            passed += 1
        else:
            failed += 1
    if a.table:
        os.makedirs(os.path.dirname(os.path.abspath(a.table)), exist_ok=True)
        with open(a.table, "w") as f:
            f.write("| case | check | render time | NaN/Inf | result | notes |\n|---|---|---|---|---|---|\n")
            for r in rows:
                f.write("| %s | %s | %s | %d | %s | %s |\n" % (r[0], r[1], r[2], r[3], r[4], r[5].replace("|", "/")))
    if not a.keep:
        shutil.rmtree(tmp, ignore_errors=True)
    else:
        print("kept", tmp)
    print("numeric: %s mode, %d cases in %.0f s" % ("full" if full else "quick", passed + failed, time.time() - t_start))
    print("numeric: %d passed, %d failed" % (passed, failed))
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
