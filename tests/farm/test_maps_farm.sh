#!/usr/bin/env bash
# test_maps_farm.sh — the farm traces once (issue 20): a node gets the photon maps another node
# built instead of tracing them again. (1) Peers behind nginx: n1 and n2 behind a real nginx
# (deploy/nginx/gen-nginx-conf.sh --standalone), every node with one bearer token; n2 runs with
# --peers NGINX: a job traced on n1, then the same job on n2 is a hit "from peer" (nginx's
# /v1/maps/KEY tries the key's node, then the other), nothing traced on n2, pixels identical.
# n3 with --peers n1 directly: the same. (2) A lying peer (tests/farm/lying_peer.py): another
# key's valid maps, a flipped byte, lying counts and kd order with correct checksums, a file over
# --peer-max-mb: each is rejected (logged), the job traces, the pixels are right; the liar saw
# the node's bearer token. (3) A shared --cache-dir: n5 traces, n6 reads the file ("shared"),
# same pixels; two nodes writing one key at once leave one valid file and no temporary files.
# Run by `make test-farm`. Bounded waits; cleanup on exit.
set -u
cd "$(dirname "$0")/../.." || exit 2
ROOT=$PWD
TMP=$(mktemp -d "${TMPDIR:-/tmp}/photond-mapsfarm.XXXXXX")
. "$ROOT/tests/farm/lib.sh"
NGINX_PID="" LIAR_PID=""
trap '[ -n "$NGINX_PID" ] && kill "$NGINX_PID" 2>/dev/null; [ -n "$LIAR_PID" ] && kill "$LIAR_PID" 2>/dev/null; farm_cleanup; rm -rf "$TMP"' EXIT

NGINX=$(command -v nginx || echo /usr/sbin/nginx)
if [ ! -x "$NGINX" ]; then
    echo "test_maps_farm: nginx is not installed (make test-farm installs it)"
    echo "0 passed, 1 failed"
    exit 1
fi
echo "farm-secret" >"$TMP/token"
AUTH=(-H "Authorization: Bearer farm-secret")
T=(--token-file "$TMP/token" --cache-disk-mb 64)
NPORT=$(free_port)
NGX=http://127.0.0.1:$NPORT
node_url() { echo "http://127.0.0.1:${NODE_PORTS[$1 - 1]}"; }

