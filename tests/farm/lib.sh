# tests/farm/lib.sh — shell helpers shared by the render-farm tests (tests/integration/
# test_farm.sh and tests/farm/test_*.sh): pass/fail counters, free loopback ports, starting N
# photond nodes with their own data dirs, JSON field access (python3, no jq), submitting and
# waiting for jobs with bounded waits, and comparing two EXRs layer by layer for bit-identity.
# Source it after setting ROOT (the source tree) and TMP (a private temporary directory);
# call farm_cleanup from the caller's EXIT trap.

PHOTOND=${PHOTOND:-$ROOT/bin/photond}
PHOTON=${PHOTON:-$ROOT/bin/photon}
PASS=0 FAIL=0 SKIP=0
NODE_PIDS=()   # index i: pid of node n$((i+1)), "" once stopped
NODE_PORTS=()

ok() { PASS=$((PASS + 1)); echo "ok   $*"; }
bad() { FAIL=$((FAIL + 1)); echo "FAIL $*"; }
skip() { SKIP=$((SKIP + 1)); echo "SKIP $*"; }
check() { # check DESC COMMAND...
    local d=$1
    shift
    if "$@"; then ok "$d"; else bad "$d"; fi
}
summary() { # the last line run-integration.sh reads; exit status 1 on any failure
    echo "$PASS passed, $FAIL failed${SKIP:+, $SKIP skipped}"
    [ "$FAIL" -eq 0 ]
}

free_port() { python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1]); s.close()'; }

# jget FILE 'd["a"]["b"]' prints the value ("" on any error)
jget() { python3 -c 'import json,sys
try:
    d=json.load(open(sys.argv[1])); v=eval(sys.argv[2])
    print(json.dumps(v) if isinstance(v,(dict,list,bool)) or v is None else v)
except Exception: print("")' "$1" "$2"; }

wait_http() { # wait_http URL TRIES: until URL answers 200 (0.1 s apart)
    local i
    for i in $(seq 1 "$2"); do
        curl -sf -o /dev/null --max-time 1 "$1" && return 0
        sleep 0.1
    done
    return 1
}

start_nodes() { # start_nodes N [photond options...]: nodes n1..nN on free ports, 1 thread each
    local n=$1 i port
    shift
    for i in $(seq 1 "$n"); do
        port=$(free_port)
        mkdir -p "$TMP/node$i"
        "$PHOTOND" --listen 127.0.0.1 --port "$port" --threads 1 --node "n$i" --data-dir "$TMP/node$i" \
            --scenes "$ROOT/scenes" --cache-mb 256 "$@" 2>>"$TMP/node$i.log" &
        NODE_PIDS[i - 1]=$!
        NODE_PORTS[i - 1]=$port
    done
    for i in $(seq 1 "$n"); do
        if ! wait_http "http://127.0.0.1:${NODE_PORTS[i - 1]}/v1/health" 100; then
            echo "node n$i did not come up; log:"
            tail -20 "$TMP/node$i.log"
            return 1
        fi
    done
}

start_node() { # start_node I [photond options...]: node nI alone on a free port (NODE_PORTS[I-1])
    local i=$1 port
    shift
    port=$(free_port)
    mkdir -p "$TMP/node$i"
    "$PHOTOND" --listen 127.0.0.1 --port "$port" --threads 1 --node "n$i" --data-dir "$TMP/node$i" \
        --scenes "$ROOT/scenes" --cache-mb 256 "$@" 2>>"$TMP/node$i.log" &
    NODE_PIDS[i - 1]=$!
    NODE_PORTS[i - 1]=$port
    wait_http "http://127.0.0.1:$port/v1/health" 100 || { echo "node n$i did not come up; log:"; tail -20 "$TMP/node$i.log"; return 1; }
}

stop_node() { # stop_node I (1-based): kill -9, as a crashed machine
    local p=${NODE_PIDS[$1 - 1]}
    [ -n "$p" ] || return 0
    kill -9 "$p" 2>/dev/null
    wait "$p" 2>/dev/null
    NODE_PIDS[$1 - 1]=""
}

farm_cleanup() {
    local i
    for i in "${!NODE_PIDS[@]}"; do [ -n "${NODE_PIDS[i]}" ] && kill -9 "${NODE_PIDS[i]}" 2>/dev/null; done
    wait 2>/dev/null
}

# post BASE JSON [curl args...]: sets CODE and ID (body in $TMP/post.json)
post() {
    local base=$1 body=$2
    shift 2
    CODE=$(curl -s -o "$TMP/post.json" -w '%{http_code}' --max-time 20 -H 'Content-Type: application/json' \
        --data-binary "$body" "$@" "$base/v1/jobs")
    ID=$(jget "$TMP/post.json" 'd["id"]')
}

# wait_done BASE ID SECONDS: long-polls until the job is done (0) or failed/cancelled/timeout (1);
# the final document is in $TMP/job.json
wait_done() {
    local base=$1 id=$2 end=$((SECONDS + $3)) st
    while [ $SECONDS -lt $end ]; do
        curl -s -o "$TMP/job.json" --max-time 15 "$base/v1/jobs/$id?wait=5"
        st=$(jget "$TMP/job.json" 'd["state"]')
        case $st in
        done) return 0 ;;
        failed | cancelled)
            echo "job $id $st: $(jget "$TMP/job.json" 'd["error"]')"
            return 1
            ;;
        esac
        sleep 0.1
    done
    echo "job $id: not done after $3 s (state ${st:-?})"
    return 1
}

# same_exr A B [LAYERS]: every layer of A equals B's bit for bit (photon diff: largest absolute
# error exactly 0 and no NaN/Inf); LAYERS defaults to the five layers of path and photonmap
same_exr() {
    local a=$1 b=$2 l
    for l in ${3:-beauty direct specular caustic indirect}; do
        if ! "$PHOTON" diff "$a" "$b" --layer "$l" --max-rmse 0 --json >"$TMP/diff.json" 2>&1 ||
            [ "$(jget "$TMP/diff.json" 'd["max_abs_err"]')" != "0" ]; then
            echo "layer $l of $a and $b differ: $(tr -d '\n' <"$TMP/diff.json")"
            return 1
        fi
    done
}
