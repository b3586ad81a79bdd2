#!/bin/sh
# run-unit.sh — run every cmocka unit-test binary given on the command line; print each
# binary's result and a final "N passed, M failed" line (counting test cases); exit non-zero if
# anything failed.
pass=0; fail=0; bad=""
for t in "$@"; do
    out=$("$t" 2>&1); rc=$?
    p=$(printf '%s\n' "$out" | sed -n 's/^\[  PASSED  \] \([0-9]*\) test.*/\1/p' | awk '{s+=$1} END {print s+0}')
    f=$(printf '%s\n' "$out" | sed -n 's/^\[  FAILED  \] \([0-9]*\) test.*/\1/p' | awk '{s+=$1} END {print s+0}')
    if [ "$rc" -ne 0 ] && [ "$f" -eq 0 ]; then f=1; fi
    pass=$((pass + p)); fail=$((fail + f))
    if [ "$rc" -ne 0 ]; then
        bad="$bad $(basename "$t")"
        printf '%s\n' "$out" | grep -E 'FAILED|ERROR|error|Assert|failure' | head -20
        echo "FAIL $(basename "$t") ($p passed, $f failed)"
    else
        echo "ok   $(basename "$t") ($p passed)"
    fi
done
echo "unit: $pass passed, $fail failed"
[ -z "$bad" ]
