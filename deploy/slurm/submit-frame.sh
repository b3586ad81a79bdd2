#!/bin/sh
# submit-frame.sh — render one frame on a Slurm cluster: a job array of N tasks, each rendering
# one band with `photon render --split I/N` (photon-tile.sbatch), then a merge job that runs after
# all of them succeeded (photon-merge.sbatch, --dependency=afterok). Prints the two job ids
# ("ARRAY_ID MERGE_ID"); `sbatch` options (partition, account, time, cpus) go in $SBATCH_OPTS.
#
# usage: submit-frame.sh [-n N] [-c CPUS_PER_TASK] SCENE.json OUT.exr [photon render options...]
#   e.g. submit-frame.sh -n 16 -c 8 scenes/cornell-specular.json /shared/frames/f0001.exr \
#            --integrator photonmap --spp 256 --seed 7
# TILES go to OUT.exr.tiles/ (and the tasks' logs to OUT.exr.logs/); both must be on a filesystem
# every node sees. $PHOTON names the photon binary on the nodes (default: photon on PATH).
set -eu
here=$(cd "$(dirname "$0")" && pwd)
n=4 cpus=1
while getopts n:c: o; do
    case $o in
    n) n=$OPTARG ;;
    c) cpus=$OPTARG ;;
    *) exit 2 ;;
    esac
done
shift $((OPTIND - 1))
[ $# -ge 2 ] || { echo "usage: submit-frame.sh [-n N] [-c CPUS] SCENE.json OUT.exr [photon render options...]" >&2; exit 2; }
case $n in '' | *[!0-9]* | 0) echo "submit-frame: -n must be a positive integer" >&2; exit 2 ;; esac
scene=$(realpath "$1") out=$(realpath -m "$2")
shift 2
tiles=$out.tiles logs=$out.logs
mkdir -p "$tiles" "$logs"
rm -f "$tiles"/tile-*.exr
# shellcheck disable=SC2086 # SBATCH_OPTS is a list of options
array=$(sbatch --parsable ${SBATCH_OPTS:-} --array=0-$((n - 1)) --cpus-per-task="$cpus" \
    --output="$logs/tile-%a.out" --export=ALL "$here/photon-tile.sbatch" "$scene" "$tiles" "$@")
array=${array%%;*}
# shellcheck disable=SC2086
merge=$(sbatch --parsable ${SBATCH_OPTS:-} --dependency=afterok:"$array" --kill-on-invalid-dep=yes \
    --output="$logs/merge.out" --export=ALL "$here/photon-merge.sbatch" "$out" "$tiles" "$n")
echo "${array} ${merge%%;*}"
