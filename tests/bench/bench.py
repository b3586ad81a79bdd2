#!/usr/bin/env python3
"""bench.py — the benchmark sweep behind `make bench` / `make bench-quick` (tests/bench/run.sh).

Runs every measurement of issue 6 (and the benchmark parts of issues 2 and 3) with the real
binaries, writes one CSV per section into tests/bench/results/ (quick: results/quick/), then
tests/bench/plot.py draws the PNGs and tests/bench/report.py writes docs/BENCHMARKS.md.
Every row carries the command that produced it, so any number can be re-run by hand.

Errors are measured by `photon diff A REF --json` (RMSE over linear RGB, relative MSE with
eps 0.01) against the references in tests/bench/ref/ (see references.sh). The error-vs-time
curves come from build/bench/bench_curve, which lets the render compare itself with the
reference after every pass (same formulas); its last point is checked against photon diff.

Sections (--sections a,b,...; default all): rates photons kdtree knn thesis equal scaling
targets complete jobs auto budget real. Environment: PHOTON (the photon binary, default bin/photon), BENCH_BIN
(the directory of the bench tools, default build/bench).
"""
import argparse
import csv
import json
import os
import re
import resource
import shlex
import statistics
import subprocess
import sys
import time

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
PHOTON = os.environ.get("PHOTON", os.path.join(ROOT, "bin", "photon"))
BENCH_BIN = os.environ.get("BENCH_BIN", os.path.join(ROOT, "build", "bench"))
SCENES = ["cornell-empty", "cornell-diffuse", "cornell-specular"]
BUDGETS_DEFAULT = "1,4,16,64"
# The project's targets (issue 6): RMSE the best mature renderer reaches, and its time.
TARGETS = {"cornell-diffuse": (0.0038, 19.0, "path tracing"),
           "cornell-specular": (0.0146, 22.0, "progressive photon mapping")}
# The thesis's times (seed-notes section 5), for the table columns.
THESIS = {
    "direct": "Tables 1/3/5: 1-100 rays/px took 3.6-290.9 s (empty), 5.2-470 s (diffuse), 6.0-559.5 s (specular)",
    "photonmap-direct": "Tables 2/4/6/8: 10k-5M photons, 15-1000 per estimate, radius 25-200: 20-2102 s (direct), 158-20083 s (indirect)",
    "path": "Table 7: 10-1000 rays/px, 133-6739 s, still noisy at 1000",
    "fg": "Table 9: 10k photons, 500 per estimate, radius 100, 10-40 gather rays x 4 rays/px: 1344-5026 s",
    "caustic": "ch. 7: caustic map of 50k photons, radius 1.0, with and without filters (no time given)",
    "complete": "ch. 7.5: direct 10 rays/px + 10 shadow rays, ~200 gather rays, 100k caustic photons: just under 7 hours",
}


