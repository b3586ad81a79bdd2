#!/usr/bin/env bash
# test_slurm.sh — deploy/slurm/ for real on a one-node Slurm cluster on this machine (Debian's
# slurm-wlm and munge): munged on a private socket, slurmctld and slurmd in the foreground as
# root with a minimal slurm.conf for localhost, all under a temporary directory on free ports.
# submit-frame.sh renders a frame as one photon job (`photon photons`, the maps traced once), a
# 4-task job array depending on it (`photon render --split I/4 --maps`) and a dependent merge
# job; the merged EXR must equal `photon render` of the whole frame, every layer bit for bit, and
# the tasks must have used the photon job's maps (their logs say so, none traced). A missing piece (not root, no slurm-wlm/munge, daemons that do not come up) is a
# FAILURE that says what is missing, never a pass. Run by `make test-farm`. Bounded waits.
set -u
cd "$(dirname "$0")/../.." || exit 2
ROOT=$PWD
TMP=$(mktemp -d "${TMPDIR:-/tmp}/photond-slurm.XXXXXX")
chmod 755 "$TMP" # slurmstepd and munge clients walk into it
. "$ROOT/tests/farm/lib.sh"
PIDS=()
cleanup() {
    local p
    for p in "${PIDS[@]}"; do kill "$p" 2>/dev/null; done
    sleep 0.5
    for p in "${PIDS[@]}"; do kill -9 "$p" 2>/dev/null; done
    wait 2>/dev/null
    rm -rf "$TMP"
}
trap cleanup EXIT

cannot() { # the test cannot run here: say why, and fail
    echo "test_slurm: CANNOT RUN: $*"
    echo "test_slurm: the Slurm deployment is NOT verified on this machine"
    bad "slurm test environment ($*)"
    [ -f "$TMP/slurmctld.log" ] && { echo "--- slurmctld.log"; tail -15 "$TMP/slurmctld.log"; }
    [ -f "$TMP/slurmd.log" ] && { echo "--- slurmd.log"; tail -15 "$TMP/slurmd.log"; }
    summary
    exit 1
}

[ "$(id -u)" -eq 0 ] || cannot "needs root (slurmd runs jobs as their users)"
for b in munged munge slurmctld slurmd sbatch scontrol sinfo; do
    command -v $b >/dev/null || cannot "$b is missing (PHOTON_EXTRA_PKGS='slurm-wlm munge' deploy/install-deps.sh)"
done
[ -r /etc/munge/munge.key ] || cannot "/etc/munge/munge.key is missing (the munge package creates it)"

# ---- munge on a private socket ----
mkdir -p "$TMP/munge" "$TMP/spool/ctld" "$TMP/spool/d" "$TMP/work"
chmod 700 "$TMP/munge"
cp /etc/munge/munge.key "$TMP/munge/munge.key"
chmod 600 "$TMP/munge/munge.key"
chmod 711 "$TMP/munge"
MSOCK=$TMP/munge/munge.sock
munged -F -f -S "$MSOCK" --key-file="$TMP/munge/munge.key" --log-file="$TMP/munged.log" \
    --pid-file="$TMP/munge/munged.pid" --seed-file="$TMP/munge/munged.seed" >>"$TMP/munged.out" 2>&1 &
PIDS+=($!)
for _ in $(seq 1 50); do [ -S "$MSOCK" ] && break; sleep 0.1; done
munge -S "$MSOCK" -n </dev/null | unmunge -S "$MSOCK" >/dev/null 2>&1 || cannot "munged did not start: $(tail -3 "$TMP/munged.out")"
ok "munged runs on a private socket"

