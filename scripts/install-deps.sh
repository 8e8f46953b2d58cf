#!/bin/sh
# Installs the Debian packages midframe needs to build and test, when they are
# missing. As root it uses apt-get; otherwise it names what to install.
set -eu
packages="cmake make gcc libc6-dev libcmocka-dev libjansson-dev libstb-dev libgif-dev pkg-config jq"
# Optional: python3-scipy (benchmark comparison), clang (fuzzing), valgrind (leak checks).
if [ "${MF_EXTRA_PACKAGES:-}" != "" ]; then
    packages="$packages $MF_EXTRA_PACKAGES"
fi
missing=""
for p in $packages; do
    if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
        missing="$missing $p"
    fi
done
[ -z "$missing" ] && exit 0
if [ "$(id -u)" -ne 0 ]; then
    echo "midframe: missing build dependencies:$missing" >&2
    echo "install them with: sudo apt-get install$missing" >&2
    exit 1
fi
echo "installing:$missing" >&2
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq
apt-get install -y -qq --no-install-recommends $missing >/dev/null