class Bench:
    def __init__(self, args):
        self.quick = args.quick
        self.mode = "quick" if args.quick else "lite" if args.lite else "full"
        self.reps = args.reps if args.reps else (1 if self.mode != "full" else 3)
        self.out = os.path.join(ROOT, "tests", "bench", "results", "quick" if self.quick else "")
        self.out = os.path.normpath(args.out or self.out)
        self.tmp = os.path.join(ROOT, "build", "bench", f"runs-{os.getpid()}")
        os.makedirs(self.out, exist_ok=True)
        os.makedirs(self.tmp, exist_ok=True)
        self.res = 64 if self.quick else 256
        self.scenes = ["cornell-diffuse", "cornell-specular"] if self.quick else SCENES
        if args.scenes:
            self.scenes = [s for s in self.scenes if s in args.scenes.split(",")]
            CsvOut.append = True
        # quick: the sections other than `equal` use one scene (the one with every component)
        self.few = ["cornell-specular"] if self.quick else self.scenes
        self.one = ["cornell-diffuse"] if self.mode == "lite" else self.few  # lite: costly tables on one scene
        self.few = [s for s in self.few if s in self.scenes]
        self.one = [s for s in self.one if s in self.scenes]
        self.refs = {}
        self.ref_noise = {}
        self.load_refs()
        self.counter = 0
        self.startup_cpu = self.measure_startup()
        self.budgets = tuple(int(x) for x in args.budgets.split(","))
        self.curve_seconds = args.curve_seconds
        self.candidates = args.candidates
        self.methods = args.methods
        self.budgets_given = args.budgets != BUDGETS_DEFAULT and "real" in args.sections.split(",")
        self.real_scenes = args.real_scenes
        self.real_res = args.real_res
        self.real_reps_long = args.real_reps_long or self.reps

    def measure_startup(self):
        """CPU time of starting photon and exiting (libraries, static init): subtracted from runs."""
        best = 1e9
        for _ in range(3):
            c0 = child_cpu()
            subprocess.run([PHOTON, "integrators"], cwd=ROOT, capture_output=True)
            best = min(best, child_cpu() - c0)
        return best

    # ---- references ---------------------------------------------------------------------
    def load_refs(self):
        refdir = os.path.join(ROOT, "tests", "bench", "ref")
        noise_csv = os.path.join(refdir, "references.csv")
        if os.path.exists(noise_csv):
            with open(noise_csv) as f:
                for row in csv.DictReader(f):
                    self.ref_noise[row["file"]] = float(row["noise_rmse"])
        for s in SCENES:
            name = f"{s}-64.exr" if self.quick else f"{s}.exr"
            p = os.path.join(refdir, name)
            if os.path.exists(p):
                self.refs[s] = p
        missing = [s for s in self.scenes if s not in self.refs]
        if missing:
            print(f"bench: no reference for {missing} in tests/bench/ref/ (run `make references`); "
                  "their errors are left empty", file=sys.stderr)

    def noise(self, scene):
        p = self.refs.get(scene)
        return self.ref_noise.get(os.path.basename(p), float("nan")) if p else float("nan")

    # ---- running ------------------------------------------------------------------------
    def scene_path(self, s):
        return os.path.join("scenes", s + ".json")

    def render(self, scene, sets, spp=None, integrator=None, res=None, tag="r", layers=()):
        """photon render, then photon diff against the reference. Returns a dict of results."""
        res = res or self.res
        self.counter += 1
        out = os.path.join(self.tmp, f"{tag}-{self.counter}.exr")
        cmd = [PHOTON, "render", self.scene_path(scene), "-o", out]
        if integrator:
            cmd += ["--integrator", integrator]
        if spp:
            cmd += ["--spp", str(spp)]
        allsets = [f"image.width={res}", f"image.height={res}"] + list(sets)
        for kv in allsets:
            cmd += ["--set", kv]
        t0 = time.monotonic()
        c0 = child_cpu()
        p = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
        wall = time.monotonic() - t0
        cpu = child_cpu() - c0
        if p.returncode != 0:
            raise RuntimeError(f"render failed ({p.returncode}): {shlex.join(cmd)}\n{p.stderr}")
        r = parse_summary(p.stdout)
        r["wall_s"] = wall
        # CPU seconds of the render proper (process start-up subtracted) and the share of the
        # threads' wall time they got: a load-independent measure of the work done.
        r["cpu_s"] = max(0.0, cpu - self.startup_cpu)
        th = next((int(kv.split("=")[1]) for kv in sets if kv.startswith("render.threads=")), 0) or os.cpu_count()
        r["cpu_share"] = min(1.0, r["cpu_s"] / (max(r.get("total_s", wall), 1e-3) * th))
        r["idle_est_s"] = r["cpu_s"] / th
        shown = ["photon", "render", self.scene_path(scene), "-o", "out.exr"] + cmd[5:]
        r["cmd"] = shlex.join(shown).replace(" --set image.width=256 --set image.height=256", "")
        ref = self.refs.get(scene) if res == self.res else None
        for layer in ("beauty",) + tuple(layers):
            d = self.diff(out, ref, layer) if ref else {}
            pre = "" if layer == "beauty" else layer + "_"
            r[pre + "rmse"] = d.get("rmse", "")
            r[pre + "rel_mse"] = d.get("rel_mse", "")
        if ref and r["rmse"] != "":
            n = self.noise(scene)
            r["rmse_corr"] = (max(0.0, r["rmse"] ** 2 - n * n)) ** 0.5 if n == n else ""
        else:
            r["rmse_corr"] = ""
        os.unlink(out)
        return r

    def diff(self, a, ref, layer="beauty"):
        cmd = [PHOTON, "diff", a, ref, "--json"] + (["--layer", layer] if layer != "beauty" else [])
        p = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
        if p.returncode not in (0, 3):
            raise RuntimeError(f"diff failed: {shlex.join(cmd)}\n{p.stderr}")
        return json.loads(p.stdout)

    def median_render(self, scene, sets, reps=None, **kw):
        """Repeated renders (different seeds), the median time and the median error."""
        runs = []
        for i in range(reps or self.reps):
            runs.append(self.render(scene, list(sets) + [f"render.seed={1 + i}"], **kw))
        out = dict(runs[0])
        for k, v in runs[0].items():
            if isinstance(v, float) or isinstance(v, int):
                vals = [r[k] for r in runs if isinstance(r.get(k), (int, float))]
                if vals:
                    m = statistics.median(vals)
                    out[k] = int(round(m)) if all(isinstance(v, int) for v in vals) else m
        out["reps"] = len(runs)
        out["total_s_min"] = min(r["total_s"] for r in runs)
        out["total_s_max"] = max(r["total_s"] for r in runs)
        out["cmd"] = runs[0]["cmd"].replace(" --set render.seed=1", "")
        return out

    def curve(self, scene, sets, seconds, tag, scene_file=None, ref=None, res=None):
        """bench_curve: one progressive render with the reference attached."""
        ref = ref or self.refs.get(scene)
        if not ref:
            return None, {}
        self.counter += 1
        out = os.path.join(self.tmp, f"{tag}-{self.counter}.exr")
        scene_file = scene_file or self.scene_path(scene)
        res = res or self.res
        cmd = [os.path.join(BENCH_BIN, "bench_curve"), scene_file, ref, "-o", out]
        allsets = [f"image.width={res}", f"image.height={res}", f"render.stop.max_seconds={seconds}"] + list(sets)
        for kv in allsets:
            cmd += ["--set", kv]
        c0 = child_cpu()
        p = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
        cpu = max(0.0, child_cpu() - c0 - self.startup_cpu)
        if p.returncode != 0:
            raise RuntimeError(f"bench_curve failed: {shlex.join(cmd)}\n{p.stderr}")
        meta, pts = {}, []
        for line in p.stdout.splitlines():
            if line.startswith("# "):
                k, _, v = line[2:].partition(" ")
                meta[k] = v
            elif line and line[0].isdigit():
                t, spp, rmse, rel, ermse, erel = line.split(",")
                pts.append((float(t), int(spp), float(rmse), float(rel), float(ermse), float(erel)))
        d = self.diff(out, ref)
        meta["diff_rmse"] = d["rmse"]
        meta["cpu_s"] = cpu
        meta["cpu_share"] = min(1.0, cpu / (max(float(meta.get("total_s", 1)), 1e-3) * int(meta.get("threads", 2))))
        meta["cmd"] = shlex.join(["bench_curve", scene_file, os.path.relpath(ref, ROOT)] + cmd[5:])
        os.unlink(out)
        return pts, meta


def child_cpu():
    u = resource.getrusage(resource.RUSAGE_CHILDREN)
    return u.ru_utime + u.ru_stime


def parse_summary(text):
    r = {}
    m = re.search(r"time: total ([\d.]+) s \(photons ([\d.]+) s, preprocess ([\d.]+) s, render ([\d.]+) s\)", text)
    if m:
        r["total_s"], r["photons_s"], r["preprocess_s"], r["render_s"] = map(float, m.groups())
    m = re.search(r"rays: ([\d.e+-]+)/s \(primary ([\d.e+-]+)/s, shadow ([\d.e+-]+)/s, bounce ([\d.e+-]+)/s\); samples ([\d.e+-]+)/s", text)
    if m:
        r["rays_per_s"], r["primary_per_s"], r["shadow_per_s"], r["bounce_per_s"], r["samples_per_s"] = map(float, m.groups())
    m = re.search(r"photons: emitted (\d+), stored global (\d+), caustic (\d+)", text)
    r["photons_emitted"], r["photons_global"], r["photons_caustic"] = map(int, m.groups()) if m else (0, 0, 0)
    m = re.search(r"rendered \d+x\d+ with \S+, (\d+) spp", text)
    r["spp"] = int(m.group(1)) if m else 0
    m = re.search(r"global lookup radius ([\d.]+)", text)
    r["global_radius"] = float(m.group(1)) if m else ""
    m = re.search(r"caustic lookup radius ([\d.]+)", text)
    r["caustic_radius"] = float(m.group(1)) if m else ""
    return r


def sel(b, quick, lite, full):
    return quick if b.mode == "quick" else lite if b.mode == "lite" else full


class CsvOut:
    append = False  # --scenes: add rows to the CSVs of an earlier run instead of starting them again

    def __init__(self, path, cols):
        add = CsvOut.append and os.path.exists(path)
        self.f = open(path, "a" if add else "w", newline="")
        self.w = csv.DictWriter(self.f, fieldnames=cols, extrasaction="ignore")
        if not add:
            self.w.writeheader()

    def row(self, **kw):
        self.w.writerow({k: fmt(v) for k, v in kw.items()})
        self.f.flush()

    def close(self):
        self.f.close()