# ---- a one-node cluster: this host is controller and compute node ----
HOST=$(hostname -s)
CPORT=$(free_port)
DPORT=$(free_port)
CPUS=$(nproc)
MEM=$(($(awk '/MemTotal/ {print $2}' /proc/meminfo) / 1024 / 2))
export SLURM_CONF=$TMP/slurm.conf
cat >"$SLURM_CONF" <<EOF
# minimal single-node slurm.conf written by tests/farm/test_slurm.sh
ClusterName=photontest
SlurmctldHost=$HOST(127.0.0.1)
SlurmctldPort=$CPORT
SlurmdPort=$DPORT
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$MSOCK
StateSaveLocation=$TMP/spool/ctld
SlurmdSpoolDir=$TMP/spool/d
SlurmctldPidFile=$TMP/slurmctld.pid
SlurmdPidFile=$TMP/slurmd.pid
SlurmctldLogFile=$TMP/slurmctld.log
SlurmdLogFile=$TMP/slurmd.log
SlurmctldDebug=info
SlurmdDebug=info
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
MpiDefault=none
SchedulerType=sched/builtin
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
ReturnToService=2
MinJobAge=600
NodeName=$HOST NodeAddr=127.0.0.1 CPUs=$CPUS RealMemory=$MEM State=UNKNOWN
PartitionName=photon Nodes=$HOST Default=YES MaxTime=INFINITE State=UP
EOF
slurmctld -D -i -f "$SLURM_CONF" >>"$TMP/slurmctld.out" 2>&1 &
PIDS+=($!)
slurmd -D -N "$HOST" -f "$SLURM_CONF" >>"$TMP/slurmd.out" 2>&1 &
PIDS+=($!)
state=""
for _ in $(seq 1 60); do
    state=$(sinfo -h -N -o '%T' 2>/dev/null | head -1)
    [ "$state" = idle ] && break
    sleep 0.5
done
[ "$state" = idle ] || cannot "the node did not become idle within 30 s (state '${state:-none}'): $(tail -2 "$TMP/slurmctld.out" "$TMP/slurmd.out" 2>/dev/null | tr '\n' ' ')"
ok "slurmctld and slurmd up, node $HOST idle"

# ---- the frame: 4-task job array + dependent merge, against a whole render ----
SCENE=$ROOT/scenes/cornell-specular.json
OPTS=(--integrator photonmap --spp 2 --seed 5 --set image.width=40 --set image.height=32
    --set render.photons.global=10000 --set render.photons.caustic=3000 --set render.tile_size=8
    --set render.irradiance_cache.rays=128)
"$PHOTON" render "$SCENE" -o "$TMP/whole.exr" "${OPTS[@]}" --quiet || bad "whole render"
cd "$TMP/work" || exit 2
ids=$(PHOTON=$PHOTON "$ROOT/deploy/slurm/submit-frame.sh" -n 4 -c 1 "$SCENE" "$TMP/work/frame.exr" "${OPTS[@]}")
set -- $ids
ARRAY=${1:-} MERGE=${2:-} MAPS=${3:-}
check "submit-frame.sh submitted the photon job, the array and the merge job ($ids)" \
    test -n "$ARRAY" -a -n "$MERGE" -a -n "$MAPS" -a "$MAPS" != -
mstate=""
end=$((SECONDS + 240))
while [ $SECONDS -lt $end ]; do
    mstate=$(scontrol show job "$MERGE" 2>/dev/null | sed -n 's/.*JobState=\([A-Z_]*\).*/\1/p' | head -1)
    case $mstate in COMPLETED | FAILED | CANCELLED | TIMEOUT | NODE_FAIL | OUT_OF_MEMORY) break ;; esac
    sleep 1
done
check "the merge job completed (state ${mstate:-unknown})" test "$mstate" = COMPLETED
tasks=$(scontrol show job "$ARRAY" 2>/dev/null | grep -c 'JobState=COMPLETED')
check "all 4 array tasks completed ($tasks)" test "$tasks" -eq 4
mapsstate=$(scontrol show job "$MAPS" 2>/dev/null | sed -n 's/.*JobState=\([A-Z_]*\).*/\1/p' | head -1)
check "the photon job completed before the array ($mapsstate)" test "$mapsstate" = COMPLETED
check "the photon job wrote the maps file" test -s "$TMP/work/frame.exr.tiles/maps.pmaps"
# every band's EXR says the maps were reused from the file, i.e. no task traced photons
reused=0
for t in "$TMP/work/frame.exr.tiles"/tile-*.exr; do
    grep -qa "photon maps reused (built by file" "$t" && reused=$((reused + 1))
done
check "all 4 tasks rendered with the photon job's maps, none traced ($reused)" test "$reused" -eq 4
ntiles=$(ls "$TMP/work/frame.exr.tiles"/tile-*.exr 2>/dev/null | wc -l)
check "4 tiles written" test "$ntiles" -eq 4
if [ -f "$TMP/work/frame.exr" ]; then
    check "the Slurm-merged frame equals the whole render (every layer, bit for bit)" same_exr "$TMP/work/frame.exr" "$TMP/whole.exr"
else
    bad "the merged frame exists"
    for f in "$TMP/work/frame.exr.logs"/*; do [ -f "$f" ] && { echo "--- $f"; tail -5 "$f"; }; done
fi

summary
