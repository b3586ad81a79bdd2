#!/bin/bash
# test_bench_real.sh — the real-geometry benchmark set (scenes/bench-real/, tests/bench section
# `real`): its meshes hold the triangles the README promises (>= 50k in all), every scene renders
# with `path` and `photonmap` (tiny images), the environment-light scene either renders or is
# refused with a named field (never a crash), and build/bench/exr_compare measures energy
# correctly: a render whose light is twice as bright, with the same seed, has exactly twice the
# mean (the transport is linear in the emitted radiance), and masking drops pixels it must.
. "$(dirname "$0")/lib.sh"
lib_init bench-real python3
CMP=${BENCH_BIN:-$ROOT/build/bench}/exr_compare
# strict access (a missing key is an error, None prints null), unlike lib.sh's
jget() { python3 -c 'import json,sys; d=json.load(open(sys.argv[1])); v=eval(sys.argv[2]); print("null" if v is None else v)' "$1" "$2"; }
near() { python3 -c 'import sys; a,b,t=map(float,sys.argv[1:]); sys.exit(0 if abs(a-b)<=t else 1)' "$1" "$2" "$3"; }
S=scenes/bench-real
TINY=(--spp 1 --set image.width=8 --set image.height=8 --quiet)

# 1. the meshes: triangle counts from the PLY headers
counts=$(python3 - "$S/meshes" <<'EOF'
import os, re, sys
d = sys.argv[1]
out = {}
for n in sorted(os.listdir(d)):
    head = open(os.path.join(d, n), "rb").read(1000).split(b"end_header")[0].decode()
    assert "binary_little_endian" in head and "property float nx" in head, n
    out[n] = int(re.search(r"element face (\d+)", head).group(1))
print(" ".join(f"{k}={v}" for k, v in out.items()), sum(out.values()))
EOF
)
check "meshes: $counts" test "$counts" = "blob.ply=20480 bunny-smooth.ply=14696 bunny.ply=3674 torusknot.ply=16000 54850"

# 2. every scene renders (path, photonmap), no NaN/Inf
for f in "$S"/*.json; do
    n=$(basename "$f" .json)
    [ "$n" = env ] && continue
    for i in path photonmap; do
        if "$PHOTON" render "$f" -o "$TMP/$n.$i.exr" --integrator "$i" "${TINY[@]}" \
            --set render.photons.global=5000 --set render.photons.caustic=2000 >"$TMP/out" 2>&1; then
            "$CMP" "$TMP/$n.$i.exr" "$TMP/$n.$i.exr" >"$TMP/self.json"
            check "$n $i: renders, finite, exr_compare of itself is exact" \
                test "$(jget "$TMP/self.json" 'int(d["layers"]["beauty"]["nonfinite"] == 0 and d["layers"]["beauty"]["rmse"] == 0)')" = 1
        else
            bad "$n $i: render failed: $(tail -1 "$TMP/out")"
        fi
    done
done

# 3. the environment-light scene: renders, or exit 2 naming the light's type
"$PHOTON" render "$S/env.json" -o "$TMP/env.exr" "${TINY[@]}" >"$TMP/env.out" 2>&1
rc=$?
if [ $rc = 0 ]; then ok "env: renders (environment lights supported)"
else check "env: refused with exit 2 naming lights[0].type (got $rc: $(tail -1 "$TMP/env.out"))" \
    grep -q 'lights\[0\]\.type' "$TMP/env.out"; [ $rc = 2 ] || bad "env: exit $rc, not 2"; fi

# 4. energy: the floor scene with its light doubled, same seed, has twice the mean in every layer
mkdir -p "$TMP/s/meshes"
cp "$S"/meshes/*.ply "$TMP/s/meshes/"
python3 - "$S/floor.json" "$TMP/s" <<'EOF'
import json, sys
d = json.load(open(sys.argv[1]))
json.dump(d, open(sys.argv[2] + "/one.json", "w"))
d["lights"][0]["radiance"] = [2 * x for x in d["lights"][0]["radiance"]]
json.dump(d, open(sys.argv[2] + "/two.json", "w"))
EOF
R=(--spp 4 --seed 3 --set image.width=24 --set image.height=24 --quiet)
"$PHOTON" render "$TMP/s/one.json" -o "$TMP/one.exr" "${R[@]}" && "$PHOTON" render "$TMP/s/two.json" -o "$TMP/two.exr" "${R[@]}"
"$CMP" "$TMP/two.exr" "$TMP/one.exr" >"$TMP/c.json"
check "exr_compare: doubled light -> energy ratio 2 ($(jget "$TMP/c.json" 'd["layers"]["beauty"]["ratio"]'))" \
    near "$(jget "$TMP/c.json" 'd["layers"]["beauty"]["ratio"]')" 2 1e-4
check "exr_compare: doubled light -> indirect ratio 2 ($(jget "$TMP/c.json" 'd["layers"]["indirect"]["ratio"]'))" \
    near "$(jget "$TMP/c.json" 'd["layers"]["indirect"]["ratio"]')" 2 1e-4
# rmse of (2x - x) is the RMS of x itself: compare with the black-image identity via mean_ref
rms=$(python3 -c 'import json,sys; d=json.load(open(sys.argv[1]))["layers"]["beauty"]; print(d["rmse"])' "$TMP/c.json")
"$CMP" "$TMP/one.exr" "$TMP/one.exr" --mask-above 1e30 >"$TMP/m0.json"
check "exr_compare: nothing above 1e30 -> no pixel masked" test "$(jget "$TMP/m0.json" 'd["masked_pixels"]')" = 0
"$CMP" "$TMP/one.exr" "$TMP/one.exr" --mask-above 1e-12 >"$TMP/m1.json"
check "exr_compare: every pixel above 1e-12 -> all 576 masked, mean null" \
    test "$(jget "$TMP/m1.json" 'd["masked_pixels"]') $(jget "$TMP/m1.json" 'd["layers"]["beauty"]["mean_a"]')" = "576 null"
check "exr_compare: rmse of 2x against x is positive ($rms)" python3 -c "import sys; sys.exit(0 if float('$rms') > 0 else 1)"
"$CMP" "$TMP/one.exr" "$TMP/one.exr" --mask-above 0 >/dev/null 2>&1
check "exr_compare: --mask-above 0 is a usage error (exit 2)" test $? = 2
"$CMP" "$TMP/one.exr" "$TMP/floor.path.exr" >/dev/null 2>"$TMP/err"
check "exr_compare: different sizes -> exit 1 naming both ($(cat "$TMP/err"))" grep -q "24x24.*8x8" "$TMP/err"

summary bench-real
