#!/usr/bin/env bash
# auto_compare.sh — the `auto` integrator against path, photonmap and sppm at equal time budgets
# (issue 16 item 4; docs/BENCHMARKS.md "auto"): every scene x budget x method renders once with
# `photon render --set render.stop.max_seconds=B`, and build/bench/exr_compare measures RMSE
# against the scene's reference. For auto also its choice and the pilot's wall time (from the
# decisions). One CSV row per render on stdout:
#   scene,budget,method,total_s,rmse,energy,choice,pilot_s
# Usage: tests/bench/auto_compare.sh [--methods "auto path photonmap sppm"] [--budgets "5 20"] [SCENE...]
# SCENE is real-NAME (scenes/bench-real/NAME.json at 128x128, ref tests/bench/ref/real-NAME.exr)
# or cornell-NAME (scenes/cornell-NAME.json at 256x256, ref tests/bench/ref/cornell-NAME.exr).
set -u
ROOT=$(cd "$(dirname "$0")/../.." && pwd)
PHOTON=${PHOTON:-$ROOT/bin/photon}
CMP=${CMP:-$ROOT/build/bench/exr_compare}
METHODS="auto path photonmap sppm"
BUDGETS="5 20"
while [ $# -gt 0 ]; do
    case "$1" in
    --methods) METHODS=$2; shift 2 ;;
    --budgets) BUDGETS=$2; shift 2 ;;
    *) break ;;
    esac
done
SCENES=${*:-"real-floor real-glass real-gap real-metal real-window cornell-diffuse cornell-empty cornell-specular"}
OUT=${OUT:-$(mktemp -d)}
mkdir -p "$OUT"
echo "scene,budget,method,total_s,rmse,energy,choice,pilot_s"
for sc in $SCENES; do
    case "$sc" in
    real-*) json=$ROOT/scenes/bench-real/${sc#real-}.json ;;
    *) json=$ROOT/scenes/$sc.json ;;
    esac
    ref=$ROOT/tests/bench/ref/$sc.exr
    for b in $BUDGETS; do
        for m in $METHODS; do
            o=$OUT/$sc-$b-$m.exr
            # REUSE=1: measure renders already in $OUT again (no rendering)
            [ "${REUSE:-0}" = 1 ] && [ -f "$o" ] ||
                nice "$PHOTON" render "$json" -o "$o" --integrator "$m" --set render.stop.max_seconds="$b" >"$OUT/$sc-$b-$m.log" 2>&1
            total=$(sed -n 's/^time: total \([0-9.]*\) s.*/\1/p' "$OUT/$sc-$b-$m.log" | head -1)
            read -r rmse energy < <(python3 - "$CMP" "$o" "$ref" <<'PY'
import json, subprocess, sys
r = subprocess.run([sys.argv[1], sys.argv[2], sys.argv[3]], capture_output=True, text=True)
try:
    d = json.loads(r.stdout)
    b = d["layers"]["beauty"]
    print(b.get("rmse", "nan"), b.get("ratio", "nan"))
except Exception:
    print("nan nan")
PY
)
            choice=$(sed -n 's/^decision: auto: chose \([a-z-]*\).*/\1/p' "$OUT/$sc-$b-$m.log" | head -1)
            pilot=$(sed -n 's/^decision: auto: pilot wall time \([0-9.]*\) s.*/\1/p' "$OUT/$sc-$b-$m.log" | head -1)
            printf '%s,%s,%s,%s,%s,%s,%s,%s\n' "$sc" "$b" "$m" "${total:-nan}" "$rmse" "$energy" "${choice:-}" "${pilot:-}"
        done
    done
done
