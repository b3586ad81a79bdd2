#!/usr/bin/env bash
# test_cli.sh — the `photon` CLI against a real daemon, and `photon diff` on synthetic images.
# Starts bin/photond on a free loopback port with a temporary data dir (and a second one with a
# bearer token), then drives it with photon submit/status/wait/fetch/cancel/list: job ids,
# progress lines, fetched results equal to a local render, --json passthrough, the display of
# server errors (a 400 names its field) and of connection failures (the message names the URL),
# local validation before anything is sent (exit 2), exit codes, tokens. `photon diff` is checked
# on synthetic EXRs written by a tiny C helper built here against build/libpmcore.a: identical
# images, a pair with known RMSE, relative MSE and PSNR, a size mismatch (exit 2), NaN pixels
# (reported; failing when a threshold is given). Every wait is bounded; the daemons are killed
# on exit. The last line is "N passed, M failed"; the exit status is non-zero on any failure.
. "$(dirname "$0")/lib.sh"
lib_init photon-cli-test python3 timeout
lib_need "$PHOTON" "$PHOTOND"
unset PHOTON_SERVER PHOTON_TOKEN_FILE

# Two daemons at once (the second with a token file), each with its own data dir: this one
# takes the data dir and leaves the pid in LASTPID.
start_daemon() { # start_daemon DATADIR [options...]: sets PORT, BASE, LASTPID
    local data=$1
    shift
    PORT=$(free_port)
    BASE="http://127.0.0.1:$PORT"
    "$PHOTOND" --listen 127.0.0.1 --port "$PORT" --threads 2 --data-dir "$data" --scenes "$ROOT/scenes" \
        --max-job-mb 512 "$@" 2>>"$TMP/daemon.log" &
    LASTPID=$!
    for _ in $(seq 1 100); do
        "$PHOTON" list --server "$BASE" --limit 1 >/dev/null 2>&1 && return 0
        curl -s -o /dev/null --max-time 1 "$BASE/v1/health" 2>/dev/null && return 0
        sleep 0.1
    done
    echo "daemon did not come up; log:"
    tail -20 "$TMP/daemon.log"
    return 1
}

echo "# photon CLI test (tmp $TMP)"

# ==== photon diff on synthetic images ====
cat >"$TMP/mkexr.c" <<'EOF'
/* mkexr: write small synthetic float EXRs for the photon diff tests.
 *   mkexr OUT.exr W H const V     every channel V
 *   mkexr OUT.exr W H checker V   V where x+y is odd, else 0
 *   mkexr OUT.exr W H nan V       every channel V, but pixel (0,0) is NaN */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "pm_film.h"
#include "pm_image_io.h"
int main(int argc, char **argv)
{
    if (argc != 6) return 2;
    int w = atoi(argv[2]), h = atoi(argv[3]);
    float v = strtof(argv[5], NULL);
    pm_film f;
    pm_error err = {0};
    if (pm_film_init(&f, w, h, 0, 0, w, h, NULL, 1, &err) != PM_OK) return 1;
    for (int y = 0; y < h; y++)
        for (int x = 0; x < w; x++)
            for (int c = 0; c < 3; c++) {
                float *p = &f.layers[0][3 * (y * w + x) + c];
                if (!strcmp(argv[4], "checker")) *p = (x + y) % 2 ? v : 0.0f;
                else *p = v;
                if (!strcmp(argv[4], "nan") && x == 0 && y == 0) *p = NAN;
            }
    if (pm_exr_write(argv[1], &f, 0, &err) != PM_OK) { fprintf(stderr, "%s\n", err.message); return 1; }
    pm_film_free(&f);
    return 0;
}
EOF
PKGS="OpenEXR OpenImageIO jansson libmicrohttpd assimp libcurl nettle"
MKEXR=$TMP/mkexr
if cc -std=c11 -D_GNU_SOURCE -O1 -Icore -Iproto $(pkg-config --cflags $PKGS 2>/dev/null) -o "$MKEXR" "$TMP/mkexr.c" \
    build/libpmcore.a $(pkg-config --libs $PKGS 2>/dev/null) -lembree3 -lOpenEXRCore -lstdc++ -lm -pthread \
    2>"$TMP/cc.err"; then
    ok "built the synthetic-EXR helper"
else
    bad "cannot build the synthetic-EXR helper: $(head -3 "$TMP/cc.err" | tr '\n' ' ')"
    MKEXR=false
