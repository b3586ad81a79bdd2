#!/usr/bin/env bash
# test_sparse_support.sh — photons.sparse_support through the real interfaces (the unit test
# tests/unit/test_sparse_records.c holds the records it changes against mathematics: πL under a
# uniform sky). CLI (`photon render`) and daemon (POST /v1/jobs, status, result.exr), on
# cornell-specular at 24x24, 1 spp, a few thousand photons, fixed radii, no irradiance cache (each
# render well under a second): the setting is accepted and said in the decisions (the precomputed
# irradiance decision names it; the EXR's photond:decisions too); with precomputed irradiance
# (photons.irradiance_stride, default 4) it shapes the maps, so it changes the photon key
# (proto/hash.c; the daemon traces new maps instead of serving the default job's from its cache,
# and a map file built without it is refused); without records (stride 0) it does nothing and the
# key stays the default's; wrong types, null and a misspelt key are refused with exit 2 / HTTP 400
# naming the field. Last line "N passed, M failed".
. "$(dirname "$0")/lib.sh"
lib_init photond-sparse curl python3 timeout
lib_need "$PHOTON" "$PHOTOND"

SCENE=$ROOT/scenes/cornell-specular.json
CLIOPT=(--integrator photonmap --spp 1 --seed 7 --threads 2 --set image.width=24 --set image.height=24
        --set render.photons.global=3000 --set render.photons.caustic=2000 --set render.photons.max_emitted=100000
        --set render.final_gather.rays=4 --set render.irradiance_cache.enabled=false
        --set render.photons.max_radius=40 --set render.photons.caustic_max_radius=40)
# cli NAME EXTRA...: photon render into $TMP/NAME.exr, summary in $TMP/NAME.out; status in RC
cli() {
    local n=$1
    shift
    timeout 120 "$PHOTON" render "$SCENE" -o "$TMP/$n.exr" "${CLIOPT[@]}" "$@" >"$TMP/$n.out" 2>"$TMP/$n.err"
    RC=$?
}
# key NAME: the photon key in $TMP/NAME.exr's metadata (read once: python starts slowly)
key() { [ -e "$TMP/$1.key" ] || exr_meta "$TMP/$1.exr" photond:photon_key >"$TMP/$1.key"; cat "$TMP/$1.key"; }
decided() { grep -q "^decision: .*$2" "$TMP/$1.out"; }
in_exr() { exr_meta "$TMP/$1.exr" photond:decisions | grep -- "$2" >/dev/null; }
# rejected GOT WANT FIELD FILE: the status is WANT and FILE names FIELD (else FILE's start is shown)
rejected() { [ "$1" = "$2" ] && grep -qF -- "$3" "$4" || { echo "     $(head -c 200 "$4")"; return 1; }; }
SAID="sparse ones over the surface found around them: photons.sparse_support"

echo "# photons.sparse_support test (tmp $TMP)"

# ---- CLI ----
cli def
check "CLI default: exit 0 ($RC)" [ $RC = 0 ]
check "CLI default: precomputed irradiance, sparse_support not said" \
    eval 'decided def "final gathering reads precomputed irradiance" && ! grep -q "photons.sparse_support" "$TMP/def.out"'
cli on --set render.photons.sparse_support=true
check "CLI sparse_support=true: exit 0 ($RC)" [ $RC = 0 ]
check "CLI sparse_support=true: said in the decisions" decided on "precomputed irradiance .*$SAID"
check "CLI sparse_support=true: said in the EXR's photond:decisions" in_exr on "$SAID"
check "CLI sparse_support=true: another photon key" [ -n "$(key on)" -a -n "$(key def)" -a "$(key on)" != "$(key def)" ]
cli off --set render.photons.sparse_support=false
check "CLI sparse_support=false: the default's photon key" [ $RC = 0 -a -n "$(key off)" -a "$(key off)" = "$(key def)" ]
cli s0 --set render.photons.irradiance_stride=0
cli s0on --set render.photons.irradiance_stride=0 --set render.photons.sparse_support=true
check "CLI without records (stride 0): sparse_support keeps the key, says nothing" \
    eval '[ $RC = 0 -a -n "$(key s0on)" -a "$(key s0on)" = "$(key s0)" ] && ! grep -q "photons.sparse_support" "$TMP/s0on.out"'

