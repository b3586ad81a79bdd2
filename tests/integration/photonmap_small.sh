# tests/integration/photonmap_small.sh — what the photon-setting suites (test_aim.sh,
# test_sparse_support.sh) share, sourced after lib.sh: one small photonmap render of
# cornell-specular (24x24, 1 spp, seed 7, a few thousand photons, fixed radii, 4 gather rays, no
# irradiance cache: well under a second) by the CLI and by the daemon, and reading its results.
#   cli NAME EXTRA...         photon render into $TMP/NAME.exr, summary $TMP/NAME.out, stderr
#                             $TMP/NAME.err; status in RC (CLIOPT: the options, for `photon photons`)
#   key NAME                  the photon key in $TMP/NAME.exr's metadata
#   decided NAME PATTERN      the CLI's summary has a decision matching PATTERN
#   in_exr NAME PATTERN       $TMP/NAME.exr's photond:decisions matches PATTERN
#   rejected GOT WANT FIELD FILE   the status is WANT and FILE names FIELD
#   job NAME PHOTONS_EXTRA    (daemon started) POST the job with ',"key":value' added to its
#                             render.photons, wait; status $TMP/NAME.json, result $TMP/NAME.exr
#   src NAME                  "state/photon_maps/photon_cache" of that job
#   said NAME PATTERN         the job's status decisions (stats.skipped) match PATTERN
#   cli_rejects / post_rejects   bad values refused by the CLI (exit 2) / the daemon (400)
SCENE=$ROOT/scenes/cornell-specular.json
CLIOPT=(--integrator photonmap --spp 1 --seed 7 --threads 2 --set image.width=24 --set image.height=24
        --set render.photons.global=3000 --set render.photons.caustic=2000 --set render.photons.max_emitted=100000
        --set render.final_gather.rays=4 --set render.irradiance_cache.enabled=false
        --set render.photons.max_radius=40 --set render.photons.caustic_max_radius=40)
cli() {
    local n=$1
    shift
    timeout 120 "$PHOTON" render "$SCENE" -o "$TMP/$n.exr" "${CLIOPT[@]}" "$@" >"$TMP/$n.out" 2>"$TMP/$n.err"
    RC=$?
}
# (read once: python starts slowly)
key() { [ -e "$TMP/$1.key" ] || exr_meta "$TMP/$1.exr" photond:photon_key >"$TMP/$1.key"; cat "$TMP/$1.key"; }
decided() { grep -q "^decision: .*$2" "$TMP/$1.out"; }
# (else FILE's start is shown)
rejected() { [ "$1" = "$2" ] && grep -qF -- "$3" "$4" || { echo "     $(head -c 200 "$4")"; return 1; }; }
in_exr() { exr_meta "$TMP/$1.exr" photond:decisions | grep -- "$2" >/dev/null; }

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

# cli_rejects SETTING=VALUE...: each `--set render.photons.SETTING=VALUE` exits 2 naming
# render.photons.SETTING (one check each)
cli_rejects() {
    local bad f
    for bad in "$@"; do
        f=render.photons.${bad%%=*}
        cli bad --set "render.photons.$bad"
        check "CLI render.photons.$bad: exit 2 ($RC), the message names $f" rejected "$RC" 2 "$f" "$TMP/bad.err"
    done
}
# post_rejects '"KEY":VALUE'...: (daemon started) each job with it in render.photons is answered
# 400 naming render.photons.KEY (one check each)
post_rejects() {
    local bad f
    for bad in "$@"; do
        f=${bad%%:*}
        f=render.photons.${f//\"/}
        post_job '{"scene_name":"cornell-specular","image":{"width":24,"height":24},"render":{"integrator":"photonmap","photons":{'"$bad"'}}}'
        check "POST photons {$bad}: 400 ($CODE), the answer names $f" rejected "$CODE" 400 "$f" "$TMP/body"
    done
}
