#!/bin/sh
# Installs the Debian packages drilldyn needs when any is missing (run as root on Debian 12).
PKGS="build-essential pkg-config libmicrohttpd-dev libjansson-dev liblapacke-dev libopenblas-dev \
libfftw3-dev libsqlite3-dev sqlite3 libpq-dev postgresql nettle-dev libgnutls28-dev python3 python3-yaml curl clang libclang-rt-14-dev"
missing=""
for p in $PKGS; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing="$missing $p"
done
[ -z "$missing" ] && exit 0
echo "deps: installing$missing"
SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO=sudo
$SUDO apt-get update -qq || exit 1
DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends $missing >/dev/null || exit 1
