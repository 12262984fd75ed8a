#!/bin/sh
# mk/nginx.sh: prints the path of an nginx binary for the deployment test and the bench,
# fetching one when the machine has none: Debian's nginx package is downloaded and
# unpacked into build/tools (apt-get download + dpkg-deb -x), never installed, so no system
# service is started or enabled on the machine. Exits 1 (with the reason on stderr) when
# none can be had. Usage: sh mk/nginx.sh [BUILD]
BUILD=${1:-build}
if command -v nginx >/dev/null 2>&1; then
  command -v nginx
  exit 0
fi
dir="$BUILD/tools/nginx"
bin="$dir/usr/sbin/nginx"
if [ ! -x "$bin" ]; then
  mkdir -p "$dir/deb" || exit 1
  ( cd "$dir/deb" && apt-get download -qq nginx >/dev/null 2>&1 ) ||
    { [ "$(id -u)" -eq 0 ] && apt-get update -qq && ( cd "$dir/deb" && apt-get download -qq nginx ); } ||
    { echo "mk/nginx.sh: cannot download Debian's nginx package" >&2; exit 1; }
  dpkg-deb -x "$dir"/deb/nginx_*.deb "$dir" || exit 1
fi
[ -x "$bin" ] || { echo "mk/nginx.sh: no nginx in the nginx package" >&2; exit 1; }
echo "$(cd "$(dirname "$bin")" && pwd)/nginx"
