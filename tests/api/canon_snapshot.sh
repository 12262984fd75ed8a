#!/bin/sh
# tests/api/canon_snapshot.sh [BASE]: proves a change to api/ keeps what api_job_prepare makes of
# every request: canonical text, cache key, error status, code and path (messages may differ).
# Builds tests/api/canon_snapshot.c against BASE (default HEAD, from git archive, in a temp
# folder) and against the working tree (build/), runs both over the examples, their mutations
# and the working tree's tests/api/cases, and diffs. Exit 0 when equal. Not part of make test.
set -eu
base=${1:-HEAD}
top=$(git rev-parse --show-toplevel)
tmp=${SNAP_TMP:-$(mktemp -d /tmp/drilldyn-snap-XXXXXX)}
mkdir -p "$tmp/base"
cd "$top"
if [ ! -x "$tmp/base/build/tests/api/canon_snapshot" ]; then
	git archive "$base" | tar -x -C "$tmp/base"
	cp tests/api/canon_snapshot.c "$tmp/base/tests/api/"
	make -s -C "$tmp/base" -j2 OPT=-O1 build/tests/api/canon_snapshot
fi
make -s -j2 build/tests/api/canon_snapshot
"$tmp/base/build/tests/api/canon_snapshot" tests/api/cases >"$tmp/base.txt"
build/tests/api/canon_snapshot tests/api/cases >"$tmp/head.txt"
sed 's/ | .*//' "$tmp/base.txt" >"$tmp/base.cmp"
sed 's/ | .*//' "$tmp/head.txt" >"$tmp/head.cmp"
n=$(wc -l <"$tmp/base.cmp")
if diff "$tmp/base.cmp" "$tmp/head.cmp" >"$tmp/diff.txt"; then
	echo "canon_snapshot: $n lines identical to $base (full outputs in $tmp)"
else
	echo "canon_snapshot: differs from $base ($tmp/diff.txt):"
	head -40 "$tmp/diff.txt"
	exit 1
fi