fi
D=$TMP/d
mkdir -p "$D"
$MKEXR "$D/zero.exr" 4 4 const 0 && $MKEXR "$D/zero2.exr" 4 4 const 0 && $MKEXR "$D/check.exr" 4 4 checker 1 &&
    $MKEXR "$D/small.exr" 4 5 const 0 && $MKEXR "$D/nan.exr" 4 4 nan 0.5 && $MKEXR "$D/half.exr" 4 4 const 0.5 ||
    bad "writing the synthetic EXRs"

run 0 "diff: identical images pass" "$PHOTON" diff "$D/zero.exr" "$D/zero2.exr" --max-rmse 0 --max-relmse 0 --max-pixel-fail 0
check "diff: identical images have zero error" has "rmse 0  relmse 0  psnr inf dB  max 0 " "$TMP/out"
run 0 "diff --json on identical images" "$PHOTON" diff "$D/zero.exr" "$D/zero2.exr" --json
check "diff --json: rmse 0, pass true" python3 -c 'import json,sys; d=json.load(open(sys.argv[1])); sys.exit(not (d["rmse"]==0 and d["pass"] is True and d["nan_a"]==0))' "$TMP/out"

# checker(1) vs zero on 4x4: 8 of 16 pixels differ by 1 in every channel, so
# RMSE = sqrt(24/48) = 0.70710678, relative MSE = (24 x 1/(0 + 0.01))/48 = 50,
# PSNR = 20 log10(1/RMSE) = 3.0103 dB, max 1, half the pixels over the tolerance.
run 0 "diff: known difference without thresholds reports and passes" "$PHOTON" diff "$D/check.exr" "$D/zero.exr" --json
check "diff: known difference has the exact expected statistics" python3 -c '
import json, math, sys
d = json.load(open(sys.argv[1]))
want = {"rmse": math.sqrt(0.5), "rel_mse": 50.0, "psnr": 20 * math.log10(1 / math.sqrt(0.5)), "max_abs_err": 1.0,
        "frac_over_tolerance": 0.5}
bad = [k for k, v in want.items() if abs(d[k] - v) > 1e-7 * max(1, abs(v))]
print("mismatch:", bad, d) if bad else None
sys.exit(bool(bad) or d["width"] != 4 or d["height"] != 4)' "$TMP/out"
run 0 "diff: text summary of the known difference" "$PHOTON" diff "$D/check.exr" "$D/zero.exr"
check "diff: text summary shows rmse 0.707107 and 8 px over" has "rmse 0.707107 .* 8 px (50.0000%)" "$TMP/out"
run 3 "diff: --max-rmse 0.7 < 0.7071 fails with exit 3" "$PHOTON" diff "$D/check.exr" "$D/zero.exr" --max-rmse 0.7
check "diff: the failure says why" has "FAIL: RMSE above --max-rmse" "$TMP/out"
run 0 "diff: --max-rmse 0.71 passes" "$PHOTON" diff "$D/check.exr" "$D/zero.exr" --max-rmse 0.71
run 3 "diff: --max-relmse 49 fails" "$PHOTON" diff "$D/check.exr" "$D/zero.exr" --max-relmse 49
run 3 "diff: --max-pixel-fail 0.4 fails (half the pixels over)" "$PHOTON" diff "$D/check.exr" "$D/zero.exr" --max-pixel-fail 0.4
run 2 "diff: size mismatch is an error" "$PHOTON" diff "$D/zero.exr" "$D/small.exr" --max-rmse 1
check "diff: size mismatch names both sizes" has "image sizes differ: 4x4 (test) vs 4x5 (reference)" "$TMP/err"
run 2 "diff: size mismatch without thresholds is an error too" "$PHOTON" diff "$D/small.exr" "$D/zero.exr"
run 2 "diff: a missing file is an error" "$PHOTON" diff "$D/zero.exr" "$D/none.exr"
run 0 "diff: NaN in the test image without thresholds is reported" "$PHOTON" diff "$D/nan.exr" "$D/half.exr"
check "diff: the NaN pixel is reported" has "NON-FINITE pixels (NaN/Inf): 1 in the test image, 0 in the reference" "$TMP/out"
check "diff: the NaN pixel is left out of the sums (rmse 0 over 15 pixels)" has "rmse 0 .*15 of 16 pixels compared" <(tr '\n' ' ' <"$TMP/out")
run 3 "diff: NaN in the test image fails when a threshold is given" "$PHOTON" diff "$D/nan.exr" "$D/half.exr" --max-rmse 1
check "diff: the NaN failure says why" has "FAIL: the tested image has NaN/Inf pixels" "$TMP/out"
run 3 "diff: NaN in the reference fails when a threshold is given" "$PHOTON" diff "$D/half.exr" "$D/nan.exr" --max-rmse 1
run 3 "diff --json: NaN with a threshold" "$PHOTON" diff "$D/nan.exr" "$D/half.exr" --max-rmse 1 --json
check "diff --json: nan_a 1 and pass false" python3 -c 'import json,sys; d=json.load(open(sys.argv[1])); sys.exit(not (d["nan_a"]==1 and d["pass"] is False))' "$TMP/out"
run 0 "diff --diff-png writes an error map" "$PHOTON" diff "$D/nan.exr" "$D/half.exr" --diff-png "$D/map.png"
check "diff: the error map is a PNG" is_png "$D/map.png"
run 2 "diff: a negative threshold is a usage error" "$PHOTON" diff "$D/zero.exr" "$D/zero2.exr" --max-rmse -1

