#!/usr/bin/env python3
"""plot.py — the PNG plots of the benchmark results, drawn with gnuplot (Debian gnuplot-nox).
usage: plot.py RESULTS_DIR. Reads the CSVs bench.py wrote there and writes, into the same
directory: error_vs_time_SCENE.png (RMSE against total time, log-log, one line per method, from
curves.csv, and from real_curves.csv for the real-geometry scenes, SCENE = real-NAME), relmse_vs_time_SCENE.png (the same for relative MSE), kdtree_build.png (build time
against n with an n log n line, from kdtree.csv), photon_scaling.png (from scaling.csv),
job_curves_SCENE.png (the curves the daemon's jobs reported, jobcurves.csv) and auto_photons.png
(automatic photon counts against a sweep, auto_photons.csv).
Intermediate .dat files and the gnuplot script go to build/bench/plotdata-NAME/."""
import csv
import math
import os
import shutil
import subprocess
import sys
from collections import OrderedDict

TARGETS = {"cornell-diffuse": 0.0038, "cornell-specular": 0.0146}
# one distinct colour per method (gnuplot's default cycle repeats after 8)
COLOURS = ["#9400d3", "#009e73", "#56b4e9", "#e69f00", "#f0e442", "#0072b2", "#e51e10", "#000000",
           "#a0522d", "#ff69b4", "#808080", "#2e8b57"]


def read(path):
    if not os.path.exists(path):
        return []
    with open(path) as f:
        return list(csv.DictReader(f))


