#!/usr/bin/env bash
# cli_dl.sh -- the libraries opened at first use (plugin/base/dl.c,
# plugin/dl/): libmatio and libmicrohttpd are not among the program's
# libraries (no start of the program loads them), a MAT file and --view still
# work, and with either library made unloadable (a mount namespace binds an
# empty file over it: skipped, 77, where unshare -m is not allowed) the
# feature fails with one line naming the library and the feature, while a
# CSV run goes on as before.
# usage: cli_dl.sh HYDROTHERM_BINARY SOURCE_DIR
set -u
. "$(dirname "$0")/lib.sh"
ht_test_init "$1" "$2"

ldd "$bin" >ldd.txt || fail "ldd $bin failed"
for l in libmatio libmicrohttpd libhdf5 libgnutls libcurl; do
  grep -q "$l" ldd.txt && fail "the program loads $l at start: $(grep "$l" ldd.txt)"
done
grep -q libhydrotherm ldd.txt || fail "ldd lists no libhydrotherm: $(head -3 ldd.txt)"

# the features, with the libraries there
"$bin" run --set duration_s=2 --quiet --out r.mat >/dev/null 2>err.txt || fail "run --out r.mat: $(cat err.txt)"
[ -s r.mat ] && head -c 116 r.mat | grep -q "MATLAB 5.0 MAT-file" || fail "r.mat is no MAT v5 file"
port=$((20000 + $$ % 20000))
"$bin" run --set duration_s=2 --quiet --view "127.0.0.1:$port" --out v.csv >/dev/null 2>verr.txt ||
  fail "run --view: $(cat verr.txt)"

# where is the library the program would open?
lib_of() { ldconfig -p | awk -v n="$1" 'index($1, n ".so.") == 1 && /x86-64/ {print $NF; exit}'; }
mat=$(lib_of libmatio)
mhd=$(lib_of libmicrohttpd)
: >empty.so
if [ -z "$mat" ] || [ -z "$mhd" ] || ! unshare -m true 2>/dev/null; then
  echo "cli_dl: no mount namespace (unshare -m) or no libmatio/libmicrohttpd: the missing-library half skipped"
  [ "$fails" -eq 0 ] || exit "$fails"
  exit 77
fi
# CMD with LIB made unloadable
hidden() {
  local lib=$1
  shift
  unshare -m sh -c 'mount --bind "$0" "$1" && shift && exec "$@"' "$tmp/empty.so" "$lib" "$@"
}
hidden "$mat" "$bin" run --set duration_s=2 --quiet --out m.mat >/dev/null 2>err.txt
st=$?
[ "$st" -eq 2 ] || fail "libmatio hidden: run --out m.mat exit $st, expected 2"
grep -q "^hydrotherm: writing or reading a MAT file needs libmatio\.so\.[0-9]*, which could not be loaded: " err.txt ||
  fail "libmatio hidden: no line naming the library and the feature: $(cat err.txt)"
[ -e m.mat ] && fail "libmatio hidden: m.mat written"
hidden "$mat" "$bin" run --set duration_s=2 --quiet --out c.csv >/dev/null 2>err.txt ||
  fail "libmatio hidden: a CSV run failed: $(cat err.txt)"
[ -s err.txt ] && fail "libmatio hidden: a CSV run printed: $(cat err.txt)"
hidden "$mhd" "$bin" run --set duration_s=2 --quiet --view "127.0.0.1:$port" --out w.csv >/dev/null 2>err.txt
st=$?
[ "$st" -ne 0 ] || fail "libmicrohttpd hidden: run --view exit 0"
grep -q "^hydrotherm: the bench console (--view) needs libmicrohttpd\.so\.[0-9]*, which could not be loaded: " err.txt ||
  fail "libmicrohttpd hidden: no line naming the library and the feature: $(cat err.txt)"
ht_finish cli_dl
