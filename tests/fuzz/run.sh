#!/bin/sh
# run.sh — drive the libFuzzer targets built by mk/fuzz.mk.
#   run.sh --regress DIR          run every kept input of tests/fuzz/regressions/TARGET/ once
#   run.sh --fuzz DIR SECONDS     fuzz each target SECONDS from tests/fuzz/corpus/TARGET/ (new
#                                 inputs go to DIR/corpus/TARGET, crashes to DIR/artifacts/)
# Prints one line per target and "N passed, M failed" last; exits non-zero on any crash.
cd "$(dirname "$0")/../.." || exit 2
mode=$1 dir=$2 secs=${3:-30}
export PHOTON_FUZZ_SCENES="$PWD/scenes"
export ASAN_OPTIONS=detect_leaks=1:halt_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
    LSAN_OPTIONS=suppressions=$PWD/tests/fuzz/lsan.supp:print_suppressions=0
pass=0 fail=0
for t in fuzz_scene fuzz_request fuzz_image fuzz_pbrt fuzz_maps fuzz_bundle; do
    bin=$dir/fuzz/$t
    # OpenImageIO has no frame pointers: only the slow unwinder sees the frames lsan.supp names
    unwind=""; [ $t = fuzz_image ] && unwind=":fast_unwind_on_malloc=0"
    export ASAN_OPTIONS="detect_leaks=1:halt_on_error=1$unwind"
    if [ ! -x "$bin" ]; then echo "FAIL $t: $bin is not built"; fail=$((fail + 1)); continue; fi
    case $mode in
    --regress)
        files=$(find tests/fuzz/regressions/$t -type f 2>/dev/null | sort)
        if [ -z "$files" ]; then echo "ok   $t: no regression inputs"; pass=$((pass + 1)); continue; fi
        if "$bin" -runs=1 $files >"$dir/$t.regress.log" 2>&1; then
            echo "ok   $t: $(echo "$files" | wc -l) regression inputs"; pass=$((pass + 1))
        else
            echo "FAIL $t: a regression input crashes:"; grep -E "ERROR|SUMMARY|Running" "$dir/$t.regress.log" | tail -5
            fail=$((fail + 1))
        fi ;;
    --fuzz)
        mkdir -p "$dir/corpus/$t" "$dir/artifacts"
        dict=""; [ -f tests/fuzz/$t.dict ] && dict="-dict=tests/fuzz/$t.dict"
        "$bin" -max_total_time="$secs" -timeout=20 -rss_limit_mb=3072 -max_len=65536 -print_final_stats=1 $dict \
            -artifact_prefix="$dir/artifacts/$t-" "$dir/corpus/$t" "tests/fuzz/corpus/$t" >"$dir/$t.fuzz.log" 2>&1
        rc=$?
        stats=$(grep -E "^stat::number_of_executed_units|^stat::new_units_added" "$dir/$t.fuzz.log" | awk '{print $2}' | tr '\n' ' ')
        cov=$(grep -oE "cov: [0-9]+" "$dir/$t.fuzz.log" | tail -1)
        if [ $rc = 0 ]; then
            echo "ok   $t: ${secs}s, runs/new units: $stats$cov"; pass=$((pass + 1))
        else
            echo "FAIL $t (exit $rc): $(grep -E "ERROR|SUMMARY|Test unit written" "$dir/$t.fuzz.log" | tail -3)"
            fail=$((fail + 1))
        fi ;;
    esac
done
echo "fuzz: $pass passed, $fail failed"
[ $fail = 0 ]
