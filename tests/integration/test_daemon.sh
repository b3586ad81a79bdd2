#!/usr/bin/env bash
# test_daemon.sh — photond over real HTTP: starts bin/photond on a free loopback port with a
# temporary data dir and drives it with curl (python3 parses JSON). Covers submit/poll/fetch for
# every bundled scene, CLI equality, the photon-map cache (also: automatic photon counts at two image
# sizes are two misses, two cameras at one size a hit), cancel, long-poll, previews, error
# statuses (400/401/404/405/409/413/415/429), kill -9 recovery, SIGTERM shutdown and 50
# concurrent pollers. Every wait is bounded; the daemons are killed on exit. The last line is
# "N passed, M failed[, K skipped]"; the exit status is non-zero on any failure.
. "$(dirname "$0")/lib.sh"
lib_init photond-test curl python3
lib_need "$PHOTOND"
DAEMON_OPTS=(--max-queue 6 --max-body-mb 1 --max-job-mb 256)

echo "# photond integration test (tmp $TMP)"
start_daemon || { echo "0 passed, 1 failed"; exit 1; }

# ---- health, metrics, scenes ----
req GET /v1/health
check "health is 200 ok" [ "$CODE" = 200 -a "$(jget "$TMP/body" 'd["status"]')" = ok ]
req GET /metrics
check "metrics in Prometheus text" grep -q '^photond_queue_length ' "$TMP/body"
check "metrics has job gauges" grep -q '^photond_jobs{state="done"} ' "$TMP/body"
req GET /v1/scenes
SCENES=$(jget "$TMP/body" '" ".join(s["name"] for s in d["scenes"])')
check "scenes listed ($SCENES)" [ -n "$SCENES" ]
INTEGRATORS=$(curl -s --max-time 5 "$BASE/v1/health" | python3 -c 'import json,sys; print(" ".join(json.load(sys.stdin)["integrators"]))')

# ---- submit -> poll -> fetch for each bundled scene ----
HAVE_DIFF=0
if [ -x "$PHOTON" ] && ! "$PHOTON" diff 2>&1 | grep -q "unknown command"; then HAVE_DIFF=1; fi
FIRST_DONE=""
for s in $SCENES; do
    post_job "{\"scene_name\":\"$s\",\"image\":{\"width\":32,\"height\":32},\"render\":{\"spp\":4,\"seed\":7}}"
    if [ "$CODE" != 202 ] || [ -z "$ID" ]; then bad "$s: submit answered $CODE"; continue; fi
    loc=$(grep -i '^Location:' "$TMP/hdr" | tr -d '\r' | awk '{print $2}')
    check "$s: 202 with Location" [ "$loc" = "/v1/jobs/$ID" ]
    st=$(wait_for "$ID" 60 done failed cancelled)
    check "$s: job done ($st)" [ "$st" = done ]
    req GET "/v1/jobs/$ID/result.exr"
    check "$s: result.exr is an EXR" python3 -c 'import sys; sys.exit(open(sys.argv[1],"rb").read(4)!=b"\x76\x2f\x31\x01")' "$TMP/body"
    cp "$TMP/body" "$TMP/$s.daemon.exr"
    req GET "/v1/jobs/$ID/result.png"
    check "$s: result.png is a PNG" python3 -c 'import sys; sys.exit(open(sys.argv[1],"rb").read(8)!=b"\x89PNG\r\n\x1a\n")' "$TMP/body"
    [ -z "$FIRST_DONE" ] && FIRST_DONE=$ID
    if [ $HAVE_DIFF = 1 ]; then
        if "$PHOTON" render "$ROOT/scenes/$s.json" -o "$TMP/$s.cli.exr" --spp 4 --seed 7 \
            --set image.width=32 --set image.height=32 --quiet >/dev/null 2>&1; then
            check "$s: daemon EXR == CLI EXR (photon diff --max-rmse 0)" \
                "$PHOTON" diff "$TMP/$s.daemon.exr" "$TMP/$s.cli.exr" --max-rmse 0
        else
            bad "$s: local CLI render failed"
        fi
    else
        skip "$s: daemon EXR == CLI EXR (bin/photon diff does not exist yet)"
    fi
