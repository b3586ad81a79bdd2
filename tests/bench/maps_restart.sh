#!/usr/bin/env bash
# maps_restart.sh — issue 20's numbers: for each bundled scene with `photonmap` defaults, the job
# time of a cold start (the job traces its photon maps) against the same job after a daemon
# restart with the persisted disk cache (maps read from DATA/photon-maps). Each scene is run
# REPS times (default 3: a fresh data dir, a cold job, a restart, the same job again) and the
# medians are printed, with the 1-minute load average before the scene's first run and after
# its last (the machine is shared: read the load next to the times). Prints a markdown table:
# scene, median cold total_s (photons_s), median restarted total_s (photons_s), photon_maps
# sources, map file size, load. Usage: [REPS=3] [SPP=N] [THREADS=2] maps_restart.sh [SCENE...]
# (default: every scenes/*.json). SPP overrides the scenes' spp (the photon settings stay the
# defaults); unset, the scenes' own spp is used.
set -u
cd "$(dirname "$0")/../.." || exit 2
ROOT=$PWD
REPS=${REPS:-3}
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
render='"integrator":"photonmap"'
[ -n "${SPP:-}" ] && render="$render,\"spp\":$SPP"
run() { # run SCENE OUT.json
    local id
    id=$(curl -s -H 'Content-Type: application/json' --data-binary \
        '{"scene_name":"'"$1"'","outputs":["exr"],"render":{'"$render"'}}' "$BASE/v1/jobs" |
        python3 -c 'import json,sys; print(json.load(sys.stdin)["id"])')
    for _ in $(seq 1 600); do
        curl -s -o "$2" "$BASE/v1/jobs/$id?wait=5"
        case $(python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["state"])' "$2") in
        done | failed | cancelled) return ;;
        esac
    done
}
load() { cut -d' ' -f1 /proc/loadavg; }
# med KIND: "median total (median photons)" and the sources over $TMP/KIND.*.json
med() { python3 - "$TMP" "$1" <<'PY'
import glob, json, statistics, sys
ds = [json.load(open(f)) for f in sorted(glob.glob("%s/%s.*.json" % (sys.argv[1], sys.argv[2])))]
t = [d["stats"]["times"]["total_s"] for d in ds if d.get("state") == "done"]
p = [d["stats"]["times"]["photons_s"] for d in ds if d.get("state") == "done"]
src = sorted({d["stats"]["photon_maps"] for d in ds if d.get("state") == "done"})
print("%.2f (%.2f) |%s" % (statistics.median(t), statistics.median(p), "/".join(src)) if t else "failed |-")
PY
}
scenes=("$@")
[ ${#scenes[@]} = 0 ] && for s in scenes/*.json; do scenes+=("$(basename "$s" .json)"); done
echo "| scene | cold: median job s (photons s) | after restart: median job s (photons s) | maps from | map file | load before → after |"
echo "| --- | --- | --- | --- | --- | --- |"
for s in "${scenes[@]}"; do
    l0=$(load)
    rm -f "$TMP"/cold.*.json "$TMP"/warm.*.json
    for r in $(seq 1 "$REPS"); do
        rm -rf "$TMP/data"
        start; run "$s" "$TMP/cold.$r.json"; stop
        start; run "$s" "$TMP/warm.$r.json"; stop
    done
    sz=$(du -k "$TMP"/data/photon-maps/*.pmaps 2>/dev/null | awk '{s+=$1} END {printf "%.1f MB", s/1024}')
    c=$(med cold) w=$(med warm)
    echo "| $s | ${c%% |*} | ${w%% |*} | ${c##*|} → ${w##*|} | $sz | $l0 → $(load) |"
done
