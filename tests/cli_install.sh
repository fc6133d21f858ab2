#!/usr/bin/env bash
# cli_install.sh BINARY SOURCE_DIR -- the installed prefix works on its own.
# Installs the build tree into a temporary prefix (cmake --install), then,
# with LD_LIBRARY_PATH unset (the programs find the libraries by their RPATH):
#   1. the installed examples/c build with their own CMakeLists.txt
#      (find_package(hydrotherm)) and pass: thesis_test1 300 s of Test 1 (its
#      own check against ht_bench_build; the fan comes on at 175 s, so the
#      radiator's air side is in the check) and own_controller;
#   2. thesis_test1.c built with `pkg-config hydrotherm` alone (its Libs carry
#      the -rpath of a prefix outside the system directories) passes;
#   3. the installed examples/simbody builds with its own CMakeLists.txt,
#      which finds hydrotherm only (hydrotherm::core brings Simbody's headers,
#      libraries and -UNDEBUG), and passes its gear check; fan_gear.cpp built
#      with `pkg-config hydrotherm-core` (Requires: simbody) starts;
#   4. (the Python package against the prefix: its section below);
#   5. the installed program runs, and --version gives the version of the top
#      CMakeLists.txt and the git revision (a commit of the source tree, or
#      "unknown" when the source tree is not a git repository's top);
#   6. the manual page renders (man -l, no groff warnings) with a section for
#      every command `hydrotherm --help` lists, holding every option that
#      command's --help lists;
#   7. the bash completion, sourced, completes the commands, each command's
#      options (exactly those its --help lists), a choice option's values, the
#      parameter keys of --set, files and directories;
#   8. the documents are installed: README, LICENSE (Apache-2.0), NOTICE,
#      CHANGELOG and every docs/*.md.
# Nothing outside the temporary directory is touched.
set -euo pipefail
bin=$1
src=$(realpath "$2")
build=$(dirname "$bin")
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
. "$src/tests/lib.sh" # ht_commands
fail() { echo "FAIL: $*" >&2; exit 1; }
unset LD_LIBRARY_PATH

cmake --install "$build" --prefix "$tmp/prefix" >"$tmp/install.log" 2>&1 ||
  { cat "$tmp/install.log" >&2; fail "cmake --install"; }
pfx=$tmp/prefix
libdir=$(dirname "$(find "$pfx" -name pkgconfig -type d | head -1)")
ex=$pfx/share/hydrotherm/examples
for f in include/hydrotherm/hydrotherm.h include/hydrotherm/simbody.hpp \
  share/hydrotherm/examples/c/CMakeLists.txt share/hydrotherm/examples/simbody/CMakeLists.txt; do
  [ -f "$pfx/$f" ] || fail "$f not installed"
done
[ -f "$libdir/cmake/hydrotherm/hydrothermConfig.cmake" ] || fail "no CMake package config"

# 1. the installed examples/c with their own CMakeLists.txt (find_package)
cmake -S "$ex/c" -B "$tmp/ex" -DCMAKE_PREFIX_PATH="$pfx" ${HT_EXAMPLE_CFLAGS:+-DCMAKE_C_FLAGS="$HT_EXAMPLE_CFLAGS"} >"$tmp/ex.log" 2>&1 ||
  { cat "$tmp/ex.log" >&2; fail "configuring the installed examples/c"; }
cmake --build "$tmp/ex" >>"$tmp/ex.log" 2>&1 ||
  { cat "$tmp/ex.log" >&2; fail "building the installed examples/c"; }
out=$("$tmp/ex/thesis_test1" 300) || { echo "$out" >&2; fail "thesis_test1 (find_package)"; }
echo "$out"
grep -q "PASS" <<<"$out" || fail "thesis_test1 (find_package) did not pass"
# a program's own control law (ht_controller) run by the installed library
out=$("$tmp/ex/own_controller" 1500) || { echo "$out" >&2; fail "own_controller (find_package)"; }
echo "$out"
grep -q "PASS" <<<"$out" || fail "own_controller did not pass"

# 2. pkg-config hydrotherm, nothing else on the command line
export PKG_CONFIG_PATH="$libdir/pkgconfig"
pkg-config --exists hydrotherm || fail "pkg-config does not find hydrotherm"
grep -qF -- "-Wl,-rpath,$libdir" <<<"$(pkg-config --libs hydrotherm)" ||
  fail "pkg-config --libs hydrotherm has no -rpath to $libdir: $(pkg-config --libs hydrotherm)"