done

# ---- photon-map cache: hit on a camera change, miss on a light change ----
if echo " $INTEGRATORS " | grep -q " photonmap "; then
    python3 - "$ROOT/scenes/cornell-specular.json" "$TMP" <<'EOF'
import json, sys, copy
scene = json.load(open(sys.argv[1])); out = sys.argv[2]
scene["image"] = {"width": 24, "height": 24}
render = {"integrator": "photonmap", "spp": 1, "seed": 3,
          "photons": {"global": 4000, "caustic": 2000}, "final_gather": {"rays": 8}}
def job(s): return json.dumps({"scene": s, "render": render, "outputs": ["exr"]})
open(out + "/cache_a.json", "w").write(job(scene))
cam = copy.deepcopy(scene); cam["camera"]["position"][0] += 10
open(out + "/cache_cam.json", "w").write(job(cam))
light = copy.deepcopy(scene)
l = light["lights"][0]
for k in ("radiance", "intensity", "power"):
    if k in l:
        l[k] = [v * 0.5 for v in l[k]] if isinstance(l[k], list) else l[k] * 0.5
        break
else:
    l["radiance"] = [5, 5, 5]
open(out + "/cache_light.json", "w").write(job(light))
EOF
    for name in a cam light; do
        post_job "$(cat "$TMP/cache_$name.json")"
        if [ "$CODE" != 202 ]; then bad "cache $name: submit answered $CODE: $(head -c 300 "$TMP/body")"; continue; fi
        st=$(wait_for "$ID" 120 done failed cancelled)
        req GET "/v1/jobs/$ID"
        pc=$(jget "$TMP/body" 'd["stats"]["photon_cache"]')
        case $name in
        a) check "cache: first photonmap job is a miss ($st, $pc)" [ "$st" = done -a "$pc" = miss ] ;;
        cam) check "cache: camera change is a hit ($st, $pc)" [ "$st" = done -a "$pc" = hit ] ;;
        light) check "cache: light change is a miss ($st, $pc)" [ "$st" = done -a "$pc" = miss ] ;;
        esac
    done
    curl -s --max-time 5 "$BASE/metrics" >"$TMP/metrics"
    check "metrics count the cache hit" grep -q '^photond_photon_cache_hits_total [1-9]' "$TMP/metrics"
    check "metrics report cache bytes" grep -q '^photond_photon_cache_bytes [1-9]' "$TMP/metrics"
else
    skip "cache hit/miss (integrator photonmap is not registered)"
fi

