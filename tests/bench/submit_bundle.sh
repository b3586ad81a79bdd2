#!/usr/bin/env bash
# submit_bundle.sh — issue 18's numbers: the time from `photon submit scene.json` to the job's
# first preview (the first 200 on GET /v1/jobs/ID/preview.png) for a scene with a ~100k-triangle
# OBJ, on a fresh local daemon: the first submission (the OBJ is uploaded once, PUT
# /v1/assets/sha256:HEX) against a re-submission (HEAD says stored: only the job JSON is sent),
# and, for comparison, the same scene as a multipart body with curl -F (every file every time).
# Bytes: what photon submit reports uploading plus the job JSON (--dry-run prints its size), and
# curl's size_upload for the multipart body. Prints a markdown table. The mesh is a grid of
# spheres made by python (deterministic). Usage: submit_bundle.sh [RUNS] (default 3; medians).
set -u
cd "$(dirname "$0")/../.." || exit 2
ROOT=$PWD
RUNS=${1:-3}
TMP=$(mktemp -d "${TMPDIR:-/tmp}/photond-bench-submit.XXXXXX")
PID=""
trap '[ -n "$PID" ] && kill -9 $PID 2>/dev/null; [ -n "${KEEP:-}" ] && cp "$TMP/log" "$KEEP"; rm -rf "$TMP"' EXIT
port() { python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1]); s.close()'; }
now() { date +%s.%N; }
start() {
    rm -rf "$TMP/data"
    PORT=$(port); BASE=http://127.0.0.1:$PORT
    "$ROOT/bin/photond" --listen 127.0.0.1 --port "$PORT" --threads "${THREADS:-2}" --data-dir "$TMP/data" \
        --scenes "$ROOT/scenes" 2>>"$TMP/log" & PID=$!
    for _ in $(seq 1 100); do curl -s -o /dev/null "$BASE/v1/health" && return; sleep 0.1; done
}
stop() { kill -TERM $PID; wait $PID 2>/dev/null; PID=""; }

# the scene: cornell-empty with a grid of 7x7 UV spheres (~102k triangles) in models/spheres.obj
mkdir -p "$TMP/sc/models"
python3 - "$ROOT/scenes/cornell-empty.json" "$TMP/sc" <<'PY'
import json, math, sys
s = json.load(open(sys.argv[1])); d = sys.argv[2]
nu, nv, g = 46, 23, 7  # 2*46*22 = 2024 triangles a sphere, 49 spheres
v, f = [], []
for gi in range(g):
    for gj in range(g):
        cx, cz, r, base = 60 + gi * 72, 60 + gj * 72, 30.0, len(v)
        for j in range(nv + 1):
            th = math.pi * j / nv
            for i in range(nu):
                ph = 2 * math.pi * i / nu
                v.append((cx + r * math.sin(th) * math.cos(ph), 120 + r * math.cos(th), cz + r * math.sin(th) * math.sin(ph)))
        for j in range(nv):
            for i in range(nu):
                a, b = base + j * nu + i, base + j * nu + (i + 1) % nu
                c, e = a + nu, b + nu
                if j > 0: f.append((a, b, e))
                if j < nv - 1: f.append((a, e, c))
with open(d + "/models/spheres.obj", "w") as o:
    o.write("# %d spheres, %d triangles\n" % (g * g, len(f)))
    for p in v: o.write("v %.4f %.4f %.4f\n" % p)
    for t in f: o.write("f %d %d %d\n" % (t[0] + 1, t[1] + 1, t[2] + 1))
s["shapes"].append({"type": "mesh", "file": "models/spheres.obj", "material": next(iter(s["materials"]))})
s["image"] = {"width": 128, "height": 128}
json.dump(s, open(d + "/scene.json", "w"))
print(len(f), file=open(d + "/ntris", "w"))
PY
NTRIS=$(cat "$TMP/sc/ntris")
OBJ_BYTES=$(stat -c %s "$TMP/sc/models/spheres.obj")
SUB=("$ROOT/bin/photon" submit "$TMP/sc/scene.json" --spp 64 --seed 1)

