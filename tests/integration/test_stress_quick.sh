#!/usr/bin/env bash
# test_stress_quick.sh — the fast subset of the robustness suites (issue 9, docs/ROBUSTNESS.md)
# for `make test`: every numerical-stability case at a small size (tests/stress/numeric.py
# --quick: path, direct and photonmap; finite non-negative pixels, NaN/Inf counters 0, bounded
# time, expected images), then the quick load and fault tests against the real daemon
# (tests/stress/faults.py --quick: a 150-job burst, a full disk, ulimit -f, idle/half-open/slow
# connections, connection limits, early 413), and tests/stress/daemon_load.py's retention checks
# and a 1,000-job soak under --keep-jobs 100 (memory flat, disk bounded). The long versions run
# in `make stress`.
# The last line is "N passed, M failed"; the exit status is non-zero on any failure.
set -u
cd "$(dirname "$0")/../.." || exit 2
ROOT=$PWD
TOOL=${PM_STRESS:-$ROOT/build/stress/pm_stress}
PHOTOND=${PHOTOND:-$ROOT/bin/photond}
pass=0 fail=0 rc=0
run() { # run NAME CMD...: add the "NAME: N passed, M failed" line of CMD to the totals
    local name=$1 out line p f r
    shift
    out=$("$@" 2>&1); r=$?
    printf '%s\n' "$out"
    line=$(printf '%s\n' "$out" | grep -E "^$name: [0-9]+ passed, [0-9]+ failed" | tail -1)
    p=$(echo "$line" | sed -n 's/.* \([0-9]*\) passed.*/\1/p'); f=$(echo "$line" | sed -n 's/.* \([0-9]*\) failed.*/\1/p')
    [ $r != 0 ] && [ "${f:-0}" = 0 ] && f=1
    pass=$((pass + ${p:-0})); fail=$((fail + ${f:-0}))
    [ $r != 0 ] && rc=1
}
if [ ! -x "$TOOL" ]; then
    echo "test_stress_quick: $TOOL is not built (make $TOOL)"
    echo "0 passed, 1 failed"
    exit 1
fi
run numeric python3 tests/stress/numeric.py --quick --tool "$TOOL"
run faults python3 tests/stress/faults.py --quick --photond "$PHOTOND" --tool "$TOOL"
run daemon_load python3 tests/stress/daemon_load.py --only retention,soak --jobs 1000 --keep 100 --ci --photond "$PHOTOND"
echo "$pass passed, $fail failed"
exit $rc
