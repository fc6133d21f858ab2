#!/usr/bin/env bash
# cli_errors.sh -- bad input to the hydrotherm program: exit status 2, one
# clear line on stderr that names the file, line and key (or the option, the
# key's range, a suggestion), and no output file created.
# usage: cli_errors.sh HYDROTHERM_BINARY SOURCE_DIR
set -u
. "$(dirname "$0")/lib.sh"
ht_test_init "$1" "$2"

# expect_bad NAME PATTERN... -- CMD: exit 2, every PATTERN on stderr (one
# line), and nothing but the inputs left in the directory.
expect_bad() {
  local name=$1; shift
  local pats=()
  while [ "$1" != "--" ]; do pats+=("$1"); shift; done
  shift
  mkdir -p "$tmp/out"
  "$@" >"$tmp/stdout" 2>"$tmp/stderr"
  local rc=$?
  [ $rc -eq 2 ] || fail "$name: exit status $rc, expected 2"
  local lines
  lines=$(wc -l <"$tmp/stderr")
  [ "$lines" -eq 1 ] || fail "$name: $lines lines on stderr, expected 1: $(cat "$tmp/stderr")"
  grep -q '^hydrotherm: ' "$tmp/stderr" || fail "$name: stderr does not start with 'hydrotherm: '"
  for p in "${pats[@]}"; do
    grep -qF -- "$p" "$tmp/stderr" || fail "$name: stderr lacks '$p': $(cat "$tmp/stderr")"
  done
  local left
  left=$(ls -A "$tmp/out")
  [ -z "$left" ] || fail "$name: output left behind: $left"
  [ ! -e "$tmp/results.csv" ] || fail "$name: results.csv created"
  rm -rf "$tmp/out" "$tmp/results.csv"
  echo "ok: $name: $(cat "$tmp/stderr")"
}

printf 'name: bad\nduration_s: 100\nQ_inn_W: 5000\n' >unknown.yaml
expect_bad "unknown key in a file" "unknown.yaml:3:" "'Q_inn_W'" "Q_in_W" -- \
  "$bin" run unknown.yaml --out out/r.csv --metrics-json out/m.json

printf 'duration_s: 100\nheat_disturbance:\n  - {t_on_s: 700, t_off_s: 700, dQ_W: 4000}\n' >window.yaml
expect_bad "empty window" "window.yaml:3:" "'heat_disturbance'" "t_off_s > t_on_s" -- \
  "$bin" run window.yaml --out out/r.csv

printf 'duration_s: 100\nT_amb_K: hot\n' >nan.yaml
expect_bad "not a number" "nan.yaml:2:" "'T_amb_K'" "not a number" -- \
  "$bin" run nan.yaml --out out/r.csv

printf 'duration_s: 100\nC_engine_JK: -5\n' >range.yaml
expect_bad "out of range in a file" "range.yaml:2:" "'C_engine_JK'" "J/K" -- \
  "$bin" run range.yaml --out out/r.csv

printf 'duration_s: [100\nQ_in_W: 1\n' >syntax.yaml
expect_bad "YAML syntax error" "syntax.yaml:2:" "YAML syntax error" -- \
  "$bin" run syntax.yaml --out out/r.csv

expect_bad "missing file" "nosuch.yaml" -- "$bin" run nosuch.yaml --out out/r.csv

expect_bad "--set unknown key" "nosuchkey" "hydrotherm params" -- \
  "$bin" run --set nosuchkey=1 --out out/r.csv
expect_bad "--set misspelt key" "did you mean 'duration_s'" -- \
  "$bin" run --set duration=400 --out out/r.csv
expect_bad "--set out of range" "J_fan_kgm2" "1e-09" "1000" "kg.m^2" -- \
  "$bin" run --set J_fan_kgm2=-1 --out out/r.csv
expect_bad "--set without =" "expected key=value" -- "$bin" run --set duration_s --out out/r.csv
expect_bad "--set in a file run" "'nosuchkey'" -- \
  "$bin" run "$src/examples/thesis/test01.yaml" --set nosuchkey=1 --out out/r.csv
expect_bad "bad valve word" "servo or poppet" -- "$bin" run --set valve=hydraulic --out out/r.csv
expect_bad "unknown option" "--frobnicate" -- "$bin" run --frobnicate --out out/r.csv
expect_bad "bad integrator" "cvode, rkm or cpodes" -- "$bin" run --integrator euler --out out/r.csv
expect_bad "output directory missing" "nodir" -- "$bin" run --out nodir/r.csv
expect_bad "unknown command" "frobnicate" -- "$bin" frobnicate
expect_bad "campaign bad tests" "--tests" -- "$bin" campaign --tests 0-11 --out out/c
expect_bad "campaign bad --set" "nosuchkey" -- \
  "$bin" campaign --examples "$src/examples/thesis" --set nosuchkey=1 --out out/c

# every shipped scenario loads (bad input is found before a run, so a typo in a
# scenario shows up here as exit 2; an integrator setting nobody has, as 2 too)
# (targets_*.yaml are targets files of 'hydrotherm calibrate', not scenarios)
for f in "$src"/examples/thesis/*.yaml; do
  case $(basename "$f") in targets_*) continue ;; esac
  "$bin" run "$f" --set nosuchkey=1 --out out.csv 2>"$tmp/stderr"
  grep -q "nosuchkey" "$tmp/stderr" || fail "$(basename "$f") does not load: $(cat "$tmp/stderr")"
done

# help and exit statuses are documented
"$bin" --help >help.txt || fail "--help exit status"
grep -q "2  bad input" help.txt || fail "--help does not document exit status 2"
for c in run campaign params; do
  "$bin" "$c" --help >help.txt || fail "$c --help exit status"
  grep -q "exit status" help.txt || fail "$c --help does not document exit statuses"
done

if [ $fails -ne 0 ]; then
  echo "$fails failure(s)"
  exit 1
fi
echo "all passed"