first_preview() { # first_preview ID: returns when preview.png answers 200 (or the job is done); no python
    # here: under load its start-up alone is a large part of a second
    for _ in $(seq 1 2000); do
        code=$(curl -s -o /dev/null -w '%{http_code}' "$BASE/v1/jobs/$1/preview.png")
        [ "$code" = 200 ] && return 0
        curl -s "$BASE/v1/jobs/$1" | grep -q '"state": "done"' && return 0
        sleep 0.02
    done
    return 1
}
# one_submit KIND: prints "submit_s preview_s bytes"
one_submit() {
    local t0 t1 t2 id bytes
    t0=$(now)
    if [ "$1" = multipart ]; then
        (cd "$TMP/sc" && curl -s -o "$TMP/mp.json" -w '%{size_upload}' "$BASE/v1/jobs" -F scene=@scene.json \
            -F 'job={"render":{"spp":64,"seed":1}}' -F models/spheres.obj=@models/spheres.obj) >"$TMP/mp.bytes"
        id=$(sed -n 's/^ *"id": "\([^"]*\)".*/\1/p' "$TMP/mp.json" | head -1) # no python in the timed part
        bytes=$(cut -d. -f1 "$TMP/mp.bytes")
    else
        id=$("${SUB[@]}" --server "$BASE" 2>"$TMP/sub.err" | head -1)
        up=$(grep -o 'uploaded [0-9]* ([0-9]* bytes)' "$TMP/sub.err" | sed 's/.*(\([0-9]*\) bytes)/\1/')
        bytes=$((up + JSON_BYTES))
    fi
    t1=$(now)
    first_preview "$id" || { echo "no preview for $id" >&2; }
    t2=$(now)
    # let the job finish so the next run starts on an idle daemon
    for _ in $(seq 1 120); do
        st=$(curl -s "$BASE/v1/jobs/$id?wait=5" | python3 -c 'import json,sys; print(json.load(sys.stdin)["state"])')
        case $st in done | failed | cancelled) break ;; esac
    done
    echo "$(echo "$t1 - $t0" | bc) $(echo "$t2 - $t0" | bc) $bytes"
}
median() { sort -n | awk '{a[NR]=$1} END {print a[int((NR + 1) / 2)]}'; }

LOAD0=$(cut -d' ' -f1-3 /proc/loadavg)
start
JSON_BYTES=$("${SUB[@]}" --server "$BASE" --dry-run | sed -n 's/^would send   POST .v1.jobs (\([0-9]*\) bytes of JSON)/\1/p')
stop
: >"$TMP/first"; : >"$TMP/again"; : >"$TMP/mp"
for _ in $(seq 1 "$RUNS"); do
    start
    one_submit submit >>"$TMP/first"
    one_submit submit >>"$TMP/again"
    one_submit multipart >>"$TMP/mp"
    stop
done
row() { # row LABEL FILE NOTE
    printf '| %s | %.2f s | %.2f s | %s | %s |\n' "$1" "$(cut -d' ' -f1 "$2" | median)" "$(cut -d' ' -f2 "$2" | median)" \
        "$(cut -d' ' -f3 "$2" | median)" "$3"
}
echo "scene: cornell-empty + models/spheres.obj ($NTRIS triangles, $OBJ_BYTES bytes), 128x128, spp 64, $RUNS runs (medians);"
echo "load average before/after: $LOAD0 / $(cut -d' ' -f1-3 /proc/loadavg), $(nproc) cores"
echo
echo "| run | submit returns | first preview | bytes sent | what is sent |"
echo "| --- | --- | --- | --- | --- |"
row "photon submit, first upload" "$TMP/first" "the OBJ (PUT once) + the job JSON ($JSON_BYTES B)"
row "photon submit, re-submission" "$TMP/again" "the job JSON only (HEAD: stored)"
row "curl -F multipart, every time" "$TMP/mp" "scene + OBJ as form parts"