def main():
    res = sys.argv[1]
    if not shutil.which("gnuplot"):
        print("plot: gnuplot not installed, no plots", file=sys.stderr)
        return
    root = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
    dd = os.path.join(root, "build", "bench", "plotdata-" + os.path.basename(os.path.normpath(res)))
    os.makedirs(dd, exist_ok=True)
    gp = ["set terminal pngcairo size 1000,700 noenhanced font ',11'" if has_cairo() else
          "set terminal png size 1000,700 noenhanced", "set datafile separator ' '", "set grid"]
    # the Cornell scenes (section equal) and the real-geometry ones (section real, scenes "real-NAME")
    curves = read(os.path.join(res, "curves.csv")) + read(os.path.join(res, "real_curves.csv"))
    by = OrderedDict()
    for r in curves:
        if r["rmse"] in ("", "-1"):
            continue
        by.setdefault(r["scene"], OrderedDict()).setdefault(r["method"], []).append(r)
    for scene, methods in by.items():
        for metric, label, fname in (("rmse", "RMSE (linear RGB)", "error_vs_time"),
                                     ("rel_mse", "relative MSE", "relmse_vs_time")):
            plots = []
            for i, (m, rows) in enumerate(methods.items()):
                dat = os.path.join(dd, f"{scene}-{metric}-{i}.dat")
                with open(dat, "w") as f:
                    for r in rows:
                        if float(r[metric]) > 0:
                            # real-geometry curves: wall time, as their budgets are (see report.py)
                            t = r["t_s"] if scene.startswith("real-") else (r.get("t_idle_s") or r["t_s"])
                            f.write(f"{t} {r[metric]}\n")
                plots.append(f"'{dat}' using 1:2 with linespoints pt 7 ps 0.4 lw 2 lc rgb '{COLOURS[i % len(COLOURS)]}' "
                             f"dt {1 + i // len(COLOURS)} title '{m}'")
            if metric == "rmse" and scene in TARGETS:
                t = TARGETS[scene]
                plots.append(f"{t} with lines dt 2 lc rgb 'black' title 'target RMSE {t}'")
                plots.append(f"{t / 2} with lines dt 3 lc rgb 'black' title 'half the target'")
            gp += [f"set output '{os.path.join(res, fname + '_' + scene + '.png')}'",
                   f"set title '{scene}: {label} against total render time'",
                   "set logscale xy", "set xlabel '" + ("total wall time incl. photons and preprocessing (s, on the shared 2 cores)"
                                                       if scene.startswith("real-") else
                                                       "total time incl. photons and preprocessing (s, idle 2-core equivalent)") + "'", f"set ylabel '{label}'", "set key outside below maxrows 4",
                   "set xrange [*:*]", "set yrange [*:*]",
                   "plot " + ", ".join(plots), "unset logscale"]
    # issue 12: the curves the daemon's jobs reported (true RMSE solid, their own estimate dashed)
    jobs = OrderedDict()
    for r in read(os.path.join(res, "jobcurves.csv")):
        jobs.setdefault(r["scene"], OrderedDict()).setdefault(r["method"], []).append(r)
    for scene, methods in jobs.items():
        plots = []
        for i, (m, rows) in enumerate(methods.items()):
            dat = os.path.join(dd, f"jobs-{scene}-{i}.dat")
            with open(dat, "w") as f:
                for r in rows:
                    if r["rmse"] and float(r["rmse"]) > 0:
                        f.write(f"{r['t_s']} {r['rmse']} {r['est_rmse'] or '?'}\n")
            plots.append(f"'{dat}' using 1:2 with lines lw 2 lc {i + 1} title '{m} (true RMSE)'")
            plots.append(f"'{dat}' using 1:3 with lines lw 1 dt 2 lc {i + 1} title '{m} (estimated by the job)'")
        if scene in TARGETS:
            plots.append(f"{TARGETS[scene]} with lines dt 3 lc rgb 'black' title 'target RMSE {TARGETS[scene]}'")
        gp += [f"set output '{os.path.join(res, 'job_curves_' + scene + '.png')}'",
               f"set title '{scene}: the curves photond jobs report (stats.curve)'",
               "set logscale xy", "set xlabel 'time since the job started rendering, photon tracing included (s, wall, from the job report)'", "set ylabel 'RMSE (linear RGB)'",
               "set key outside below maxrows 3", "set xrange [*:*]", "set yrange [*:*]",
               "plot " + ", ".join(plots), "unset logscale"]
    # issue 12: automatic photon counts against a sweep at equal time
    au = read(os.path.join(res, "auto_photons.csv"))
    if au:
        plots = []
        i = 0
        for scene in OrderedDict((r["scene"], 1) for r in au):
            for varied in ("global", "caustic"):
                rows = sorted((r for r in au if r["scene"] == scene and r["varied"] == varied),
                              key=lambda r: float(r["photons_global" if varied == "global" else "photons_caustic"]))
                auto = [r for r in au if r["scene"] == scene and r["varied"] == "both"]
                if not rows or not auto:
                    continue
                col = "photons_global" if varied == "global" else "photons_caustic"
                i += 1
                dat = os.path.join(dd, f"auto-{i}.dat")
                with open(dat, "w") as f:
                    for r in rows:
                        f.write(f"{r[col]} {r['rmse']}\n")
                with open(dat + ".auto", "w") as f:
                    f.write(f"{auto[0][col]} {auto[0]['rmse']}\n")
                plots.append(f"'{dat}' using 1:2 with linespoints pt 7 lw 2 lc {i} title '{scene}: {varied} photons varied'")
                plots.append(f"'{dat}.auto' using 1:2 with points pt 5 ps 2.5 lc {i} title '{scene}: automatic'")
        if plots:
            gp += [f"set output '{os.path.join(res, 'auto_photons.png')}'",
                   "set title 'photonmap at equal time: RMSE against the photon count (squares: the automatic choice)'",
                   "set logscale xy", "set xlabel 'stored photons in the varied map'", "set ylabel 'RMSE (linear RGB)'",
                   "set key outside below maxrows 2", "set xrange [*:*]", "set yrange [*:*]",
                   "plot " + ", ".join(plots), "unset logscale"]
    kd = [r for r in read(os.path.join(res, "kdtree.csv")) if r["metric"] == "build_time"]
    if kd:
        for th in ("1", "2"):
            with open(os.path.join(dd, f"kd{th}.dat"), "w") as f:
                for r in kd:
                    if r["threads"] == th:
                        f.write(f"{r['n']} {r['value']}\n")
        n0 = [r for r in kd if r["threads"] == "1"][0]
        c = float(n0["value"]) / (float(n0["n"]) * math.log2(float(n0["n"])))
        gp += [f"set output '{os.path.join(res, 'kdtree_build.png')}'", "set title 'photon map (kd-tree) build time'",
               "set logscale xy", "set xlabel 'photons'", "set ylabel 'seconds'", "set key top left",
               f"plot '{dd}/kd1.dat' using 1:2 with linespoints pt 7 lw 2 title '1 thread', "
               f"'{dd}/kd2.dat' using 1:2 with linespoints pt 7 lw 2 title '2 threads', "
               f"[1e5:1e7] {c:.6g}*x*log(x)/log(2) with lines dt 2 title 'n log2 n (through the first point)'",
               "unset logscale"]
    sc = [r for r in read(os.path.join(res, "scaling.csv")) if r["what"].startswith("photons")]
    if sc:
        with open(os.path.join(dd, "ph.dat"), "w") as f:
            for r in sc:
                f.write(f"{r['x']} {r['photons_s']} {r['render_s']}\n")
        gp += [f"set output '{os.path.join(res, 'photon_scaling.png')}'",
               "set title 'cost against photon count (photonmap-direct, cornell-diffuse, 4 spp)'",
               "set logscale xy", "set xlabel 'stored global photons'", "set ylabel 'seconds'", "set key top left",
               f"plot '{dd}/ph.dat' using 1:2 with linespoints pt 7 lw 2 title 'photon tracing + kd-tree build', "
               f"'{dd}/ph.dat' using 1:3 with linespoints pt 7 lw 2 title 'render (k-NN queries)'", "unset logscale"]
    script = os.path.join(dd, "plots.gp")
    with open(script, "w") as f:
        f.write("\n".join(gp) + "\n")
    p = subprocess.run(["gnuplot", script], capture_output=True, text=True)
    if p.returncode != 0:
        print("plot: gnuplot failed:\n" + p.stderr, file=sys.stderr)
        sys.exit(1)
    print(f"plot: PNGs in {res}/")


def has_cairo():
    p = subprocess.run(["gnuplot", "-e", "set terminal"], capture_output=True, text=True)
    return "pngcairo" in (p.stdout + p.stderr)


if __name__ == "__main__":
    main()
