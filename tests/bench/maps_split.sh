#!/usr/bin/env bash
# maps_split.sh — issue 20's farm numbers without a cluster: a 4-way split of a WxW frame run the
# way deploy/slurm/ runs it, task by task on this machine (each task a separate process, as on a
# node), before (every task traces the photon maps: photon-tile.sbatch without a maps file) and
# after tracing once (photon-maps.sbatch, then the tasks with --maps). Reports total CPU seconds
# (user + sys of every process) and the wall time a cluster of 4 nodes would see (before: the
# slowest task; after: the photon job plus the slowest task, since the array waits for it;
# modelled from CPU seconds / THREADS, i.e. as if each process had its THREADS cores alone), and
# checks both merged frames are identical. Per process: CPU/wall seconds; the median task; the
# 1-minute load average before and after each run (the machine is shared: read the load next to
# the wall times). Usage: [THREADS=2] maps_split.sh [SCENE.json] [W] [render opts...]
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
load() { cut -d' ' -f1 /proc/loadavg; }
echo "maps_split: $SCENE ${W}x$W, photon render ${OPTS[*]}, --threads $SLURM_CPUS_PER_TASK per task"
for v in before after; do
    l0=$(load)
    : >"$TMP/times"; run_split $v; mv "$TMP/times" "$TMP/$v.times"
    echo "$l0 → $(load)" >"$TMP/$v.load"
done
same=$("$PHOTON" diff "$TMP/before.exr" "$TMP/after.exr" --max-rmse 0 --tolerance 0 >/dev/null 2>&1 && echo yes || echo NO)
echo "| | total CPU s | 4-node wall s (model, from CPU) | median task CPU/wall s | per process CPU/wall s | load before → after |"
echo "| --- | --- | --- | --- | --- | --- |"
for v in before after; do
    c=$(awk '$1 != "maps" {print $2}' "$TMP/$v.times" | sort -n | awk '{a[NR] = $1} END {printf "%.1f", (a[2] + a[3]) / 2}')
    w=$(awk '$1 != "maps" {print $3}' "$TMP/$v.times" | sort -n | awk '{a[NR] = $1} END {printf "%.1f", (a[2] + a[3]) / 2}')
    awk -v v=$v -v med="$c/$w" -v load="$(cat "$TMP/$v.load")" -v th="$SLURM_CPUS_PER_TASK" '
        {cpu += $2; if ($1 == "maps") m = $2 / th; else if ($2 / th > t) t = $2 / th; all = all sprintf(" %s %.1f/%.1f", $1, $2, $3)}
        END {model = (m > 0) ? sprintf("%.1f + %.1f = %.1f", m, t, m + t) : sprintf("%.1f", t)
             printf("| %s | %.1f | %s | %s |%s | %s |\n", v, cpu, model, med, all, load)}' "$TMP/$v.times"
    [ -n "${KEEP:-}" ] && mkdir -p "$KEEP" && cp "$TMP/$v.times" "$TMP/$v.load" "$KEEP/"
done
echo "merged frames identical: $same"