def fmt(v):
    if isinstance(v, float):
        return f"{v:.6g}"
    return v


RUNCOLS = ["total_s", "photons_s", "preprocess_s", "render_s", "cpu_s", "cpu_share", "idle_est_s",
           "rmse", "rel_mse", "rmse_corr", "spp",
           "photons_emitted", "photons_global", "photons_caustic", "reps", "total_s_min", "total_s_max", "cmd"]


def log(msg):
    print(f"[{time.strftime('%H:%M:%S')}] {msg}", flush=True)


# ---- sections -------------------------------------------------------------------------------
def sec_rates(b):
    """Issue 2: rays/s (primary, shadow) and path samples/s on cornell-specular."""
    o = CsvOut(os.path.join(b.out, "rates.csv"), ["scene", "integrator", "spp", "rays_per_s", "primary_per_s",
                                                 "shadow_per_s", "bounce_per_s", "samples_per_s", "render_s", "cpu_s",
                                                 "cpu_share", "reps", "cmd"])
    for integ, spp in (("path", sel(b, 4, 16, 32)), ("direct", sel(b, 16, 32, 64))):
        r = b.median_render("cornell-specular", [], spp=spp, integrator=integ, tag="rates",
                            reps=None if b.quick else max(b.reps, 3))
        o.row(scene="cornell-specular", integrator=integ, **r)
        log(f"rates {integ}: {r['rays_per_s']:.3g} rays/s, {r['samples_per_s']:.3g} samples/s")
    o.close()


def sec_photons(b):
    """Issue 3: photons emitted and stored per second; photonmap at default settings."""
    o = CsvOut(os.path.join(b.out, "photons.csv"), ["scene", "global", "caustic", "photons_s", "photons_emitted",
                                                   "photons_global", "photons_caustic", "emitted_per_s", "stored_per_s", "reps", "cmd"])
    counts = sel(b, (100000,), (100000, 1000000), (100000, 1000000, 4000000))
    for s in [x for x in (["cornell-specular"] if b.mode == "lite" else b.few) if x in b.scenes]:
        for n in counts:
            caustic = n // 2 if s == "cornell-specular" else 0
            r = b.median_render(s, [f"render.photons.global={n}", f"render.photons.caustic={caustic}",
                                    "render.photons.irradiance_stride=0"], spp=1, integrator="photonmap-direct",
                                res=16, tag="ph")
            stored = r["photons_global"] + r["photons_caustic"]
            o.row(scene=s, **{"global": n, "caustic": caustic}, emitted_per_s=r["photons_emitted"] / r["photons_s"],
                  stored_per_s=stored / r["photons_s"], **{k: r[k] for k in ("photons_s", "photons_emitted", "photons_global",
                                                                         "photons_caustic", "reps", "cmd")})
            log(f"photons {s} {n}: {r['photons_s']:.3f} s, {stored / r['photons_s']:.3g} stored/s")
    o.close()
    o = CsvOut(os.path.join(b.out, "photonmap_default.csv"), ["scene"] + RUNCOLS)
    for s in b.scenes:
        r = b.median_render(s, [], integrator="photonmap", tag="pmdef")
        o.row(scene=s, **r)
        log(f"photonmap default {s}: {r['total_s']:.2f} s rmse {r['rmse']}")
    o.close()


def run_tool(args, out_csv):
    p = subprocess.run(args, cwd=ROOT, capture_output=True, text=True)
    if p.returncode != 0:
        raise RuntimeError(f"{shlex.join(args)} failed:\n{p.stderr}")
    with open(out_csv, "w") as f:
        f.write(p.stdout)


def sec_kdtree(b):
    log("bench_kdtree")
    run_tool([os.path.join(BENCH_BIN, "bench_kdtree")] + sel(b, ["--smoke"], ["--quick"], []), os.path.join(b.out, "kdtree.csv"))


def sec_knn(b):
    exe = os.path.join(BENCH_BIN, "bench_knn")
    if not os.path.exists(exe):
        log("bench_knn not built (libnanoflann-dev missing?): skipped")
        return
    log("bench_knn")
    run_tool([exe] + (["--quick"] if b.quick else []), os.path.join(b.out, "knn.csv"))


def sec_thesis(b):
    """The thesis's experiments (ch. 7) with our time and error beside them."""
    o = CsvOut(os.path.join(b.out, "thesis.csv"), ["experiment", "scene", "params", "compared"] + RUNCOLS +
               ["direct_rmse", "indirect_rmse", "caustic_rmse", "caustic_rel_mse", "global_radius", "caustic_radius"])
    q = b.quick

    def row(exp, s, params, compared, r):
        o.row(experiment=exp, scene=s, params=params, compared=compared, **r)
        log(f"thesis {exp} {s} {params}: {r['total_s']:.2f} s rmse {r.get('rmse')} direct {r.get('direct_rmse', '')}")

    # Tables 1/3/5: ray tracing of direct light, 1-100 rays per pixel; error of the direct layer.
    for s in b.few:
        for spp in sel(b, (4,), (1, 10, 100), (1, 4, 10, 50, 100)):
            r = b.median_render(s, [], spp=spp, integrator="direct", tag="t1", layers=("direct",))
            row("T1/3/5 direct", s, f"{spp} rays/px", "direct layer", r)
    # Tables 2/4/6: direct visualisation of the photon map (photons, per estimate, radius, rays/px).
    pmd = [(100000, 100, 50, 4)] if q else [(10000, 50, 100, 4), (100000, 100, 50, 4)] if b.mode == "lite" else \
          [(10000, 15, 25, 4), (10000, 50, 100, 4), (100000, 100, 50, 4), (1000000, 500, 50, 4), (1000000, 1000, 200, 1)]
    for s in (b.one if b.mode == "lite" else b.few):
        for n, k, rad, spp in pmd:
            sets = [f"render.photons.global={n}", f"render.photons.estimate={k}", f"render.photons.max_radius={rad}",
                    "render.photons.irradiance_stride=0"]
            r = b.median_render(s, sets, spp=spp, integrator="photonmap-direct", tag="t2", reps=1 if n >= 1000000 else None)
            row("T2/4/6/8 photonmap-direct", s, f"{n} photons, {k}/estimate, r {rad}, {spp} rays/px", "beauty", r)
    # Table 7: path tracing, 10-1000 rays per pixel.
    for s in (b.one if b.mode == "lite" else b.few):
        for spp in sel(b, (10,), (10, 100), (10, 100, 1000)):
            if spp == 1000 and s != "cornell-diffuse":
                continue
            r = b.median_render(s, [], spp=spp, integrator="path", tag="t7", layers=("indirect",),
                                reps=1 if spp >= 1000 else None)
            row("T7 path", s, f"{spp} rays/px", "beauty", r)
    # Table 9: final gathering, 10k photons, 500 per estimate, radius 100, 10-40 gather rays x 4.
    for s in b.one:
        for ic in ("false", "true"):
            for g in sel(b, (10,), (10, 40), (10, 20, 40)):
                sets = ["render.photons.global=10000", "render.photons.estimate=500", "render.photons.max_radius=100",
                        f"render.final_gather.rays={g}", f"render.irradiance_cache.enabled={ic}"]
                if ic == "true":
                    sets.append(f"render.irradiance_cache.rays={max(g * 4, 16)}")
                r = b.median_render(s, sets, spp=4, integrator="photonmap", tag="t9", layers=("direct", "indirect"))
                row("T9 final gathering" + (" + irradiance cache" if ic == "true" else ""), s,
                    f"10k photons, 500/estimate, r 100, {g} gather rays x 4 rays/px", "beauty", r)
    # Caustics: 50k caustic photons, radius 1.0 (thesis) and automatic, each filter.
    s = "cornell-specular"
    if s in b.scenes:
        for rad in sel(b, ("auto",), ("auto",), ("1.0", "auto")):
            for filt in (("none", "cone") if q else ("none", "cone", "gauss", "simpson")):
                sets = ["render.photons.caustic=50000", f"render.photons.filter={filt}"]
                if rad != "auto":
                    sets.append(f"render.photons.caustic_max_radius={rad}")
                r = b.median_render(s, sets, spp=4, integrator="photonmap", tag="tc", layers=("caustic",))
                row("caustic map", s, f"50k caustic photons, radius {rad}, filter {filt}", "caustic layer", r)
    o.close()