# a map file built without it is refused with it (the key differs)
timeout 120 "$PHOTON" photons "$SCENE" -o "$TMP/def.pmaps" "${CLIOPT[@]}" --quiet
check "photon photons (default) writes a map file" [ -s "$TMP/def.pmaps" ]
cli m1 --maps "$TMP/def.pmaps" --quiet --set render.photons.sparse_support=true
check "render --maps built without sparse_support, with it: exit 2 ($RC), naming the photon key" \
    eval '[ $RC = 2 ] && grep -q "photon key" "$TMP/m1.err"'

for bad in 'sparse_support="yes"' 'sparse_support=null' 'sparse_support=1' 'sparse_suport=true'; do
    f=render.photons.${bad%%=*}
    cli bad --set "render.photons.$bad"
    check "CLI render.photons.$bad: exit 2 ($RC), the message names $f" rejected "$RC" 2 "$f" "$TMP/bad.err"
done

# ---- daemon ----
start_daemon || { bad "the daemon did not start"; summary; exit 1; }
# job NAME PHOTONS_JSON_EXTRA: submit, wait, the status in $TMP/NAME.json, the result in $TMP/NAME.exr
job() {
    local n=$1 extra=$2
    post_job '{"scene_name":"cornell-specular","image":{"width":24,"height":24},"outputs":["exr"],"render":{"integrator":"photonmap","spp":1,"seed":7,"photons":{"global":3000,"caustic":2000,"max_emitted":100000,"max_radius":40,"caustic_max_radius":40'"$extra"'},"final_gather":{"rays":4},"irradiance_cache":{"enabled":false}}}'
    [ "$CODE" = 201 ] || [ "$CODE" = 202 ] || [ "$CODE" = 200 ] || { echo "     POST: $CODE $(head -c 200 "$TMP/body")"; return 1; }
    wait_for "$ID" 120 done failed cancelled >/dev/null
    cp "$TMP/w.json" "$TMP/$n.json"
    curl -s -o "$TMP/$n.exr" --max-time 20 "$BASE/v1/jobs/$ID/result.exr"
}
src() { [ -e "$TMP/$1.src" ] || jget "$TMP/$1.json" 'd["state"]+"/"+d["stats"]["photon_maps"]+"/"+d["stats"]["photon_cache"]' >"$TMP/$1.src"; cat "$TMP/$1.src"; }
said() { jget "$TMP/$1.json" '"\n".join(d["stats"]["skipped"])' | grep -- "$2" >/dev/null; }

job ja ''
check "daemon default: done, maps traced ($(src ja))" [ "$(src ja)" = done/traced/miss ]
job jb ',"sparse_support":true'
check "daemon sparse_support=true: done, maps traced anew, not from the cache ($(src jb))" [ "$(src jb)" = done/traced/miss ]
check "daemon sparse_support=true: said in the status's decisions" said jb "$SAID"
check "daemon sparse_support=true: said in result.exr's photond:decisions" in_exr jb "$SAID"
check "daemon sparse_support=true: another photon key, the CLI's" [ -n "$(key jb)" -a "$(key jb)" != "$(key ja)" -a "$(key jb)" = "$(key on)" ]
job jc ',"sparse_support":true'
check "daemon sparse_support=true again: from the cache ($(src jc))" [ "$(src jc)" = done/memory/hit ]
job jd ',"sparse_support":false'
check "daemon sparse_support=false: the default's maps, from the cache ($(src jd))" [ "$(src jd)" = done/memory/hit ]

for bad in '"sparse_support":"yes"' '"sparse_support":1' '"sparse_support":null' '"sparse_suport":true'; do
    f=${bad%%:*}
    f=render.photons.${f//\"/}
    post_job '{"scene_name":"cornell-specular","image":{"width":24,"height":24},"render":{"integrator":"photonmap","photons":{'"$bad"'}}}'
    check "POST photons {$bad}: 400 ($CODE), the answer names $f" rejected "$CODE" 400 "$f" "$TMP/body"
done
stop_daemon

summary
