# tests/lib.sh -- what the shell tests and the benchmarks share; sourced, not run
# (`. "$(dirname "$0")/lib.sh"` from tests/, `. "$src/tests/lib.sh"` from bench/).
#
#   ht_test_init BIN SRC  bin and src as absolute paths, tmp a new directory (the working
#                         directory, removed at exit), fails=0, PIDS=() (the processes a
#                         test starts in the background, PIDS+=($!): killed at exit)
#   ht_fail_fast          from here on fail also exits (status 1), for a test whose later
#                         steps need the earlier ones (a bench that did not start)
#   fail MSG...           prints "FAIL: MSG" and counts it in fails
#   ht_refused NAME CMD...  CMD must exit 2 with one line on stderr (kept in $tmp/err.txt)
#   ht_metric NAME FILE   the number on the line of metric NAME (ess_K, emax_K, pavg_W, ...)
#                         of run's summary in FILE ("" when there is none)
#   ht_le A B             true when A is a number and A <= B
#   ht_commands BIN       the commands `BIN --help` lists, one a line (the command table's)
#   ht_finish NAME        "NAME: all passed" when nothing failed; exits with the count
#   HT_PY                 the Python the tests' scripts run: ctest hands in the one CMake
#                         found (Python3_EXECUTABLE); by hand, python3 on the PATH

HT_PY=${HT_PY:-python3}

ht_test_init() {
  bin=$(realpath "$1")
  src=$(realpath "$2")
  tmp=$(mktemp -d)
  PIDS=()
  trap ht_test_exit_ EXIT
  cd "$tmp" || exit 1
  fails=0
}

ht_test_exit_() {
  local p
  for p in "${PIDS[@]}"; do kill -9 "$p" 2>/dev/null; done
  rm -rf "$tmp"
}

fail() {
  echo "FAIL: $*"
  fails=$((fails + 1))
}

ht_fail_fast() {
  fail() {
    echo "FAIL: $*"
    exit 1
  }
}

ht_refused() {
  local name=$1
  shift
  "$@" >/dev/null 2>"$tmp/err.txt"
  local st=$?
  [ "$st" -eq 2 ] || fail "$name: exit $st, expected 2: $(head -c 300 "$tmp/err.txt")"
  [ "$(wc -l <"$tmp/err.txt")" -eq 1 ] || fail "$name: stderr not one line: $(cat "$tmp/err.txt")"
}

ht_metric() { sed -n "s/^ *$1 *\([0-9.e+-]*\) .*/\1/p" "$2"; }

ht_le() { awk -v a="$1" -v b="$2" 'BEGIN { exit !(a != "" && a + 0 <= b + 0) }'; }

ht_commands() { "$1" --help | awk '/^commands:/ {on = 1; next} /^$/ {on = 0} on && /^  [a-z]/ {print $1}'; }

ht_finish() {
  [ "$fails" -eq 0 ] && echo "$1: all passed"
  exit "$fails"
}