# ==== the daemon commands ====
start_daemon "$TMP/data" || { echo "$PASS passed, $((FAIL + 1)) failed"; exit 1; }
PID=$LASTPID
S=(--server "$BASE")
SMALL=(--set image.width=32 --set image.height=32 --spp 4 --seed 7)
IDRE='^[A-Za-z0-9_-]\+$'

run 0 "submit --scene-name prints a job id" "$PHOTON" submit --scene-name cornell-empty "${SMALL[@]}" "${S[@]}"
ID1=$(head -1 "$TMP/out")
check "submit: the output is one job id ($ID1)" [ "$(wc -l <"$TMP/out")" = 1 -a -n "$(echo "$ID1" | grep "$IDRE")" ]
run 0 "wait ID follows the job to the end" "$PHOTON" wait "$ID1" --timeout 60 "${S[@]}"
check "wait: prints the final state" has "^$ID1 done$" "$TMP/out"
check "wait: plain progress lines when stderr is not a terminal" has "^progress: $ID1 .*%" "$TMP/err"
run 0 "status ID" "$PHOTON" status "$ID1" "${S[@]}"
check "status: state, scene and image shown" grep -qzE "state +done.*scene +cornell-empty.*image +32x32" "$TMP/out"
run 0 "status --json prints the server's JSON" "$PHOTON" status "$ID1" --json "${S[@]}"
check "status --json: the job document" [ "$(jget "$TMP/out" 'd["id"]')" = "$ID1" -a "$(jget "$TMP/out" 'd["state"]')" = done ]
run 0 "fetch ID -o OUT.exr" "$PHOTON" fetch "$ID1" -o "$TMP/f1.exr" "${S[@]}"
check "fetch: the EXR result" is_exr "$TMP/f1.exr"
run 0 "fetch ID -o OUT.png" "$PHOTON" fetch "$ID1" -o "$TMP/f1.png" "${S[@]}"
check "fetch: the PNG result" is_png "$TMP/f1.png"
if "$PHOTON" render "$ROOT/scenes/cornell-empty.json" -o "$TMP/local1.exr" "${SMALL[@]}" --quiet >/dev/null 2>&1; then
    run 0 "fetched EXR == local photon render (diff --max-rmse 0)" "$PHOTON" diff "$TMP/f1.exr" "$TMP/local1.exr" --max-rmse 0
else
    bad "local render for the comparison failed"
fi

# a scene file with --set overrides, --wait, -o and --png, with the server from $PHOTON_SERVER
export PHOTON_SERVER=$BASE
run 0 "submit SCENE.json --set ... --wait -o --png (server from \$PHOTON_SERVER)" "$PHOTON" submit \
    "$ROOT/scenes/cornell-diffuse.json" "${SMALL[@]}" --set 'materials.white.albedo=[0.5,0.5,0.5]' --wait \
    -o "$TMP/s2.exr" --png "$TMP/s2.png"
ID2=$(head -1 "$TMP/out")
check "submit --wait: the id on stdout, the results written" eval '[ -n "$(echo "$ID2" | grep "$IDRE")" ] && is_exr "$TMP/s2.exr" && is_png "$TMP/s2.png"'
check "submit --wait: progress lines with phase and percent" has "^progress: $ID2 [a-z]* [0-9.]*%" "$TMP/err"
"$PHOTON" render "$ROOT/scenes/cornell-diffuse.json" -o "$TMP/local2.exr" "${SMALL[@]}" \
    --set 'materials.white.albedo=[0.5,0.5,0.5]' --quiet >/dev/null 2>&1
run 0 "the --set override reached the daemon (result == local render with the same --set)" \
    "$PHOTON" diff "$TMP/s2.exr" "$TMP/local2.exr" --max-rmse 0
unset PHOTON_SERVER

run 0 "submit --scene-name with render.* and image.* overrides" "$PHOTON" submit --scene-name cornell-diffuse \
    --set image.width=24 --set image.height=16 --set render.integrator=direct --set render.spp=2 --json "${S[@]}"
