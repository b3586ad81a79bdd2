#!/bin/sh
# references.sh — `make references`: regenerate tests/bench/ref/, the converged references the
# benchmarks measure their error against. Each reference is the average (build/bench/exr_average)
# of N independent `path` renders (different seeds) of the bundled scene; the spread between them
# estimates the noise left in the average, recorded in tests/bench/ref/references.csv and in the
# file's photond:reference_noise_rmse attribute. All layers are kept (beauty, direct, specular,
# caustic, indirect), so a method's components can be compared with `photon diff --layer NAME`.
#   256x256 (the bench size): half-float EXR, plan REF_PLAN="scene:N:SPP ..." (default below);
#   64x64 (unit tests): cornell-diffuse-64.exr, cornell-specular-64.exr, float, 2 x 16384 spp.
#   the real-geometry scenes (scenes/bench-real/NAME.json, bench section `real`): real-NAME.exr,
#   half-float, at REAL_RES (default 128), plan REAL_PLAN="name:N:SPP ...", rendered with
#   render.max_depth=64 so that the reference's own path-length cutoff (16 by default) does not
#   darken it (the closed rooms keep 0.72^16 = 0.5% of the light after 16 bounces). A scene
#   that does not validate is skipped
#   with a note. The committed ones are the low-cost set (~20 CPU-minutes in all); the full
#   set is REAL_RES=256 REAL_PLAN="floor:4:4096 glass:4:4096 gap:8:4096 metal:4:4096
#   window:4:4096 env:4:4096" (about 16x the cost; tests/bench/README.md).
# Renders go to build/bench/ref-renders/SCENE-RES-SPP-SEED.exr and are reused when present, so an
# interrupted run resumes, and renders made elsewhere can be dropped in under that name.
# Time on 2 idle cores: ~220 s per 2048-spp 256x256 render, so the default plan (24 renders) is
# ~1.5 h, plus ~8 min for the 64x64 pairs. cornell-specular needs the most samples: its caustics
# (paths through the glass sphere) leave 0.0076 RMSE of noise in one 2048-spp render.
set -e
cd "$(dirname "$0")/../.."
PHOTON=${PHOTON:-bin/photon}
AVG=${BENCH_BIN:-build/bench}/exr_average
PLAN=${REF_PLAN-"cornell-empty:4:2048 cornell-diffuse:4:2048 cornell-specular:16:2048"}
PLAN64=${REF_PLAN64-"cornell-diffuse:2:16384 cornell-specular:2:16384"}
REAL_PLAN=${REAL_PLAN-"floor:2:2048 metal:2:2048 window:2:2048 glass:2:2048 gap:2:2048 env:2:2048"}
REAL_RES=${REAL_RES:-128}
R=build/bench/ref-renders
OUT=tests/bench/ref
mkdir -p "$R" "$OUT"
csv=$OUT/references.csv
[ -f "$csv" ] || echo "file,scene,res,inputs,spp_each,noise_rmse,half_quantisation_rmse,note" > "$csv"

render_set() { # scene res n spp [scene file, name, extra --set args] -> prints the input files
    scene=$1 res=$2 n=$3 spp=$4 file=${5:-scenes/$1.json} name=${6:-$1}
    shift 4; shift $(( $# < 2 ? $# : 2 ))
    i=1
    while [ "$i" -le "$n" ]; do
        seed=$((1000 + i))
        f=$R/$name-$res-$spp-$seed.exr
        if [ ! -f "$f" ]; then
            echo "references: rendering $f" >&2
            nice -n "${REF_NICE:-10}" "$PHOTON" render "$file" -o "$f.tmp.exr" --spp "$spp" --seed "$seed" \
                --set image.width="$res" --set image.height="$res" "$@" --quiet >&2
            mv "$f.tmp.exr" "$f"
        fi
        echo "$f"
        i=$((i + 1))
    done
}

record() { # file scene res n spp noise quant
    grep -v "^$1," "$csv" > "$csv.tmp" || true
    echo "$1,$2,$3,$4,$5,$6,$7,seeds 1001.." >> "$csv.tmp"
    mv "$csv.tmp" "$csv"
}

for item in $PLAN; do
    scene=${item%%:*} rest=${item#*:}; n=${rest%%:*} spp=${rest#*:}
    inputs=$(render_set "$scene" 256 "$n" "$spp")
    noise=$($AVG "$R/$scene-256-avg.exr" $inputs | sed 's/.*: //')
    $AVG --half "$OUT/$scene.exr" $inputs >/dev/null
    quant=$("$PHOTON" diff "$OUT/$scene.exr" "$R/$scene-256-avg.exr" --json | sed -n 's/.*"rmse": \([0-9.e+-]*\).*/\1/p')
    record "$scene.exr" "$scene" 256 "$n" "$spp" "$noise" "$quant"
    echo "references: $OUT/$scene.exr: $n x $spp spp, noise RMSE $noise, half-float quantisation RMSE $quant"
done
for item in $PLAN64; do
    scene=${item%%:*} rest=${item#*:}; n=${rest%%:*} spp=${rest#*:}
    inputs=$(render_set "$scene" 64 "$n" "$spp")
    noise=$($AVG "$OUT/$scene-64.exr" $inputs | sed 's/.*: //')
    record "$scene-64.exr" "$scene" 64 "$n" "$spp" "$noise" 0
    echo "references: $OUT/$scene-64.exr: $n x $spp spp, noise RMSE $noise"
done
for item in $REAL_PLAN; do
    name=${item%%:*} rest=${item#*:}; n=${rest%%:*} spp=${rest#*:}
    file=scenes/bench-real/$name.json
    if ! "$PHOTON" render "$file" -o "$R/validate.exr" --spp 1 --set image.width=4 --set image.height=4 \
            --set render.integrator=path --quiet >/dev/null 2>"$R/validate.err"; then
        echo "references: $file skipped: $(tail -1 "$R/validate.err")"
        continue
    fi
    inputs=$(render_set "$name" "$REAL_RES" "$n" "$spp" "$file" "real-$name" --set render.max_depth=64)
    noise=$($AVG "$R/real-$name-$REAL_RES-avg.exr" $inputs | sed 's/.*: //')
    $AVG --half "$OUT/real-$name.exr" $inputs >/dev/null
    quant=$("$PHOTON" diff "$OUT/real-$name.exr" "$R/real-$name-$REAL_RES-avg.exr" --json | sed -n 's/.*"rmse": \([0-9.e+-]*\).*/\1/p')
    record "real-$name.exr" "bench-real/$name" "$REAL_RES" "$n" "$spp" "$noise" "$quant"
    echo "references: $OUT/real-$name.exr: $n x $spp spp, noise RMSE $noise, half-float quantisation RMSE $quant"
done
