#!/bin/sh
# mk/funclen.sh: prints every C function longer than MAX (120) lines, from its opening to its
# closing brace at column 0, as "lines file:line name"; a function whose comment just above says
# "one piece" is listed with "(one piece)". Usage: sh mk/funclen.sh [--check] [dir...] (default
# engine api server). With --check (`make check-funclen`, run by `make test`) it exits 1 when a
# listed function is not marked one piece, and prints "funclen ok" otherwise.
MAX=${MAX:-120}
check=0
[ "$1" = --check ] && { check=1; shift; }
[ $# -eq 0 ] && set -- engine api server
long=$(for d in "$@"; do ls "$d"/*.c; done | while read -r f; do
	awk -v max="$MAX" -v file="$f" '
	/^[A-Za-z_].*\(/ && !/;[ \t]*$/ { sig = $0; sigline = NR }
	/\/\*/ { cmt = "" } { cmt = cmt $0 }
	/^\{/ { start = NR; name = sig; line = sigline; piece = (prev ~ /one piece/) }
	/^\}/ && start { n = NR - start - 1; if (n > max) {
		sub(/\(.*/, "", name); sub(/.*[ *]/, "", name)
		printf "%5d %s:%d %s%s\n", n, file, line, name, piece ? " (one piece)" : "" }
		start = 0 }
	{ if (/\*\//) prev = cmt }' "$f"
done | sort -rn)
[ -n "$long" ] && printf '%s\n' "$long"
[ $check -eq 1 ] || exit 0
bad=$(printf '%s\n' "$long" | grep -v -e '(one piece)$' -e '^$' | wc -l)
if [ "$bad" -gt 0 ]; then
	echo "funclen: $bad function(s) over $MAX lines whose comment does not say why they are one piece" >&2
	exit 1
fi
echo "funclen ok"
