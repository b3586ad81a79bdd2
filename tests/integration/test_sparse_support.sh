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

. "$(dirname "$0")/photonmap_small.sh"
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

cli_rejects 'sparse_support="yes"' 'sparse_support=null' 'sparse_support=1' 'sparse_suport=true'

# ---- daemon ----
start_daemon || { bad "the daemon did not start"; summary; exit 1; }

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

post_rejects '"sparse_support":"yes"' '"sparse_support":1' '"sparse_support":null' '"sparse_suport":true'
stop_daemon

summary