# ---- photon-map cache with automatic photon counts: the image size is part of what the maps
# are (issue 15: a 512x512 job reused a 64x64 job's 50k-photon maps) ----
if echo " $INTEGRATORS " | grep -q " photonmap "; then
    # auto_job WIDTH DX: cornell-specular inline at WIDTH x WIDTH, camera moved by DX; automatic
    # photon counts, cheap gathering
    auto_job() {
        python3 - "$ROOT/scenes/cornell-specular.json" "$1" "$2" <<'EOF'
import json, sys
s = json.load(open(sys.argv[1])); w = int(sys.argv[2])
s["image"] = {"width": w, "height": w}
s["camera"]["position"][0] += float(sys.argv[3])
s.pop("render", None)
print(json.dumps({"scene": s, "outputs": ["exr"],
                  "render": {"integrator": "photonmap", "spp": 1, "seed": 5, "final_gather": {"rays": 4},
                             "irradiance_cache": {"enabled": False}}}))
EOF
    }
    AUTO_IDS=""
    for spec in "64 0" "200 0" "200 1"; do
        read -r AW AC <<<"$spec"
        body=$(auto_job "$AW" "$((AC * 20))")
        post_job "$body"
        if [ "$CODE" != 202 ]; then bad "auto cache $spec: submit answered $CODE: $(head -c 300 "$TMP/body")"; continue; fi
        AUTO_IDS="$AUTO_IDS $ID"
        st=$(wait_for "$ID" 240 done failed cancelled)
        req GET "/v1/jobs/$ID"
        cp "$TMP/body" "$TMP/auto_${AW}_$AC.json"
        pc=$(jget "$TMP/body" 'd["stats"]["photon_cache"]')
        g=$(jget "$TMP/body" 'd["stats"]["photons"]["global"]')
        case "$spec" in
        "64 0") check "auto counts: the 64x64 job is a miss with 50000 global photons ($st, $pc, $g)" \
                    [ "$st" = done -a "$pc" = miss -a "$g" = 50000 ] ;;
        "200 0") check "auto counts: the 200x200 job is a miss too, with its own 80000 photons ($st, $pc, $g)" \
                    [ "$st" = done -a "$pc" = miss -a "$g" = 80000 ] ;;
        "200 1") check "auto counts: another camera at 200x200 is a hit on the same maps ($st, $pc, $g)" \
                    [ "$st" = done -a "$pc" = hit -a "$g" = 80000 ] ;;
        esac
    done
    # The hit reports the maps' own facts once, naming the job that built them, and nothing
    # contradicts its own decisions (no "stopped at" against a larger target).
    B=$(echo $AUTO_IDS | awk '{print $2}')
    check "auto counts: the hit names the job that built the maps, once" \
        python3 -c 'import json,sys; d=json.load(open(sys.argv[1])); s=d["stats"]["skipped"]
r=[x for x in s if x.startswith("photon maps reused")]
sys.exit(not (len(r)==1 and ("job "+sys.argv[2]) in r[0] and "80000 global" in r[0]))' "$TMP/auto_200_1.json" "$B"
    check "auto counts: the hit's decisions do not contradict its maps" \
        python3 -c 'import json,sys; s=json.load(open(sys.argv[1]))["stats"]["skipped"]
sys.exit(not ("photons.global 80000 (auto: 2 per pixel)" in s and not any("stopped at" in x for x in s)))' "$TMP/auto_200_1.json"
    check "auto counts: the 200x200 miss decided 80000 (auto: 2 per pixel)" \
        python3 -c 'import json,sys; s=json.load(open(sys.argv[1]))["stats"]["skipped"]
sys.exit("photons.global 80000 (auto: 2 per pixel)" not in s)' "$TMP/auto_200_0.json"
fi

# ---- client errors ----
J='-H Content-Type:application/json'
req POST /v1/jobs $J --data-binary '{"scene_name":'
check "400 on malformed JSON" [ "$CODE" = 400 ]
req POST /v1/jobs $J --data-binary '{"scene_name":"cornell-empty","bogus":1}'
check "400 on an unknown key, field names it" [ "$CODE" = 400 -a "$(jget "$TMP/body" 'd["error"]["field"]')" = bogus ]
req POST /v1/jobs $J --data-binary '{"scene_name":"cornell-empty","render":{"spp":0}}'
check "400 on spp 0, field render.spp" [ "$CODE" = 400 -a "$(jget "$TMP/body" 'd["error"]["field"]')" = render.spp ]
req POST /v1/jobs $J --data-binary '{"scene_name":"no-such-scene"}'
check "400 on an unknown scene_name" [ "$CODE" = 400 -a "$(jget "$TMP/body" 'd["error"]["field"]')" = scene_name ]
req POST /v1/jobs $J --data-binary '{"scene_name":"cornell-empty","image":{"width":0,"height":8}}'
check "400 on a bad image override, field image.width" [ "$CODE" = 400 -a "$(jget "$TMP/body" 'd["error"]["field"]')" = image.width ]
python3 - "$ROOT/scenes/cornell-empty.json" >"$TMP/mesh.json" <<'EOF'
import json, sys
s = json.load(open(sys.argv[1])); m = next(iter(s["materials"]))
s["shapes"].append({"type": "mesh", "file": "bunny.obj", "material": m})
print(json.dumps({"scene": s}))
EOF
req POST /v1/jobs $J --data-binary @"$TMP/mesh.json"
f=$(jget "$TMP/body" 'd["error"]["field"]')
check "400 on a mesh in an inline scene (field $f)" [ "$CODE" = 400 -a "${f#scene.}" != "$f" ]
python3 -c 'import json,sys; s=json.load(open(sys.argv[1])); del s["camera"]; print(json.dumps({"scene": s}))' \
    "$ROOT/scenes/cornell-empty.json" >"$TMP/nocam.json"