def complete_sets():
    return ["render.shadow_rays=10", "render.final_gather.rays=200", "render.irradiance_cache.rays=200",
            "render.photons.caustic=100000"]


def sec_complete(b):
    """ch. 7.5: the complete solution at 512x512 (target <= 30 s), and at the bench size with its error."""
    o = CsvOut(os.path.join(b.out, "complete.csv"), ["scene", "res", "variant"] + RUNCOLS)
    res = 128 if b.quick else 512
    for s in [x for x in (["cornell-specular"] if b.mode == "lite" else b.few) if x in b.scenes]:
        r = b.median_render(s, complete_sets(), spp=10, integrator="photonmap", res=res, tag="c512",
                            reps=sel(b, 1, 1, 2))
        o.row(scene=s, res=res, variant="irradiance cache (default)", **r)
        log(f"complete {s} {res}: {r['total_s']:.2f} s")
        r = b.median_render(s, complete_sets(), spp=10, integrator="photonmap", tag="c256", reps=1)
        o.row(scene=s, res=b.res, variant="irradiance cache (default)", **r)
        log(f"complete {s} {b.res}: {r['total_s']:.2f} s rmse {r['rmse']}")
    o.close()


def equal_methods(quick):
    m = [("path", "path", []),
         ("path+adaptive", "path", ["render.adaptive.enabled=true", "render.adaptive.min_spp=16", "render.adaptive.step=8"]),
         ("photonmap-direct", "photonmap-direct", []),
         ("photonmap", "photonmap", []),
         ("photonmap, no irradiance cache", "photonmap", ["render.irradiance_cache.enabled=false"]),
         ("photonmap, no precomputed irradiance", "photonmap", ["render.final_gather.precomputed=false"]),
         ("photonmap+adaptive", "photonmap", ["render.adaptive.enabled=true", "render.adaptive.min_spp=16",
                                              "render.adaptive.step=8"]),
         ("auto", "auto", [])]  # the default: what a job that names no integrator gets
    return m


# The extensions of issue 8, each measured by its curve only (no separate budget runs): the
# report gives the time each needs to reach the error its baseline reaches (EXTENSION_BASE).
EXTENSIONS = [("photonmap+guided (no cache)", "photonmap", ["render.irradiance_cache.enabled=false",
                                                            "render.final_gather.guided=true"]),
              ("photonmap+shadow photons", "photonmap", ["render.photons.shadow=true"]),
              ("photonmap+importons", "photonmap", ["render.photons.importons=200000"]),
              ("sppm", "sppm", [])]
EXTENSION_BASE = {"photonmap+guided (no cache)": "photonmap, no irradiance cache"}


def sec_equal(b):
    """Equal-time comparison: curves (error after every pass) and separate max_seconds renders."""
    budgets = (1, 4) if b.quick else b.budgets
    curve_s = b.curve_seconds or budgets[-1]
    only = set(b.methods.split(",")) if b.methods else None
    if only:  # re-run some methods: their old rows go, the rest of the earlier run stays
        for name in ("curves.csv", "curves_meta.csv", "equal_time.csv"):
            drop_rows(os.path.join(b.out, name), lambda r: r["scene"] in b.scenes and r["method"] in only)
        CsvOut.append = True
    oc = CsvOut(os.path.join(b.out, "curves.csv"), ["scene", "method", "t_s", "t_idle_s", "spp", "rmse", "rel_mse",
                                                   "est_rmse", "est_rel_mse"])
    om = CsvOut(os.path.join(b.out, "curves_meta.csv"), ["scene", "method", "total_s", "photons_s", "preprocess_s",
                                                        "render_s", "cpu_s", "cpu_share", "passes", "spp", "last_rmse",
                                                        "diff_rmse", "cmd"])
    oe = CsvOut(os.path.join(b.out, "equal_time.csv"), ["scene", "method", "budget_s"] + RUNCOLS)
    for s in b.scenes:
        for name, integ, sets in equal_methods(b.quick) + EXTENSIONS:
            if only and name not in only:
                continue
            allsets = [f"render.integrator={integ}"] + sets
            pts, meta = b.curve(s, allsets, curve_s, "curve")
            if pts is None:
                continue
            share = meta["cpu_share"]  # t_idle_s: the time on 2 idle cores, if the CPU share was steady
            for p in pts:
                oc.row(scene=s, method=name, t_s=p[0], t_idle_s=p[0] * share, spp=p[1], rmse=p[2], rel_mse=p[3], est_rmse=p[4], est_rel_mse=p[5])
            om.row(scene=s, method=name, last_rmse=pts[-1][2] if pts else "", **meta)
            log(f"curve {s} {name}: {len(pts)} points, last rmse {pts[-1][2] if pts else '-'} (photon diff {meta['diff_rmse']:.6g})")
            if any(name == e[0] for e in EXTENSIONS) or name.startswith("photonmap, no"):
                runs = ()  # variants and extensions: the curve only
            elif b.mode == "full":
                runs = budgets[:-1]
            else:  # quick, lite: one short budget, for path and photonmap only
                runs = budgets[-2:-1] if integ in ("path", "photonmap") and not sets else ()
            for S in runs:
                reps = b.reps if S <= 4 else 1
                r = b.median_render(s, sets + [f"render.stop.max_seconds={S}"], integrator=integ, tag="eq", reps=reps)
                oe.row(scene=s, method=name, budget_s=S, **r)
                log(f"equal {s} {name} {S}s: total {r['total_s']:.2f} s rmse {r['rmse']}")
    oc.close()
    om.close()
    oe.close()