# job JSON of one small photonmap render of cornell-specular (global + caustic maps), seed $1
job() { echo '{"scene_name":"cornell-specular","image":{"width":32,"height":32},"outputs":["exr"],"render":{"integrator":"photonmap","spp":1,"seed":'"$1"',"photons":{"global":5000,"caustic":2000},"final_gather":{"rays":4},"irradiance_cache":{"enabled":false}}}'; }
# run NODE SEED NAME: the job on node NODE (directly); status in $TMP/NAME.json, image $TMP/NAME.exr
run() {
    local base; base=$(node_url "$1")
    local code id # (not post(): two of these run at once below)
    code=$(curl -s -o "$TMP/$3.post" -w '%{http_code}' --max-time 20 -H 'Content-Type: application/json' \
        --data-binary "$(job "$2")" "${AUTH[@]}" "$base/v1/jobs")
    id=$(jget "$TMP/$3.post" 'd["id"]')
    [ "$code" = 202 ] || { echo "POST to n$1: $code $(cat "$TMP/$3.post")"; return 1; }
    local end=$((SECONDS + 120)) st=""
    while [ $SECONDS -lt $end ]; do
        curl -s -o "$TMP/$3.json" --max-time 15 "${AUTH[@]}" "$base/v1/jobs/$id?wait=5"
        st=$(jget "$TMP/$3.json" 'd["state"]')
        case $st in done | failed | cancelled) break ;; esac
        sleep 0.1
    done
    curl -s -o "$TMP/$3.exr" --max-time 20 "${AUTH[@]}" "$base/v1/jobs/$id/result.exr"
    [ "$st" = done ]
}
src() { jget "$TMP/$1.json" 'd["state"]+"/"+d["stats"]["photon_maps"]+"/"+d["stats"]["photon_cache"]'; }
traced_total() { curl -s --max-time 5 "$(node_url "$1")/metrics" | sed -n 's/^photond_photons_traced_total //p'; }
same() { same_exr "$1" "$2" "beauty"; }
wait_maps() { # wait_maps DIR: a .pmaps file appears (written after the job is reported done)
    local i
    for i in $(seq 1 100); do ls "$1"/*.pmaps >/dev/null 2>&1 && return 0; sleep 0.1; done
    return 1
}

# ---------------- bad options: exit 2, naming the option ----------------
for bad_peers in "ftp://x" "http://a,,http://b" "http://a," "http://a b"; do
    "$PHOTOND" --peers "$bad_peers" --port 0 --data-dir "$TMP/bad" 2>"$TMP/bad.err" </dev/null; rc=$?
    check "photond --peers '$bad_peers': exit 2 naming --peers ($rc)" sh -c "[ $rc = 2 ] && grep -q -- '--peers' '$TMP/bad.err'"
done
"$PHOTOND" --peer-max-mb 0 --port 0 --data-dir "$TMP/bad" 2>"$TMP/bad.err" </dev/null; rc=$?
check "photond --peer-max-mb 0: exit 2 ($rc)" [ $rc = 2 ]

# ---------------- (1) peers behind nginx ----------------
start_node 1 "${T[@]}" || { bad "n1 starts"; summary; exit 1; }
start_node 2 "${T[@]}" --peers "$NGX" || { bad "n2 starts"; summary; exit 1; }
start_node 3 "${T[@]}" --peers "$(node_url 1)/" || { bad "n3 starts"; summary; exit 1; }
mkdir -p "$TMP/nginx/tmp"
"$ROOT/deploy/nginx/gen-nginx-conf.sh" --listen "127.0.0.1:$NPORT" --standalone "$TMP/nginx" \
    "n1=127.0.0.1:${NODE_PORTS[0]}" "n2=127.0.0.1:${NODE_PORTS[1]}" >"$TMP/nginx/nginx.conf"
check "generated nginx.conf (with /v1/maps/) passes nginx -t" "$NGINX" -t -q -p "$TMP/nginx" -c "$TMP/nginx/nginx.conf" -e stderr
"$NGINX" -p "$TMP/nginx" -c "$TMP/nginx/nginx.conf" -e stderr 2>>"$TMP/nginx.log" &
NGINX_PID=$!
wait_http "$NGX/v1/health" 100 || { bad "nginx comes up"; cat "$TMP/nginx.log"; summary; exit 1; }

run 1 7 a
check "n1: the first job traces ($(src a))" [ "$(src a)" = done/traced/miss ]
check "n1: its maps land in its disk cache" wait_maps "$TMP/node1/photon-maps"
KF=$(basename "$(ls "$TMP"/node1/photon-maps/*.pmaps | head -1)" .pmaps)
code=$(curl -s -o /dev/null -w '%{http_code}' --max-time 10 "$NGX/v1/maps/$KF")
check "GET /v1/maps/KEY through nginx without the token: 401 ($code)" [ "$code" = 401 ]
code=$(curl -s -o "$TMP/via-nginx.pmaps" -w '%{http_code}' --max-time 10 "${AUTH[@]}" "$NGX/v1/maps/$KF")
check "GET /v1/maps/KEY through nginx with the token: n1's file, whichever node the key hashes to ($code)" \
    sh -c "[ '$code' = 200 ] && cmp -s '$TMP/via-nginx.pmaps' '$TMP/node1/photon-maps/$KF.pmaps'"
code=$(curl -s -o /dev/null -w '%{http_code}' --max-time 10 "${AUTH[@]}" "$NGX/v1/maps/$(printf '%064d' 0)")
check "a key no node has: 404 through nginx after trying both ($code)" [ "$code" = 404 ]

run 2 7 b
check "n2 (--peers nginx): the same job is a hit from a peer ($(src b))" [ "$(src b)" = done/peer/hit ]
check "n2's metrics: one map set fetched from a peer" sh -c "curl -s '$(node_url 2)/metrics' | grep -q '^photond_peer_maps_total{result=\"fetched\"} 1\$'"
check "n2: nothing traced (photond_photons_traced_total $(traced_total 2))" [ "$(traced_total 2)" = 0 ]
check "n2: the decision names the builder and the peer" grep -q "built by job n1-.*from peer $NGX" "$TMP/b.json"
check "n2: pixels identical to n1's" same "$TMP/a.exr" "$TMP/b.exr"
check "n2: keeps the fetched file in its own disk cache" wait_maps "$TMP/node2/photon-maps"
check "n2: the file is n1's, byte for byte" cmp -s "$TMP/node1/photon-maps/$KF.pmaps" "$TMP/node2/photon-maps/$KF.pmaps"
run 3 7 c
check "n3 (--peers n1 directly): a hit from a peer ($(src c))" [ "$(src c)" = done/peer/hit ]
check "n3: nothing traced" [ "$(traced_total 3)" = 0 ]
check "n3: pixels identical to n1's" same "$TMP/a.exr" "$TMP/c.exr"
run 2 8 d
check "n2, a key no node has: traced ($(src d))" [ "$(src d)" = done/traced/miss ]

# a node whose token the others do not accept: its request is refused (401), it traces
echo "other-secret" >"$TMP/token2"
start_node 7 --token-file "$TMP/token2" --cache-disk-mb 64 --peers "$(node_url 1)"
AUTH=(-H "Authorization: Bearer other-secret")
run 7 7 g
AUTH=(-H "Authorization: Bearer farm-secret")
check "a node with another token: n1 refuses it (HTTP 401 in its log), it traces ($(src g))" \
    sh -c "[ '$(src g)' = done/traced/miss ] && grep -q 'peer .*HTTP 401' '$TMP/node7.log'"

# ---------------- (2) a lying peer ----------------
M=$TMP/lies
mkdir -p "$M"
cp "$TMP/node1/photon-maps/$KF.pmaps" "$M/valid.pmaps"
python3 "$ROOT/tests/integration/lying_maps.py" "$M/valid.pmaps" "$M" >/dev/null
python3 -c 'import sys; b=bytearray(open(sys.argv[1],"rb").read()); b[len(b)//2]^=0x40; open(sys.argv[2],"wb").write(b)' "$M/valid.pmaps" "$M/flipped.pmaps"
head -c 2000 "$M/valid.pmaps" >"$M/truncated.pmaps"
KF8=$(basename "$(ls "$TMP"/node2/photon-maps/*.pmaps | grep -v "$KF" | head -1)" .pmaps)
cp "$TMP/node2/photon-maps/$KF8.pmaps" "$M/other-key.pmaps"      # valid, but seed 8's maps
head -c 1500000 /dev/urandom >"$M/huge.pmaps"                      # over --peer-max-mb 1
LIES=(other-key flipped truncated counts-larger-than-file kd-order-not-tree nan-radius huge)
LPORT=$(free_port)
python3 "$ROOT/tests/farm/lying_peer.py" "$LPORT" "$TMP/liar.log" $(for l in "${LIES[@]}"; do echo "$M/$l.pmaps"; done) &
LIAR_PID=$!
wait_http "http://127.0.0.1:$LPORT/v1/health" 100 || bad "the lying peer comes up"
# no memory or disk cache on n4: every job asks the liar again
start_node 4 --token-file "$TMP/token" --cache-mb 0 --cache-disk-mb 0 --peers "http://127.0.0.1:$LPORT" --peer-max-mb 1
for l in "${LIES[@]}"; do
    run 4 7 "lie-$l"
    check "lying peer ($l): rejected, traced ($(src "lie-$l"))" [ "$(src "lie-$l")" = done/traced/miss ]
    check "lying peer ($l): the pixels are right (n1's)" same "$TMP/a.exr" "$TMP/lie-$l.exr"
done
check "lying peer: every answer was asked for" [ "$(grep -c '^/v1/maps/' "$TMP/liar.log")" -ge ${#LIES[@]} ]
check "the peer saw the node's bearer token" sh -c "grep '^/v1/maps/' '$TMP/liar.log' | cut -f2 | sort -u | grep -qx 'Bearer farm-secret'"
check "n4's log: another key rejected" grep -q "peer .* rejected.*key" "$TMP/node4.log"
check "n4's log: the checksum rejected" grep -q "peer .* rejected.*checksum" "$TMP/node4.log"
check "n4's log: lying counts rejected" grep -q "peer .* rejected.*truncated or lying" "$TMP/node4.log"
check "n4's log: a broken kd-tree order rejected" grep -q "peer .* rejected.*kd-tree order" "$TMP/node4.log"
check "n4's log: NaN radii rejected" grep -q "peer .* rejected.*radii" "$TMP/node4.log"
check "n4's log: the file over --peer-max-mb not taken" grep -q "larger than --peer-max-mb" "$TMP/node4.log"
rej=$(curl -s --max-time 5 "$(node_url 4)/metrics" | sed -n 's/^photond_peer_maps_total{result="rejected"} //p')
fai=$(curl -s --max-time 5 "$(node_url 4)/metrics" | sed -n 's/^photond_peer_maps_total{result="failed"} //p')
check "n4's metrics: $((${#LIES[@]} - 1)) rejected, 1 failed (the oversized one) ($rej, $fai)" [ "$rej" = $((${#LIES[@]} - 1)) -a "$fai" = 1 ]
rej=$(curl -s --max-time 5 "$(node_url 4)/metrics" | sed -n 's/^photond_peer_maps_total{result="rejected"} //p')
fai=$(curl -s --max-time 5 "$(node_url 4)/metrics" | sed -n 's/^photond_peer_maps_total{result="failed"} //p')
check "n4's metrics: $((${#LIES[@]} - 1)) rejected, 1 failed (the oversized one) ($rej, $fai)" [ "$rej" = $((${#LIES[@]} - 1)) -a "$fai" = 1 ]
kill "$LIAR_PID" 2>/dev/null
wait "$LIAR_PID" 2>/dev/null
LIAR_PID=""

# ---------------- (3) a shared --cache-dir ----------------
SH=$TMP/shared
start_node 5 --token-file "$TMP/token" --cache-dir "$SH" --cache-disk-mb 64
start_node 6 --token-file "$TMP/token" --cache-dir "$SH" --cache-disk-mb 64
run 5 7 e
check "n5 (--cache-dir): traces ($(src e))" [ "$(src e)" = done/traced/miss ]
check "n5: the file is in the shared directory" wait_maps "$SH"
KF5=$(basename "$(ls "$SH"/*.pmaps | head -1)" .pmaps)
check "n5: nothing under its own data dir" [ ! -e "$TMP/node5/photon-maps" ]
run 6 7 f
check "n6 (same --cache-dir): a hit from the shared directory ($(src f))" [ "$(src f)" = done/shared/hit ]
check "n6: nothing traced" [ "$(traced_total 6)" = 0 ]
check "n6: the decision names n5's job and the shared directory" grep -q "built by job n5-.*shared cache directory" "$TMP/f.json"
check "n6: pixels identical to n5's" same "$TMP/e.exr" "$TMP/f.exr"
check "n6: pixels identical to n1's (peers and shared directory agree)" same "$TMP/a.exr" "$TMP/f.exr"
# two writers, one key, at once
run 5 9 g5 &
p5=$!
run 6 9 g6
wait $p5
check "concurrent writers: both jobs done ($(src g5), $(src g6))" sh -c "case '$(src g5)' in done/*) ;; *) exit 1;; esac; case '$(src g6)' in done/*) ;; *) exit 1;; esac"
sleep 1
n=$(ls "$SH" | grep -c '\.pmaps$')
check "concurrent writers: two keys, two files ($n)" [ "$n" = 2 ]
check "concurrent writers: no temporary file left" sh -c "! ls '$SH' | grep -q tmp"
run 5 9 h
check "after the concurrent writes, seed 9 on n5: from memory or the shared file ($(src h))" sh -c "case '$(src h)' in done/memory/hit|done/shared/hit) ;; *) exit 1;; esac"
K9=$(ls "$SH"/*.pmaps | grep -v "/$KF5.pmaps" | head -1)
CLI=(--integrator photonmap --spp 1 --seed 9 --set image.width=32 --set image.height=32 --set render.photons.global=5000
    --set render.photons.caustic=2000 --set render.final_gather.rays=4 --set render.irradiance_cache.enabled=false --quiet)
check "the file both wrote is valid: photon render --maps accepts it" "$PHOTON" render scenes/cornell-specular.json \
    -o "$TMP/cli.exr" --maps "$K9" "${CLI[@]}"
check "... and renders the daemon's pixels" same "$TMP/g5.exr" "$TMP/cli.exr"
summary
