#!/usr/bin/env bash
# test_farm.sh — render-farm tiles without nginx or Slurm (fast enough for `make test`):
# `photon render --split I/N` bands merged by `photon merge` equal the whole render bit for bit;
# then 3 photond nodes on loopback ports (--node n1..n3): a frame rendered as 4 region jobs
# spread over the 3 nodes and merged equals the frame rendered whole by one node, for `path` and
# `photonmap` (irradiance cache on), and split jobs do too; merge's errors (gap, overlap,
# mismatched seed, integrator, display window) and the daemon's split validation. The nginx and
# Slurm parts are in `make test-farm` (tests/farm/). Bounded waits; nodes killed on exit.
set -u
cd "$(dirname "$0")/../.." || exit 2
ROOT=$PWD
TMP=$(mktemp -d "${TMPDIR:-/tmp}/photond-farm.XXXXXX")
. "$ROOT/tests/farm/lib.sh"
trap 'farm_cleanup; rm -rf "$TMP"' EXIT

for tool in curl python3; do
    command -v $tool >/dev/null || { echo "test_farm: $tool is required"; echo "0 passed, 1 failed"; exit 1; }
done
[ -x "$PHOTOND" ] && [ -x "$PHOTON" ] || { echo "test_farm: build bin/photon and bin/photond first"; echo "0 passed, 1 failed"; exit 1; }

W=48 H=40
SCENE=cornell-specular
SETS=(--set image.width=$W --set image.height=$H --set render.photons.global=10000 --set render.photons.caustic=3000
    --set render.tile_size=8 --spp 2 --seed 3 --threads 2 --quiet)

# ---- local: photon render --split I/N, photon merge ----
"$PHOTON" render "scenes/$SCENE.json" -o "$TMP/whole-local.exr" --integrator path "${SETS[@]}"
for i in 0 1 2; do "$PHOTON" render "scenes/$SCENE.json" -o "$TMP/band$i.exr" --integrator path --split $i/3 "${SETS[@]}"; done
"$PHOTON" merge -q -o "$TMP/merged-local.exr" "$TMP"/band{2,0,1}.exr
check "photon render --split i/3 (path) merged equals the whole render" same_exr "$TMP/merged-local.exr" "$TMP/whole-local.exr"
# progressive photonmap in a scene with a mirror and glass: the extra camera chains of its
# pixels that see them (core/integrators/eye_split.c) are chosen per pixel from its own passes
P=(--integrator photonmap --set render.photons.progressive=on)
"$PHOTON" render "scenes/$SCENE.json" -o "$TMP/whole-prog.exr" "${P[@]}" "${SETS[@]}"
for i in 0 1 2; do "$PHOTON" render "scenes/$SCENE.json" -o "$TMP/pband$i.exr" "${P[@]}" --split $i/3 "${SETS[@]}"; done
"$PHOTON" merge -q -o "$TMP/merged-prog.exr" "$TMP"/pband{1,2,0}.exr
check "photon render --split i/3 (progressive photonmap, eye chains) merged equals the whole render" \
    same_exr "$TMP/merged-prog.exr" "$TMP/whole-prog.exr"

expect_merge_error() { # DESC PATTERN TILES...: exit 2 with a message matching PATTERN
    local d=$1 pat=$2 rc
    shift 2
    "$PHOTON" merge -o "$TMP/bad.exr" "$@" >"$TMP/merge.out" 2>&1
    rc=$?
    if [ $rc -eq 2 ] && grep -q -- "$pat" "$TMP/merge.out" && [ ! -e "$TMP/bad.exr" ]; then ok "$d"
    else bad "$d (exit $rc: $(cat "$TMP/merge.out"))"; fi
}
expect_merge_error "merge: a missing band is a gap" "uncovered" "$TMP/band0.exr" "$TMP/band2.exr"
expect_merge_error "merge: a tile given twice overlaps" "overlap" "$TMP"/band{0,1,2}.exr "$TMP/band1.exr"
"$PHOTON" render "scenes/$SCENE.json" -o "$TMP/band1-seed.exr" --integrator path --split 1/3 "${SETS[@]}" --seed 4
expect_merge_error "merge: tiles of another seed" "seed" "$TMP/band0.exr" "$TMP/band1-seed.exr" "$TMP/band2.exr"
"$PHOTON" render "scenes/$SCENE.json" -o "$TMP/band1-direct.exr" --integrator direct --split 1/3 "${SETS[@]}"
expect_merge_error "merge: tiles of another integrator" "integrator" "$TMP/band0.exr" "$TMP/band1-direct.exr" "$TMP/band2.exr"
"$PHOTON" render "scenes/$SCENE.json" -o "$TMP/other-size.exr" --integrator path --split 1/3 "${SETS[@]}" --set image.width=50
expect_merge_error "merge: tiles of another display window" "display window" "$TMP/band0.exr" "$TMP/other-size.exr"
"$PHOTON" render "scenes/$SCENE.json" -o "$TMP/x.exr" --integrator path --split 4/4 "${SETS[@]}" 2>"$TMP/err"
check "render --split 4/4 is a usage error (exit 2)" test $? -eq 2
"$PHOTON" render "scenes/$SCENE.json" -o "$TMP/x.exr" --integrator path --split 0/41 "${SETS[@]}" 2>"$TMP/err"
check "render --split 0/41 on 40 rows: exit 2 naming render.split.count" grep -q "render.split.count" "$TMP/err"

