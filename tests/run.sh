#!/bin/sh
# Runs every test program and script; each prints TAP-like lines ("ok - name" or
# "not ok - name: why"). Ends with the line "N passed, N failed"; exits 1 on any failure.
BUILD=${1:-build}
export DRILLDYN_BIN="$BUILD/drilldyn"
# the thesis cases are the project's own fixtures (tests/cases); DRILLDYN_CASES=DIR overrides
export DRILLDYN_CASES="${DRILLDYN_CASES:-$(cd "$(dirname "$0")/.." && pwd)/tests/cases}"
if [ -n "${SANITIZE:-}" ]; then
  # Sanitizer builds: waits on the server stretch (tests/http/drilldyn_http.py), and a
  # deliberate SIGSEGV in a worker stays a signal (as in production) instead of becoming an
  # ASan report with exit status 1; real memory errors are still reported by ASan.
  export DRILLDYN_TEST_SLOW="${DRILLDYN_TEST_SLOW:-4}"
  export ASAN_OPTIONS="${ASAN_OPTIONS:-handle_segv=0:detect_leaks=1}"
  export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1}"
fi
log=$(mktemp)
status=0
run() {
  name=$1; shift
  start=$(date +%s)
  if ! timeout "${TEST_TIMEOUT:-600}" "$@" >"$log.one" 2>"$log.err"; then
    if ! grep -q '^not ok' "$log.one"; then
      echo "not ok - $name: exited with status $? $(tail -n 3 "$log.err" | tr '\n' ' ')" >>"$log.one"
    fi
  fi
  cat "$log.one"
  cat "$log.one" >>"$log"
  grep -q '^not ok' "$log.one" && sed -n '1,40p' "$log.err" >&2
  echo "# $name: $(( $(date +%s) - start )) s"
}
for t in "$BUILD"/tests/engine/test_* "$BUILD"/tests/api/test_*; do
  [ -x "$t" ] || continue
  run "$(basename "$t")" "$t"
done
# the store conformance suite, SQLite and (its own throw-away cluster) PostgreSQL
run store_conformance python3 tests/store/run_store.py "$BUILD"
for t in tests/http/test_*.py; do
  [ -f "$t" ] || continue
  run "$(basename "$t")" python3 "$t"
done
if [ -f tests/fuzz/run.sh ] && [ -z "${NO_FUZZ:-}" ]; then
  run fuzz sh tests/fuzz/run.sh "$BUILD" "${FUZZ_SECONDS:-20}"
fi
for t in tests/browser/test_*.mjs; do
  [ -f "$t" ] || continue
  run "$(basename "$t")" node "$t"
done
passed=$(grep -c '^ok' "$log")
failed=$(grep -c '^not ok' "$log")
rm -f "$log" "$log.one" "$log.err"
echo "$passed passed, $failed failed"
[ "$failed" -eq 0 ] && [ "$passed" -gt 0 ]
