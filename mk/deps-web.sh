#!/bin/sh
# Installs what the dashboard and its browser tests need, on Debian 12 as root (or with sudo):
# Debian's chromium (never a downloaded browser), node and npm, the pinned npm packages of
# package.json/package-lock.json (uplot, playwright-core) by `npm ci`, and copies uPlot's
# built files into static/vendor/, where the server serves them (server/static.c).
# Idempotent and quick when everything is present: it only checks versions and compares files.
set -e
cd "$(dirname "$0")/.."
SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO=sudo

missing=""
for p in chromium nodejs; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing="$missing $p"
done
command -v npm >/dev/null 2>&1 || missing="$missing npm"
if [ -n "$missing" ]; then
  echo "deps-web: installing$missing"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends $missing >/dev/null
fi

# npm packages at the versions of the lock file; npm ci only when one is missing or differs.
want() { node -e 'const l=require("./package-lock.json");process.stdout.write(l.packages["node_modules/"+process.argv[1]].version)' "$1"; }
have() { node -e 'try{process.stdout.write(require("./node_modules/"+process.argv[1]+"/package.json").version)}catch(e){}' "$1"; }
for m in uplot playwright-core; do
  if [ "$(want $m)" != "$(have $m)" ]; then
    echo "deps-web: npm ci (need $m $(want $m))"
    npm ci --no-audit --no-fund --ignore-scripts --loglevel=error
    break
  fi
done

mkdir -p static/vendor
for f in uPlot.iife.min.js uPlot.min.css; do
  cmp -s "node_modules/uplot/dist/$f" "static/vendor/$f" || cp "node_modules/uplot/dist/$f" "static/vendor/$f"
done
