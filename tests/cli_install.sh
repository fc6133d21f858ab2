#!/usr/bin/env bash
# cli_install.sh BINARY SOURCE_DIR -- install the build tree into a temporary
# prefix (cmake --install), build examples/c/thesis_test1.c against it with
# find_package(hydrotherm) and with pkg-config, run both for 300 s of Test 1
# (each checks its own answer against ht_bench_build; the fan comes on at
# 175 s, so the radiator's air side is in the check: at 20 s it was not, and
# an example that built the old radiator passed) and the installed program.  Nothing outside the temporary directory is touched.
set -euo pipefail
bin=$1
src=$2
build=$(dirname "$bin")
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }

cmake --install "$build" --prefix "$tmp/prefix" >"$tmp/install.log" 2>&1 ||
  { cat "$tmp/install.log" >&2; fail "cmake --install"; }
pfx=$tmp/prefix
libdir=$(dirname "$(find "$pfx" -name pkgconfig -type d | head -1)")
[ -f "$pfx/include/hydrotherm/hydrotherm.h" ] || fail "header not installed"
[ -f "$libdir/cmake/hydrotherm/hydrothermConfig.cmake" ] || fail "no CMake package config"

# 1. find_package(hydrotherm)
cmake -S "$src/examples/c" -B "$tmp/ex" -DCMAKE_PREFIX_PATH="$pfx" ${HT_EXAMPLE_CFLAGS:+-DCMAKE_C_FLAGS="$HT_EXAMPLE_CFLAGS"} >"$tmp/ex.log" 2>&1 ||
  { cat "$tmp/ex.log" >&2; fail "configuring examples/c with find_package"; }
cmake --build "$tmp/ex" >>"$tmp/ex.log" 2>&1 ||
  { cat "$tmp/ex.log" >&2; fail "building examples/c with find_package"; }
out=$("$tmp/ex/thesis_test1" 300) || { echo "$out" >&2; fail "thesis_test1 (find_package)"; }
echo "$out"
grep -q "PASS" <<<"$out" || fail "thesis_test1 (find_package) did not pass"
# a program's own control law (ht_controller) run by the installed library
out=$("$tmp/ex/own_controller" 1500) || { echo "$out" >&2; fail "own_controller (find_package)"; }
echo "$out"
grep -q "PASS" <<<"$out" || fail "own_controller did not pass"

# 2. pkg-config hydrotherm
export PKG_CONFIG_PATH="$libdir/pkgconfig"
pkg-config --exists hydrotherm || fail "pkg-config does not find hydrotherm"
cc -std=c11 -Wall -Wextra -Werror ${HT_EXAMPLE_CFLAGS:-} -o "$tmp/tt1_pc" "$src/examples/c/thesis_test1.c" \
  $(pkg-config --cflags --libs hydrotherm) -lm -Wl,-rpath,"$(pkg-config --variable=libdir hydrotherm)" ||
  fail "building thesis_test1 with pkg-config"
out=$("$tmp/tt1_pc" 300) || { echo "$out" >&2; fail "thesis_test1 (pkg-config)"; }
grep -q "PASS" <<<"$out" || fail "thesis_test1 (pkg-config) did not pass"

# 3. the installed program runs without the build tree
"$pfx/bin/hydrotherm" --version | grep -q "hydrotherm" || fail "installed hydrotherm --version"
(cd "$tmp" && "$pfx/bin/hydrotherm" run --set duration_s=5 --out r.csv -q >/dev/null) ||
  fail "installed hydrotherm run"
echo "PASS: installed to a temporary prefix; examples/c builds with find_package and pkg-config"
