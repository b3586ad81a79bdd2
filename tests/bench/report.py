#!/usr/bin/env python3
"""report.py — writes docs/BENCHMARKS.md from the CSVs of a benchmark run (tests/bench/bench.py).
usage: report.py RESULTS_DIR OUT.md. Everything in the report is derived from the results and
tests/bench/ref/references.csv, so re-running `make bench` regenerates it; the fixed text
explains how each number was measured. Missing sections are left out with a note."""
import csv
import json
import math
import os
import statistics
import subprocess
import sys
from collections import OrderedDict

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
sys.path.insert(0, os.path.dirname(__file__))
from bench import TARGETS, THESIS  # noqa: E402


def read(res, name):
    p = os.path.join(res, name)
    if not os.path.exists(p):
        return []
    with open(p) as f:
        return list(csv.DictReader(f))


def num(v):
    try:
        x = float(v)
        return x if math.isfinite(x) else None
    except (TypeError, ValueError):
        return None


def f(v, digits=3):
    x = num(v)
    if x is None:
        return "—"
    if x == 0:
        return "0"
    if abs(x) >= 1000:
        return f"{x:.3g}" if abs(x) >= 1e5 else f"{x:.0f}"
    return f"{x:.{digits}g}"


def secs(v):
    x = num(v)
    return "—" if x is None else (f"{x:.2f}" if x < 10 else f"{x:.1f}")


def code(cmd):
    return f"`{cmd}`" if cmd else ""


def table(head, rows):
    out = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in rows:
        out.append("| " + " | ".join(str(c) for c in r) + " |")
    return "\n".join(out) + "\n"


def share_median(res):
    v = []
    for name in ("rates.csv", "photonmap_default.csv", "thesis.csv", "targets.csv", "equal_time.csv", "scaling.csv",
                 "curves_meta.csv", "complete.csv"):
        v += [num(r.get("cpu_share")) for r in read(res, name) if num(r.get("cpu_share"))]
    return statistics.median(v) if v else None


def machine():
    model, mem = "?", "?"
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
        for line in open("/proc/meminfo"):
            if line.startswith("MemTotal"):
                mem = f"{int(line.split()[1]) / 1048576:.0f} GiB"
    except OSError:
        pass
    rev = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True, text=True).stdout.strip()
    return model, os.cpu_count(), mem, rev


def curve_sets(res):
    by = OrderedDict()
    for r in read(res, "curves.csv"):
        if num(r["rmse"]) is None or num(r["rmse"]) < 0:
            continue
        t = num(r.get("t_idle_s")) or float(r["t_s"])
        by.setdefault(r["scene"], OrderedDict()).setdefault(r["method"], []).append(
            (t, float(r["rmse"]), float(r["rel_mse"]), int(r["spp"])))
    return by


def time_to(pts, e):
    for t, rmse, _, _ in pts:
        if rmse <= e:
            return t
    return None


def error_at(pts, S):
    best = None
    for t, rmse, rel, _ in pts:
        if t <= S:
            best = (rmse, rel)
    return best


REAL_INFO = {  # what each scene holds (scenes/bench-real/, make_meshes.py); triangles of its meshes
    "floor": ("sphere light r 0.05, radiance 3000, 2.5 m up", "metres", "bunny-smooth 14,696 + blob 20,480"),
    "glass": ("sphere light r 80, radiance 100", "2000-unit floor", "glass bunny-smooth 14,696 + torus knot 16,000"),
    "gap": ("area light in a corridor, seen only through a 4 × 22 door gap", "decimetres", "bunny 3,674 + torus knot 16,000"),
    "metal": ("area light 60 × 60 above", "centimetres", "copper knot 16,000 + gold blob 20,480 + silver bunny 3,674"),
    "window": ("directional sun through a 1.2 × 1.2 m window", "millimetres", "blob 20,480 + bunny-smooth 14,696"),
    "env": ("environment light, uniform radiance 1 (a sky)", "metres", "bunny-smooth + blob + knot"),
}


def pct(x):
    return "—" if x is None else f"{(x - 1) * 100:+.2f}%"


