#!/usr/bin/env bash
# test_hostile.sh — hostile input against the real daemon (issue 9, docs/ROBUSTNESS.md): starts
# bin/photond on a free loopback port with a scenes dir that holds the bundled scenes plus scenes
# whose meshes lie about their sizes or try to leave the directory (../, absolute, a symlink
# out), then sends the table of tests/integration/hostile.py (malformed JSON, limits, framing,
# bad values; each with its expected status and message). Also checks that the daemon binds to
# loopback by default, that the bad scenes were left out at start-up with a reason, and that
# `photon render` refuses the escaping mesh paths, and that `photon render --maps` refuses
# lying photon-map files (tests/integration/lying_maps.py). The last line is "N passed, M failed".
. "$(dirname "$0")/lib.sh"
lib_init photond-hostile python3 curl
lib_need "$PHOTOND"

# ---- the scenes dir: bundled scenes + lying meshes + escaping mesh paths
S=$TMP/scenes
mkdir -p "$S" "$TMP/outside"
cp "$ROOT"/scenes/*.json "$S/"
printf 'v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n' >"$TMP/outside/secret.obj"
ln -s "$TMP/outside/secret.obj" "$S/link.obj"
python3 - "$S" <<'EOF'
import json, struct, sys
d = sys.argv[1]
base = json.load(open(d + "/cornell-empty.json"))
mat = next(iter(base["materials"]))
def scene(name, f):
    s = json.loads(json.dumps(base))
    s["shapes"].append({"type": "mesh", "file": f, "material": mat})
    json.dump(s, open("%s/%s.json" % (d, name), "w"))
# PLY whose header claims 2e9 vertices and faces, with 3 vertices of data
open(d + "/lie.ply", "wb").write(b"ply\nformat binary_little_endian 1.0\nelement vertex 2000000000\n"
    b"property float x\nproperty float y\nproperty float z\nelement face 2000000000\n"
    b"property list uchar int vertex_indices\nend_header\n" + struct.pack("<9f", 0, 0, 0, 1, 0, 0, 0, 1, 0))
# binary STL whose triangle count says 1e9, with one triangle of data
open(d + "/lie.stl", "wb").write(b"\0" * 80 + struct.pack("<I", 1000000000) + struct.pack("<12fH", *([0.0] * 12), 0))
# OBJ with a face naming vertices that do not exist
open(d + "/lie.obj", "w").write("v 0 0 0\nv 1 0 0\nf 1 2 3000000000\nf 1 2 -7\n")
scene("lie-ply", "lie.ply"); scene("lie-stl", "lie.stl"); scene("lie-obj", "lie.obj")
scene("escape-dotdot", "../outside/secret.obj"); scene("escape-abs", "/etc/passwd")
scene("escape-link", "link.obj")
EOF

PORT=$(free_port)
# No --listen: the default must be loopback.
"$PHOTOND" --port "$PORT" --threads 2 --data-dir "$TMP/data" --scenes "$S" --max-queue 8 --max-body-mb 1 \
    --max-job-mb 256 2>"$TMP/daemon.log" &
PID=$!
up=0
for _ in $(seq 1 200); do
    curl -s -o /dev/null --max-time 1 "http://127.0.0.1:$PORT/v1/health" && { up=1; break; }
    kill -0 "$PID" 2>/dev/null || break
    sleep 0.1
done
if [ $up != 1 ]; then
    echo "daemon did not come up (the lying meshes?); log:"
    tail -20 "$TMP/daemon.log"
    echo "$PASS passed, $((FAIL + 1)) failed"
    exit 1
fi
ok "daemon starts with lying and escaping meshes in its scenes dir"
check "binds to 127.0.0.1 by default" grep -q "listening on http://127.0.0.1:$PORT/" "$TMP/daemon.log"
if command -v ss >/dev/null; then
    check "no socket on a non-loopback address" sh -c "! ss -ltnp 2>/dev/null | grep ':$PORT ' | grep -qv '127.0.0.1:$PORT'"
fi
for nm in lie-ply lie-stl lie-obj escape-dotdot escape-abs escape-link; do
    line=$(grep "scenes: .*/$nm.json left out" "$TMP/daemon.log" | head -1)
    check "scene $nm left out at start-up: ${line#*left out: }" [ -n "$line" ]
done

# ---- the table
python3 "$ROOT/tests/integration/hostile.py" 127.0.0.1 "$PORT" "$S" --data "$TMP/data" ${HOSTILE_TABLE:+--table "$HOSTILE_TABLE"} \
    >"$TMP/hostile.out" 2>&1
rc=$?
cat "$TMP/hostile.out" | grep -v '^hostile: '
line=$(grep -E '^hostile: [0-9]+ passed' "$TMP/hostile.out" | tail -1)
p=$(echo "$line" | sed -n 's/.* \([0-9]*\) passed.*/\1/p'); f=$(echo "$line" | sed -n 's/.* \([0-9]*\) failed.*/\1/p')
PASS=$((PASS + ${p:-0})); FAIL=$((FAIL + ${f:-0}))
[ $rc != 0 ] && [ "${f:-0}" = 0 ] && bad "hostile.py exited $rc"
check "daemon process still alive after the table" kill -0 "$PID"

# ---- the CLI refuses the same mesh paths (exit 2, message names the field)
if [ -x "$PHOTON" ]; then
    for nm in escape-dotdot escape-abs escape-link; do
        out=$("$PHOTON" render "$S/$nm.json" -o "$TMP/x.exr" --quiet 2>&1); rc=$?
        check "photon render $nm: exit 2 ($rc: $(echo "$out" | head -1 | cut -c1-120))" [ $rc = 2 ]
    done
fi

# ---- lying photon-map files (issue 20, tests/integration/lying_maps.py): counts larger than the
# file, records not in kd-tree order, NaN radii... each with correct checksums: `photon render
# --maps` refuses them (exit 2, the message says what is wrong); a forged but well-formed file
# (every photon a copy of one) loads and renders without a crash
if [ -x "$PHOTON" ]; then
    MOPT=(--integrator photonmap --set image.width=16 --set image.height=16 --set render.photons.global=300
          --set render.photons.caustic=120 --set render.final_gather.rays=2 --spp 1 --quiet)
    mkdir -p "$TMP/maps"
    "$PHOTON" photons "$ROOT/scenes/cornell-specular.json" -o "$TMP/maps/valid.pmaps" "${MOPT[@]}"
    python3 "$ROOT/tests/integration/lying_maps.py" "$TMP/maps/valid.pmaps" "$TMP/maps" >"$TMP/maps/rows" ||
        bad "lying_maps.py failed"
    while IFS=$'\t' read -r nm why; do
        out=$("$PHOTON" render "$ROOT/scenes/cornell-specular.json" -o "$TMP/x.exr" --maps "$TMP/maps/$nm.pmaps" \
            "${MOPT[@]}" 2>&1); rc=$?
        if [ -n "$why" ]; then
            check "render --maps $nm: exit 2 ($rc: $(echo "$out" | head -1 | sed 's|.*pmaps: ||' | cut -c1-100))" \
                sh -c "[ $rc = 2 ] && echo \"\$1\" | grep -q \"\$2\"" _ "$out" "$why"
        else
            check "render --maps $nm: well-formed, renders without a crash ($rc)" [ $rc = 0 ]
        fi
    done <"$TMP/maps/rows"
fi

kill -TERM "$PID"
wait "$PID"
rc=$?
PID=""
check "SIGTERM exit status 0 ($rc)" [ $rc = 0 ]
summary