req POST /v1/jobs $J --data-binary @"$TMP/nocam.json"
check "400 on an inline scene without camera, field scene.camera" [ "$CODE" = 400 -a "$(jget "$TMP/body" 'd["error"]["field"]')" = scene.camera ]
req POST /v1/jobs -H 'Content-Type: text/plain' --data-binary '{"scene_name":"cornell-empty"}'
check "415 on text/plain" [ "$CODE" = 415 ]
head -c 1100000 /dev/zero | tr '\0' ' ' >"$TMP/big.json"
req POST /v1/jobs $J --data-binary @"$TMP/big.json"
check "413 on a body over --max-body-mb (Content-Length)" [ "$CODE" = 413 ]
req POST /v1/jobs $J -H 'Transfer-Encoding: chunked' --data-binary @"$TMP/big.json"
check "413 on a chunked body over the limit" [ "$CODE" = 413 ]
req POST /v1/jobs $J --data-binary '{"scene_name":"cornell-empty","image":{"width":8000,"height":8000},"render":{"integrator":"path"}}'
check "413 when the memory estimate exceeds --max-job-mb" [ "$CODE" = 413 ] && grep -q "estimated memory" "$TMP/body"
req GET /v1/jobs/nope-123
check "404 on an unknown job (JSON body)" [ "$CODE" = 404 -a "$(jget "$TMP/body" 'd["error"]["code"]')" = not_found ]
req GET /v1/nothing
check "404 on an unknown path" [ "$CODE" = 404 ]
req PUT /v1/jobs
check "405 on PUT /v1/jobs with Allow" [ "$CODE" = 405 ] && grep -qi '^Allow:' "$TMP/hdr"
req POST /v1/health
check "405 on POST /v1/health" [ "$CODE" = 405 ]

# ---- a long render: preview, 409, long-poll, 50 pollers, 429, cancel ----
LONG='{"scene_name":"cornell-specular","render":{"spp":2048,"tile_size":8},"priority":5}'
post_job "$LONG"
LID=$ID
st=$(wait_for "$LID" 30 rendering done failed)
check "long job reaches rendering ($st)" [ "$st" = rendering ]
req GET "/v1/jobs/$LID/result.exr"
check "409 on result.exr while rendering" [ "$CODE" = 409 ]
sleep 1
req GET "/v1/jobs/$LID/preview.png"
check "preview.png while rendering is a PNG" [ "$CODE" = 200 ] && python3 -c 'import sys; sys.exit(open(sys.argv[1],"rb").read(4)!=b"\x89PNG")' "$TMP/body"

post_job '{"scene_name":"cornell-empty","image":{"width":16,"height":16},"render":{"spp":1}}'
QID=$ID
check "queued job behind the long one is queued" [ "$(state_of "$QID")" = queued ]
req GET "/v1/jobs/$QID/preview.png"
check "409 on preview.png of a queued job" [ "$CODE" = 409 ]
req GET "/v1/jobs/$QID/result.png"
check "409 on result.png of a queued job" [ "$CODE" = 409 ]

