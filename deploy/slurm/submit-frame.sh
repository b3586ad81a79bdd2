#!/bin/sh
# submit-frame.sh — render one frame on a Slurm cluster: one photon job that traces the photon
# maps once (photon-maps.sbatch: `photon photons` into OUT.exr.tiles/maps.pmaps), a job array of N
# tasks that runs after it (--dependency=afterok), each rendering one band with `photon render
# --split I/N --maps` (photon-tile.sbatch), then a merge job that runs after all of them
# succeeded (photon-merge.sbatch). -M skips the photon job: every task traces the maps itself (the
# old way; for comparison). Prints the job ids ("ARRAY_ID MERGE_ID MAPS_ID", MAPS_ID "-" with -M);
# `sbatch` options (partition, account, time, cpus) go in $SBATCH_OPTS.
#
# usage: submit-frame.sh [-n N] [-c CPUS_PER_TASK] [-M] SCENE.json OUT.exr [photon render options...]
#   e.g. submit-frame.sh -n 16 -c 8 scenes/cornell-specular.json /shared/frames/f0001.exr \
#            --integrator photonmap --spp 256 --seed 7
# TILES go to OUT.exr.tiles/ (and the tasks' logs to OUT.exr.logs/); both must be on a filesystem
# every node sees. $PHOTON names the photon binary on the nodes (default: photon on PATH).
set -eu
here=$(cd "$(dirname "$0")" && pwd)
n=4 cpus=1 maps_job=1
while getopts n:c:M o; do
    case $o in
    n) n=$OPTARG ;;
    c) cpus=$OPTARG ;;
    M) maps_job=0 ;;
    *) exit 2 ;;
    esac
done
shift $((OPTIND - 1))
[ $# -ge 2 ] || { echo "usage: submit-frame.sh [-n N] [-c CPUS] [-M] SCENE.json OUT.exr [photon render options...]" >&2; exit 2; }
case $n in '' | *[!0-9]* | 0) echo "submit-frame: -n must be a positive integer" >&2; exit 2 ;; esac
scene=$(realpath "$1") out=$(realpath -m "$2")
shift 2
tiles=$out.tiles logs=$out.logs
mkdir -p "$tiles" "$logs"
rm -f "$tiles"/tile-*.exr "$tiles/maps.pmaps"
maps=- dep=""
if [ $maps_job = 1 ]; then
    # shellcheck disable=SC2086 # SBATCH_OPTS is a list of options
    maps=$(sbatch --parsable ${SBATCH_OPTS:-} --cpus-per-task="$cpus" --output="$logs/maps.out" --export=ALL \
        "$here/photon-maps.sbatch" "$scene" "$tiles" "$@")
    maps=${maps%%;*}
    dep="--dependency=afterok:$maps --kill-on-invalid-dep=yes"
fi
# shellcheck disable=SC2086 # SBATCH_OPTS and dep are lists of options
array=$(sbatch --parsable ${SBATCH_OPTS:-} $dep --array=0-$((n - 1)) --cpus-per-task="$cpus" \
    --output="$logs/tile-%a.out" --export=ALL "$here/photon-tile.sbatch" "$scene" "$tiles" "$@")
array=${array%%;*}
# shellcheck disable=SC2086
merge=$(sbatch --parsable ${SBATCH_OPTS:-} --dependency=afterok:"$array" --kill-on-invalid-dep=yes \
    --output="$logs/merge.out" --export=ALL "$here/photon-merge.sbatch" "$out" "$tiles" "$n")
echo "${array} ${merge%%;*} ${maps}"
