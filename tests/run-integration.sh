#!/bin/sh
# run-integration.sh — run every tests/integration/test_*.sh (each starts what it needs, e.g.
# a daemon on a free loopback port, and ends with a "N passed, M failed" line).
cd "$(dirname "$0")/.." || exit 1
status=0; pass=0; fail=0
for t in tests/integration/test_*.sh; do
    [ -e "$t" ] || continue
    echo "== $t"
    out=$(bash "$t" 2>&1); rc=$?
    printf '%s\n' "$out" | tail -40
    line=$(printf '%s\n' "$out" | grep -E '^[a-z-]*:? ?[0-9]+ passed, [0-9]+ failed' | tail -1)
    p=$(printf '%s' "$line" | sed -n 's/.*\b\([0-9][0-9]*\) passed.*/\1/p'); p=${p:-0}
    f=$(printf '%s' "$line" | sed -n 's/.* \([0-9][0-9]*\) failed.*/\1/p'); f=${f:-0}
    [ "$rc" -ne 0 ] && [ "$f" -eq 0 ] && f=1
    pass=$((pass + p)); fail=$((fail + f))
    [ "$rc" -ne 0 ] && status=1
done
echo "integration: $pass passed, $fail failed"
exit $status