ID3=$(jget "$TMP/out" 'd["id"]')
check "submit --json: the server's 202 document" [ -n "$ID3" -a -n "$(jget "$TMP/out" 'd["progress"]["phase"]')" ]
check "the overrides became the job's image and render objects (24x16, direct)" \
    [ "$(jget "$TMP/out" 'd["image"]["width"]')x$(jget "$TMP/out" 'd["image"]["height"]')/$(jget "$TMP/out" 'd["integrator"]')" = 24x16/direct ]
run 0 "wait --json prints the final job document" "$PHOTON" wait "$ID3" --timeout 60 --json "${S[@]}"
check "wait --json: state done" [ "$(jget "$TMP/out" 'd["state"]')" = done ]

# progress bar on a terminal (script(1) gives the command a pty)
if command -v script >/dev/null; then
    "$PHOTON" submit --scene-name cornell-empty "${SMALL[@]}" "${S[@]}" >"$TMP/id4" 2>/dev/null
    ID4=$(head -1 "$TMP/id4")
    timeout 60 script -qec "$PHOTON wait $ID4 --timeout 50 --server $BASE" /dev/null >"$TMP/tty.out" 2>&1
    check "wait on a terminal draws a bar with phase and percent" grep -qaE $'\r''[a-z]+ +\[[#.]{30}\] +[0-9.]+%' "$TMP/tty.out"
fi

# list
run 0 "list" "$PHOTON" list "${S[@]}"
check "list: shows the jobs" eval 'has "$ID1" "$TMP/out" && has "$ID2" "$TMP/out" && has "cornell-empty" "$TMP/out"'
run 0 "list --json --state done --limit 2" "$PHOTON" list --json --state done --limit 2 "${S[@]}"
check "list --json: at most 2 jobs, all done, total counted" python3 -c '
import json, sys; d = json.load(open(sys.argv[1]))
sys.exit(not (len(d["jobs"]) == 2 and all(j["state"] == "done" for j in d["jobs"]) and d["total"] >= 4))' "$TMP/out"
run 2 "list --state with a bad value is a usage error" "$PHOTON" list --state 'x&y' "${S[@]}"

# cancel a long job; fetching it before it is done is a 409
run 0 "submit a long job" "$PHOTON" submit --scene-name cornell-specular --spp 4096 --set render.tile_size=8 "${S[@]}"
LID=$(head -1 "$TMP/out")
run 1 "fetch before the job is done: 409 (exit 1)" "$PHOTON" fetch "$LID" -o "$TMP/early.exr" "${S[@]}"
check "fetch 409: the message names the status and leaves no file" eval 'has "409 not_ready" "$TMP/err" && [ ! -e "$TMP/early.exr" ] &&
    [ -z "$(ls "$TMP" | grep early.exr.part)" ]'
run 0 "cancel ID" "$PHOTON" cancel "$LID" "${S[@]}"
check "cancel: says so" has "^$LID cancel" "$TMP/out"
run 1 "wait on the cancelled job exits 1" "$PHOTON" wait "$LID" --timeout 20 "${S[@]}"
check "wait: says the job was cancelled" has "cancelled" "$TMP/err"
run 0 "status of the cancelled job" "$PHOTON" status "$LID" "${S[@]}"
check "status: state cancelled" has "^state *cancelled" "$TMP/out"
run 1 "cancel of a done job: 409 (exit 1)" "$PHOTON" cancel "$ID1" "${S[@]}"
check "cancel 409: the server's code and message are shown" has "409 conflict" "$TMP/err"
run 1 "wait --timeout gives up on a job that does not end in time" "$PHOTON" submit --scene-name cornell-specular \
    --spp 4096 --wait --timeout 1 "${S[@]}"
TID=$(head -1 "$TMP/out")
check "wait --timeout: says the job keeps running" has "is still [a-z]* after 1 s (--timeout); it keeps running" "$TMP/err"
"$PHOTON" cancel "$TID" "${S[@]}" >/dev/null 2>&1

# errors from the server: shown with their field and message
run 2 "submit of an unknown scene name: 400 (exit 2)" "$PHOTON" submit --scene-name no-such-scene "${S[@]}"
check "400: status, code, field and message shown" has "400 invalid: scene_name: no bundled scene named \"no-such-scene\"" "$TMP/err"
run 2 "a job over the daemon's --max-job-mb, which the client cannot check: exit 2" "$PHOTON" submit \
    "$ROOT/scenes/cornell-empty.json" --set image.width=8000 --set image.height=8000 "${S[@]}"