def drop_rows(path, pred):
    if not os.path.exists(path):
        return
    with open(path) as f:
        rd = csv.DictReader(f)
        cols, rows = rd.fieldnames, [r for r in rd if not pred(r)]
    with open(path, "w", newline="") as f:
        wr = csv.DictWriter(f, fieldnames=cols)
        wr.writeheader()
        wr.writerows(rows)


def sec_scaling(b):
    """How cost grows: photon count (trace+build, render = queries), resolution, gather rays, threads."""
    o = CsvOut(os.path.join(b.out, "scaling.csv"), ["what", "scene", "x", "threads"] + RUNCOLS +
               ["rays_per_s", "samples_per_s"])
    s = "cornell-diffuse"
    if s not in b.scenes:
        return
    for n in sel(b, (10000, 100000), (10000, 100000, 1000000), (10000, 100000, 1000000, 4000000)):
        r = b.median_render(s, [f"render.photons.global={n}", "render.photons.irradiance_stride=0"], spp=4,
                            integrator="photonmap-direct", tag="sc", reps=1 if n >= 1000000 else None)
        o.row(what="photons (photonmap-direct, 4 spp)", scene=s, x=n, threads=2, **r)
        log(f"scaling photons {n}: photons {r['photons_s']:.3f} s, render {r['render_s']:.3f} s")
    for res in sel(b, (32, 64), (128, 256), (128, 256, 512)):
        r = b.median_render(s, [], spp=4 if b.quick else 16, integrator="path", res=res, tag="sc")
        o.row(what="resolution (path)", scene=s, x=res, threads=2, **r)
        log(f"scaling res {res}: render {r['render_s']:.3f} s")
    for g in sel(b, (8,), (8, 32), (8, 16, 32, 64, 128)):
        r = b.median_render(s, [f"render.final_gather.rays={g}", "render.irradiance_cache.enabled=false"], spp=1,
                            integrator="photonmap", tag="sc")
        o.row(what="final-gather rays (photonmap, no cache, 1 spp)", scene=s, x=g, threads=2, **r)
        log(f"scaling gather {g}: render {r['render_s']:.3f} s")
    # threads 1 vs 2, back to back in one run (the ratio is what matters on a shared machine)
    for integ, spp in ((("path", 16),) if b.quick else (("path", 16), ("photonmap", 4))):
        for th in (1, 2):
            r = b.median_render(s, [f"render.threads={th}"], spp=spp, integrator=integ, tag="th",
                                reps=sel(b, 1, 1, None))
            o.row(what=f"threads ({integ}, {spp} spp)", scene=s, x=th, threads=th, **r)
            log(f"scaling threads {integ} {th}: total {r['total_s']:.3f} s render {r['render_s']:.3f} s")
    o.close()


def target_candidates(quick):
    """Settings tried against the project's targets (RMSE of the mature renderer, <= 5 s)."""
    ad = ["render.adaptive.enabled=true", "render.adaptive.min_spp=16", "render.adaptive.threshold=0.02"]
    return {
        "cornell-diffuse": [
            ("photonmap+adaptive (issue's example)", ["render.integrator=photonmap", "render.spp=1024"] + ad),
            ("photonmap+adaptive thr 0.01", ["render.integrator=photonmap", "render.spp=1024",
                                             "render.adaptive.enabled=true", "render.adaptive.min_spp=16",
                                             "render.adaptive.threshold=0.01"]),
            ("path, 256 spp", ["render.integrator=path", "render.spp=256"]),
            ("photonmap, 64 spp", ["render.integrator=photonmap", "render.spp=64"]),
            ("photonmap+adaptive, 400k photons", ["render.integrator=photonmap", "render.spp=1024",
                                                  "render.photons.global=400000"] + ad),
        ],
        "cornell-specular": [
            ("photonmap+adaptive", ["render.integrator=photonmap", "render.spp=1024"] + ad),
            ("photonmap+adaptive, 400k caustic", ["render.integrator=photonmap", "render.spp=1024",
                                                  "render.photons.caustic=400000"] + ad),
            ("photonmap+adaptive thr 0.1, min 8, max 256 spp", ["render.integrator=photonmap", "render.spp=256",
                                                                "render.adaptive.enabled=true", "render.adaptive.min_spp=8",
                                                                "render.adaptive.threshold=0.1"]),
            ("photonmap+adaptive thr 0.04", ["render.integrator=photonmap", "render.spp=1024",
                                             "render.adaptive.enabled=true", "render.adaptive.min_spp=16",
                                             "render.adaptive.threshold=0.04"]),
            ("path, 256 spp", ["render.integrator=path", "render.spp=256"]),
            ("photonmap, 64 spp", ["render.integrator=photonmap", "render.spp=64"]),
            ("path, 1024 spp", ["render.integrator=path", "render.spp=1024"]),
        ],
    }


def sec_targets(b):
    o = CsvOut(os.path.join(b.out, "targets.csv"), ["scene", "setting", "target_rmse", "target_s"] + RUNCOLS)
    for s, cands in target_candidates(b.quick).items():
        if s not in b.scenes:
            continue
        if b.candidates:
            cands = [cands[int(i)] for i in b.candidates.split(",") if int(i) < len(cands)]
        for name, sets in sel(b, cands[:2], cands[:2], cands) if not b.candidates else cands:
            r = b.median_render(s, sets, tag="tg", reps=None if b.quick else max(b.reps, 3))
            tr, ts, _ = TARGETS[s]
            o.row(scene=s, setting=name, target_rmse=tr, target_s=ts, **r)
            log(f"target {s} {name}: {r['total_s']:.2f} s rmse {r['rmse']}")
    o.close()


def free_port():
    import socket
    with socket.socket() as so:
        so.bind(("127.0.0.1", 0))
        return so.getsockname()[1]


def http_json(url, body=None, timeout=60):
    import urllib.request
    req = urllib.request.Request(url, data=json.dumps(body).encode() if body is not None else None,
                                 headers={"Content-Type": "application/json"} if body is not None else {})
    with urllib.request.urlopen(req, timeout=timeout) as r:
        return json.load(r)


