#!/usr/bin/env bash
# test_golden.sh — golden-image regression: renders every bundled scene with every integrator
# at the fixed settings of tests/golden/golden.sh and compares each layer with the stored golden
# (tests/golden/SCENE.INTEGRATOR.exr) through `photon diff` at tight thresholds. Also proves the
# thresholds catch a real bug: a deliberately wrong material (the white albedo of
# cornell-diffuse set to 0.5) must exceed them with every integrator, by a wide margin. On a
# failure the renders and diff maps are kept in build/golden/failed/. The last line is
# "N passed, M failed"; the exit status is non-zero on any failure.
. "$(dirname "$0")/lib.sh"
lib_init photon-golden
. "$ROOT/tests/golden/golden.sh"
PHOTON=$GOLDEN_PHOTON
lib_need "$PHOTON"
t0=$SECONDS
SCENES=$(golden_scenes)
INTEGRATORS=$(golden_integrators)
# Each image is one render plus one diff; two run at a time, each render on one thread (the
# pixels do not depend on the thread count), which keeps both cores busy through the
# single-threaded process start-up and file I/O.
JOBS=${GOLDEN_JOBS:-2}
echo "# golden images: $(echo $SCENES | wc -w) scenes x $(echo $INTEGRATORS | wc -w) integrators, $JOBS at a time"
mkdir -p "$TMP/new" "$TMP/diff" "$TMP/res"

# check_one SCENE INTEGRATOR: render and compare; the verdict goes to $TMP/res/SCENE.INTEGRATOR.{rc,out}
check_one() {
    local s=$1 i=$2 n=$1.$2 r=$TMP/res/$1.$2
    if [ ! -e "$GOLDEN_DIR/$n.exr" ]; then
        echo "no golden tests/golden/$n.exr (a new scene or integrator? run make golden)" >"$r.out"
        echo 1 >"$r.rc"
    elif ! golden_render_one "$s" "$i" "$TMP/new/$n.exr" --threads 1 2>"$r.err"; then
        echo "render failed: $(head -3 "$r.err" | tr '\n' ' ')" >"$r.out"
        echo 1 >"$r.rc"
    else
        golden_compare "$TMP/new/$n.exr" "$GOLDEN_DIR/$n.exr" "$TMP/diff" >"$r.out"
        echo $? >"$r.rc"
    fi
}

# wrong_one INTEGRATOR: cornell-diffuse with a deliberately wrong white albedo, diffed with the golden
wrong_one() {
    local i=$1 r=$TMP/res/wrong.$1
    if golden_render_one cornell-diffuse "$i" "$TMP/wrong.$i.exr" --threads 1 \
        --set 'materials.white.albedo=[0.5,0.5,0.5]' 2>"$r.err"; then
        "$PHOTON" diff "$TMP/wrong.$i.exr" "$GOLDEN_DIR/cornell-diffuse.$i.exr" "${GOLDEN_DIFF_ARGS[@]}" --json >"$r.out" 2>&1
        echo $? >"$r.rc"
    else
        echo render >"$r.rc"
    fi
}

# run at most JOBS of these at once
running=0
spawn() {
    "$@" &
    running=$((running + 1))
    if [ $running -ge "$JOBS" ]; then
        wait -n
        running=$((running - 1))
    fi
}
for s in $SCENES; do
    for i in $INTEGRATORS; do spawn check_one "$s" "$i"; done
done
for i in $INTEGRATORS; do
    [ -e "$GOLDEN_DIR/cornell-diffuse.$i.exr" ] && spawn wrong_one "$i"
done
wait

# ---- every golden present, every image rendered and within the thresholds ----
for s in $SCENES; do
    for i in $INTEGRATORS; do
        n=$s.$i
        r=$TMP/res/$n
        if [ "$(cat "$r.rc" 2>/dev/null)" = 0 ]; then
            ok "$n: within thresholds ($(grep -c '^ok' "$r.out") layers; beauty $(head -1 "$r.out" | sed 's/^ok *beauty: //'))"
        elif grep -q '^FAIL' "$r.out" 2>/dev/null; then
            bad "$n:"
            grep '^FAIL' "$r.out" | sed 's/^/     /'
            mkdir -p "$ROOT/build/golden/failed"
            cp "$TMP/new/$n.exr" "$TMP"/diff/"$n".*.png "$ROOT/build/golden/failed/" 2>/dev/null
            echo "     (render and diff maps kept in build/golden/failed/)"
        else
            bad "$n: $(cat "$r.out" 2>/dev/null)"
        fi
    done
done
for f in "$GOLDEN_DIR"/*.exr; do
    [ -e "$f" ] || continue
    n=$(basename "$f" .exr)
    [ -e "$ROOT/scenes/${n%%.*}.json" ] && printf '%s\n' $INTEGRATORS | grep -qx "${n#*.}" ||
        bad "$n: stale golden (no such scene or integrator any more; run make golden)"
done

# ---- the thresholds catch a real bug: a wrong material value, with every integrator ----
max_rmse=$(printf '%s\n' "${GOLDEN_DIFF_ARGS[@]}" | sed -n '/--max-rmse/{n;p}')
for i in $INTEGRATORS; do
    n=cornell-diffuse.$i
    [ -e "$GOLDEN_DIR/$n.exr" ] || continue
    rc=$(cat "$TMP/res/wrong.$i.rc" 2>/dev/null)
    if [ "$rc" = render ]; then
        bad "$n with a wrong albedo: render failed: $(head -2 "$TMP/res/wrong.$i.err" | tr '\n' ' ')"
        continue
    fi
    rmse=$(sed -n 's/.*"rmse": \([^,]*\),/\1/p' "$TMP/res/wrong.$i.out")
    # the margin: the bug's RMSE must be at least 4x the threshold, so the check is not marginal
    if [ "$rc" = 3 ] && awk -v r="$rmse" -v t="$max_rmse" 'BEGIN { exit !(r >= 4 * t) }'; then
        ok "$n: white albedo 0.5 instead of 0.725 fails the check (exit 3, rmse $rmse >= 4 x $max_rmse)"
    else
        bad "$n: white albedo 0.5 instead of 0.725 was not caught (exit $rc, rmse $rmse, threshold $max_rmse)"
    fi
done

echo "# golden suite took $((SECONDS - t0)) s"
summary