# long-poll returns early on a state change (the cancel)
t0=$(date +%s.%N)
curl -s -o "$TMP/lp.json" --max-time 40 "$BASE/v1/jobs/$QID?wait=30" &
LP=$!
sleep 1
req DELETE "/v1/jobs/$QID"
wait $LP
t1=$(date +%s.%N)
el=$(python3 -c "print(round($t1-$t0,2))")
check "long-poll returned on the state change after ${el}s with cancelled" \
    python3 -c "import json,sys; sys.exit(not ($el < 5 and json.load(open('$TMP/lp.json'))['state']=='cancelled'))"

# 50 concurrent pollers while the render runs
seq 1 50 | xargs -P 50 -I{} curl -s -o /dev/null -w '%{http_code} %{time_total}\n' --max-time 10 \
    "$BASE/v1/jobs/$LID" >"$TMP/pollers" 2>/dev/null
n200=$(grep -c '^200 ' "$TMP/pollers")
maxt=$(awk '{ if ($2 > m) m = $2 } END { print m + 0 }' "$TMP/pollers")
check "50 concurrent pollers all answered 200 ($n200/50, slowest ${maxt}s)" [ "$n200" = 50 ]

# 429 when the queue is full (max-queue 6; the long job is running, not queued)
codes=""
QIDS=""
for i in 1 2 3 4 5 6 7; do
    post_job '{"scene_name":"cornell-empty","image":{"width":16,"height":16},"render":{"spp":1}}'
    codes="$codes $CODE"
    [ "$CODE" = 202 ] && QIDS="$QIDS $ID"