def sec_jobs(b):
    """Issue 12: the error curves as the daemon reports them. One photond, one job per scene and
    method with a time budget ("stop": {"max_seconds"}) and a reference ("reference"); the curve
    is the job's own stats.curve (true RMSE against the reference and the estimated error, per pass)."""
    budget = 4 if b.quick else 16
    port = free_port()
    data = os.path.join(b.tmp, "jobs-data")
    log_path = os.path.join(b.tmp, "photond.log")
    photond = os.path.join(os.path.dirname(PHOTON), "photond")
    with open(log_path, "w") as lf:
        d = subprocess.Popen([photond, "--listen", "127.0.0.1", "--port", str(port), "--threads", "2", "--nice", "0",
                              "--data-dir", data, "--scenes", os.path.join(ROOT, "scenes"),
                              "--references", os.path.join(ROOT, "tests", "bench", "ref")],
                             cwd=ROOT, stdout=lf, stderr=lf)
    base = f"http://127.0.0.1:{port}"
    o = CsvOut(os.path.join(b.out, "jobcurves.csv"), ["scene", "method", "t_s", "spp", "rmse", "rel_mse", "est_rmse",
                                                     "est_rel_mse"])
    om = CsvOut(os.path.join(b.out, "jobcurves_meta.csv"), ["scene", "method", "budget_s", "total_s", "photons_s",
                                                           "preprocess_s", "render_s", "passes", "spp", "stop_reason",
                                                           "last_rmse", "est_rel_error", "request"])
    try:
        for _ in range(100):
            try:
                http_json(base + "/v1/health", timeout=1)
                break
            except OSError:
                time.sleep(0.1)
        for s in b.scenes:
            ref = os.path.basename(b.refs.get(s, ""))[:-4]
            if not ref:
                continue
            for integ in ("path", "photonmap", "sppm"):
                job = {"scene_name": s, "image": {"width": b.res, "height": b.res}, "render": {"integrator": integ},
                       "stop": {"max_seconds": budget}, "reference": ref}
                jid = http_json(base + "/v1/jobs", job)["id"]
                for _ in range(200):
                    st = http_json(f"{base}/v1/jobs/{jid}?wait=30", timeout=60)
                    if st["state"] in ("done", "failed", "cancelled"):
                        break
                if st["state"] != "done":
                    raise RuntimeError(f"job {jid} ({s}, {integ}) ended {st['state']}: {st.get('error')}")
                stats = st["stats"]
                for p in stats["curve"]:
                    o.row(scene=s, method=integ, t_s=p["t"], spp=p["spp"], rmse=p["rmse"], rel_mse=p["relmse"],
                          est_rmse=p.get("est_rmse", ""), est_rel_mse=p.get("est_relmse", ""))
                tm = stats.get("times", {})
                last = stats["curve"][-1] if stats["curve"] else {}
                om.row(scene=s, method=integ, budget_s=budget, total_s=tm.get("total_s", ""), photons_s=tm.get("photons_s", ""),
                       preprocess_s=tm.get("preprocess_s", ""), render_s=tm.get("render_s", ""), passes=stats.get("passes", ""),
                       spp=stats.get("spp", ""), stop_reason=stats.get("stop_reason", ""), last_rmse=last.get("rmse", ""),
                       est_rel_error=(stats.get("estimated_error") or {}).get("rel_error", ""),
                       request="curl -s -H 'Content-Type: application/json' -d '" + json.dumps(job) +
                               "' http://127.0.0.1:8080/v1/jobs")
                log(f"job {s} {integ}: {len(stats['curve'])} points, last rmse {last.get('rmse')}")
    finally:
        d.terminate()
        d.wait(timeout=30)
        o.close()
        om.close()


def sec_auto(b):
    """Issue 12: automatic photon counts against hand-tuned ones, at equal time (photonmap with a
    render budget): the automatic choice should land near the best of the sweep."""
    budget = 2 if b.quick else 8
    o = CsvOut(os.path.join(b.out, "auto_photons.csv"), ["scene", "varied", "setting"] + RUNCOLS)
    px = b.res * b.res
    for s in [x for x in ("cornell-diffuse", "cornell-specular") if x in b.scenes]:
        sweeps = [("global", None)] + [("global", int(px * m)) for m in sel(b, (0.5, 8), (0.5, 1, 4, 8), (0.25, 0.5, 1, 4, 8, 16))]
        if s == "cornell-specular":
            sweeps += [("caustic", int(px * m)) for m in sel(b, (0.25, 4), (0.25, 4), (0.125, 0.25, 0.5, 2, 4, 8))]
        for varied, n in sweeps:
            sets = [f"render.stop.max_seconds={budget}"]
            if n is not None:
                sets.append(f"render.photons.{varied}={n}")
            r = b.median_render(s, sets, integrator="photonmap", tag="auto", reps=1 if b.quick else 2)
            label = "auto" if n is None else f"{varied} {n}"
            o.row(scene=s, varied="both" if n is None else varied, setting=label, **r)
            log(f"auto {s} {label}: stored {r['photons_global']}/{r['photons_caustic']}, total {r['total_s']:.2f} s rmse {r['rmse']}")
    o.close()


def sec_budget(b):
    """Issue 15: render.stop.max_seconds bounds the whole job. The wall time of `photon render`
    (process start to outputs written) against the budget, for every integrator; the ratio
    should stay <= 1.1 (test_budget.sh allows 1.1 x budget + 0.3 s)."""
    budgets = (2,) if b.quick else (2, 5)
    o = CsvOut(os.path.join(b.out, "budget.csv"), ["scene", "integrator", "budget_s", "wall_s", "ratio", "total_s",
                                                  "photons_s", "preprocess_s", "render_s", "spp", "cpu_share",
                                                  "photons_global", "cmd"])
    for s in [x for x in ("cornell-diffuse", "cornell-specular", "cornell-refraction") if x in b.scenes]:
        for integ in ("direct", "path", "photonmap", "photonmap-direct", "sppm"):
            for S in budgets:
                r = b.render(s, [f"render.stop.max_seconds={S}"], integrator=integ, tag="budget")
                o.row(scene=s, integrator=integ, budget_s=S, ratio=r["wall_s"] / S, **r)
                log(f"budget {s} {integ} {S}s: wall {r['wall_s']:.2f} s (ratio {r['wall_s'] / S:.3f}), {r.get('spp')} spp")
    o.close()


