#!/bin/sh
# run.sh — `make bench` (full sweep, ~1.5 h on 2 cores, of which ~35 min the real-geometry section) and `make bench-quick` (--quick, ~5 min).
# Installs the bench-only packages (nanoflann for the k-NN comparison, gnuplot for the plots)
# through deploy/install-deps.sh, builds the bench tools, runs tests/bench/bench.py (CSV into
# tests/bench/results/, or results/quick/ for --quick), draws the plots (plot.py) and, for the
# full sweep, rewrites docs/BENCHMARKS.md (report.py). Extra arguments go to bench.py, e.g.
#   ./tests/bench/run.sh --sections equal,targets      (re-run two sections, then the report)
#   ./tests/bench/run.sh --sections real --real-scenes gap   (the real-geometry scenes, issue 16)
# PHOTON=/path/to/photon and BENCH_BIN=/path/to/tools measure another build of the same tree.
set -e
cd "$(dirname "$0")/../.."
PHOTON_EXTRA_PKGS="libnanoflann-dev gnuplot-nox" ./deploy/install-deps.sh
if [ -z "${BENCH_BIN:-}" ]; then
    make --no-print-directory bench-tools >/dev/null
fi
quick=0
for a in "$@"; do [ "$a" = "--quick" ] && quick=1; done
results=tests/bench/results
[ $quick = 1 ] && results=tests/bench/results/quick
python3 tests/bench/bench.py "$@"
python3 tests/bench/plot.py "$results"
if [ $quick = 1 ]; then
    python3 tests/bench/report.py "$results" "$results/BENCHMARKS.md"
    echo "bench-quick: results in $results/ (report: $results/BENCHMARKS.md)"
else
    python3 tests/bench/report.py "$results" docs/BENCHMARKS.md
    echo "bench: results in $results/, report in docs/BENCHMARKS.md"
fi
