#!/usr/bin/env bash
# maps_restart.sh — issue 20's numbers: for each bundled scene with `photonmap` defaults, the job
# time of a cold start (the job traces its photon maps) against the same job after a daemon
# restart with the persisted disk cache (maps read from DATA/photon-maps). Prints a markdown
# table: scene, cold total_s and photons_s, restarted total_s and photons_s, photon_maps source,
# map file size. Usage: maps_restart.sh [SCENE...] (default: every scenes/*.json).
set -u
cd "$(dirname "$0")/../.." || exit 2
ROOT=$PWD
TMP=$(mktemp -d "${TMPDIR:-/tmp}/photond-bench-maps.XXXXXX")
PID=""
trap '[ -n "$PID" ] && kill -9 $PID 2>/dev/null; rm -rf "$TMP"' EXIT
port() { python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1]); s.close()'; }
start() {
    PORT=$(port); BASE=http://127.0.0.1:$PORT
    "$ROOT/bin/photond" --listen 127.0.0.1 --port "$PORT" --threads "${THREADS:-2}" --data-dir "$TMP/data" \
        --scenes "$ROOT/scenes" 2>>"$TMP/log" & PID=$!
    for _ in $(seq 1 100); do curl -s -o /dev/null "$BASE/v1/health" && return; sleep 0.1; done
}
stop() { kill -TERM $PID; wait $PID 2>/dev/null; PID=""; }
run() { # run SCENE OUT.json
    local id
    id=$(curl -s -H 'Content-Type: application/json' --data-binary \
        '{"scene_name":"'"$1"'","outputs":["exr"],"render":{"integrator":"photonmap"}}' "$BASE/v1/jobs" |
        python3 -c 'import json,sys; print(json.load(sys.stdin)["id"])')
    for _ in $(seq 1 600); do
        curl -s -o "$2" "$BASE/v1/jobs/$id?wait=5"
        case $(python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["state"])' "$2") in
        done | failed | cancelled) return ;;
        esac
    done
}
f() { python3 -c 'import json,sys; d=json.load(open(sys.argv[1])); print(eval(sys.argv[2]))' "$1" "$2"; }
scenes=("$@")
[ ${#scenes[@]} = 0 ] && for s in scenes/*.json; do scenes+=("$(basename "$s" .json)"); done
echo "| scene | cold: job s (photons s) | after restart: job s (photons s) | maps from | map file |"
echo "| --- | --- | --- | --- | --- |"
for s in "${scenes[@]}"; do
    rm -rf "$TMP/data"
    start; run "$s" "$TMP/cold.json"; stop
    start; run "$s" "$TMP/warm.json"; stop
    sz=$(du -k "$TMP"/data/photon-maps/*.pmaps 2>/dev/null | awk '{s+=$1} END {printf "%.1f MB", s/1024}')
    echo "| $s | $(f "$TMP/cold.json" '"%.2f (%.2f)" % (d["stats"]["times"]["total_s"], d["stats"]["times"]["photons_s"])') |" \
         "$(f "$TMP/warm.json" '"%.2f (%.2f)" % (d["stats"]["times"]["total_s"], d["stats"]["times"]["photons_s"])') |" \
         "$(f "$TMP/cold.json" 'd["stats"]["photon_maps"]') → $(f "$TMP/warm.json" 'd["stats"]["photon_maps"]') | $sz |"
done
