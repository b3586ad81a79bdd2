#!/bin/bash
# test_quality.sh — "render to a quality, not to a guess" over HTTP: a job with a time budget
# ("stop": {"max_seconds"}) and a reference image ("reference") returns the run-time-against-
# error curve; a target-error job stops once its estimated error is reached; bad stop and
# reference values are 400s naming the field. Starts its own daemon on a free loopback port.
. "$(dirname "$0")/lib.sh"
lib_init photond-quality curl python3
lib_need "$PHOTOND"
start_daemon --references "$ROOT/tests/bench/ref" || { summary quality; exit 1; }

post() { CODE=$(curl -s -o "$TMP/body" -w '%{http_code}' --max-time 20 -H 'Content-Type: application/json' -d "$1" "$BASE/v1/jobs"); }
wait_done() { # wait_done ID -> $TMP/st
    for _ in $(seq 1 120); do
        curl -s --max-time 40 -o "$TMP/st" "$BASE/v1/jobs/$1?wait=30"
        case "$(jget "$TMP/st" 'd["state"]')" in done|failed|cancelled) return 0 ;; esac
    done
    return 1
}

# 1. a time budget and a reference: the curve of true error over passes
post '{"scene_name": "cornell-diffuse", "image": {"width": 64, "height": 64}, "render": {"integrator": "path"},
       "stop": {"max_seconds": 2, "pass_spp": 4}, "reference": "cornell-diffuse-64"}'
check "budget job accepted (202)" [ "$CODE" = 202 ]
ID=$(jget "$TMP/body" 'd["id"]')
wait_done "$ID"
check "budget job done" [ "$(jget "$TMP/st" 'd["state"]')" = done ]
check "stopped by max_seconds" [ "$(jget "$TMP/st" 'd["stats"]["stop_reason"]')" = max_seconds ]
RS=$(jget "$TMP/st" 'd["stats"]["times"]["render_s"]')
PS=$(jget "$TMP/st" 'd["stats"]["times"]["render_s"]/d["stats"]["passes"]')
check "render time within 10% plus one pass of 2 s ($RS s, $PS s/pass)" python3 -c "import sys; sys.exit(0 if $RS <= 2.2 + $PS else 1)"
N=$(jget "$TMP/st" 'len(d["stats"]["curve"])')
check "the curve has a point per pass ($N)" [ "$N" = "$(jget "$TMP/st" 'd["stats"]["passes"]')" ]
check "every point has t, spp, rmse and relmse" python3 -c '
import json,sys; c=json.load(open(sys.argv[1]))["stats"]["curve"]
sys.exit(0 if c and all(k in p for p in c for k in ("t","spp","rmse","relmse")) else 1)' "$TMP/st"
check "the true error falls along the curve" python3 -c '
import json,sys; c=json.load(open(sys.argv[1]))["stats"]["curve"]
sys.exit(0 if len(c) >= 3 and c[-1]["rmse"] < 0.6 * c[0]["rmse"] else 1)' "$TMP/st"
check "the estimated error is within 1.5x of the true one at the end" python3 -c '
import json,sys,math; p=json.load(open(sys.argv[1]))["stats"]["curve"][-1]
r=math.sqrt(p["est_relmse"]/p["relmse"]); sys.exit(0 if 1/1.5 < r < 1.5 else 1)' "$TMP/st"

# 2. a target error
post '{"scene_name": "cornell-diffuse", "image": {"width": 64, "height": 64}, "render": {"integrator": "path"},
       "stop": {"target_error": 0.05, "pass_spp": 4}}'
check "target job accepted (202)" [ "$CODE" = 202 ]
ID=$(jget "$TMP/body" 'd["id"]')
wait_done "$ID"
check "stopped by target_error" [ "$(jget "$TMP/st" 'd["stats"]["stop_reason"]')" = target_error ]
check "estimated error reached" python3 -c "import sys; sys.exit(0 if $(jget "$TMP/st" 'd["stats"]["estimated_error"]["rel_error"]') <= 0.05 else 1)"

# 3. bad input names the field
post '{"scene_name": "cornell-diffuse", "stop": {"max_seconds": -1}}'
check "negative max_seconds is 400 naming stop.max_seconds" [ "$CODE" = 400 -a "$(jget "$TMP/body" 'd["error"]["field"]')" = stop.max_seconds ]
post '{"scene_name": "cornell-diffuse", "stop": {"max_second": 1}}'
check "misspelled stop key is 400 naming it" [ "$CODE" = 400 -a "$(jget "$TMP/body" 'd["error"]["field"]')" = stop.max_second ]
post '{"scene_name": "cornell-diffuse", "reference": "../etc/passwd"}'
check "a reference path that escapes is 400 naming reference" [ "$CODE" = 400 -a "$(jget "$TMP/body" 'd["error"]["field"]')" = reference ]
post '{"scene_name": "cornell-diffuse", "reference": "no-such-ref"}'
check "an unknown reference is 400" [ "$CODE" = 400 ]
post '{"scene_name": "cornell-diffuse", "reference": "cornell-diffuse-64"}'
ID=$(jget "$TMP/body" 'd["id"]')
wait_done "$ID"
check "a reference of the wrong size fails the job with a clear error" python3 -c '
import json,sys; d=json.load(open(sys.argv[1])); sys.exit(0 if d["state"]=="failed" and "reference" in d["error"]["message"] else 1)' "$TMP/st"

summary quality
