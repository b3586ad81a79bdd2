#!/bin/bash
# photon-merge.sbatch — the merge job of a frame rendered by a photon-tile.sbatch job array:
# checks that all N tiles are there, then `photon merge` assembles them into OUT.exr (it fails,
# naming the problem, on a gap, an overlap or tiles of different settings). Submitted by
# submit-frame.sh with --dependency=afterok:ARRAY_JOB, so it runs only when every task succeeded.
#
# usage: sbatch --dependency=afterok:JOBID photon-merge.sbatch OUT.exr TILES_DIR N
#SBATCH --job-name=photon-merge
#SBATCH --cpus-per-task=1
#SBATCH --output=photon-merge-%j.out
set -euo pipefail
[ $# -eq 3 ] || { echo "usage: sbatch photon-merge.sbatch OUT.exr TILES_DIR N" >&2; exit 2; }
out=$1 tiles=$2 n=$3
files=()
for ((i = 0; i < n; i++)); do
    f=$(printf '%s/tile-%04d.exr' "$tiles" "$i")
    [ -f "$f" ] || { echo "photon-merge: missing tile $f (did task $i fail?)" >&2; exit 1; }
    files+=("$f")
done
"${PHOTON:-photon}" merge -o "$out" "${files[@]}"
