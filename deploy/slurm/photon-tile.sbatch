#!/bin/bash
# photon-tile.sbatch — one band of a frame, as one task of a Slurm job array: task
# SLURM_ARRAY_TASK_ID renders band (ID - min)/(max - min + 1) of the image with
# `photon render --split I/N` into TILES/tile-IIII.exr (an EXR crop: data window = the band,
# display window = the whole frame). Submitted by submit-frame.sh together with the dependent
# merge job (photon-merge.sbatch); see deploy/README.md. When TILES/maps.pmaps exists (written
# by the photon job the array depends on, photon-maps.sbatch) the band renders with those maps
# (`--maps`) instead of tracing them again; a maps file of other settings fails the task (exit 2).
#
# usage: sbatch --array=0-(N-1) photon-tile.sbatch SCENE.json TILES_DIR [photon render options...]
# The photon binary is $PHOTON (default: photon on PATH). Every task must see SCENE.json (and its
# meshes) and TILES_DIR at the same path: a shared filesystem.
#SBATCH --job-name=photon-tile
#SBATCH --cpus-per-task=1
#SBATCH --output=photon-tile-%A_%a.out
set -euo pipefail
if [ -z "${SLURM_ARRAY_TASK_ID:-}" ]; then
    echo "photon-tile: not a job array task: submit with sbatch --array=0-N (or use submit-frame.sh)" >&2
    exit 2
fi
[ $# -ge 2 ] || { echo "usage: sbatch --array=0-N photon-tile.sbatch SCENE.json TILES_DIR [photon render options...]" >&2; exit 2; }
scene=$1 tiles=$2
shift 2
min=${SLURM_ARRAY_TASK_MIN:-0}
max=${SLURM_ARRAY_TASK_MAX:?SLURM_ARRAY_TASK_MAX is not set}
i=$((SLURM_ARRAY_TASK_ID - min)) n=$((max - min + 1))
mkdir -p "$tiles"
out=$(printf '%s/tile-%04d.exr' "$tiles" "$i")
echo "photon-tile: task $SLURM_ARRAY_TASK_ID on $(hostname): band $i/$n of $scene -> $out"
# Same scene, settings and seed in every task: the photon maps are identical on every node and
# the pixel streams are keyed by the full-image pixel, so the merged frame equals a whole render.
maps=()
[ -f "$tiles/maps.pmaps" ] && maps=(--maps "$tiles/maps.pmaps")
exec "${PHOTON:-photon}" render "$scene" -o "$out" --split "$i/$n" --threads "${SLURM_CPUS_PER_TASK:-0}" --quiet \
    ${maps[@]+"${maps[@]}"} "$@"
