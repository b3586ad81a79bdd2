#!/bin/sh
# tests/farm/run.sh — `make test-farm`: runs the farm suites one after the other (each starts
# and stops what it needs), shows their output, and ends with "test-farm: N passed, M failed";
# the exit status is non-zero if any suite failed (or could not run: that is a failure too).
cd "$(dirname "$0")/../.." || exit 1
status=0 pass=0 fail=0
for t in tests/integration/test_farm.sh tests/farm/test_nginx.sh tests/farm/test_maps_farm.sh tests/farm/test_slurm.sh tests/farm/test_install.sh; do
    echo "== $t"
    out=$(bash "$t" 2>&1); rc=$?
    printf '%s\n' "$out" | tail -40
    line=$(printf '%s\n' "$out" | grep -E '^[0-9]+ passed, [0-9]+ failed' | tail -1)
    p=$(printf '%s' "$line" | sed -n 's/^\([0-9]*\) passed.*/\1/p'); p=${p:-0}
    f=$(printf '%s' "$line" | sed -n 's/.* \([0-9][0-9]*\) failed.*/\1/p'); f=${f:-0}
    [ "$rc" -ne 0 ] && [ "$f" -eq 0 ] && f=1
    pass=$((pass + p)); fail=$((fail + f))
    [ "$rc" -ne 0 ] && status=1
done
echo "test-farm: $pass passed, $fail failed"
exit $status
