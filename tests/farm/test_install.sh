#!/usr/bin/env bash
# test_install.sh — `make install PREFIX=TMP/prefix DESTDIR=` (mk/install.mk) into a temporary
# prefix: the files are where the docs say, the installed photond finds its dashboard and scenes
# from its own prefix and renders, the installed photon renders and merges, the systemd unit has
# @PREFIX@ filled in and the hardening it promises and passes `systemd-analyze verify` without a
# warning (skipped, and said so, where systemd-analyze is missing); `make uninstall` removes it.
# Run by `make test-farm`.
set -u
cd "$(dirname "$0")/../.." || exit 2
ROOT=$PWD
TMP=$(mktemp -d "${TMPDIR:-/tmp}/photond-install.XXXXXX")
. "$ROOT/tests/farm/lib.sh"
DPID=""
trap '[ -n "$DPID" ] && kill -9 "$DPID" 2>/dev/null; wait 2>/dev/null; rm -rf "$TMP"' EXIT

P=$TMP/prefix
make --no-print-directory install PREFIX="$P" DEFAULTS_DIR="$TMP/etc/default" >"$TMP/install.log" 2>&1
check "make install PREFIX=... succeeds" test $? -eq 0 || tail -20 "$TMP/install.log"
for f in bin/photon bin/photond share/photond/scenes/cornell-diffuse.json share/photond/web/index.html \
    share/photond/deploy/nginx/gen-nginx-conf.sh share/photond/deploy/slurm/submit-frame.sh \
    share/photond/deploy/slurm/photon-tile.sbatch share/doc/photond/README.md lib/systemd/system/photond.service; do
    [ -e "$P/$f" ] || bad "installed $f"
done
ok "installed files are in place"
check "/etc/default/photond written (DEFAULTS_DIR)" test -f "$TMP/etc/default/photond"

UNIT=$P/lib/systemd/system/photond.service
check "unit: @PREFIX@ replaced" grep -q "^ExecStart=$P/bin/photond " "$UNIT"
missing=""
for k in DynamicUser=yes StateDirectory=photond ProtectSystem=strict NoNewPrivileges=yes MemoryMax= Restart=on-failure \
    PrivateTmp=yes ProtectHome=yes CapabilityBoundingSet= "--data-dir /var/lib/photond"; do
    grep -q -- "$k" "$UNIT" || missing="$missing $k"
done
check "unit: hardening and restart settings present${missing:+ (missing:$missing)}" test -z "$missing"
if command -v systemd-analyze >/dev/null; then
    systemd-analyze verify "$UNIT" >"$TMP/verify.log" 2>&1
    rc=$?
    if [ $rc -eq 0 ] && [ ! -s "$TMP/verify.log" ]; then ok "systemd-analyze verify: clean"
    else bad "systemd-analyze verify (exit $rc): $(cat "$TMP/verify.log")"; fi
else
    skip "systemd-analyze is not installed: the unit is not verified here"
fi

# The installed daemon: dashboard and scenes from its own prefix, no options.
PORT=$(free_port)
(cd "$TMP" && exec "$P/bin/photond" --port "$PORT" --threads 1 --data-dir "$TMP/data" \
    --scenes "$P/share/photond/scenes" 2>"$TMP/daemon.log") &
DPID=$!
if wait_http "http://127.0.0.1:$PORT/v1/health" 100; then
    check "installed photond serves the dashboard from PREFIX/share/photond/web" grep -Eq "web dashboard: ($P/bin/../|$(realpath "$P")/)share/photond/web" "$TMP/daemon.log"
    code=$(curl -s -o /dev/null -w '%{http_code}' "http://127.0.0.1:$PORT/")
    check "GET / (dashboard) is 200" test "$code" = 200
    post "http://127.0.0.1:$PORT" '{"scene_name": "cornell-diffuse", "image": {"width": 16, "height": 16}, "render": {"integrator": "direct", "spp": 1}}'
    check "installed photond renders an installed scene" wait_done "http://127.0.0.1:$PORT" "$ID" 60
else
    bad "installed photond starts: $(tail -5 "$TMP/daemon.log")"
fi
"$P/bin/photon" render "$P/share/photond/scenes/cornell-diffuse.json" -o "$TMP/a.exr" --split 0/2 --spp 1 \
    --set image.width=16 --set image.height=16 --quiet &&
    "$P/bin/photon" render "$P/share/photond/scenes/cornell-diffuse.json" -o "$TMP/b.exr" --split 1/2 --spp 1 \
        --set image.width=16 --set image.height=16 --quiet &&
    "$P/bin/photon" merge -q -o "$TMP/ab.exr" "$TMP/a.exr" "$TMP/b.exr"
check "installed photon renders --split and merges" test $? -eq 0

make --no-print-directory uninstall PREFIX="$P" >/dev/null 2>&1
check "make uninstall removes the binaries and share/photond" test ! -e "$P/bin/photond" -a ! -e "$P/share/photond"

summary
