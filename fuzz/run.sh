#!/usr/bin/env bash
# run.sh -- runs every libFuzzer target of fuzz/ over its seeds and regression
# inputs, then for as long as the libFuzzer options given say.
#   fuzz/run.sh BUILD_DIR -runs=3000          the smoke run of the test suite
#   fuzz/run.sh BUILD_DIR -max_total_time=60  tools/test.sh --fuzz
# Seeds: examples/ (scenarios, register maps) and fuzz/seeds/; regression
# inputs (every past finding): fuzz/regress/TARGET/.  New inputs go to a
# scratch corpus, never into the source tree.  A finding is left as
# BUILD_DIR/findings/TARGET/crash-* until the next run (copy it to
# fuzz/regress/TARGET/ with the fix).
# Prints one line per target: executions, coverage, findings.
set -u
build=$1
shift
here=$(cd "$(dirname "$0")" && pwd)
src=$(dirname "$here")
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=0}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT
export TMPDIR=$scratch
status=0
for t in scenario set_arg regmap replay vbench calib sweep_journal view; do
  bin=$build/fuzz_$t
  [ -x "$bin" ] || { echo "FAIL: $bin not built"; status=1; continue; }
  max_len=65536
  case $t in
    set_arg) max_len=1024; seeds=("$here/seeds/$t") ;;
    vbench) max_len=4096; seeds=("$here/seeds/$t") ;;
    view) max_len=4096; seeds=("$here/seeds/$t") ;;
    sweep_journal) max_len=8192; seeds=("$here/seeds/$t") ;;
    scenario) seeds=("$src/examples/thesis" "$src/examples/beyond") ;;
    regmap) seeds=("$src/examples/bench") ;;
    *) seeds=("$here/seeds/$t") ;;
  esac
  [ -d "$here/regress/$t" ] && seeds+=("$here/regress/$t")
  rm -rf "$build/findings/$t"
  mkdir -p "$scratch/corpus_$t" "$build/findings/$t"
  log=$build/findings/$t.log
  # -timeout: an input taking 10 s is a finding (the 38 s nested mapping was one)
  "$bin" "$@" -timeout=10 -rss_limit_mb=2048 -max_len=$max_len -print_final_stats=1 \
    -artifact_prefix="$build/findings/$t/" \
    "$scratch/corpus_$t" "${seeds[@]}" >"$log" 2>&1
  rc=$?
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  cov=$(grep -o 'cov: [0-9]*' "$log" | tail -1)
  n=$(find "$build/findings/$t" -type f | wc -l)
  echo "fuzz_$t: ${execs:-?} executions, ${cov:-cov: ?}, exit $rc, findings $n"
  if [ "$rc" -ne 0 ] || [ "$n" -ne 0 ]; then
    status=1
    grep -m5 -E 'ERROR|SUMMARY|violated|runtime error' "$log" | sed 's/^/  /'
    echo "  log: $log"
  fi
done
exit $status
