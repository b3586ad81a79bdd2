#!/usr/bin/env bash
# test_nginx.sh — three photond nodes behind a real nginx (Debian's; deploy/nginx/
# gen-nginx-conf.sh --standalone, nginx in the foreground as a child with its own prefix, pid,
# logs and temp dirs under a temporary directory). Shows: cache affinity (`photon submit` sends
# X-Photon-Key; the second job on a scene lands on the same node and is a photon-map cache hit),
# plain curl without the key spread round-robin, status and results reachable through nginx (and
# equal to the node's own), unknown job ids answered by nginx; then the node that owns the scene
# is killed and the farm keeps serving: jobs on the other nodes stay reachable, new jobs (keyed
# or not) go elsewhere, health answers. Scene bundles: a tar and a multipart body through nginx
# render on whichever node took them (the files travel with the job); `photon submit` of a scene
# with a mesh and a texture puts its files on the node its key routes the job to (X-Photon-Key on
# the asset requests), re-submits with nothing uploaded and a cache hit, and the same files under
# other names route to the same node. Run by `make test-farm`. Bounded waits; cleanup on exit.
set -u
cd "$(dirname "$0")/../.." || exit 2
ROOT=$PWD
TMP=$(mktemp -d "${TMPDIR:-/tmp}/photond-nginx.XXXXXX")
. "$ROOT/tests/farm/lib.sh"
NGINX_PID=""
trap '[ -n "$NGINX_PID" ] && kill "$NGINX_PID" 2>/dev/null; farm_cleanup; rm -rf "$TMP"' EXIT

NGINX=$(command -v nginx || echo /usr/sbin/nginx)
if [ ! -x "$NGINX" ]; then
    echo "test_nginx: nginx is not installed (make test-farm installs it: PHOTON_EXTRA_PKGS=nginx deploy/install-deps.sh)"
    echo "0 passed, 1 failed"
    exit 1
fi

start_nodes 3 || { bad "three photond nodes start"; summary; exit 1; }
NPORT=$(free_port)
NGX=http://127.0.0.1:$NPORT
mkdir -p "$TMP/nginx/tmp"
# nginx started as root runs its worker as nobody, which writes request bodies over 16 KB (bundles,
# asset uploads) to tmp/body: it must be able to reach that directory below the 0700 mktemp dir
[ "$(id -u)" = 0 ] && chmod 0711 "$TMP"
"$ROOT/deploy/nginx/gen-nginx-conf.sh" --listen "127.0.0.1:$NPORT" --standalone "$TMP/nginx" \
    "n1=127.0.0.1:${NODE_PORTS[0]}" "n2=127.0.0.1:${NODE_PORTS[1]}" "n3=127.0.0.1:${NODE_PORTS[2]}" >"$TMP/nginx/nginx.conf"
check "generated nginx.conf passes nginx -t" "$NGINX" -t -q -p "$TMP/nginx" -c "$TMP/nginx/nginx.conf" -e stderr
"$NGINX" -p "$TMP/nginx" -c "$TMP/nginx/nginx.conf" -e stderr 2>>"$TMP/nginx.log" &
NGINX_PID=$!
if ! wait_http "$NGX/v1/health" 100; then
    bad "nginx comes up in front of the nodes"
    cat "$TMP/nginx.log"
    summary
    exit 1
fi
ok "nginx answers /v1/health"

node_of() { echo "${1%%-*}"; } # n2-20250131-... -> n2
idx_of() { echo $(($(node_of "$1" | tr -d n) - 1)); }
jobdoc() { curl -s -o "$TMP/doc.json" --max-time 10 "$NGX/v1/jobs/$1"; }

# ---- cache affinity: photon submit sends X-Photon-Key ----
SUB=(--server "$NGX" --scene-name cornell-diffuse --integrator photonmap --spp 1 --set image.width=32
    --set image.height=32 --set render.photons.global=5000 --set render.photons.caustic=1000
    --set render.irradiance_cache.enabled=false --quiet)
A=$("$PHOTON" submit "${SUB[@]}" --wait --timeout 120 | head -1)
B=$("$PHOTON" submit "${SUB[@]}" --wait --timeout 120 | head -1)
check "photon submit: two jobs on one scene land on the same node ($A, $B)" test -n "$A" -a "$(node_of "$A")" = "$(node_of "$B")"
jobdoc "$B"
check "the second job on the scene is a photon-map cache hit" test "$(jget "$TMP/doc.json" 'd["stats"]["photon_cache"]')" = hit
jobdoc "$A"
check "the first was a miss" test "$(jget "$TMP/doc.json" 'd["stats"]["photon_cache"]')" = miss
OWNER=$(idx_of "$A")

INL=(--server "$NGX" scenes/cornell-specular.json --integrator photonmap --spp 1 --set image.width=32
    --set image.height=32 --set render.photons.global=5000 --set render.photons.caustic=1000
    --set render.irradiance_cache.enabled=false --quiet)