# shellcheck disable=SC2046
cc -std=c11 -Wall -Wextra -Werror ${HT_EXAMPLE_CFLAGS:-} -o "$tmp/tt1_pc" "$ex/c/thesis_test1.c" \
  $(pkg-config --cflags --libs hydrotherm) -lm || fail "building thesis_test1 with pkg-config"
out=$("$tmp/tt1_pc" 300) || { echo "$out" >&2; fail "thesis_test1 (pkg-config) without LD_LIBRARY_PATH"; }
grep -q "PASS" <<<"$out" || fail "thesis_test1 (pkg-config) did not pass"

# 3. a Simbody program: the installed examples/simbody with its own CMakeLists.txt
cmake -S "$ex/simbody" -B "$tmp/sb" -DCMAKE_PREFIX_PATH="$pfx" ${HT_EXAMPLE_CFLAGS:+-DCMAKE_CXX_FLAGS="$HT_EXAMPLE_CFLAGS"} >"$tmp/sb.log" 2>&1 ||
  { cat "$tmp/sb.log" >&2; fail "configuring the installed examples/simbody"; }
cmake --build "$tmp/sb" >>"$tmp/sb.log" 2>&1 ||
  { cat "$tmp/sb.log" >&2; fail "building the installed examples/simbody (hydrotherm::core)"; }
out=$("$tmp/sb/fan_gear" 250 1.5 50 0.1) || { echo "$out" >&2; fail "fan_gear (find_package)"; }
echo "$out" | tail -1
grep -q "PASS" <<<"$out" || fail "fan_gear did not pass"
pkg-config --exists hydrotherm-core || fail "pkg-config does not find hydrotherm-core"
grep -qw simbody <<<"$(pkg-config --print-requires hydrotherm-core)" || fail "hydrotherm-core.pc does not require simbody"
# shellcheck disable=SC2046
c++ ${HT_EXAMPLE_CFLAGS:-} -o "$tmp/fan_pc" "$ex/simbody/fan_gear.cpp" $(pkg-config --cflags --libs hydrotherm-core) ||
  fail "building fan_gear with pkg-config hydrotherm-core"
# no time to run: it starts (its libraries found) and prints its table's header
out=$("$tmp/fan_pc" 0 2>&1) || true
grep -q "t_s  motor_rpm" <<<"$out" || fail "fan_gear (pkg-config) did not start: $out"

# 4. the Python package against the prefix
# (its build and run against "$pfx" go here, with the Python package)

# 5. the installed program without the build tree
hy=$pfx/bin/hydrotherm
(cd "$tmp" && "$hy" run --set duration_s=5 --out r.csv -q >/dev/null) || fail "installed hydrotherm run"
version=$(sed -nE 's/^project\(hydrotherm VERSION ([0-9.]+).*/\1/p' "$src/CMakeLists.txt")
[ -n "$version" ] || fail "no project(VERSION) in CMakeLists.txt"
"$hy" --version >"$tmp/version.txt" || fail "hydrotherm --version: exit $?"
[ "$(wc -l <"$tmp/version.txt")" -eq 1 ] || fail "--version: the program and its library differ: $(cat "$tmp/version.txt")"
rev=$(sed -nE "s/^hydrotherm $version \(revision ([^ ]+)\)\$/\1/p" "$tmp/version.txt")
[ -n "$rev" ] || fail "--version: expected 'hydrotherm $version (revision REV)', got '$(cat "$tmp/version.txt")'"
top=$(git -C "$src" rev-parse --show-toplevel 2>/dev/null) || top=
if [ -n "$top" ] && [ "$(realpath "$top")" = "$src" ]; then
  hash=${rev%-dirty}
  [[ $hash =~ -g([0-9a-f]+)$ ]] && hash=${BASH_REMATCH[1]}
  git -C "$src" cat-file -e "$hash^{commit}" 2>/dev/null ||
    fail "--version: revision '$rev' is no commit of $src"
else
  [ "$rev" = unknown ] || fail "--version: revision '$rev' of a source tree that is no git repository's top (expected unknown)"
fi
echo "ok: $(cat "$tmp/version.txt")"

# the commands `hydrotherm --help` lists, and the options `hydrotherm CMD --help` lists
commands=$(ht_commands "$hy")
[ "$(wc -w <<<"$commands")" -ge 10 ] || fail "hydrotherm --help lists too few commands: $commands"
help_opts() { # CMD: each option name (and alias) its --help lists, one a line
  "$hy" "$1" --help | grep -E '^  (-[a-zA-Z], )?--[A-Za-z]' |
    sed -E 's/^  ((-[a-zA-Z]), )?(--[A-Za-z0-9-]+).*/\2 \3/' | tr ' ' '\n' | sed '/^$/d'
}