def real_section(res, relimg, w, info):
    rows = read(res, "real.csv")
    if not rows:
        return
    curves = OrderedDict()
    for r in read(res, "real_curves.csv"):
        if num(r["rmse"]) is None:
            continue
        curves.setdefault(r["scene"], OrderedDict()).setdefault(r["method"], []).append(
            (num(r.get("t_idle_s")) or float(r["t_s"]), float(r["rmse"]), float(r["t_s"])))
    refs = {r["file"]: r for r in read(os.path.join(ROOT, "tests", "bench", "ref"), "references.csv")}
    runs = [x for x in info.get("runs", [info]) if "real" in x.get("sections", "").split(",")]
    w("## Real geometry\n")
    w("Issue 16, item 5: scenes with real meshes that photond was never tuned on (`scenes/bench-real/`, meshes "
      "from `scenes/bench-real/make_meshes.py`: the Stanford bunny of npm `bunny` 1.0.1, its Loop-subdivided "
      "version, a displaced icosphere and a torus knot, 54,850 triangles in all), each at another scale. Every "
      "integrator (`direct` left out: it has no indirect light) renders with a time budget, "
      "`--set render.stop.max_seconds=B` for B = 5 and 20 s, at the references' size (128×128), on the same 2 "
      "shared cores. Numbers are `build/bench/exr_compare OUT REF` (tests/bench/exr_compare.c): RMSE and relative "
      "MSE as `photon diff`, and the **energy ratio** = mean of the image (linear RGB, all pixels) ÷ mean of the "
      "reference, per layer; no light is in any frame, so nothing is masked (the *masked* column would count "
      "emitter pixels). The references are `path` with `render.max_depth=64` (low-cost set, table below); "
      "*±* is one standard error of the energy ratio from the run's and the reference's noise, "
      "RMSE/√(3·pixels)/mean. *indirect* is the ratio of the indirect layer's mean to the reference's (= path's) "
      "indirect layer; *caustic* the same for the caustic layer (paths L S+ D E). Medians over *runs* seeds.\n")
    if runs:
        w("Run: " + "; ".join(f"`./tests/bench/run.sh {x.get('args', '')}` ({x.get('date', '')}, git "
                                f"`{x.get('rev', '?')}`, {x.get('elapsed_s', '?')} s, load {' '.join(x.get('load_before', []))} "
                                f"before, {' '.join(x.get('load_after', []))} after)" for x in runs) + ".\n")
    rs_md = os.path.join(ROOT, "tests", "bench", "summary_real.md")
    if os.path.exists(rs_md) and not info.get("quick"):
        w(open(rs_md).read().strip() + "\n")  # the hand-written reading of the real-geometry numbers
    trows = []
    for name, (light, scale, meshes) in REAL_INFO.items():
        rf = refs.get(f"real-{name}.exr")
        trows.append([f"`{name}`", scale, meshes, light,
                      f"{rf['inputs']} × {rf['spp_each']} spp, noise RMSE {f(rf['noise_rmse'])}" if rf else "none (skipped)"])
    w(table(["scene", "units", "meshes (triangles)", "light", "reference"], trows))
    scenes = OrderedDict()
    for r in rows:
        scenes.setdefault(r["scene"], []).append(r)
    summary = []
    for scene, rs in scenes.items():
        name = scene[5:]
        w(f"### {name}\n")
        tr = []
        for r in rs:
            e = num(r["energy_ratio"])
            m, mr = num(r["mean"]), num(r["mean_ref"])
            npx = 128 * 128 * 3
            sd = None
            if m and mr and num(r["rmse"]) is not None:
                sd = ((num(r["rmse"]) ** 2 + (num(r["ref_noise"]) or 0) ** 2) / npx) ** 0.5 / mr
            tr.append([r["method"], r["budget_s"], r["reps"], f"{secs(r['total_s'])} ({secs(r['total_s_min'])}–{secs(r['total_s_max'])})",
                       r["spp"], f(r["rmse"], 4), f(r["rmse_corr"], 4), f(r["rel_mse"], 3),
                       f"{pct(e)} ± {sd * 100:.2f}%" if e is not None and sd is not None else pct(e),
                       pct(num(r["indirect_ratio"])), pct(num(r["caustic_ratio"])), r["masked_pixels"], code(r["cmd"])])
        w(table(["method", "budget s", "runs", "total s (min–max)", "spp", "RMSE", "RMSE (ref-corr.)", "rel MSE",
                 "energy", "indirect", "caustic", "masked", "command"], tr))
        if os.path.exists(os.path.join(res, f"error_vs_time_{scene}.png")):
            w(f"![error vs time {name}]({relimg}/error_vs_time_{scene}.png)\n")
        by = {(r["method"], r["budget_s"]): r for r in rs}
        notes = []
        for B in sorted({r["budget_s"] for r in rs}, key=float):
            p, q = by.get(("path", B)), by.get(("photonmap", B))
            if p and q and num(p["rmse"]) and num(q["rmse"]):
                ratio = num(q["rmse"]) / num(p["rmse"])
                notes.append(f"at {B} s photonmap's RMSE is {ratio:.2f}× path's ({'no worse' if ratio <= 1 else '**worse**'})")
        cs = curves.get(scene, {})
        for B in sorted({r["budget_s"] for r in rs}, key=float):
            ep = error_at([(tw, e, 0, 0) for _, e, tw in cs.get("path", [])], float(B))
            eq = error_at([(tw, e, 0, 0) for _, e, tw in cs.get("photonmap", [])], float(B))
            if ep and eq:
                notes.append(f"on the curves at equal total wall time {B} s (photon tracing and preprocessing "
                             f"included) photonmap's RMSE is {eq[0] / ep[0]:.2f}× path's")
            elif ep and cs.get("photonmap"):
                notes.append(f"on the curves photonmap has no image yet at {B} s of total wall time (its first pass "
                             f"ends at {secs(cs['photonmap'][0][2])} s: photon tracing and preprocessing)")
        p20 = by.get(("path", "20"))
        pm_curve = cs.get("photonmap", [])
        reach = None
        if p20 and num(p20["rmse"]):
            reach = next((tw for _, e, tw in pm_curve if e <= num(p20["rmse"])), None)
            notes.append(f"photonmap's curve reaches path's 20-s RMSE {f(p20['rmse'], 4)} "
                         + (f"at {secs(reach)} s (total wall time)" if reach is not None else "nowhere on its 20-s curve"))
        if notes:
            w("- " + "; ".join(notes) + ".\n")
        pm = by.get(("photonmap", "20")) or by.get(("photonmap", "5"))
        summary.append([name,
                        " / ".join(f"{num(by[('photonmap', B)]['rmse']) / num(by[('path', B)]['rmse']):.2f}×"
                                   for B in ("5", "20") if ("photonmap", B) in by and ("path", B) in by) or "—",
                        secs(reach) if reach is not None else ("not reached" if p20 else "—"),
                        ", ".join(f"{r['method']} {pct(num(r['energy_ratio']))}" for r in rs if r["budget_s"] == "20")
                        or ", ".join(f"{r['method']} {pct(num(r['energy_ratio']))}" for r in rs),
                        pct(num(pm["indirect_ratio"])) if pm else "—",
                        " / ".join(auto_vs_best(by, B) for B in ("5", "20") if ("auto", B) in by) or "—"])
    w("### Against the targets\n")
    w("Targets (issue 16): photonmap no worse than path at 5 and 20 s on every real scene; on `glass` and `gap` "
      "photonmap reaches path's 20-s error in ≤ 5 s; every integrator's mean energy within 0.5% of the reference; "
      "photonmap's indirect layer within 1% of path's; where photonmap loses, `auto` (the default) picks the better one. *auto ÷ best*: auto's RMSE ÷ the best other method's at that budget, measured in the same sweep. *pm ÷ path*: RMSE ratio at 5 s / 20 s (< 1: photonmap "
      "better). *reaches*: total wall time on photonmap's curve (photon tracing and preprocessing included) to path's 20-s RMSE. *energy*: at 20 s.\n")
    w(table(["scene", "pm ÷ path RMSE (5 s / 20 s)", "pm reaches path's 20-s RMSE", "energy vs reference (20 s)",
             "pm indirect vs path", "auto ÷ best (5 s / 20 s)"], summary))


