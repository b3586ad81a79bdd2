#!/usr/bin/env bash
# test_aim.sh — photons.caustic_aim and photons.importon_aim through the real interfaces (the
# unit tests in tests/unit/test_photon_aim.c hold the aimed maps against mathematics), and the
# render's decisions in the EXR metadata. CLI (`photon render`, `photon photons`, --maps) and
# daemon (POST /v1/jobs, status, result.exr), on cornell-specular at 24x24, 1 spp, a few
# thousand photons, fixed radii, no irradiance cache (each render well under a second): each setting is accepted and said in the decisions (aimed / not aimed);
# it changes the photon key (EXR photond:photon_key), so a map file built with the other value
# is refused (exit 2 naming the key) and the daemon traces new maps instead of serving its
# cache (a repeat of the same job is a memory hit); importon_aim shapes the maps only with
# photons.importons (the key stays without them); wrong types, null and misspelt keys are
# refused with exit 2 / HTTP 400 naming the field. The EXR header's photond:decisions carries
# every decision, photonmap's near-gather-hit share (noted at the end of the render) too.
# Last line "N passed, M failed".
. "$(dirname "$0")/lib.sh"
lib_init photond-aim curl python3 timeout
lib_need "$PHOTON" "$PHOTOND"

. "$(dirname "$0")/photonmap_small.sh"

echo "# photons.caustic_aim / importon_aim test (tmp $TMP)"

# ---- CLI ----
cli def
check "CLI default: exit 0 ($RC)" [ $RC = 0 ]
check "CLI default: caustic photons aimed (decision)" decided def "caustic photons aimed at .* (photons.caustic_aim)"
check "CLI default: the EXR has a photon key" [ -n "$(key def)" ]
cli caoff --set render.photons.caustic_aim=false
check "CLI caustic_aim=false: exit 0 ($RC)" [ $RC = 0 ]
check "CLI caustic_aim=false: not aimed (decision)" decided caoff "caustic photons not aimed (photons.caustic_aim off)"
check "CLI caustic_aim=false: another photon key" [ -n "$(key caoff)" -a "$(key caoff)" != "$(key def)" ]
cli caon --set render.photons.caustic_aim=true
check "CLI caustic_aim=true: the default's photon key" [ -n "$(key caon)" -a "$(key caon)" = "$(key def)" ]

# the EXR header carries every decision the CLI printed, the near gather hits' share (made at
# the render's end, after the pixels) too
check "EXR metadata: the near-gather-hit decision" in_exr def "diffuse gather hits within .* passed by a bounce"
all_in_exr() {
    local d
    exr_meta "$TMP/def.exr" photond:decisions >"$TMP/def.meta" || return 1
    while IFS= read -r d; do grep -qF -- "${d#decision: }" "$TMP/def.meta" || { echo "     not in the EXR: $d"; return 1; }; done \
        < <(grep '^decision: ' "$TMP/def.out")
}
check "EXR metadata: every decision the CLI printed" all_in_exr

# map files: built with one value, refused with the other (the key differs), used with the same
timeout 120 "$PHOTON" photons "$SCENE" -o "$TMP/def.pmaps" "${CLIOPT[@]}" --quiet
check "photon photons (default aim) writes a map file" [ -s "$TMP/def.pmaps" ]
cli m1 --maps "$TMP/def.pmaps" --quiet
check "render --maps with the same caustic_aim: exit 0 ($RC)" [ $RC = 0 ]
cli m2 --maps "$TMP/def.pmaps" --quiet --set render.photons.caustic_aim=false
check "render --maps built aimed, caustic_aim=false: exit 2 ($RC)" [ $RC = 2 ]
check "... the message names the photon key" grep -q "photon key" "$TMP/m2.err"

# importon_aim: only with importons
cli imon --set render.photons.importons=2000
check "CLI importons: exit 0 ($RC)" [ $RC = 0 ]
check "CLI importons: global photons aimed at what is seen (decision)" decided imon "global photons aimed at what is seen.*(photons.importon_aim)"
cli imoff --set render.photons.importons=2000 --set render.photons.importon_aim=false
check "CLI importon_aim=false: exit 0 ($RC)" [ $RC = 0 ]
check "CLI importon_aim=false: not aimed (decision)" decided imoff "global photons not aimed at what is seen (photons.importon_aim off)"
check "CLI importon_aim=false: another photon key" [ -n "$(key imoff)" -a "$(key imoff)" != "$(key imon)" ]
cli noimoff --set render.photons.importon_aim=false
check "CLI importon_aim=false without importons: exit 0, the default's key ($RC)" [ $RC = 0 -a "$(key noimoff)" = "$(key def)" ]

# bad values: exit 2, the message names the field
cli_rejects 'caustic_aim="yes"' 'caustic_aim=null' 'importon_aim=0' 'caustic_aimed=false'

# ---- daemon ----
start_daemon || { bad "the daemon did not start"; summary; exit 1; }

job ja ''
check "daemon default: done, maps traced ($(src ja))" [ "$(src ja)" = done/traced/miss ]
check "daemon default: caustic photons aimed (skipped)" said ja "caustic photons aimed at .* (photons.caustic_aim)"
check "daemon result.exr: the near-gather-hit decision in the metadata" in_exr ja "diffuse gather hits within .* passed by a bounce"
job jb ',"caustic_aim":false'
check "daemon caustic_aim=false: done, maps traced anew, not from the cache ($(src jb))" [ "$(src jb)" = done/traced/miss ]
check "daemon caustic_aim=false: not aimed (skipped)" said jb "caustic photons not aimed (photons.caustic_aim off)"
check "daemon caustic_aim=false: another photon key" [ -n "$(key jb)" -a "$(key jb)" != "$(key ja)" ]
check "daemon and CLI agree on the key (caustic_aim=false)" [ "$(key jb)" = "$(key caoff)" ]
job jc ',"caustic_aim":false'
check "daemon caustic_aim=false again: from the cache ($(src jc))" [ "$(src jc)" = done/memory/hit ]
job jd ',"importons":2000'
check "daemon importons: done, traced ($(src jd))" [ "$(src jd)" = done/traced/miss ]
check "daemon importons: global photons aimed at what is seen (skipped)" said jd "global photons aimed at what is seen"
job je ',"importons":2000,"importon_aim":false'
check "daemon importon_aim=false: done, maps traced anew ($(src je))" [ "$(src je)" = done/traced/miss ]
check "daemon importon_aim=false: not aimed (skipped)" said je "photons.importon_aim off"
check "daemon importon_aim=false: another photon key" [ -n "$(key je)" -a "$(key je)" != "$(key jd)" ]

post_rejects '"caustic_aim":"yes"' '"caustic_aim":1' '"importon_aim":null' '"importon_aim":"off"' '"importon_aimed":false'
stop_daemon

summary