# ---- real geometry (issue 16, item 5) ------------------------------------------------------
# The scenes of scenes/bench-real/ (meshes from make_meshes.py there), each with what it tests.
# Their references are tests/bench/ref/real-NAME.exr (references.sh, REAL_PLAN); a scene without
# one, or one that does not validate, is skipped
# with a printed note. mask_above: reference beauty values above this are emitters seen
# directly and are left out of every number (with a 1-pixel rim); the scenes keep their lights
# out of the frame, so None (no mask) is the rule.
REAL_SCENES = [
    ("floor", "small bright sphere light over a large floor (metres)", None),
    ("glass", "glass bunny casting a caustic (2000-unit floor)", None),
    ("gap", "closed room lit through a door gap (decimetres)", None),
    ("metal", "glossy metal meshes (centimetres)", None),
    ("window", "sun through a window into a closed room (millimetres)", None),
    ("env", "environment light (metres)", None),
]
REAL_METHODS = [("path", "path", []),
                ("photonmap", "photonmap", []),
                ("photonmap+adaptive", "photonmap", ["render.adaptive.enabled=true", "render.adaptive.min_spp=16",
                                                     "render.adaptive.step=8"]),
                ("sppm", "sppm", []),
                ("auto", "auto", [])]  # the default: what a job that names no integrator gets
REAL_COLS = ["scene", "method", "budget_s", "wall_s", "total_s", "photons_s", "preprocess_s", "render_s", "cpu_s",
             "cpu_share", "spp", "rmse", "rmse_corr", "rel_mse", "mean", "mean_ref", "energy_ratio",
             "indirect_mean", "indirect_ref", "indirect_ratio", "caustic_ratio", "direct_ratio", "masked_pixels",
             "ref_noise", "reps", "total_s_min", "total_s_max", "photons_global", "photons_caustic", "cmd"]


def real_scene_ok(b, name):
    """The scene validates and renders (one 4x4 sample), else the reason."""
    p = subprocess.run([PHOTON, "render", os.path.join("scenes", "bench-real", name + ".json"), "-o",
                        os.path.join(b.tmp, "validate.exr"), "--spp", "1", "--set", "image.width=4",
                        "--set", "image.height=4", "--set", "render.integrator=path", "--quiet"],
                       cwd=ROOT, capture_output=True, text=True)
    return None if p.returncode == 0 else (p.stderr.strip().splitlines() or ["failed"])[-1]


def real_compare(b, out, ref, mask_above):
    cmd = [os.path.join(BENCH_BIN, "exr_compare"), out, ref] + (["--mask-above", str(mask_above)] if mask_above else [])
    p = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
    if p.returncode != 0:
        raise RuntimeError(f"exr_compare failed: {shlex.join(cmd)}\n{p.stderr}")
    return json.loads(p.stdout)


def real_numbers(cmp, noise):
    """The row fields from exr_compare's JSON: beauty error and energy, component layers' energy."""
    L = cmp["layers"]
    be = L["beauty"]
    r = {"rmse": be["rmse"], "rel_mse": be["rel_mse"], "mean": be["mean_a"], "mean_ref": be["mean_ref"],
         "energy_ratio": be["ratio"], "masked_pixels": cmp["masked_pixels"], "ref_noise": noise}
    r["rmse_corr"] = (max(0.0, be["rmse"] ** 2 - noise ** 2)) ** 0.5 if noise == noise else ""
    for layer in ("indirect", "caustic", "direct"):
        d = L.get(layer) or {}
        r[layer + "_ratio"] = d.get("ratio") if d.get("ratio") is not None else ""
        if layer == "indirect":
            r["indirect_mean"], r["indirect_ref"] = d.get("mean_a", ""), d.get("mean_ref", "")
    return r


def real_render(b, name, sets, integ, ref, mask_above, tag):
    """One photon render of a real scene at the reference's size, measured by exr_compare."""
    b.counter += 1
    out = os.path.join(b.tmp, f"{tag}-{b.counter}.exr")
    scene = os.path.join("scenes", "bench-real", name + ".json")
    cmd = [PHOTON, "render", scene, "-o", out, "--integrator", integ]
    for kv in sets:
        cmd += ["--set", kv]
    t0 = time.monotonic()
    c0 = child_cpu()
    p = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
    wall, cpu = time.monotonic() - t0, child_cpu() - c0
    if p.returncode != 0:
        raise RuntimeError(f"render failed ({p.returncode}): {shlex.join(cmd)}\n{p.stderr}")
    r = parse_summary(p.stdout)
    r["wall_s"] = wall
    r["cpu_s"] = max(0.0, cpu - b.startup_cpu)
    r["cpu_share"] = min(1.0, r["cpu_s"] / (max(r.get("total_s", wall), 1e-3) * (os.cpu_count() or 2)))
    r.update(real_numbers(real_compare(b, out, ref, mask_above), b.ref_noise.get(os.path.basename(ref), float("nan"))))
    r["cmd"] = shlex.join(["photon", "render", scene, "-o", "out.exr"] + cmd[5:]).replace(
        f" --set image.width={b.real_res} --set image.height={b.real_res}", "")
    os.unlink(out)
    return r


def median_rows(runs):
    out = dict(runs[0])
    for k, v in runs[0].items():
        vals = [x[k] for x in runs if isinstance(x.get(k), (int, float))]
        if vals and isinstance(v, (int, float)):
            m = statistics.median(vals)
            out[k] = int(round(m)) if all(isinstance(x, int) for x in vals) else m
    out["reps"] = len(runs)
    out["total_s_min"] = min(x.get("total_s", 0) for x in runs)
    out["total_s_max"] = max(x.get("total_s", 0) for x in runs)
    out["cmd"] = runs[0]["cmd"].replace(" --set render.seed=1", "")
    return out


