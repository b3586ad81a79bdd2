# tests/integration/lib.sh — the preamble every integration script shares: the source tree
# and binaries, a private temporary directory removed on exit, the ok/bad/skip counters and
# the last line run-integration.sh reads, bounded command runs, JSON field access (python3, no
# jq), and one photond on a free loopback port (start, stop, requests, job waits). Daemons it
# started are killed on exit. exr_meta reads an EXR's metadata.
#
#   . "$(dirname "$0")/lib.sh"
#   lib_init NAME [TOOL...]   # cd to the tree; TMP=/tmp/NAME.XXXXXX; requires the TOOLs
#   lib_need BINARY...        # exit "0 passed, 1 failed" unless each is built
#   ... ok/bad/check ...
#   summary [LABEL]           # "[LABEL: ]N passed, M failed[, K skipped]"; status 1 on any failure
#
# A script adds its own clean-up with lib_on_exit 'COMMAND' (run before TMP is removed).

set -u
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
PHOTON=${PHOTON:-$ROOT/bin/photon}
PHOTOND=${PHOTOND:-$ROOT/bin/photond}   # override to test another build (e.g. with sanitizers)
PASS=0 FAIL=0 SKIP=0
PID="" PID2=""
LIB_NAME=test
LIB_ON_EXIT=()

lib_cleanup() {
    local c
    for c in "${LIB_ON_EXIT[@]}"; do eval "$c"; done
    [ -n "$PID" ] && kill -9 "$PID" 2>/dev/null
    [ -n "$PID2" ] && kill -9 "$PID2" 2>/dev/null
    wait 2>/dev/null
    [ -n "${TMP:-}" ] && rm -rf "$TMP"
}
lib_on_exit() { LIB_ON_EXIT+=("$1"); }

lib_fail_setup() { # lib_fail_setup MESSAGE: a setup failure is one failed check
    echo "$LIB_NAME: $*"
    echo "0 passed, 1 failed"
    exit 1
}

lib_init() { # lib_init NAME [TOOL...]
    LIB_NAME=$1
    shift
    cd "$ROOT" || exit 2
    local tool
    for tool in "$@"; do
        command -v "$tool" >/dev/null || lib_fail_setup "$tool is required"
    done
    TMP=$(mktemp -d "${TMPDIR:-/tmp}/$LIB_NAME.XXXXXX")
    DATA=$TMP/data
    trap lib_cleanup EXIT
}

lib_need() { # lib_need BINARY...
    local b
    for b in "$@"; do [ -x "$b" ] || lib_fail_setup "$b is not built"; done
}

ok() { PASS=$((PASS + 1)); echo "ok   $*"; }
bad() { FAIL=$((FAIL + 1)); echo "FAIL $*"; }
skip() { SKIP=$((SKIP + 1)); echo "SKIP $*"; }
check() { # check DESC COND...
    local d=$1
    shift
    if "$@"; then ok "$d"; else bad "$d"; fi
}
summary() { # summary [LABEL]: "[LABEL: ]N passed, M failed[, K skipped]"
    local l=${1:+$1: }
    if [ "$SKIP" -gt 0 ]; then echo "$l$PASS passed, $FAIL failed, $SKIP skipped"; else echo "$l$PASS passed, $FAIL failed"; fi
    [ "$FAIL" = 0 ]
}

# run EXPECTED_RC DESC CMD...: runs CMD (bounded by RUN_TIMEOUT s, default 120) with stdout in
# $TMP/out and stderr in $TMP/err, checks the exit status (left in RC)
RC=0
run() {
    local want=$1 d=$2
    shift 2
    timeout "${RUN_TIMEOUT:-120}" "$@" >"$TMP/out" 2>"$TMP/err"
    RC=$?
    if [ "$RC" = "$want" ]; then ok "$d (exit $RC)"; else
        bad "$d (exit $RC, expected $want)"
        head -5 "$TMP/err" | sed 's/^/     stderr: /'
    fi
}
has() { grep -q -- "$1" "$2"; }
is_exr() { python3 -c 'import sys; sys.exit(open(sys.argv[1],"rb").read(4)!=b"\x76\x2f\x31\x01")' "$1" 2>/dev/null; }
is_png() { python3 -c 'import sys; sys.exit(open(sys.argv[1],"rb").read(8)!=b"\x89PNG\r\n\x1a\n")' "$1" 2>/dev/null; }