# 6. the manual page
man1=$pfx/share/man/man1/hydrotherm.1
[ -f "$man1" ] || fail "no share/man/man1/hydrotherm.1"
MANWIDTH=100 man --warnings -l "$man1" >"$tmp/man.txt" 2>"$tmp/man.err" || fail "man -l: exit $?: $(cat "$tmp/man.err")"
[ ! -s "$tmp/man.err" ] || fail "man -l warns: $(head -5 "$tmp/man.err")"
grep -q "^NAME" "$tmp/man.txt" && grep -q "^SYNOPSIS" "$tmp/man.txt" && grep -q "^EXIT STATUS" "$tmp/man.txt" ||
  fail "the manual lacks NAME, SYNOPSIS or EXIT STATUS"
nopts=0
for c in $commands; do
  grep -qE "^ {7}$c( |\$)" "$tmp/man.txt" || fail "the manual's COMMANDS does not list $c"
  awk -v h="hydrotherm $c" '$0 == h {on = 1; next} /^[^ ]/ {on = 0} on' "$tmp/man.txt" >"$tmp/sec.txt"
  [ -s "$tmp/sec.txt" ] || fail "the manual has no section 'hydrotherm $c'"
  for o in $(help_opts "$c"); do
    grep -qE -- "^ {7}(-[a-zA-Z], )?$o( |,|\$)|^ {7}$o, " "$tmp/sec.txt" || fail "the manual's section 'hydrotherm $c' lacks $o"
    nopts=$((nopts + 1))
  done
done
echo "ok: man -l renders $(wc -w <<<"$commands") command sections with their $nopts options"

# 7. the bash completion
comp=$pfx/share/bash-completion/completions/hydrotherm
[ -f "$comp" ] || fail "no share/bash-completion/completions/hydrotherm"
mkdir -p "$tmp/cwd/outdir" && touch "$tmp/cwd/out.csv"
# complete WORD...: the candidates bash would offer for the last word
complete_words() {
  (cd "$tmp/cwd" && bash --norc --noprofile -c '
    source "$1" || exit 3
    shift
    COMP_WORDS=("$@")
    COMP_CWORD=$((${#COMP_WORDS[@]} - 1))
    COMPREPLY=()
    _hydrotherm
    printf "%s\n" "${COMPREPLY[@]}" | sort' bash "$comp" "$@")
}
expect() { # WANT WORD...: the candidates are WANT (sorted, space separated)
  local want=$1 got
  shift
  got=$(complete_words hydrotherm "$@" | tr '\n' ' ' | sed 's/ $//')
  [ "$got" = "$want" ] || fail "completing 'hydrotherm $*': got '$got', expected '$want'"
}
expect "run" ru
expect "calibrate campaign characterize" c
expect "--version" --vers
expect "fan pump" lag --actuator ""
expect "mpc" tune --controller m
expect "duration_s=" run --set durat
expect "out.csv outdir" run --out ou
expect "outdir" campaign --out ou
expect "out.csv outdir" run ou
expect "bash" --completion ""
# a shell it does not write for: one line, exit 2
rc=0
"$hy" --completion zsh >/dev/null 2>"$tmp/err.txt" || rc=$?
[ "$rc" -eq 2 ] || fail "--completion zsh: exit $rc, expected 2"
grep -qxF "hydrotherm: --completion: expected bash, got 'zsh'" "$tmp/err.txt" ||
  fail "--completion zsh: $(cat "$tmp/err.txt")"
for c in $commands; do
  want=$(help_opts "$c" | sort | tr '\n' ' ' | sed 's/ $//')
  expect "$want" "$c" -
done
echo "ok: the completion completes every command's options as its --help lists them"

# 8. the documents
doc=$pfx/share/doc/hydrotherm
for f in README.md LICENSE NOTICE CHANGELOG.md; do [ -s "$doc/$f" ] || fail "share/doc/hydrotherm/$f not installed"; done
grep -q "Apache License" "$doc/LICENSE" && grep -q "Version 2.0, January 2004" "$doc/LICENSE" ||
  fail "LICENSE is not the Apache License 2.0"
for f in "$src"/docs/*.md; do
  cmp -s "$f" "$doc/docs/$(basename "$f")" || fail "docs/$(basename "$f") not installed"
done
echo "PASS: installed to a temporary prefix; the C and Simbody examples build with their own CMakeLists.txt and pkg-config and run without LD_LIBRARY_PATH; --version, man page, completion and documents"