done
check "queue fills: 6 x 202 then 429 ($codes)" [ "$codes" = " 202 202 202 202 202 202 429" ]
check "429 carries Retry-After" grep -qi '^Retry-After: [0-9]' "$TMP/hdr"
for q in $QIDS; do req DELETE "/v1/jobs/$q"; done
check "queued jobs cancel at once" [ "$(state_of "${QIDS##* }")" = cancelled ]
req GET "/v1/jobs?limit=3"
check "job list newest first" python3 -c "import json,sys; j=json.load(open('$TMP/body'))['jobs']; sys.exit(not (len(j)==3 and j[0]['id']>j[1]['id']>j[2]['id']))"

# cancel during rendering
req DELETE "/v1/jobs/$LID"
check "DELETE of a running job is accepted" [ "$CODE" = 202 ]
t0=$(date +%s.%N)
st=$(wait_for "$LID" 5 cancelled done failed)
el=$(python3 -c "print(round($(date +%s.%N)-$t0,2))")
check "running job cancelled within a second ($st after ${el}s)" \
    python3 -c "import sys; sys.exit(not ('$st' == 'cancelled' and $el < $([ -n "${PHOTON_SANITIZED:-}" ] && echo 4 || echo 1.5)))"  # sanitized builds are ~3x slower
req DELETE "/v1/jobs/$FIRST_DONE"
check "409 on DELETE of a done job" [ "$CODE" = 409 ]

# ---- kill -9 mid-render, then recovery ----
# sanitized builds (ASan ~3x, TSan ~10x slower) render fewer samples: the job must still be
# rendering when it is killed, and finish again within the wait below
KSPP=$([ -n "${PHOTON_SANITIZED:-}" ] && echo 64 || echo 512)
post_job '{"scene_name":"cornell-specular","image":{"width":64,"height":64},"render":{"spp":'$KSPP',"tile_size":8}}'
KID=$ID
st=$(wait_for "$KID" 30 rendering done)
check "job to be killed is rendering ($st)" [ "$st" = rendering ]
req GET "/v1/jobs/$FIRST_DONE"
cp "$TMP/body" "$TMP/before-crash.json"
kill -9 "$PID"
wait "$PID" 2>/dev/null
PID=""
start_daemon || { bad "restart after kill -9"; echo "$PASS passed, $FAIL failed, $SKIP skipped"; exit 1; }
st=$(state_of "$KID")
check "after kill -9 the running job is queued again ($st)" [ "$st" = queued -o "$st" = rendering -o "$st" = photons -o "$st" = done ]
st=$(wait_for "$KID" 120 done failed cancelled)
check "the recovered job finishes ($st)" [ "$st" = done ]
req GET "/v1/jobs/$FIRST_DONE/result.exr"
check "results of jobs finished before the crash are still served" [ "$CODE" = 200 ]
# the fields of server/status_doc.c's table (and the named ones beside it) come back as they were
req GET "/v1/jobs/$FIRST_DONE"
check "a finished job's status after the restart is what it was" python3 -c '
import json, sys
a, b = (json.load(open(f)) for f in sys.argv[1:3])
keys = ["state", "priority", "scene_name", "integrator", "image", "outputs", "error"]
sk = ["photons", "times", "nan_samples", "negative_samples", "samples", "passes", "spp", "mean_spp",
      "skipped", "photon_cache", "photon_maps"]
diff = [k for k in keys if a.get(k) != b.get(k)] + ["stats." + k for k in sk if a["stats"].get(k) != b["stats"].get(k)]
diff += ["progress." + k for k in ("tiles_done", "tiles_total", "photons_stored", "photons_target", "passes")
         if a["progress"].get(k) != b["progress"].get(k)]
print("differ:", diff) if diff else None
sys.exit(1 if diff else 0)' "$TMP/before-crash.json" "$TMP/body"
check "cancelled jobs stay cancelled after the restart" [ "$(state_of "$QID")" = cancelled ]

# ---- SIGTERM: cancel cleanly, persist, exit 0; the job runs again after a restart ----
post_job "$LONG"
TID=$ID
st=$(wait_for "$TID" 30 rendering done)
kill -TERM "$PID"
rc=124
for _ in $(seq 1 100); do
    if ! kill -0 "$PID" 2>/dev/null; then wait "$PID"; rc=$?; break; fi
    sleep 0.1
done
[ $rc = 124 ] && kill -9 "$PID" 2>/dev/null
PID=""
check "SIGTERM while rendering: exit status 0 within 10 s (rc $rc)" [ "$rc" = 0 ]
st=$(python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["state"])' "$DATA/jobs/$TID/status.json" 2>/dev/null)
check "the interrupted job is persisted as queued ($st)" [ "$st" = queued ]
start_daemon || { bad "restart after SIGTERM"; echo "$PASS passed, $FAIL failed, $SKIP skipped"; exit 1; }
st=$(wait_for "$TID" 15 rendering photons done)
check "after the restart the interrupted job runs again ($st)" [ "$st" = rendering -o "$st" = photons -o "$st" = done ]
req DELETE "/v1/jobs/$TID"
kill -TERM "$PID"
wait "$PID"
rc=$?
PID=""
check "SIGTERM exit status 0 (rc $rc)" [ "$rc" = 0 ]

# ---- bearer token ----
echo "s3cret-token" >"$TMP/token"
DATA=$TMP/data-auth
start_daemon --token-file "$TMP/token" --node n1 || { bad "start with --token-file"; }
req GET /v1/jobs
check "401 without a token" [ "$CODE" = 401 ]
req GET /v1/jobs -H 'Authorization: Bearer wrong'
check "401 with a wrong token" [ "$CODE" = 401 ]
req POST /v1/jobs $J --data-binary '{"scene_name":"cornell-empty"}'
check "401 on POST without a token" [ "$CODE" = 401 ]
req GET /v1/jobs -H 'Authorization: Bearer s3cret-token'
check "200 with the token" [ "$CODE" = 200 ]
req GET /v1/health
check "/v1/health stays open" [ "$CODE" = 200 ]
req GET /metrics
check "/metrics stays open" [ "$CODE" = 200 ]
post_job '{"scene_name":"cornell-empty","image":{"width":8,"height":8},"render":{"spp":1}}' \
    -H 'Authorization: Bearer s3cret-token'
check "node prefix in job ids ($ID)" [ "$CODE" = 202 -a "${ID#n1-}" != "$ID" ]
kill -TERM "$PID"
wait "$PID"
PID=""

summary