C=$("$PHOTON" submit "${INL[@]}" --wait --timeout 120 | head -1)
D=$("$PHOTON" submit "${INL[@]}" --set camera.fov_y_deg=30 --wait --timeout 120 | head -1)
jobdoc "$D"
check "inline scene (key = pm_proto_photon_key): other camera, same node, cache hit ($C, $D)" \
    test -n "$C" -a "$(node_of "$C")" = "$(node_of "$D")" -a "$(jget "$TMP/doc.json" 'd["stats"]["photon_cache"]')" = hit

# ---- plain curl without the key: round-robin ----
PLAIN='{"scene_name": "cornell-empty", "image": {"width": 16, "height": 16}, "render": {"integrator": "direct", "spp": 1}}'
seen=""
RR_IDS=()
for i in 1 2 3 4 5 6; do
    post "$NGX" "$PLAIN"
    [ "$CODE" = 202 ] && RR_IDS+=("$ID") && seen="$seen $(node_of "$ID")"
done
distinct=$(printf '%s\n' $seen | sort -u | wc -l)
check "curl without X-Photon-Key is spread round-robin (6 jobs on $distinct nodes:$seen)" test "$distinct" -eq 3

# ---- status and results through nginx ----
wait_done "$NGX" "${RR_IDS[0]}" 60
check "status through nginx reaches the owner (state done)" test "$(jget "$TMP/job.json" 'd["id"]')" = "${RR_IDS[0]}"
curl -sf -o "$TMP/via-nginx.exr" "$NGX/v1/jobs/$A/result.exr"
curl -sf -o "$TMP/direct.exr" "http://127.0.0.1:${NODE_PORTS[$OWNER]}/v1/jobs/$A/result.exr"
check "result.exr through nginx is the owner's file" cmp -s "$TMP/via-nginx.exr" "$TMP/direct.exr"
code=$(curl -s -o /dev/null -w '%{http_code}' "$NGX/v1/jobs/$A/result.png")
check "result.png through nginx: 200" test "$code" = 200
"$PHOTON" fetch "$B" -o "$TMP/fetched.exr" --server "$NGX" && ok "photon fetch through nginx" || bad "photon fetch through nginx"
"$PHOTON" status "$C" --server "$NGX" >"$TMP/status.txt" && ok "photon status through nginx" || bad "photon status through nginx"
code=$(curl -s -o "$TMP/nf.json" -w '%{http_code}' "$NGX/v1/jobs/n9-20250101-000000-000-0000")
check "a job id of an unknown node: 404 JSON from nginx" test "$code" = 404 -a "$(jget "$TMP/nf.json" 'd["error"]["code"]')" = not_found
code=$(curl -s -o /dev/null -w '%{http_code}' "$NGX/v1/jobs/20250101-000000-000-0000")
check "a job id without a node prefix: 404" test "$code" = 404

# ---- scene bundles through the farm: the files travel with the job, or go where its key goes ----
# A bundle body (tar, multipart) carries its files: whichever node takes the POST has them.
BS=$TMP/bsc
mkdir -p "$BS/models"
cp "$ROOT/scenes/models/crate.obj" "$ROOT/scenes/models/crate.png" "$BS/models/"
python3 - "$ROOT/scenes/cornell-textured.json" "$BS" <<'PY'
import io, json, sys, tarfile
s = json.load(open(sys.argv[1])); d = sys.argv[2]
s["image"] = {"width": 16, "height": 16}
json.dump(s, open(d + "/scene.json", "w"))
buf = io.BytesIO()
with tarfile.open(fileobj=buf, mode="w") as tf:
    for n in ("scene.json", "models/crate.obj", "models/crate.png"):
        tf.add(d + "/" + n, arcname=n)
open(d + "/scene.tar", "wb").write(buf.getvalue())
PY
code=$(curl -s -o "$TMP/bt.json" -w '%{http_code}' --max-time 30 -H 'Content-Type: application/x-tar' \
    --data-binary "@$BS/scene.tar" "$NGX/v1/jobs")
BT=$(jget "$TMP/bt.json" 'd["id"]')
if [ "$code" = 202 ] && wait_done "$NGX" "$BT" 120; then
    curl -sf -o "$TMP/bt-nginx.exr" "$NGX/v1/jobs/$BT/result.exr"
    curl -sf -o "$TMP/bt-node.exr" "http://127.0.0.1:${NODE_PORTS[$(idx_of "$BT")]}/v1/jobs/$BT/result.exr"
    check "tar bundle through nginx: done on $(node_of "$BT"), its files in that node's job dir, result reachable" \
        test -f "$TMP/node$(($(idx_of "$BT") + 1))/jobs/$BT/bundle/models/crate.obj" -a -s "$TMP/bt-nginx.exr"
    check "tar bundle: result through nginx == the node's file" cmp -s "$TMP/bt-nginx.exr" "$TMP/bt-node.exr"
else
    bad "tar bundle through nginx: $code $(head -c 300 "$TMP/bt.json")"
