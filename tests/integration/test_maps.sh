#!/usr/bin/env bash
# test_maps.sh — photon maps that outlive the process (issue 20): the daemon's disk cache
# (DATA_DIR/photon-maps/KEY.pmaps) and the CLI's map files. Starts bin/photond on a free loopback
# port with a temporary data dir: a photonmap job traces (photon_maps "traced") and leaves a
# .pmaps file; after a restart the same job is a hit from disk ("disk", nothing emitted anew) with
# pixels identical to the traced job's; a corrupted and a truncated file are logged, removed and
# rebuilt; --cache-disk-mb evicts the least recently used file. CLI: `photon photons` + `render
# --maps` gives the same pixels as tracing; a key mismatch (other seed) and a corrupt file exit 2;
# the daemon's file loads in the CLI (one key for both). Last line "N passed, M failed".
. "$(dirname "$0")/lib.sh"
lib_init photond-maps curl python3
lib_need "$PHOTOND" "$PHOTON"
# job SEED: cornell-specular (global and caustic maps), small and cheap
job() { echo '{"scene_name":"cornell-specular","image":{"width":48,"height":48},"outputs":["exr"],"render":{"integrator":"photonmap","spp":1,"seed":'"$1"',"photons":{"global":20000,"caustic":10000},"final_gather":{"rays":4}}}'; }
# run_job SEED NAME: submit, wait, keep the status in $TMP/NAME.json and the image in $TMP/NAME.exr
run_job() {
    req POST /v1/jobs -H 'Content-Type: application/json' --data-binary "$(job "$1")"
    local id; id=$(jget "$TMP/body" 'd["id"]')
    local deadline=$((SECONDS + 120)) st=""
    while [ $SECONDS -lt $deadline ]; do
        curl -s -o "$TMP/$2.json" --max-time 5 "$BASE/v1/jobs/$id?wait=2"
        st=$(jget "$TMP/$2.json" 'd["state"]')
        case $st in done|failed|cancelled) break ;; esac
    done
    curl -s -o "$TMP/$2.exr" --max-time 20 "$BASE/v1/jobs/$id/result.exr"
}
src() { jget "$TMP/$1.json" 'd["state"]+"/"+d["stats"]["photon_maps"]+"/"+d["stats"]["photon_cache"]'; }
wait_file() { for _ in $(seq 1 100); do [ -n "$(ls "$DATA"/photon-maps/*.pmaps 2>/dev/null)" ] && return 0; sleep 0.1; done; return 1; }
same_pixels() { "$PHOTON" diff "$1" "$2" --max-rmse 0 --tolerance 0 --max-pixel-fail 0 >/dev/null 2>&1; }