# jq-like access: jget FILE 'd["a"]["b"]'  (prints "" on any error)
jget() { python3 -c 'import json,sys
try:
    d=json.load(open(sys.argv[1])); v=eval(sys.argv[2])
    print(json.dumps(v) if isinstance(v,(dict,list,bool)) or v is None else v)
except Exception: print("")' "$1" "$2"; }

# exr_meta FILE KEY: the string attribute KEY (photond writes the film's metadata as
# "photond:KEY") of an EXR's first header, read from the file format itself (OpenEXR's header:
# name NUL type NUL int32 size value..., ended by an empty name); status 1 if it is not there.
exr_meta() { python3 -c 'import struct,sys
b=open(sys.argv[1],"rb").read()
if b[:4]!=b"\x76\x2f\x31\x01": sys.exit(1)
i=8
while i<len(b) and b[i]!=0:
    j=b.index(0,i); k=b.index(0,j+1); n=struct.unpack("<i",b[k+1:k+5])[0]
    if b[i:j].decode()==sys.argv[2] and b[j+1:k]==b"string": print(b[k+5:k+5+n].decode()); sys.exit(0)
    i=k+5+n
sys.exit(1)' "$1" "$2" 2>/dev/null; }

free_port() { python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1]); s.close()'; }

# ---- one photond ----
# start_daemon [extra options...]: photond on a free loopback port with data dir $DATA, the
# bundled scenes and the options in the array DAEMON_OPTS (set it before); sets PORT, BASE, PID.
# Status 1 (and the log's tail) if it does not answer /v1/health within 10 s.
PORT="" BASE=""
DAEMON_OPTS=()
start_daemon() {
    PORT=$(free_port)
    BASE="http://127.0.0.1:$PORT"
    "$PHOTOND" --listen 127.0.0.1 --port "$PORT" --threads 2 --data-dir "$DATA" --scenes "$ROOT/scenes" \
        ${DAEMON_OPTS[@]+"${DAEMON_OPTS[@]}"} "$@" 2>>"$TMP/daemon.log" &
    PID=$!
    for _ in $(seq 1 100); do
        curl -s -o /dev/null --max-time 1 "$BASE/v1/health" && return 0
        sleep 0.1
    done
    echo "daemon did not come up; log:"
    tail -20 "$TMP/daemon.log"
    return 1
}
# stop_daemon: SIGTERM, up to 10 s for a clean exit, then SIGKILL
stop_daemon() {
    [ -n "$PID" ] || return 0
    kill -TERM "$PID" 2>/dev/null
    for _ in $(seq 1 100); do kill -0 "$PID" 2>/dev/null || break; sleep 0.1; done
    kill -9 "$PID" 2>/dev/null
    wait "$PID" 2>/dev/null
    PID=""
}

# req METHOD PATH [curl args...]: sets CODE, body in $TMP/body, headers in $TMP/hdr
req() {
    local m=$1 p=$2
    shift 2
    CODE=$(curl -s -X "$m" -o "$TMP/body" -D "$TMP/hdr" -w '%{http_code}' --max-time 20 "$@" "$BASE$p")
}
post_job() { # post_job JSON [curl args...] -> CODE, ID
    local body=$1
    shift
    req POST /v1/jobs -H 'Content-Type: application/json' --data-binary "$body" "$@"
    ID=$(jget "$TMP/body" 'd["id"]')
}
state_of() { req GET "/v1/jobs/$1"; jget "$TMP/body" 'd["state"]'; }
# wait_for ID SECONDS STATE... : long-polls until the state is one of STATE (echoes the final
# state; the last status is in $TMP/w.json)
wait_for() {
    local id=$1 secs=$2 st=""
    shift 2
    local deadline=$((SECONDS + secs))
    while [ $SECONDS -lt $deadline ]; do
        curl -s -o "$TMP/w.json" --max-time 5 "$BASE/v1/jobs/$id?wait=2"
        st=$(jget "$TMP/w.json" 'd["state"]')
        for want in "$@"; do [ "$st" = "$want" ] && { echo "$st"; return 0; }; done
    done
    echo "$st"
    return 1
}
