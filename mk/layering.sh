#!/bin/sh
# mk/layering.sh: `make check-layering`. Checks every #include of every C file against the
# layering of DESIGN 2 (server -> api -> engine, never back up):
#   engine/  its own headers; libc/POSIX, LAPACKE, cblas, FFTW3, pthread
#   api/     adds api/ and engine/ headers, jansson, nettle
#   server/  adds server/ headers, microhttpd, sqlite3, libpq-fe.h
#   client/  its own headers; libc/POSIX and jansson (a plain sockets client)
#   tests/, bench/: the headers of the layers they test, as the Makefile's include paths
# A quoted include is resolved as the compiler does (the including file's directory, then
# the -iquote directories in order) and must land inside a directory the layer may see;
# an angle include must be in the layer's list of system and library headers. Prints each
# offending line and exits 1; prints "layering ok" otherwise.
cd "$(dirname "$0")/.." || exit 2
root=$(pwd -P)

# libc (C11) and the POSIX/Linux headers any layer may use
LIBC="assert.h complex.h ctype.h errno.h fenv.h float.h inttypes.h iso646.h limits.h locale.h
math.h setjmp.h signal.h stdalign.h stdarg.h stdatomic.h stdbool.h stddef.h stdint.h stdio.h
stdlib.h stdnoreturn.h string.h tgmath.h threads.h time.h uchar.h wchar.h wctype.h dirent.h
dlfcn.h fcntl.h fnmatch.h glob.h grp.h libgen.h netdb.h poll.h pthread.h pwd.h sched.h
semaphore.h spawn.h strings.h syslog.h termios.h unistd.h sys/* netinet/* arpa/*"
ENGINE_LIBS="$LIBC lapacke.h cblas.h fftw3.h"
API_LIBS="$ENGINE_LIBS jansson.h nettle/*"
SERVER_LIBS="$API_LIBS microhttpd.h sqlite3.h libpq-fe.h gnutls/crypto.h"
CLIENT_LIBS="$LIBC jansson.h"


# allowed NAME LIST: 1 when NAME matches a word (glob) of LIST.
allowed() {
	for pat in $2; do
		# shellcheck disable=SC2254
		case $1 in $pat) return 0 ;; esac
	done
	return 1
}

# check LAYER "QUOTE DIRS" "SYSTEM LIST" FILES...: every include of FILES.
check() {
	layer=$1 qdirs=$2 libs=$3
	shift 3
	for f in "$@"; do
		[ -f "$f" ] || continue
		fdir=$(dirname "$f")
		# "N kind name": kind q (quotes) or a (angle brackets)
		sed -n 's/^[[:space:]]*#[[:space:]]*include[[:space:]]*\([<"]\)\([^>"]*\)[>"].*/\1 \2/p' "$f" |
			while read -r kind name; do
				if [ "$kind" = "<" ]; then
					allowed "$name" "$libs" && continue
					echo "layering: $f: #include <$name>: not a header $layer may use"
					continue
				fi
				hit=""
				for d in "$fdir" $qdirs; do
					if [ -f "$d/$name" ]; then
						hit=$(realpath "$d/$name")
						break
					fi
				done
				if [ -z "$hit" ]; then
					echo "layering: $f: #include \"$name\": no such header on $layer's path ($qdirs)"
					continue
				fi
				ok=0
				for d in $qdirs; do
					case $hit in "$root/$d"/*) ok=1 ;; esac
				done
				if [ $ok -eq 0 ]; then
					echo "layering: $f: #include \"$name\" is ${hit#"$root"/}, outside $layer's layers ($qdirs)"
				fi
			done
	done
}

out=$(
	check engine/ "engine" "$ENGINE_LIBS" engine/*.[ch]
	check api/ "engine api" "$API_LIBS" api/*.[ch]
	check server/ "engine api server" "$SERVER_LIBS" server/*.[ch]
	check client/ "client" "$CLIENT_LIBS" client/*.[ch]
	check tests/ "tests" "$LIBC" tests/*.h
	check tests/engine/ "engine tests" "$ENGINE_LIBS" tests/engine/*.[ch]
	check tests/api/ "engine api tests" "$API_LIBS" tests/api/*.[ch]
	check tests/fuzz/ "engine api" "$API_LIBS" tests/fuzz/*.[ch]
	check tests/store/ "engine api server tests" "$SERVER_LIBS" tests/store/*.[ch]
	check bench/ "engine api tests" "$API_LIBS" $(ls bench/*.[ch] | grep -v bench_store.c)
	# the store bench links the server library, as the store conformance suite does
	check bench/ "engine api server" "$SERVER_LIBS" bench/bench_store.c
)
if [ -n "$out" ]; then
	printf '%s\n' "$out"
	exit 1
fi
echo "layering ok"