def auto_vs_best(by, B):
    """auto's RMSE over the lowest RMSE of the other methods at budget B, as text ('—' if missing)."""
    others = [num(r["rmse"]) for (m, b), r in by.items() if b == B and m != "auto" and num(r["rmse"])]
    a = num(by[("auto", B)]["rmse"])
    return f"{a / min(others):.2f}×" if others and a else "—"


def main():
    res, out = os.path.abspath(sys.argv[1]), sys.argv[2]
    relimg = os.path.relpath(res, os.path.dirname(os.path.abspath(out)))
    info = {}
    if os.path.exists(os.path.join(res, "run_info.json")):
        info = json.load(open(os.path.join(res, "run_info.json")))
    model, ncpu, mem, rev = machine()
    rev = info.get("rev", rev)  # the revision the sweep measured, when run_info.json records it
    refs = read(os.path.join(ROOT, "tests", "bench", "ref"), "references.csv")
    noise = {r["scene"]: num(r["noise_rmse"]) for r in refs if r["res"] == ("64" if info.get("quick") else "256")}
    L = []
    w = L.append
    w("# photond benchmarks\n")
    w("Run time against error for every integrator on the three bundled Cornell scenes, the thesis's experiments "
      "(seed-notes §5) re-run with our code, and the raw rates of the renderer. Generated by `make bench` "
      "(`tests/bench/run.sh` → `bench.py`, `plot.py`, `report.py`); every number has the command that produced it "
      "beside it. CSVs and plots: `tests/bench/results/`.\n")
    w(f"- **Machine**: {model}, {ncpu} cores, {mem} RAM; Debian 12; photond at git `{rev}` (+ working tree).")
    w(f"- **Date**: {info.get('date', '?')}; the sweep took {f(info.get('elapsed_s'))} s in all"
      f" ({info.get('mode', 'full')} variant); medians of {info.get('reps', '?')} runs (seeds 1, 2, ...) "
      "unless a table says otherwise (column *runs*). Run as: " +
      "; ".join(f"`./tests/bench/run.sh {r.get('args', '')}` ({r.get('date', '')}, {r.get('elapsed_s', '?')} s)"
                for r in info.get("runs", [info])) + ".")
    shared = (share_median(res) or 1) < 0.9
    w(f"- **Load**: {'the 2 cores were shared with other work' if shared else 'a quiet machine (nothing else ran)'}: load average "
      f"{' '.join(info.get('load_before', []))} before, {' '.join(info.get('load_after', []))} after "
      f"(1-minute load during the sections: {', '.join(info.get('load_during', []))}; CPU pressure "
      f"{info.get('cpu_pressure', '?')}). The runs got a median **CPU share of {f(share_median(res), 2)}** of the 2 "
      "cores (1 = both cores all the time; below 1 also where a phase is serial, e.g. the kd-tree build). Every "
      "table gives the wall time *and* an idle estimate (CPU seconds ÷ 2, or wall × share); ratios between methods "
      "measured back to back are the most reliable part.")
    w("- **Error**: `photon diff IMAGE REF --json` — RMSE over linear RGB, and relative MSE = mean of "
      "(x−r)²/(r²+0.01), against the references below. *RMSE (ref-corrected)* subtracts the reference's own "
      "estimated noise in quadrature, √(RMSE² − noise²), since the two are independent.")
    w("- **Times**: `total` is the whole render (photon tracing, preprocessing — precomputed irradiance, "
      "irradiance cache — and the image), as `photon render` prints it; scene loading and file writing excluded.\n")

    summary = os.path.join(ROOT, "tests", "bench", "summary.md")
    if os.path.exists(summary) and not info.get("quick"):
        w(open(summary).read().strip() + "\n")  # the hand-written reading of this run's numbers

    # ---- references
    w("## References\n")
    w("`tests/bench/ref/`, written by `make references` (`tests/bench/references.sh`): averages of independent "
      "`path` renders (different seeds) with every layer (beauty, direct, specular, caustic, indirect); the noise "
      "is estimated from the spread between the inputs (`build/bench/exr_average`). 256×256 ones are stored as "
      "half-float EXR (quantisation RMSE in its column, well below the noise). The default plan of `make "
      "references` is 4 × 2048 spp for cornell-empty and cornell-diffuse and 16 × 2048 spp for cornell-specular "
      "(its caustics leave 0.0076 RMSE of noise in one 2048-spp render), about 1.5 h on 2 idle cores (~220 s per "
      "2048-spp render) plus ~8 min for the 64×64 pairs; renders are cached in `build/bench/ref-renders/`, so an "
      "interrupted run resumes. The table shows what the committed files actually hold.\n")
    rows = []
    for r in refs:
        rows.append([f"`{r['file']}`", r["res"], f"{r['inputs']} × {r['spp_each']} spp", f(r["noise_rmse"]),
                     f(r["half_quantisation_rmse"]),
                     f"{os.path.getsize(os.path.join(ROOT, 'tests/bench/ref', r['file'])) / 1024:.0f} KiB"
                     if os.path.exists(os.path.join(ROOT, 'tests/bench/ref', r['file'])) else "missing", r.get("note", "")])
    w(table(["file", "size", "samples", "noise RMSE", "half quantisation", "bytes", "note"], rows))

    # ---- targets
    tg = read(res, "targets.csv")
    if tg:
        w("## The project's targets\n")
        w("256×256, 2 cores, RMSE of linear RGB against the reference. The best mature renderer reaches RMSE 0.0038 on "
          "cornell-diffuse in 19 s (path tracing) and 0.0146 on cornell-specular in 22 s (progressive photon mapping). "
          "photond's aim: the same error ≤ 5 s (4× sooner), then half that error; and the thesis's complete solution "
          "at 512×512 in ≤ 30 s (next section).\n")
        rows = []
        for r in tg:
            tr = num(r["target_rmse"])
            e = num(r.get("rmse_corr")) or num(r["rmse"])  # the reference's own noise removed
            # the wall time of the render on this machine (on a loaded machine the idle estimate
            # would be fairer, but it flatters the partly serial photon phase)
            t = num(r["total_s"]) if (share_median(res) or 0) >= 0.9 else (num(r.get("idle_est_s")) or num(r["total_s"]))
            verdict = "—"
            if e is not None and t is not None:
                if e <= tr / 2 and t <= 5:
                    verdict = "**half the error, ≤ 5 s**"
                elif e <= tr and t <= 5:
                    verdict = "**target met** (≤ 5 s)"
                elif e <= tr:
                    verdict = f"error met, {t / 5:.1f}× over 5 s"
                else:
                    verdict = f"error {e / tr:.2f}× the target"
            rows.append([r["scene"], r["setting"], f(tr), secs(r["total_s"]), secs(r.get("cpu_s")), secs(r.get("idle_est_s")),
                         f(r["rmse"]), f(r["rmse_corr"]), f(r["rel_mse"]), verdict, code(r["cmd"])])
        w("*wall s*: `photon render`'s total (median); *CPU s*: the process's CPU time less start-up; *idle est. s* "
          "= CPU s / 2, what 2 idle cores would take if every phase used both. The verdict uses the ref-corrected RMSE "
          "and, on a quiet machine (median CPU share ≥ 0.9), the wall time; on a loaded one the idle estimate.\n")
        w(table(["scene", "setting", "target RMSE", "wall s", "CPU s", "idle est. s", "RMSE", "RMSE (ref-corrected)",
                 "relMSE", "verdict", "command"], rows))
    cp = read(res, "complete.csv")
    if cp:
        w("### The complete solution (thesis ch. 7.5)\n")
        w(f"{THESIS['complete']}. Ours: `photonmap`, 10 spp, 10 shadow rays, 200 final-gather rays (the irradiance "
          "cache's records also gather 200), 100k caustic photons, default 200k global photons. Target ≤ 30 s at "
          "512×512.\n")
        rows = [[r["scene"], f"{r['res']}×{r['res']}", secs(r["total_s"]), secs(r["photons_s"]), secs(r["preprocess_s"]),
                 secs(r["render_s"]), secs(r.get("idle_est_s")), f(r["rmse"]), r.get("reps", ""), code(r["cmd"])] for r in cp]
        w(table(["scene", "size", "wall s", "photons s", "preprocess s", "render s", "idle est. s", "RMSE", "runs",
                 "command"], rows))

    # ---- equal time / time to error
    by = curve_sets(res)
    meta = {(r["scene"], r["method"]): r for r in read(res, "curves_meta.csv")}
    if by:
        w("## Which method reaches a given error first\n")
        w("One progressive render per scene and method (`build/bench/bench_curve`: the render compares itself with "
          "the reference after every pass, same formulas as `photon diff`; the last point was checked against "
          "`photon diff` of the written image, column *check*). Times are total times, so the photon map and "
          "the irradiance cache are paid for, converted to an idle 2-core equivalent: wall time × the CPU share "
          "the run got (column *share*; wall = idle-equivalent ÷ share). `—`: not reached within the run. Single "
          "runs on a shared machine: a lead under ~1.3× is a tie.\n")
        for scene, methods in by.items():
            w(f"### {scene}\n")
            w(f"![error vs time]({relimg}/error_vs_time_{scene}.png)\n")
            tr = TARGETS.get(scene, (None,))[0]
            ths = [0.02, 0.01, 0.005] + ([tr, tr / 2] if tr else [0.0025])
            ths = sorted(set(ths), reverse=True)
            rows = []
            for m, pts in methods.items():
                mm = meta.get((scene, m), {})
                rows.append([m] + [secs(time_to(pts, e)) for e in ths] +
                            [f(pts[-1][1]), secs(pts[-1][0]), f(mm.get("cpu_share"), 2), f(mm.get("diff_rmse"))])
            w(table(["method"] + [f"s to RMSE {e:g}" for e in ths] + ["final RMSE", "at s", "share",
                                                                     "check (photon diff)"], rows))
            lines = []
            for e in ths:
                tt = sorted((time_to(p, e), m) for m, p in methods.items() if time_to(p, e) is not None)
                if not tt:
                    lines.append(f"- RMSE {e:g}: no method within the run.")
                elif len(tt) == 1:
                    lines.append(f"- RMSE {e:g}: only **{tt[0][1]}** ({secs(tt[0][0])} s).")
                else:
                    lines.append(f"- RMSE {e:g}: **{tt[0][1]}** first ({secs(tt[0][0])} s), "
                                 f"{tt[1][0] / tt[0][0]:.1f}× ahead of {tt[1][1]} ({secs(tt[1][0])} s).")
            w("\n".join(lines) + "\n")
            budgets = [1, 4, 16, 64]
            rows = []
            for m, pts in methods.items():
                cells = []
                for S in budgets:
                    ea = error_at(pts, S)
                    cells.append(f"{f(ea[0])} / {f(ea[1])}" if ea else "—")
                rows.append([m] + cells)
            w("Equal total time (idle-equivalent s), RMSE / relMSE of the image the run had then (same curves):\n")
            w(table(["method"] + [f"{S} s" for S in budgets], rows))
            cmds = [f"- {m}: {code(meta[(scene, m)]['cmd'])}" for m in methods if (scene, m) in meta]
            w("<details><summary>commands</summary>\n\n" + "\n".join(cmds) + "\n\n</details>\n")
        eq = read(res, "equal_time.csv")
        if eq:
            w("### Render-time budgets (`render.stop.max_seconds`)\n")
            w("Separate `photon render` runs with a budget on the *render* phase (progressive passes; photon tracing and "
              "preprocessing come on top, see the total), checked with `photon diff`; medians of the runs shown.\n")
            rows = [[r["scene"], r["method"], r["budget_s"], secs(r["total_s"]), f(r.get("cpu_share"), 2), f(r["rmse"]),
                     f(r["rel_mse"]), r["spp"], r["reps"], code(r["cmd"])] for r in eq]
            w(table(["scene", "method", "budget s (wall)", "total s (wall)", "share", "RMSE", "relMSE", "spp", "runs",
                     "command"], rows))

    # ---- issue 8: the extensions, as time to the error plain final gathering reaches
    if by:
        from bench import EXTENSIONS, EXTENSION_BASE
        ext = [e[0] for e in EXTENSIONS]
        if any(m in ms for ms in by.values() for m in ext):
            w("## Extensions: time to the error plain final gathering reaches (issue 8)\n")
            w("From the same curves as above. For each scene, *E* is the RMSE the baseline (`photonmap` at its defaults; "
              "for guided gathering, which is used only where the irradiance cache is not, `photonmap` with the cache "
              "off) reached after 16 s; the table gives the time each method needed to reach *E* and the ratio "
              "baseline ÷ method (> 1: the extension is faster). `—`: *E* not reached within the run.\n")
            rows = []
            for scene, methods in by.items():
                for m in ext:
                    if m not in methods:
                        continue
                    base = EXTENSION_BASE.get(m, "photonmap")
                    if base not in methods:
                        continue
                    ea = error_at(methods[base], 16)
                    if not ea:
                        continue
                    E = ea[0]
                    tb, tm = time_to(methods[base], E), time_to(methods[m], E)
                    rows.append([scene, m, base, f(E), secs(tb), secs(tm),
                                 f"{tb / tm:.2f}×" if tb and tm else "—", f(methods[m][-1][1]),
                                 f(methods[base][-1][1])])
            w(table(["scene", "method", "baseline", "E (baseline at 16 s)", "baseline s to E", "method s to E",
                     "speed-up", "method's final RMSE", "baseline's final RMSE"], rows))

    # ---- issue 12: the daemon's own curves, automatic photon counts
    jc = read(res, "jobcurves_meta.csv")
    if jc:
        w("## Error curves as photond's jobs report them (issue 12)\n")
        w("One `photond` (2 threads), one job per scene and method with a time budget and a reference — "
          "`\"stop\": {\"max_seconds\": B}, \"reference\": \"SCENE\"` — and the curve taken from the job's own status "
          "(`stats.curve`: per pass, the time since the job started rendering with photon tracing included, the "
          "true RMSE against the reference and the error the job estimated from its two half-images). Solid: true "
          "RMSE; dashed: the job's estimate (sppm has no half-image estimate).\n")
        for scene in OrderedDict((r["scene"], 1) for r in jc):
            w(f"![job curves {scene}]({relimg}/job_curves_{scene}.png)\n")
        rows = [[r["scene"], r["method"], r["budget_s"], secs(r["total_s"]), secs(r["photons_s"]), r["passes"], r["spp"],
                 r["stop_reason"], f(r["last_rmse"]), f(r["est_rel_error"]), code(r["request"])] for r in jc]
        w(table(["scene", "method", "budget s", "total s", "photons s", "passes", "spp", "stop", "final RMSE",
                 "estimated rel. error", "request"], rows))
    au = read(res, "auto_photons.csv")
    if au:
        w("### Automatic photon counts against hand-tuned ones\n")
        w("`photonmap` at equal time (`render.stop.max_seconds`), the photon counts left automatic (2 stored global "
          "photons per pixel, 1 caustic photon per pixel, within bounds) or set by hand, one map varied at a time. "
          "*vs best*: the setting's RMSE ÷ the lowest RMSE of its scene.\n")
        w(f"![automatic photon counts]({relimg}/auto_photons.png)\n")
        rows = []
        for scene in OrderedDict((r["scene"], 1) for r in au):
            rs = [r for r in au if r["scene"] == scene]
            best = min(num(r["rmse"]) for r in rs if num(r["rmse"]) is not None)
            for r in rs:
                e = num(r["rmse"])
                rows.append([scene, ("**auto**" if r["varied"] == "both" else r["setting"]), f"{num(r['photons_global']):.0f}",
                             f"{num(r['photons_caustic']):.0f}", secs(r["total_s"]), f(r["rmse"]), f(r["rmse_corr"]),
                             f"{e / best:.2f}" if e and best else "—", code(r["cmd"])])
            auto = [num(r["rmse"]) for r in rs if r["varied"] == "both"]
            if auto and auto[0] and best:
                rank = sorted(num(r["rmse"]) for r in rs).index(auto[0]) + 1
                rows.append([scene, f"*auto is {auto[0] / best:.2f}× the best RMSE, rank {rank} of {len(rs)}*",
                             "", "", "", "", "", "", ""])
        w(table(["scene", "setting", "stored global", "stored caustic", "total s", "RMSE", "RMSE (ref-corrected)",
                 "vs best", "command"], rows))

    bu = read(res, "budget.csv")
    if bu:
        w("### Time budgets: wall time against `render.stop.max_seconds`\n")
        w("The wall time of `photon render` (process start to outputs written: loading, photons, preprocessing, passes, "
          "writing) divided by the budget. The budget covers the whole job; `tests/integration/test_budget.sh` allows "
          "1.1 × budget + 0.3 s.\n")
        rows = [[r["scene"], r["integrator"], r["budget_s"], secs(r["wall_s"]), f(r["ratio"]), secs(r["photons_s"]),
                 secs(r["preprocess_s"]), secs(r["render_s"]), r["spp"], f(r["cpu_share"])] for r in bu]
        w(table(["scene", "integrator", "budget s", "wall s", "wall / budget", "photons s", "preprocess s", "render s", "spp",
                 "CPU share"], rows))

    # ---- thesis
    th = read(res, "thesis.csv")
    if th:
        w("## The thesis's experiments, re-run\n")
        w("Same parameters as the thesis where they map (our scenes are the Cornell box in mm, like its). The thesis's "
          "times (Java, Athlon 4850e, resolution not stated) are in the header of each group; ours are at 256×256 on "
          "2 shared cores. *compared*: the layer compared with the same layer of the reference — the `direct` "
          "integrator computes direct light only, so its direct layer is what it is judged on.\n")
        groups = OrderedDict()
        for r in th:
            groups.setdefault(r["experiment"], []).append(r)
        keys = {"T1/3/5 direct": "direct", "T2/4/6/8 photonmap-direct": "photonmap-direct", "T7 path": "path",
                "T9 final gathering": "fg", "T9 final gathering + irradiance cache": "fg", "caustic map": "caustic"}
        for exp, rows_ in groups.items():
            w(f"### {exp}\n")
            w(f"Thesis: {THESIS.get(keys.get(exp, ''), '')}.\n")
            rows = []
            for r in rows_:
                cmpv = r["rmse"]
                if r["compared"] == "direct layer":
                    cmpv = r["direct_rmse"]
                elif r["compared"] == "caustic layer":
                    cmpv = r["caustic_rmse"]
                rows.append([r["scene"], r["params"], f"{secs(r['total_s'])} ({secs(r.get('idle_est_s'))})", r["compared"],
                             f(cmpv), f(r["rmse"]),
                             f(r["rel_mse"]), f(r.get("indirect_rmse")) if r.get("indirect_rmse") else "—", code(r["cmd"])])
            w(table(["scene", "parameters", "wall s (idle est.)", "compared", "RMSE (compared)", "RMSE (beauty)", "relMSE (beauty)",
                     "RMSE (indirect layer)", "command"], rows))

    # ---- rates
    ra = read(res, "rates.csv")
    if ra:
        w("## Ray and sample rates (issue 2)\n")
        w("cornell-specular, 2 threads, medians; `photon render` prints these (`rays:` line, per second of the render phase).\n")
        def idle(r, k):
            v, sh = num(r[k]), num(r.get("cpu_share"))
            return f(v / sh) if v and sh else "—"
        rows = [[r["integrator"], r["spp"], f(r["rays_per_s"]), f(r["primary_per_s"]), f(r["shadow_per_s"]),
                 f(r["bounce_per_s"]), f(r["samples_per_s"]), f(r.get("cpu_share"), 2), idle(r, "rays_per_s"),
                 idle(r, "primary_per_s"), idle(r, "shadow_per_s"), idle(r, "samples_per_s"), code(r["cmd"])] for r in ra]
        w("The first five rates are per wall second on the loaded machine; *share* is the CPU share the run got, and "
          "the *idle* columns divide by it (what 2 idle cores would do).\n")
        w(table(["integrator", "spp", "rays/s", "primary/s", "shadow/s", "bounce/s", "samples/s", "share",
                 "idle rays/s", "idle primary/s", "idle shadow/s", "idle samples/s", "command"], rows))
    ph = read(res, "photons.csv")
    pd = read(res, "photonmap_default.csv")
    kd = read(res, "kdtree.csv")
    if ph or pd or kd:
        w("## Photon maps (issue 3)\n")
    if ph:
        w("Photon tracing and kd-tree build (`photons` phase of `photonmap-direct` at 1 spp, tiny image), 2 threads:\n")
        rows = [[r["scene"], r["global"], r["caustic"], secs(r["photons_s"]), r["photons_emitted"],
                 int(r["photons_global"]) + int(r["photons_caustic"]), f(r["emitted_per_s"]), f(r["stored_per_s"]),
                 code(r["cmd"])] for r in ph]
        w(table(["scene", "global target", "caustic target", "s", "emitted", "stored", "emitted/s", "stored/s",
                 "command"], rows))
    if kd:
        w("`build/bench/bench_kdtree` (uniform random photons in a cube; single-thread queries):\n")
        w(f"![kd-tree build]({relimg}/kdtree_build.png)\n")
        rows = [[r["metric"], r["n"], r["k"], r["threads"], f(r["value"], 4), r["unit"]] for r in kd]
        w(table(["metric", "n", "k", "threads", "value", "unit"], rows))
        w("`build_time_per_nlog2n` staying flat across n is the O(n log n) of the build. Command: "
          "`build/bench/bench_kdtree` (`--quick` skips 10^7).\n")
    if pd:
        w("`photonmap` at default settings (200k global, 100k caustic photons, 16 spp, irradiance cache and "
          "precomputed irradiance on):\n")
        rows = [[r["scene"], secs(r["total_s"]), secs(r["photons_s"]), secs(r["preprocess_s"]), secs(r["render_s"]),
                 secs(r.get("idle_est_s")), f(r["rmse"]), f(r["rmse_corr"]), f(r["rel_mse"]), code(r["cmd"])] for r in pd]
        w(table(["scene", "wall s", "photons s", "preprocess s", "render s", "idle est. s", "RMSE", "RMSE (ref-corrected)",
                 "relMSE", "command"], rows))
    kn = read(res, "knn.csv")
    if kn:
        w("### k-NN search: ours, brute force, nanoflann\n")
        w("`build/bench/bench_knn`: the same points and queries for the three, equal k and maximum radius (a "
          "radius-bounded k-nearest search in nanoflann 1.4.3, leaf size 10, built with the same -O2; "
          "*agree* = fraction of queries whose count and k-th distance match brute force exactly). Volume: uniform "
          "in the unit cube; surface: on its six faces, like photons on walls. Single thread.\n")
        qs = OrderedDict()
        extra = {}
        for r in kn:
            key = (r["points"], r["n"], r["k"], r["radius"])
            if r["metric"] == "queries_per_s":
                qs.setdefault(key, {})[r["impl"]] = r["value"]
            elif r["metric"] in ("mean_found", "agree_with_brute"):
                extra.setdefault(key, {})[(r["metric"], r["impl"])] = r["value"]
            else:
                extra.setdefault((r["points"], r["n"]), {})[(r["metric"], r["impl"])] = r["value"]
        rows = []
        for key, v in qs.items():
            e = extra.get(key, {})
            po, pn = num(v.get("photond")), num(v.get("nanoflann"))
            rows.append(list(key) + [f(v.get("photond")), f(v.get("nanoflann")), f(v.get("brute")),
                                     f"{po / pn:.2f}" if po and pn else "—", f(e.get(("mean_found", "photond"))),
                                     f"{f(e.get(('agree_with_brute', 'photond')))} / {f(e.get(('agree_with_brute', 'nanoflann')))}"])
        w(table(["points", "n", "k", "radius", "photond q/s", "nanoflann q/s", "brute q/s", "photond ÷ nanoflann",
                 "found", "agree (ours / nanoflann)"], rows))
        rows = []
        for key, e in extra.items():
            if len(key) == 2:
                rows.append([key[0], key[1], f(e.get(("build_s", "photond")), 4), f(e.get(("build_s", "nanoflann")), 4),
                             f(e.get(("bytes_per_point", "photond"))), f(e.get(("bytes_per_point", "nanoflann")))])
        w(table(["points", "n", "build s (ours)", "build s (nanoflann)", "bytes/point (ours)",
                 "bytes/point (nanoflann, incl. 12-byte points)"], rows))

    sc = read(res, "scaling.csv")
    if sc:
        w("## How cost grows\n")
        w(f"![photon scaling]({relimg}/photon_scaling.png)\n")
        rows = [[r["what"], r["x"], secs(r["total_s"]), secs(r["photons_s"]), secs(r["preprocess_s"]), secs(r["render_s"]),
                 secs(r.get("cpu_s")), f(r.get("samples_per_s")), f(r["rmse"]), code(r["cmd"])] for r in sc]
        w(table(["what", "x", "wall s", "photons s", "preprocess s", "render s", "CPU s", "samples/s", "RMSE",
                 "command"], rows))
        for integ in ("path", "photonmap"):
            t = {r["x"]: num(r["render_s"]) for r in sc if r["what"].startswith(f"threads ({integ}")}
            if t.get("1") and t.get("2"):
                w(f"- Threads, {integ}: render phase {secs(t['1'])} s on 1 thread, {secs(t['2'])} s on 2: "
                  f"speed-up **{t['1'] / t['2']:.2f}×** (measured back to back; on a loaded machine the second core "
                  "is only partly ours).")
        w("")
    real_section(res, relimg, w, info)
    nr_md = os.path.join(ROOT, "tests", "bench", "notes_real.md")
    if os.path.exists(nr_md) and not info.get("quick"):  # hand-written method studies, each with its own commands
        body = open(nr_md).read()
        w(body[body.index("-->") + 3:].strip() + "\n\n" if body.startswith("<!--") else body.strip() + "\n\n")
    au_md = os.path.join(ROOT, "tests", "bench", "summary_auto.md")
    if os.path.exists(au_md) and not info.get("quick"):
        w(open(au_md).read().strip() + "\n\n")  # the auto integrator against the methods (tests/bench/auto_compare.sh)
    w("## Re-running\n")
    w("- `make bench` — everything (about an hour on 2 idle cores); `make bench-quick` — the same code paths on "
      "64×64 images and short budgets (~5 min), results in `tests/bench/results/quick/`.\n"
      "- `./tests/bench/run.sh --sections equal,targets` — some sections only (rates photons kdtree knn thesis "
      "equal scaling targets complete jobs auto real); the report is rebuilt from every CSV present.\n"
      "- `make references` — rebuild the references (long; see `tests/bench/references.sh`).\n"
      "- Any row: run its command, then `bin/photon diff out.exr tests/bench/ref/SCENE.exr --json` (add "
      "`--layer direct|caustic|indirect` for a component).\n")
    with open(out, "w") as fo:
        fo.write("\n".join(L))
    print(f"report: wrote {out}")


if __name__ == "__main__":
    main()
