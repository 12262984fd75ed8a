#!/bin/sh
# make bench: every bench program, then the HTTP throughput bench against a live server.
BUILD=${1:-build}
for b in "$BUILD"/bench/*; do
  # bench_store needs a store URL: bench_nodes.py runs it against both backends
  [ -x "$b" ] && [ "$(basename "$b")" != bench_store ] && "$b"
done
[ -f bench/bench_nodes.py ] && DRILLDYN_BIN="$BUILD/drilldyn" python3 bench/bench_nodes.py "$BUILD"
[ -f bench/http_bench.py ] && DRILLDYN_BIN="$BUILD/drilldyn" python3 bench/http_bench.py
[ -f bench/pool_bench.py ] && DRILLDYN_BIN="$BUILD/drilldyn" python3 bench/pool_bench.py
[ -f bench/bench_result_http.py ] && DRILLDYN_BIN="$BUILD/drilldyn" python3 bench/bench_result_http.py
[ -f bench/bench_upload.py ] && DRILLDYN_BIN="$BUILD/drilldyn" python3 bench/bench_upload.py
[ -f bench/bench_whirlid_http.py ] && DRILLDYN_BIN="$BUILD/drilldyn" python3 bench/bench_whirlid_http.py
exit 0
