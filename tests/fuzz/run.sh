#!/bin/sh
# tests/fuzz/run.sh BUILD SECONDS: builds the libFuzzer targets (fuzz_logfile, fuzz_request)
# with clang -fsanitize=fuzzer,address,undefined from the engine/ and api/ sources into
# BUILD/fuzz/, then runs each for SECONDS seconds (-max_total_time) with -max_len=65536 on a
# copy of its seed corpus (tests/fuzz/corpus_*; the copy takes the new inputs, the seeds in the
# tree stay as they are). Exits non-zero when a target crashes, leaks, trips UBSan or does not
# build; the reproducer is left as BUILD/fuzz/<target>-crash-* (or leak-*, timeout-*).
# Needs clang and its fuzzer runtime (Debian: clang-14, libclang-rt-14-dev).
set -u
BUILD=${1:-build}
SECONDS_EACH=${2:-60}
ROOT=$(cd "$(dirname "$0")/../.." && pwd)
OUT="$BUILD/fuzz"
CC=${FUZZ_CC:-clang}
PKGS="jansson nettle lapacke openblas fftw3"
mkdir -p "$OUT/obj"
command -v "$CC" >/dev/null 2>&1 ||
  { echo "not ok - fuzz: $CC not found (Debian: apt-get install clang-14 libclang-rt-14-dev)"; exit 2; }

SAN="-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer"
# glibc defines CMPLX only for GCC >= 4.7 (clang says it is GCC 4.2): give clang the builtin.
CMPLX_DEF="-DCMPLX(x,y)=__builtin_complex((double)(x),(double)(y))"
CFLAGS="-std=c11 -D_GNU_SOURCE -O1 -g $SAN -pthread $(pkg-config --cflags $PKGS) -I$ROOT/engine -I$ROOT/api"
LIBS="$(pkg-config --libs $PKGS) -lm -lpthread"

# The libraries: every engine/*.c and api/*.c, instrumented for coverage (fuzzer-no-link).
objs=""
for src in "$ROOT"/engine/*.c "$ROOT"/api/*.c; do
  o="$OUT/obj/$(basename "$(dirname "$src")")_$(basename "$src" .c).o"
  if [ ! -f "$o" ] || [ "$src" -nt "$o" ] || [ "$0" -nt "$o" ] ||
     [ -n "$(find "$ROOT/engine" "$ROOT/api" -name '*.h' -newer "$o" | head -n 1)" ]; then
    $CC $CFLAGS "$CMPLX_DEF" -fsanitize=fuzzer-no-link -c "$src" -o "$o" ||
      { echo "not ok - fuzz: $src does not build with $CC"; exit 2; }
  fi
  objs="$objs $o"
done

status=0
for t in fuzz_logfile fuzz_request; do
  corpus=${t#fuzz_}
  $CC $CFLAGS -fsanitize=fuzzer -o "$OUT/$t" "$ROOT/tests/fuzz/$t.c" $objs $LIBS ||
    { echo "not ok - fuzz: $t does not build with $CC"; exit 2; }
  rm -rf "$OUT/corpus_$corpus" "$OUT/$t"-*
  mkdir -p "$OUT/corpus_$corpus"
  cp "$ROOT/tests/fuzz/corpus_$corpus"/* "$OUT/corpus_$corpus"/
  echo "# $t: ${SECONDS_EACH} s"
  # -rss_limit_mb: the parser's caps keep a 64 KiB input far below it; -timeout: one input
  # taking seconds is a finding too (a loop without a cap).
  if ASAN_OPTIONS=detect_leaks=1:abort_on_error=0 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
     "$OUT/$t" -max_total_time="$SECONDS_EACH" -max_len=65536 -timeout=10 -rss_limit_mb=2048 \
       -print_final_stats=1 -artifact_prefix="$OUT/$t-" "$OUT/corpus_$corpus" >"$OUT/$t.log" 2>&1; then
    echo "ok - $t: $(grep -E '^stat::number_of_executed_units' "$OUT/$t.log" | awk '{print $2}') executions, no crash"
  else
    status=1
    echo "not ok - $t: crashed (log $OUT/$t.log, reproducer $(ls "$OUT/$t"-* 2>/dev/null | head -n 1))"
    grep -E 'ERROR|SUMMARY|runtime error|#[0-9] ' "$OUT/$t.log" | head -n 20 >&2
  fi
done
exit $status