echo "# photon map persistence test (tmp $TMP)"
start_daemon --cache-disk-mb 64 || { echo "0 passed, 1 failed"; exit 1; }
run_job 7 a
check "first job traces its maps ($(src a))" [ "$(src a)" = done/traced/miss ]
check "the traced maps land in DATA/photon-maps" wait_file
MAPFILE=$(ls "$DATA"/photon-maps/*.pmaps 2>/dev/null | head -1)
run_job 7 b
check "same job again: from memory ($(src b))" [ "$(src b)" = done/memory/hit ]
stop_daemon

start_daemon --cache-disk-mb 64
run_job 7 c
check "after a restart: from disk, without tracing ($(src c))" [ "$(src c)" = done/disk/hit ]
check "after a restart: the same photon counts" [ "$(jget "$TMP/c.json" 'd["stats"]["photons"]')" = "$(jget "$TMP/a.json" 'd["stats"]["photons"]')" ]
check "after a restart: no photons emitted (metrics)" sh -c "curl -s '$BASE/metrics' | grep -q '^photond_photons_traced_total 0'"
check "after a restart: pixels identical to the traced job's" same_pixels "$TMP/a.exr" "$TMP/c.exr"
check "the decision names the disk cache" grep -q "disk cache" "$TMP/c.json"
stop_daemon

# corrupt one byte in the middle of the records, then truncate: each time logged, removed, rebuilt
python3 -c 'import sys; p=sys.argv[1]; b=bytearray(open(p,"rb").read()); b[len(b)//2]^=0x40; open(p,"wb").write(b)' "$MAPFILE"
start_daemon --cache-disk-mb 64
run_job 7 d
check "corrupt file: traced again ($(src d))" [ "$(src d)" = done/traced/miss ]
check "corrupt file: the log says so" grep -q "rejected.*checksum" "$TMP/daemon.log"
check "corrupt file: rebuilt" wait_file
check "corrupt file: rebuilt maps give the same pixels" same_pixels "$TMP/a.exr" "$TMP/d.exr"
stop_daemon
truncate -s 1000 "$MAPFILE"
start_daemon --cache-disk-mb 64
run_job 7 e
check "truncated file: traced again ($(src e))" [ "$(src e)" = done/traced/miss ]
check "truncated file: the log says so" grep -q "rejected.*truncated or lying" "$TMP/daemon.log"
stop_daemon

# lying files (tests/integration/lying_maps.py: correct checksums, lying counts, kd order,
# radii...) planted under the job's key: rejected, logged, traced again; the memory cache is off
# (--cache-mb 0) so every job looks at the disk
if cp "$MAPFILE" "$TMP/valid.pmaps" && python3 "$ROOT/tests/integration/lying_maps.py" "$TMP/valid.pmaps" "$TMP" >"$TMP/rows"; then
    start_daemon --cache-disk-mb 64 --cache-mb 0
    while IFS=$'\t' read -r nm why; do
        [ -n "$why" ] || continue
        cp "$TMP/$nm.pmaps" "$MAPFILE"
        n0=$(grep -c "rejected" "$TMP/daemon.log")
        run_job 7 "lie_$nm"
        n1=$(grep -c "rejected" "$TMP/daemon.log")
        check "planted $nm: traced again ($(src "lie_$nm")), logged ($(grep "rejected" "$TMP/daemon.log" | tail -1 | sed 's|.*pmaps: ||' | cut -c1-70))" \
            [ "$(src "lie_$nm")" = done/traced/miss -a "$n1" -gt "$n0" ]
    done <"$TMP/rows"
    check "planted lies: the last rebuilt file gives the traced pixels" same_pixels "$TMP/a.exr" "$TMP/lie_other-record-layout.exr"
    stop_daemon
else
    bad "lying_maps.py failed"
fi

# the disk budget: 1 MB holds one of these files (~0.6 MB) but not two: the older goes
rm -rf "$DATA/photon-maps"
start_daemon --cache-disk-mb 1
run_job 7 f
wait_file
sleep 1.1 # distinct mtimes
run_job 8 g
for _ in $(seq 1 50); do grep -q "evicted" "$TMP/daemon.log" && break; sleep 0.1; done
check "disk budget: the least recently used file is evicted" grep -q "evicted" "$TMP/daemon.log"
check "disk budget: one file left" [ "$(ls "$DATA"/photon-maps/*.pmaps 2>/dev/null | wc -l)" = 1 ]
stop_daemon

# GET /v1/maps/KEY: the node's file for a key, authenticated like the rest of /v1
echo "maps-secret" >"$TMP/token"
start_daemon --cache-disk-mb 64 --token-file "$TMP/token"
KF=$(basename "$(ls "$DATA"/photon-maps/*.pmaps | head -1)" .pmaps)
req GET "/v1/maps/$KF"
check "GET /v1/maps/KEY without a token: 401 ($CODE)" [ "$CODE" = 401 ]
req GET "/v1/maps/$KF" -H "Authorization: Bearer maps-secret"
check "GET /v1/maps/KEY: 200 ($CODE)" [ "$CODE" = 200 ]
check "GET /v1/maps/KEY: the node's file, byte for byte" cmp -s "$TMP/body" "$DATA/photon-maps/$KF.pmaps"
cp "$TMP/body" "$TMP/fetched.pmaps"
req GET "/v1/maps/0000000000000000000000000000000000000000000000000000000000000000" -H "Authorization: Bearer maps-secret"
check "GET /v1/maps/ unknown key: 404 ($CODE)" [ "$CODE" = 404 ]
req GET "/v1/maps/..%2F..%2Fetc%2Fpasswd" -H "Authorization: Bearer maps-secret"
check "GET /v1/maps/ not a key: 404 ($CODE)" [ "$CODE" = 404 ]
stop_daemon

# ---- CLI ----
SCENE=$ROOT/scenes/cornell-specular.json
CLIOPT=(--integrator photonmap --spp 1 --seed 7 --set image.width=48 --set image.height=48 --set render.photons.global=20000
        --set render.photons.caustic=10000 --set render.final_gather.rays=4 --quiet)
"$PHOTON" photons "$SCENE" -o "$TMP/m.pmaps" "${CLIOPT[@]}"
check "photon photons writes a map file (exit $?)" [ -s "$TMP/m.pmaps" ]
"$PHOTON" render "$SCENE" -o "$TMP/cli_maps.exr" --maps "$TMP/m.pmaps" "${CLIOPT[@]}"; rc=$?
check "render --maps: exit 0 ($rc)" [ $rc = 0 ]
"$PHOTON" render "$SCENE" -o "$TMP/cli_traced.exr" "${CLIOPT[@]}"
check "render --maps: pixels identical to tracing" same_pixels "$TMP/cli_maps.exr" "$TMP/cli_traced.exr"
check "CLI with the daemon's traced maps = the daemon's image" same_pixels "$TMP/cli_traced.exr" "$TMP/a.exr"
"$PHOTON" render "$SCENE" -o "$TMP/x.exr" --maps "$TMP/m.pmaps" "${CLIOPT[@]}" --seed 8 2>"$TMP/err"; rc=$?
check "render --maps with another seed: exit 2 ($rc)" [ $rc = 2 ]
check "render --maps mismatch: the message names the key" grep -q "photon key" "$TMP/err"
"$PHOTON" render "$SCENE" -o "$TMP/x.exr" --maps "$TMP/m.pmaps" "${CLIOPT[@]}" --set render.photons.global=20001 2>/dev/null; rc=$?
check "render --maps with other photon counts: exit 2 ($rc)" [ $rc = 2 ]
head -c 5000 "$TMP/m.pmaps" >"$TMP/t.pmaps"
"$PHOTON" render "$SCENE" -o "$TMP/x.exr" --maps "$TMP/t.pmaps" "${CLIOPT[@]}" 2>"$TMP/err"; rc=$?
check "render --maps with a truncated file: exit 2 ($rc): $(head -c 160 "$TMP/err")" [ $rc = 2 ]
"$PHOTON" render "$SCENE" -o "$TMP/x.exr" --maps "$TMP/none.pmaps" "${CLIOPT[@]}" 2>/dev/null; rc=$?
check "render --maps with a missing file: exit 2 ($rc)" [ $rc = 2 ]
DKEY=$(basename "$(ls "$DATA"/photon-maps/*.pmaps | head -1)")
# f/g above ran seeds 7 and 8; the one left is seed 8's
"$PHOTON" render "$SCENE" -o "$TMP/dm.exr" --maps "$DATA/photon-maps/$DKEY" "${CLIOPT[@]}" --seed 8; rc=$?
check "the daemon's map file loads in the CLI (same key; exit $rc)" [ $rc = 0 ]
check "... and gives the daemon's pixels" same_pixels "$TMP/dm.exr" "$TMP/g.exr"
"$PHOTON" render "$SCENE" -o "$TMP/fm.exr" --maps "$TMP/fetched.pmaps" "${CLIOPT[@]}" --seed 8; rc=$?
check "maps fetched over GET /v1/maps/KEY render the node's pixels (exit $rc)" same_pixels "$TMP/fm.exr" "$TMP/g.exr"

summary