def sec_real(b):
    """Real geometry: every integrator at 5 s and 20 s (render.stop.max_seconds) on the meshes of
    scenes/bench-real/, RMSE and energy against the reference outside emitters (exr_compare),
    and one error-vs-time curve (bench_curve) per scene and method up to the last budget.
    quick: two scenes, path and photonmap, a 1-s budget and a 2-s curve."""
    budgets = sel(b, (1,), (5, 20), (5, 20))
    if b.budgets_given:
        budgets = b.budgets
    names = sel(b, ["floor", "gap"], [n for n, _, _ in REAL_SCENES], [n for n, _, _ in REAL_SCENES])
    if b.real_scenes:
        names = [n for n in names if n in b.real_scenes.split(",")]
    methods = REAL_METHODS[:2] if b.quick else REAL_METHODS
    if b.methods:
        methods = [m for m in methods if m[0] in b.methods.split(",")]
    # rows of scenes/methods not re-run are kept (a run can be done scene by scene)
    for fname in ("real.csv", "real_curves.csv", "real_curves_meta.csv"):
        drop_rows(os.path.join(b.out, fname), lambda r: r["scene"][5:] in names and r["method"] in [m[0] for m in methods])
    keep = CsvOut.append
    CsvOut.append = True
    o = CsvOut(os.path.join(b.out, "real.csv"), REAL_COLS)
    oc = CsvOut(os.path.join(b.out, "real_curves.csv"), ["scene", "method", "t_s", "t_idle_s", "spp", "rmse",
                                                         "rel_mse", "est_rmse", "est_rel_mse"])
    om = CsvOut(os.path.join(b.out, "real_curves_meta.csv"), ["scene", "method", "total_s", "photons_s",
                                                              "preprocess_s", "render_s", "cpu_s", "cpu_share", "passes",
                                                              "spp", "last_rmse", "diff_rmse", "cmd"])
    CsvOut.append = keep
    refdir = os.path.join(ROOT, "tests", "bench", "ref")
    for name in names:
        mask = {n: m for n, _, m in REAL_SCENES}[name]
        ref = os.path.join(refdir, f"real-{name}.exr")
        why = real_scene_ok(b, name)
        if why:
            log(f"real {name}: skipped, the scene does not validate: {why}")
            continue
        if not os.path.exists(ref):
            log(f"real {name}: skipped, no reference tests/bench/ref/real-{name}.exr (make references)")
            continue
        for mname, integ, sets in methods:
            for S in budgets:
                reps = b.reps if S <= 5 else b.real_reps_long
                size = [f"image.width={b.real_res}", f"image.height={b.real_res}"]
                runs = [real_render(b, name, size + sets + [f"render.stop.max_seconds={S}", f"render.seed={1 + i}"], integ, ref,
                                    mask, "real") for i in range(reps)]
                r = median_rows(runs)
                o.row(scene="real-" + name, method=mname, budget_s=S, **r)
                log(f"real {name} {mname} {S}s: total {r['total_s']:.2f} s rmse {r['rmse']:.4g} energy "
                    f"{r['energy_ratio']:.4f} indirect {r['indirect_ratio'] if r['indirect_ratio'] == '' else round(r['indirect_ratio'], 4)}")
            # the curve: one progressive render with the reference attached, up to the last budget
            curve_s = b.curve_seconds or sel(b, 2, budgets[-1], budgets[-1])
            pts, meta = b.curve("real-" + name, [f"render.integrator={integ}"] + sets, curve_s, "rcurve",
                                scene_file=os.path.join("scenes", "bench-real", name + ".json"), ref=ref, res=b.real_res)
            share = meta["cpu_share"]
            for p in pts:
                oc.row(scene="real-" + name, method=mname, t_s=p[0], t_idle_s=p[0] * share, spp=p[1], rmse=p[2],
                       rel_mse=p[3], est_rmse=p[4], est_rel_mse=p[5])
            om.row(scene="real-" + name, method=mname, last_rmse=pts[-1][2] if pts else "", **meta)
            log(f"real curve {name} {mname}: {len(pts)} points, last rmse {pts[-1][2] if pts else '-'}")
    o.close()
    oc.close()
    om.close()


SECTIONS = {"rates": sec_rates, "photons": sec_photons, "kdtree": sec_kdtree, "knn": sec_knn, "thesis": sec_thesis,
            "targets": sec_targets, "complete": sec_complete, "scaling": sec_scaling, "equal": sec_equal,
            "jobs": sec_jobs, "auto": sec_auto, "budget": sec_budget, "real": sec_real}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="the short sweep (64x64, fewer points)")
    ap.add_argument("--lite", action="store_true",
                    help="the full sweep's sizes (256x256) with fewer points and single runs (for a loaded machine)")
    ap.add_argument("--sections", default=",".join(SECTIONS), help="comma-separated subset of " + ",".join(SECTIONS))
    ap.add_argument("--scenes", default="", help="only these scenes (comma-separated); rows are appended to "
                    "the CSVs already there, so a sweep can be run scene by scene")
    ap.add_argument("--out", default="", help="results directory (default tests/bench/results[/quick])")
    ap.add_argument("--candidates", default="", help="targets: indices of the settings to try (default: all; "
                    "lite/quick: the first two)")
    ap.add_argument("--methods", default="", help="equal: only these methods (comma-separated names as in the "
                    "tables); their rows replace those of the earlier run, the others are kept")
    ap.add_argument("--reps", type=int, default=0, help="repetitions for medians (default 3, quick 1)")
    ap.add_argument("--real-scenes", default="", help="real: only these scenes of scenes/bench-real/ (floor,glass,...)")
    ap.add_argument("--real-res", type=int, default=128, help="real: image size (that of the references, REAL_RES)")
    ap.add_argument("--real-reps-long", type=int, default=0,
                    help="real: repetitions of the runs over 5 s (default: --reps)")
    ap.add_argument("--budgets", default=BUDGETS_DEFAULT,
                    help="equal-time budgets in s: separate runs for all but the last, curves up to the last")
    ap.add_argument("--curve-seconds", type=float, default=0, help="length of the curves (default: the last budget)")
    args = ap.parse_args()
    b = Bench(args)
    t0 = time.monotonic()
    info = {"date": time.strftime("%Y-%m-%d %H:%M:%S %Z"), "load_before": open("/proc/loadavg").read().split()[:3],
            "quick": b.quick, "mode": b.mode, "photon": PHOTON, "sections": args.sections, "reps": b.reps,
            "args": shlex.join(sys.argv[1:]),
            "rev": subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True,
                                  text=True).stdout.strip()}
    for name in args.sections.split(","):
        if name not in SECTIONS:
            sys.exit(f"bench: unknown section {name}")
        ts = time.monotonic()
        log(f"== {name}")
        SECTIONS[name](b)
        info[f"section_s_{name}"] = round(time.monotonic() - ts, 1)
        info.setdefault("load_during", []).append(open("/proc/loadavg").read().split()[0])
    info["load_after"] = open("/proc/loadavg").read().split()[:3]
    try:  # share of time some task waited for a CPU, over the last 5 minutes
        info["cpu_pressure"] = open("/proc/pressure/cpu").readline().split()[3].replace("avg300=", "") + "% (PSI some, 5 min)"
    except (OSError, IndexError):
        pass
    info["elapsed_s"] = round(time.monotonic() - t0, 1)
    path = os.path.join(b.out, "run_info.json")
    old = {}
    if os.path.exists(path) and (args.sections != ",".join(SECTIONS) or args.scenes):
        with open(path) as f:
            old = json.load(f)  # a partial run adds to the record of the earlier one
    runs = old.get("runs", []) + [info]
    for k, v in info.items():
        if k not in old or k in ("load_after", "elapsed_s"):
            old[k] = v
    old["elapsed_s"] = round(sum(r.get("elapsed_s", 0) for r in runs), 1)
    old["runs"] = runs
    with open(path, "w") as f:
        json.dump(old, f, indent=1)
    log(f"done in {info['elapsed_s']} s")


if __name__ == "__main__":
    main()
