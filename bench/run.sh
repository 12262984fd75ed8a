#!/bin/sh
# make bench: every bench program, then the HTTP throughput bench against a live server.
BUILD=${1:-build}
for b in "$BUILD"/bench/*; do
  [ -x "$b" ] && "$b"
done
[ -f bench/http_bench.py ] && DRILLDYN_BIN="$BUILD/drilldyn" python3 bench/http_bench.py
[ -f bench/pool_bench.py ] && DRILLDYN_BIN="$BUILD/drilldyn" python3 bench/pool_bench.py
[ -f bench/bench_upload.py ] && DRILLDYN_BIN="$BUILD/drilldyn" python3 bench/bench_upload.py
[ -f bench/bench_whirlid_http.py ] && DRILLDYN_BIN="$BUILD/drilldyn" python3 bench/bench_whirlid_http.py
exit 0
