#!/usr/bin/env bash
# golden.sh — the golden-image regression suite's one definition: which images exist (every
# bundled scene, scenes/*.json, with every integrator `photon integrators` lists), the fixed
# small settings they are rendered with, and the thresholds `photon diff` holds them to.
# Sourced by tests/integration/test_golden.sh (the check `make test` runs) and run by
# `make golden` (mk/golden.mk) as `tests/golden/golden.sh update`, which re-renders, prints
# and maps the differences against the old goldens (build/golden/diff/*.png), then replaces
# them. Regenerate only after an intentional change of the renderer's output, after looking
# at the diff images (README.md, "Golden images").
#
#   golden.sh render OUTDIR     render every golden image into OUTDIR
#   golden.sh update            render, report the differences, replace tests/golden/*.exr

GOLDEN_ROOT=${GOLDEN_ROOT:-$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)}
GOLDEN_DIR=$GOLDEN_ROOT/tests/golden
GOLDEN_PHOTON=${PHOTON:-$GOLDEN_ROOT/bin/photon}

# Fixed, small settings: 64x64, 16 spp (16 passes for sppm), a fixed seed and small photon maps
# keep each image to about a second of CPU. Rendering is deterministic for fixed settings (any thread count),
# so the images only move when the renderer's output does. Stored as half-float EXR.
GOLDEN_RENDER_ARGS=(--spp 16 --seed 7 --set image.width=64 --set image.height=64
    --set render.photons.global=20000 --set render.photons.caustic=10000
    --set render.sppm.photons_per_pass=10000 --half --quiet)

# Thresholds. A re-render on the same machine is bit-identical (RMSE 0); another compiler or
# CPU may round a few operations differently, which moves a handful of Monte Carlo samples, so
# equality is not required (a build with -march=native -ffp-contract=fast, i.e. FMA contraction,
# gave RMSE up to 1.3e-5 against goldens from the default build: 150x below max-rmse). Changing the white albedo of cornell-diffuse from 0.725 to 0.5
# gives an RMSE of 0.015 (direct) to 0.027 (path) and a relative MSE of 0.01 to 0.04;
# max-rmse is about an eighth of the smallest, and test_golden.sh checks that the margin
# holds. The layer compared is beauty (one `photon diff` per image keeps the check fast);
# GOLDEN_LAYERS="beauty direct specular caustic indirect" also compares the component layers
# the golden has (the goldens store them all).
GOLDEN_DIFF_ARGS=(--max-rmse 0.002 --max-relmse 0.0005 --tolerance 0.05 --max-pixel-fail 0.01)
read -r -a GOLDEN_LAYERS <<<"${GOLDEN_LAYERS:-beauty}"

golden_scenes() { for f in "$GOLDEN_ROOT"/scenes/*.json; do basename "$f" .json; done; }
# auto has no golden images of its own: it renders as the integrator it picks (whose images
# are checked), and its choice is tested in tests/unit/test_auto.c.
golden_integrators() { "$GOLDEN_PHOTON" integrators | grep -vx auto; }

# golden_render_one SCENE INTEGRATOR OUT.exr [extra photon render args...]
golden_render_one() {
    local scene=$1 integ=$2 out=$3
    shift 3
    "$GOLDEN_PHOTON" render "$GOLDEN_ROOT/scenes/$scene.json" -o "$out" --integrator "$integ" \
        "${GOLDEN_RENDER_ARGS[@]}" "$@" >/dev/null
}

# golden_render OUTDIR: every scene x integrator as OUTDIR/SCENE.INTEGRATOR.exr
golden_render() {
    local out=$1 s i rc=0
    mkdir -p "$out"
    for s in $(golden_scenes); do
        for i in $(golden_integrators); do
            golden_render_one "$s" "$i" "$out/$s.$i.exr" || { echo "golden: rendering $s with $i failed" >&2; rc=1; }
        done
    done
    return $rc
}

# golden_compare NEW.exr GOLD.exr [DIFFDIR]: compare every layer; prints one line per layer
# ("ok LAYER: stats" or "FAIL LAYER: why"); returns 0 when all pass, 3 on a regression, 2 when
# the layers do not match (a layer appeared or disappeared: the output changed shape).
golden_compare() {
    local new=$1 gold=$2 ddir=${3:-} l out rc worst=0 name
    name=$(basename "$new" .exr)
    for l in "${GOLDEN_LAYERS[@]}"; do
        local dargs=()
        [ -n "$ddir" ] && dargs=(--diff-png "$ddir/$name.$l.png")
        out=$("$GOLDEN_PHOTON" diff "$new" "$gold" --layer "$l" "${GOLDEN_DIFF_ARGS[@]}" "${dargs[@]}" 2>&1)
        rc=$?
        if [ $rc = 2 ] && printf '%s' "$out" | grep -q "no layer \"$l\" in $new"; then
            # the new image lacks the layer: fine only if the golden lacks it too
            if "$GOLDEN_PHOTON" diff "$gold" "$gold" --layer "$l" >/dev/null 2>&1; then
                echo "FAIL $l: the new image has no \"$l\" layer but the golden has"
                worst=2
            fi
            continue
        fi
        case $rc in
        0) echo "ok   $l: $(printf '%s' "$out" | head -1)" ;;
        3) echo "FAIL $l: $(printf '%s' "$out" | tr '\n' ' ')"; [ $worst = 0 ] && worst=3 ;;
        *) echo "FAIL $l: $(printf '%s' "$out" | tr '\n' ' ')"; worst=2 ;;
        esac
    done
    return $worst
}

golden_update() {
    local work=$GOLDEN_ROOT/build/golden f n changed=0
    rm -rf "$work/new" "$work/diff"
    mkdir -p "$work/new" "$work/diff"
    golden_render "$work/new" || return 1
    for f in "$work/new"/*.exr; do
        n=$(basename "$f")
        if [ -e "$GOLDEN_DIR/$n" ]; then
            echo "== $n"
            golden_compare "$f" "$GOLDEN_DIR/$n" "$work/diff" || changed=$((changed + 1))
        else
            echo "== $n (new)"
        fi
    done
    for f in "$GOLDEN_DIR"/*.exr; do
        [ -e "$f" ] || continue
        [ -e "$work/new/$(basename "$f")" ] || { echo "== $(basename "$f") removed"; rm -f "$f"; }
    done
    cp "$work/new"/*.exr "$GOLDEN_DIR/"
    echo "golden: wrote $(ls "$work/new" | wc -l) images to tests/golden ($changed over the thresholds; diff maps in build/golden/diff)"
}

if [ "${BASH_SOURCE[0]}" = "$0" ]; then
    case ${1:-} in
    render) [ -n "${2:-}" ] || { echo "usage: golden.sh render OUTDIR" >&2; exit 2; }; golden_render "$2" ;;
    update) golden_update ;;
    *) echo "usage: golden.sh render OUTDIR | update" >&2; exit 2 ;;
    esac
fi
