#!/usr/bin/env bash
# test_load.sh — the long robustness suites for `make stress` (issue 9): numerical stability
# at full size (numeric.py --full) and every load and fault test (faults.py --full: 1,000-job
# burst, kill -9 in every phase and at random, full/read-only/size-limited data dir, timeouts,
# connection limits, early 413, a 200-job soak, wrk with 64 pollers while a render uses every
# core), then daemon_load.py (retention; 64 pollers + 8 preview clients on a 2048x2048 render;
# a 10,000-job soak under --keep-jobs 100). Writes the measured tables to build/stress/{numeric,faults}.md (docs/ROBUSTNESS.md
# quotes them). The last line is "N passed, M failed".
set -u
cd "$(dirname "$0")/../.." || exit 2
ROOT=$PWD
TOOL=${PM_STRESS:-$ROOT/build/stress/pm_stress}
PHOTOND=${PHOTOND:-$ROOT/bin/photond}
mkdir -p build/stress
pass=0 fail=0 rc=0
run() {
    local name=$1 out line p f r
    shift
    "$@" 2>&1 | tee "build/stress/$name.log"; r=${PIPESTATUS[0]}
    line=$(grep -E "^$name: [0-9]+ passed, [0-9]+ failed" "build/stress/$name.log" | tail -1)
    p=$(echo "$line" | sed -n 's/.* \([0-9]*\) passed.*/\1/p'); f=$(echo "$line" | sed -n 's/.* \([0-9]*\) failed.*/\1/p')
    [ $r != 0 ] && [ "${f:-0}" = 0 ] && f=1
    pass=$((pass + ${p:-0})); fail=$((fail + ${f:-0}))
    [ $r != 0 ] && rc=1
}
run numeric python3 tests/stress/numeric.py --full --tool "$TOOL" --table build/stress/numeric.md
run faults python3 tests/stress/faults.py --full --photond "$PHOTOND" --tool "$TOOL" --table build/stress/faults.md
run daemon_load python3 tests/stress/daemon_load.py --photond "$PHOTOND"
echo "stress: $pass passed, $fail failed"
exit $rc
