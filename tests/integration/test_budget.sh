#!/bin/bash
# test_budget.sh — render.stop.max_seconds bounds the whole job, not only its passes: from the
# command's (or the daemon job's) start to the result written, photon tracing, preprocessing
# (irradiance cache) and rendering included. For every integrator on three 256x256 scenes the
# CLI's wall time must be <= 1.1 x budget + 0.3 s (a loose bound for noisy machines), and a
# daemon job's started..finished likewise. Prints the measured ratios (wall / budget).
# BUDGET=s sets the budget (default 4); PARTS=cli or PARTS=daemon runs one part. The last line
# is "N passed, M failed".
. "$(dirname "$0")/lib.sh"
lib_init photond-budget python3
BUDGET=${BUDGET:-4}
PARTS=${PARTS:-cli,daemon}
LIMIT=$(python3 -c "print(1.1 * $BUDGET + 0.3)")
# Under ASan/UBSan (make test-asan) the fixed work a budget cannot shrink (loading, the pilot,
# one pass, writing) runs several times slower than the optimised build the bound is about:
# there the check is that a budgeted job still finishes and stops itself, within 2 x budget + 3 s.
[ -n "${PHOTON_SANITIZED:-}" ] && LIMIT=$(python3 -c "print(2.0 * $BUDGET + 3.0)")
within() { python3 -c "import sys; sys.exit(0 if float('${1:-inf}') <= $LIMIT else 1)"; }

echo "# time budget $BUDGET s: wall <= $LIMIT s (ratio = wall / budget)"

# 1. the CLI: the wall time of the whole command (process start to outputs written), measured
# with bash's own clock (no process start inside the measurement)
if [[ ",$PARTS," == *,cli,* ]]; then
    for scene in cornell-diffuse cornell-specular cornell-refraction; do
        for it in direct path photonmap photonmap-direct sppm; do
            t0=$EPOCHREALTIME
            "$PHOTON" render "$ROOT/scenes/$scene.json" --integrator "$it" --set render.stop.max_seconds="$BUDGET" \
                -o "$TMP/out.exr" --png "$TMP/out.png" >"$TMP/log" 2>/dev/null
            rc=$?
            t1=$EPOCHREALTIME
            wall=$(python3 -c "print('%.2f' % ($t1 - $t0))")
            ratio=$(python3 -c "print('%.3f' % (($t1 - $t0) / $BUDGET))")
            spp=$(sed -n 's/.*, \([0-9]*\) spp (mean.*/\1/p' "$TMP/log")
            echo "budget-ratio $scene $it $ratio (wall $wall s, $spp spp)"
            if [ $rc = 0 ] && within "$wall"; then
                ok "$scene $it: wall $wall s <= $LIMIT s"
            else
                bad "$scene $it: exit $rc, wall $wall s (limit $LIMIT s)"
                grep '^decision: \(time\|photon budget\|irradiance\)' "$TMP/log" | sed 's/^/     /'
            fi
        done
    done
    # Under a budget photonmap is progressive (photons.progressive auto), and says so.
    "$PHOTON" render "$ROOT/scenes/cornell-specular.json" --integrator photonmap --set render.stop.max_seconds="$BUDGET" \
        -o "$TMP/out.exr" >"$TMP/log" 2>/dev/null
    check "progressive photon mapping is a reported decision" grep -q '^decision: progressive photon mapping on (photons.progressive auto: a time budget)' "$TMP/log"
    check "the time budget is a reported decision" grep -q '^decision: time budget .* from the job.s start' "$TMP/log"
    # With one set of maps (progressive off) the photon counts are chosen to fit the budget, and the choice is reported.
    "$PHOTON" render "$ROOT/scenes/cornell-specular.json" --integrator photonmap --set render.stop.max_seconds="$BUDGET" \
        --set render.photons.progressive=off -o "$TMP/out.exr" >"$TMP/log" 2>/dev/null
    check "the photon budget is a reported decision" grep -q '^decision: photon budget' "$TMP/log"
fi

# 2. the daemon: a job's time from started (the scheduler took it; queue wait is not counted)
# to finished (outputs written)
if [[ ",$PARTS," == *,daemon,* ]]; then
    start_daemon || bad "the daemon did not start"
    for it in photonmap sppm path; do
        CODE=$(curl -s -o "$TMP/body" -w '%{http_code}' --max-time 20 -H 'Content-Type: application/json' \
            -d "{\"scene_name\": \"cornell-specular\", \"render\": {\"integrator\": \"$it\"}, \"stop\": {\"max_seconds\": $BUDGET}}" \
            "$BASE/v1/jobs")
        ID=$(jget "$TMP/body" 'd["id"]')
        if [ "$CODE" != 202 ]; then bad "daemon $it: submit answered $CODE"; continue; fi
        for _ in $(seq 1 60); do
            curl -s --max-time 40 -o "$TMP/st" "$BASE/v1/jobs/$ID?wait=30"
            case "$(jget "$TMP/st" 'd["state"]')" in done|failed|cancelled) break ;; esac
        done
        W=$(python3 -c 'import json,sys,datetime as dt
d=json.load(open(sys.argv[1])); p=lambda s: dt.datetime.fromisoformat(s.replace("Z","+00:00"))
print("%.2f" % (p(d["finished"]) - p(d["started"])).total_seconds())' "$TMP/st" 2>/dev/null)
        echo "budget-ratio daemon:cornell-specular $it $(python3 -c "print('%.3f' % (float('${W:-0}') / $BUDGET))") (started..finished $W s)"
        if within "$W"; then
            ok "daemon $it: $(jget "$TMP/st" 'd["state"]'), started..finished ${W:-?} s <= $LIMIT s"
        else
            bad "daemon $it: $(jget "$TMP/st" 'd["state"]'), started..finished ${W:-?} s (limit $LIMIT s)"
            python3 -c 'import json,sys; d=json.load(open(sys.argv[1]))["stats"]; print("     times", d["times"])
for x in d["skipped"]:
    if x.startswith(("time", "photon budget", "irradiance")): print("     decision:", x)' "$TMP/st"
        fi
        if [ "$it" = photonmap ]; then
            check "daemon photonmap: progressive under the budget is a decision" python3 -c 'import json,sys
s=json.load(open(sys.argv[1]))["stats"]["skipped"]; sys.exit(not any(x.startswith("progressive photon mapping on") for x in s))' "$TMP/st"
        fi
    done
fi

summary
