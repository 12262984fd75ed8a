#!/bin/sh
# make bench only: nginx (the static-file baseline of the cached result GET, bench/bench_result_http.py).
# Not part of make deps: make test never needs it. Skipped quietly where it cannot be installed.
command -v nginx >/dev/null 2>&1 || [ -x /usr/sbin/nginx ] && exit 0
[ "$(id -u)" -ne 0 ] && { echo "deps-bench: nginx missing (apt-get install nginx-light as root for the baseline)"; exit 0; }
echo "deps-bench: installing nginx-light"
apt-get update -qq >/dev/null 2>&1
DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends nginx-light >/dev/null 2>&1 ||
  echo "deps-bench: nginx-light could not be installed; the bench runs without its baseline"
exit 0