# ---- three nodes: region jobs spread over them, merged, against a whole render on one node ----
if ! start_nodes 3; then
    bad "three photond nodes start"
    summary
    exit 1
fi
node_url() { echo "http://127.0.0.1:${NODE_PORTS[$1]}"; }
job_json() { # INTEGRATOR EXTRA_RENDER_JSON
    printf '{"scene_name": "%s", "image": {"width": %d, "height": %d}, "outputs": ["exr"], "render": {"integrator": "%s", "spp": 2, "seed": 3, "tile_size": 8, "photons": {"global": 10000, "caustic": 3000}, "irradiance_cache": {"rays": 128}%s}}' \
        "$SCENE" $W $H "$1" "$2"
}
# Four regions of uneven shapes that cover the 48x40 image once.
REGIONS=("0 0 29 17" "29 0 48 17" "0 17 11 40" "11 17 48 40")
for it in path photonmap; do
    post "$(node_url 0)" "$(job_json $it "")"
    WHOLE=$ID
    k=0 ids=() nodes=()
    for r in "${REGIONS[@]}"; do
        set -- $r
        n=$((k % 3))
        post "$(node_url $n)" "$(job_json $it ", \"region\": {\"x0\": $1, \"y0\": $2, \"x1\": $3, \"y1\": $4}")"
        [ "$CODE" = 202 ] || bad "$it region job $r accepted (got $CODE: $(cat "$TMP/post.json"))"
        ids[k]=$ID nodes[k]=$n
        k=$((k + 1))
    done
    check "$it: job ids carry their node (n1-..., n2-..., n3-...)" test "${ids[0]%%-*} ${ids[1]%%-*} ${ids[2]%%-*}" = "n1 n2 n3"
    wait_done "$(node_url 0)" "$WHOLE" 120 && curl -sf -o "$TMP/whole-$it.exr" "$(node_url 0)/v1/jobs/$WHOLE/result.exr"
    tiles=()
    for k in 0 1 2 3; do
        wait_done "$(node_url ${nodes[k]})" "${ids[k]}" 120 &&
            curl -sf -o "$TMP/$it-tile$k.exr" "$(node_url ${nodes[k]})/v1/jobs/${ids[k]}/result.exr"
        tiles+=("$TMP/$it-tile$k.exr")
    done
    if "$PHOTON" merge -q -o "$TMP/merged-$it.exr" "${tiles[@]}"; then
        check "$it: 4 region jobs on 3 nodes, merged, equal the whole render on one node (every layer, bit for bit)" \
            same_exr "$TMP/merged-$it.exr" "$TMP/whole-$it.exr"
    else
        bad "$it: merge of the 4 region jobs"
    fi
done
check "photonmap: the irradiance cache was on (decision in the whole job)" grep -q "irradiance cache" "$TMP/job.json"

# The split form in a job's render overrides, two bands on two nodes.
post "$(node_url 1)" "$(job_json path ', "split": {"index": 0, "count": 2}')"
S0=$ID
post "$(node_url 2)" "$(job_json path ', "split": {"index": 1, "count": 2}')"
S1=$ID
wait_done "$(node_url 1)" "$S0" 60 && curl -sf -o "$TMP/s0.exr" "$(node_url 1)/v1/jobs/$S0/result.exr"
wait_done "$(node_url 2)" "$S1" 60 && curl -sf -o "$TMP/s1.exr" "$(node_url 2)/v1/jobs/$S1/result.exr"
if "$PHOTON" merge -q -o "$TMP/merged-split.exr" "$TMP/s1.exr" "$TMP/s0.exr"; then
    check "split jobs (render.split 0/2, 1/2) on two nodes merge to the whole render" same_exr "$TMP/merged-split.exr" "$TMP/whole-path.exr"
else
    bad "merge of the split jobs"
fi

post "$(node_url 0)" "$(job_json path ', "split": {"index": 2, "count": 2}')"
check "daemon: split index out of range is 400 naming render.split.index" \
    test "$CODE $(jget "$TMP/post.json" 'd["error"]["field"]')" = "400 render.split.index"
post "$(node_url 0)" "$(job_json path ', "split": {"index": 0, "count": 2}, "region": {"x0": 1}')"
check "daemon: region and split together is 400" test "$CODE" = 400
post "$(node_url 0)" "$(job_json path ', "split": {"index": 0, "count": 2, "size": 3}')"
check "daemon: an unknown split key is 400" test "$CODE" = 400

summary