check "413 from the daemon shown with its message" has "413 too_large" "$TMP/err"
run 2 "status of an unknown job: 404 (exit 2)" "$PHOTON" status nope-123 "${S[@]}"
check "404: code and message" has "404 not_found" "$TMP/err"
run 2 "a job id with a slash is refused locally" "$PHOTON" status "a/b" "${S[@]}"

# invalid input exits 2 before contacting the server (the server here does not exist)
DEAD=$(free_port)
run 2 "submit: invalid --set is caught locally" "$PHOTON" submit "$ROOT/scenes/cornell-empty.json" --set render.spp=0 \
    --server "http://127.0.0.1:$DEAD"
check "local validation: names the field, never tried to connect" eval 'has "render.spp" "$TMP/err" && ! has "cannot reach" "$TMP/err"'
run 2 "submit --scene-name: an unknown render key is caught locally" "$PHOTON" submit --scene-name cornell-empty \
    --set render.bogus=1 --server "http://127.0.0.1:$DEAD"
check "local validation of render overrides names render.bogus" eval 'has "render.bogus" "$TMP/err" && ! has "cannot reach" "$TMP/err"'
run 2 "submit --scene-name: a scene key cannot be overridden" "$PHOTON" submit --scene-name cornell-empty \
    --set 'materials.white.albedo=[0.5,0.5,0.5]' --server "http://127.0.0.1:$DEAD"
check "the message says only render.* and image.* can be" has "only render.\* and image.\*" "$TMP/err"
run 2 "submit: an invalid image size is caught locally" "$PHOTON" submit "$ROOT/scenes/cornell-empty.json" \
    --set image.width=0 --server "http://127.0.0.1:$DEAD"
check "the message names image.width" has "image.width" "$TMP/err"
printf '{"camera": ' >"$TMP/broken.json"
run 2 "submit: a malformed scene file is caught locally" "$PHOTON" submit "$TMP/broken.json" --server "http://127.0.0.1:$DEAD"
check "the message names the file and line" has "broken.json: line 1" "$TMP/err"
run 2 "submit: no scene is a usage error" "$PHOTON" submit "${S[@]}"
run 2 "fetch without -o is a usage error" "$PHOTON" fetch "$ID1" "${S[@]}"
run 2 "a --server without http:// is a usage error" "$PHOTON" list --server "127.0.0.1:$PORT"

# connection failures name the URL
run 1 "status against an unreachable server: exit 1" "$PHOTON" status "$ID1" --server "http://127.0.0.1:$DEAD"
check "connection failure names the URL tried" has "cannot reach photond at http://127.0.0.1:$DEAD/v1/jobs/$ID1" "$TMP/err"
PHOTON_SERVER="http://127.0.0.1:$DEAD" timeout 30 "$PHOTON" list >/dev/null 2>"$TMP/err"
check "\$PHOTON_SERVER is the default server" has "http://127.0.0.1:$DEAD" "$TMP/err"
run 1 "submit --wait against an unreachable server: exit 1" "$PHOTON" submit --scene-name cornell-empty --wait \
    --server "http://127.0.0.1:$DEAD/"
check "connection failure on submit names the URL" has "http://127.0.0.1:$DEAD/v1/jobs" "$TMP/err"

# ==== bearer token ====
echo "cli-s3cret" >"$TMP/token"
echo "wrong" >"$TMP/wrong"
start_daemon "$TMP/data-auth" --token-file "$TMP/token" || bad "start a daemon with --token-file"
PID2=$LASTPID
S2=(--server "$BASE")
run 2 "without a token: 401 (exit 2)" "$PHOTON" list "${S2[@]}"
check "401 shown with its code" has "401 unauthorized" "$TMP/err"
run 2 "a wrong token: 401" "$PHOTON" list "${S2[@]}" --token-file "$TMP/wrong"
run 0 "--token-file: submit accepted" "$PHOTON" submit --scene-name cornell-empty --set image.width=8 \
    --set image.height=8 --spp 1 --wait -o "$TMP/auth.exr" "${S2[@]}" --token-file "$TMP/token"
check "the authorised job's result was fetched" is_exr "$TMP/auth.exr"
PHOTON_TOKEN_FILE=$TMP/token timeout 30 "$PHOTON" list "${S2[@]}" >"$TMP/out" 2>"$TMP/err"
check "\$PHOTON_TOKEN_FILE is the default token file" [ $? = 0 ]
run 2 "an unreadable token file is a usage error" "$PHOTON" list "${S2[@]}" --token-file "$TMP/none"

kill -TERM "$PID" "$PID2" 2>/dev/null
wait "$PID" "$PID2" 2>/dev/null
PID="" PID2=""
summary