fi
code=$(cd "$BS" && curl -s -o "$TMP/bm.json" -w '%{http_code}' --max-time 30 "$NGX/v1/jobs" -F scene=@scene.json \
    -F 'job={"render":{"spp":1}}' -F models/crate.obj=@models/crate.obj -F models/crate.png=@models/crate.png)
BM=$(jget "$TMP/bm.json" 'd["id"]')
if [ "$code" = 202 ] && wait_done "$NGX" "$BM" 120; then
    ok "multipart (curl -F) bundle through nginx: done on $(node_of "$BM")"
else
    bad "multipart bundle through nginx: $code $(head -c 300 "$TMP/bm.json")"
fi
# photon submit: X-Photon-Key on the asset HEADs/PUTs too, so the files land on the job's node.
BSUB=(--server "$NGX" "$BS/scene.json" --integrator photonmap --spp 1 --set render.photons.global=3000
    --set render.photons.caustic=1000 --set render.irradiance_cache.enabled=false --wait --timeout 120)
F1=$("$PHOTON" submit "${BSUB[@]}" 2>"$TMP/bsub1.err" | head -1)
F2=$("$PHOTON" submit "${BSUB[@]}" 2>"$TMP/bsub2.err" | head -1)
H_CRATE=$(sha256sum "$BS/models/crate.obj" | cut -d' ' -f1)
holders=""
for i in 1 2 3; do
    [ -f "$TMP/node$i/assets/$H_CRATE" ] && holders="$holders n$i"
done
check "photon submit through nginx: the uploaded files are on the node that ran the job ($F1 on$holders)" \
    test -n "$F1" -a "$holders" = " $(node_of "$F1")"
check "photon submit through nginx: the re-submission uploads nothing ($(grep -o 'uploaded [0-9]* ([0-9]* bytes)' "$TMP/bsub2.err"))" \
    grep -q "uploaded 0 (0 bytes)" "$TMP/bsub2.err"
jobdoc "$F2"
check "photon submit through nginx: re-submission on the same node, photon-map cache hit ($F2)" \
    test -n "$F2" -a "$(node_of "$F2")" = "$(node_of "$F1")" -a "$(jget "$TMP/doc.json" 'd["stats"]["photon_cache"]')" = hit
# the same files under other names: the same (content) key, so the same node and its stored files
mkdir -p "$BS/other/m"
cp "$BS/models/crate.obj" "$BS/other/m/box.obj"; cp "$BS/models/crate.png" "$BS/other/m/box.png"
sed 's#models/crate.obj#m/box.obj#g; s#models/crate.png#m/box.png#g' "$BS/scene.json" >"$BS/other/scene.json"
BSUB[2]=$BS/other/scene.json
F3=$("$PHOTON" submit "${BSUB[@]}" 2>"$TMP/bsub3.err" | head -1)
jobdoc "$F3"
check "the same files under other names: same node, nothing uploaded, cache hit ($F3)" \
    test -n "$F3" -a "$(node_of "$F3")" = "$(node_of "$F1")" -a "$(jget "$TMP/doc.json" 'd["stats"]["photon_cache"]')" = hit
grep -q "uploaded 0 (0 bytes)" "$TMP/bsub3.err" || bad "renamed files were uploaded again: $(cat "$TMP/bsub3.err")"

# ---- node failure: kill the node that owns the scene ----
stop_node $((OWNER + 1))
others=()
for id in "${RR_IDS[@]}"; do [ "$(idx_of "$id")" != "$OWNER" ] && others+=("$id"); done
allok=1
for id in "${others[@]}"; do
    code=$(curl -s -o /dev/null -w '%{http_code}' --max-time 10 "$NGX/v1/jobs/$id")
    [ "$code" = 200 ] || { allok=0; echo "GET $id: $code"; }
done
check "after killing n$((OWNER + 1)): jobs on the other nodes are reachable (${#others[@]} jobs)" test $allok -eq 1 -a ${#others[@]} -gt 0
E=$("$PHOTON" submit "${SUB[@]}" --wait --timeout 120 | head -1)
check "a keyed job on the dead node's scene goes to another node and finishes ($E)" \
    test -n "$E" -a "$(node_of "$E")" != "n$((OWNER + 1))"
allok=1
for i in 1 2 3 4; do
    post "$NGX" "$PLAIN"
    [ "$CODE" = 202 ] && [ "$(idx_of "$ID")" != "$OWNER" ] || { allok=0; echo "POST: $CODE $ID"; }
done
check "unkeyed POSTs skip the dead node (4 of 4 accepted elsewhere)" test $allok -eq 1
allok=1
for i in 1 2 3 4; do curl -sf -o /dev/null --max-time 5 "$NGX/v1/health" || allok=0; done
check "health through nginx keeps answering" test $allok -eq 1
code=$(curl -s -o /dev/null -w '%{http_code}' --max-time 10 "$NGX/v1/jobs/$A")
check "a job on the dead node: 502 until it comes back (documented)" test "$code" = 502

summary
