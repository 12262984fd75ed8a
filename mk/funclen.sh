#!/bin/sh
# mk/funclen.sh: prints every C function longer than MAX (120) lines, from its opening to its
# closing brace at column 0, as "lines file:line name"; a function whose comment just above says
# "one piece" is listed with "(one piece)". Usage: sh mk/funclen.sh [dir...] (default engine api server).
MAX=${MAX:-120}
[ $# -eq 0 ] && set -- engine api server
for d in "$@"; do ls "$d"/*.c; done | while read -r f; do
	awk -v max="$MAX" -v file="$f" '
	/^[A-Za-z_].*\(/ && !/;[ \t]*$/ { sig = $0; sigline = NR }
	/\/\*/ { cmt = "" } { cmt = cmt $0 }
	/^\{/ { start = NR; name = sig; line = sigline; piece = (prev ~ /one piece/) }
	/^\}/ && start { n = NR - start - 1; if (n > max) {
		sub(/\(.*/, "", name); sub(/.*[ *]/, "", name)
		printf "%5d %s:%d %s%s\n", n, file, line, name, piece ? " (one piece)" : "" }
		start = 0 }
	{ if (/\*\//) prev = cmt }' "$f"
done | sort -rn
