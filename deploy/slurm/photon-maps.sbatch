#!/bin/bash
# photon-maps.sbatch — the photon pass of a farm frame, once: `photon photons` traces the photon
# maps of SCENE with the frame's render options into TILES/maps.pmaps, which every task of the
# dependent job array (photon-tile.sbatch, --dependency=afterok) reads with `photon render
# --maps` instead of tracing the same maps again. An integrator without photon maps writes no
# file (--allow-none) and the tasks render as before. Submitted by submit-frame.sh.
#
# usage: sbatch photon-maps.sbatch SCENE.json TILES_DIR [photon render options...]
# Image-only options (--png F, --reference F, --curve F, --exposure S, --half, --split I/N) are
# dropped: they do not shape the maps. TILES_DIR must be on a filesystem every node sees.
#SBATCH --job-name=photon-maps
#SBATCH --cpus-per-task=1
#SBATCH --output=photon-maps-%j.out
set -euo pipefail
[ $# -ge 2 ] || { echo "usage: sbatch photon-maps.sbatch SCENE.json TILES_DIR [photon render options...]" >&2; exit 2; }
scene=$1 tiles=$2
shift 2
opts=()
while [ $# -gt 0 ]; do
    case $1 in
    --png | --reference | --curve | --exposure | --split) shift 2 || shift ;;
    --half | --quiet) shift ;;
    *) opts+=("$1"); shift ;;
    esac
done
mkdir -p "$tiles"
rm -f "$tiles/maps.pmaps"
echo "photon-maps: $(hostname): photon maps of $scene -> $tiles/maps.pmaps"
exec "${PHOTON:-photon}" photons "$scene" -o "$tiles/maps.pmaps" --threads "${SLURM_CPUS_PER_TASK:-0}" --quiet \
    --allow-none ${opts[@]+"${opts[@]}"}
