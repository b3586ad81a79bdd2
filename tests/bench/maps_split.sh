#!/usr/bin/env bash
# maps_split.sh — issue 20's farm numbers without a cluster: a 4-way split of a WxW frame run the
# way deploy/slurm/ runs it, task by task on this machine (each task a separate process, as on a
# node), before (every task traces the photon maps: photon-tile.sbatch without a maps file) and
# after tracing once (photon-maps.sbatch, then the tasks with --maps). Reports total CPU seconds
# (user + sys of every process) and the wall time a cluster of 4 nodes would see (before: the
# slowest task; after: the photon job plus the slowest task, since the array waits for it), and
# checks both merged frames are identical. Per process: CPU/wall seconds. Usage: maps_split.sh [SCENE.json] [W] [render opts...]
set -u
cd "$(dirname "$0")/../.." || exit 2
ROOT=$PWD
SCENE=${1:-scenes/cornell-specular.json}; W=${2:-1024}
shift 2 2>/dev/null || shift $#
TMP=$(mktemp -d "${TMPDIR:-/tmp}/photond-bench-split.XXXXXX")
trap 'rm -rf "$TMP"' EXIT
export PHOTON=$ROOT/bin/photon SLURM_CPUS_PER_TASK=${THREADS:-2}
OPTS=(--integrator photonmap --set image.width="$W" --set image.height="$W" "$@")
timed() { # timed LABEL cmd...: appends "LABEL cpu wall" to $TMP/times (bash's time: user + sys of the children)
    local label=$1 TIMEFORMAT="%R %U %S" r
    shift
    r=$( { time "$@" >/dev/null 2>>"$TMP/err"; } 2>&1 ) || echo "FAILED: $*" >&2
    echo "$label $r" | awk '{printf "%s %.2f %.2f\n", $1, $3 + $4, $2}' >>"$TMP/times"
}
run_split() { # run_split before|after
    local tiles=$TMP/$1
    mkdir -p "$tiles"
    [ "$1" = after ] && timed maps bash deploy/slurm/photon-maps.sbatch "$SCENE" "$tiles" "${OPTS[@]}"
    for i in 0 1 2 3; do
        SLURM_ARRAY_TASK_ID=$i SLURM_ARRAY_TASK_MIN=0 SLURM_ARRAY_TASK_MAX=3 \
            timed "task$i" bash deploy/slurm/photon-tile.sbatch "$SCENE" "$tiles" "${OPTS[@]}"
    done
    "$PHOTON" merge -o "$TMP/$1.exr" "$tiles"/tile-*.exr >/dev/null
}
: >"$TMP/times"; run_split before; mv "$TMP/times" "$TMP/before.times"
: >"$TMP/times"; run_split after; mv "$TMP/times" "$TMP/after.times"
same=$("$PHOTON" diff "$TMP/before.exr" "$TMP/after.exr" --max-rmse 0 --tolerance 0 >/dev/null 2>&1 && echo yes || echo NO)
for v in before after; do
    awk -v v=$v '{cpu += $2; if ($1 == "maps") m = $3; else if ($3 > t) t = $3; all = all sprintf(" %s %.1f/%.1fs", $1, $2, $3)}
        END {printf "| %s | %.1f | %.1f |%s |\n", v, cpu, m + t, all}' "$TMP/$v.times"
done
echo "merged frames identical: $same"
