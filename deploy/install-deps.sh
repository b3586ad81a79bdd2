#!/bin/sh
# install-deps.sh — install the Debian packages photond builds and tests with, if missing.
# Idempotent and quiet: apt-get update runs only when something is missing.
set -e
PKGS="build-essential pkg-config clang libembree-dev libopenexr-dev libopenimageio-dev \
libmicrohttpd-dev libjansson-dev libassimp-dev libcurl4-openssl-dev libcmocka-dev nettle-dev libarchive-dev \
curl python3 ${PHOTON_EXTRA_PKGS:-}"
missing=""
for p in $PKGS; do
    if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
        missing="$missing $p"
    fi
done
[ -z "$missing" ] && exit 0
if [ "$(id -u)" -ne 0 ]; then
    echo "install-deps: missing packages:$missing (run as root, or install them)" >&2
    exit 1
fi
echo "install-deps: installing$missing"
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq
apt-get install -y -qq --no-install-recommends $missing >/dev/null
