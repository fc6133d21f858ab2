#!/usr/bin/env bash
# cli_params_overlay.sh -- parameter overlays: `--params FILE` (a YAML file of
# `params: {key: value}`) applied after the scenario file and before --set, and
# the scenario key `params_file:` that loads one where it appears.
#   - a run with --params gives the metrics JSON of a run with the same --set
#     values (all but the wall time), and keeps the scenario's name;
#   - --set after --params wins; the scenario's keys before params_file are
#     overridden by it, those after it are not;
#   - params_file: equals --params; its path is relative to the scenario file;
#   - lag and campaign take --params as they take --set;
#   - a missing overlay, a missing params_file and an include loop are one line
#     naming the file, exit 2, nothing written.
# usage: cli_params_overlay.sh HYDROTHERM_BINARY SOURCE_DIR
set -u
. "$(dirname "$0")/lib.sh"
ht_test_init "$1" "$2"
t01=$src/examples/thesis/test01.yaml
# the metrics without what differs between two runs of the same values: the
# wall time, the meta (the date, the files and --set that gave the values)
nowall() { grep -v '"wall_s"\|"meta"' "$1"; }

mkdir sub
printf '# a fitted set\nparams:\n  J_fan_kgm2: 0.01\n  Q_in_W: 10000\n  B_fan_Nms_rad: 0.06\n' >sub/over.yaml
run() { "$bin" run "$@" --out /dev/null -q >/dev/null; }

run "$t01" --set duration_s=300 --params sub/over.yaml --metrics-json p.json || fail "run --params: exit $?"
run "$t01" --set duration_s=300 --set J_fan_kgm2=0.01 --set Q_in_W=10000 --set B_fan_Nms_rad=0.06 \
  --metrics-json s.json || fail "run --set: exit $?"
run "$t01" --set duration_s=300 --metrics-json base.json || fail "run: exit $?"
[ "$(nowall p.json)" = "$(nowall s.json)" ] || fail "--params differs from the same --set: $(diff <(nowall p.json) <(nowall s.json))"
[ "$(nowall p.json)" != "$(nowall base.json)" ] || fail "--params changed nothing"
grep -q '"name": "test01"' p.json || fail "--params renamed the scenario: $(grep name p.json)"

# --set after --params wins
run "$t01" --set duration_s=300 --params sub/over.yaml --set Q_in_W=12000 --metrics-json ps.json
run "$t01" --set duration_s=300 --set J_fan_kgm2=0.01 --set B_fan_Nms_rad=0.06 --metrics-json s2.json
[ "$(nowall ps.json)" = "$(nowall s2.json)" ] || fail "--set after --params does not win"

# params_file: at the end of a copy of test01 (relative to the scenario's directory)
{ cat "$t01"; printf 'params_file: over.yaml\n'; } >sub/t01_over.yaml
run sub/t01_over.yaml --set duration_s=300 --metrics-json k.json || fail "params_file: exit $?"
[ "$(nowall k.json | grep -v '"name"')" = "$(nowall p.json | grep -v '"name"')" ] ||
  fail "params_file differs from --params: $(diff <(nowall k.json) <(nowall p.json))"
# where it appears: a key after it overrides it (Q_in_W back to 12 kW)
{ grep -v '^Q_in_W' "$t01"; printf 'params_file: over.yaml\nQ_in_W: 12000\n'; } >sub/t01_after.yaml
run sub/t01_after.yaml --set duration_s=300 --metrics-json after.json || fail "params_file then a key: exit $?"
[ "$(nowall after.json | grep -v '"name"')" = "$(nowall s2.json | grep -v '"name"')" ] ||
  fail "a key after params_file does not override it"

# lag and campaign: --params as --set
"$bin" lag --actuator fan --params sub/over.yaml --json >lp.txt || fail "lag --params: exit $?"
"$bin" lag --actuator fan --set J_fan_kgm2=0.01 --set Q_in_W=10000 --set B_fan_Nms_rad=0.06 --json >ls.txt
[ -s lp.txt ] && cmp -s lp.txt ls.txt || fail "lag --params differs from --set: $(cat lp.txt ls.txt)"
"$bin" campaign --tests 3 --set duration_s=150 --params sub/over.yaml --out cp -q --jobs 1 >/dev/null ||
  fail "campaign --params: exit $?"
"$bin" campaign --tests 3 --set duration_s=150 --set J_fan_kgm2=0.01 --set Q_in_W=10000 \
  --set B_fan_Nms_rad=0.06 --out cs -q --jobs 1 >/dev/null
cmp -s <(grep -v '^#' cp/test03.csv) <(grep -v '^#' cs/test03.csv) || fail "campaign --params: test03.csv differs from --set"

# bad input: one line naming the file, exit 2, nothing written
expect_bad() {
  local name=$1 pat=$2; shift 2
  "$@" >out.txt 2>err.txt
  local rc=$?
  [ $rc -eq 2 ] || fail "$name: exit $rc, expected 2"
  [ "$(wc -l <err.txt)" -eq 1 ] || fail "$name: stderr not one line: $(cat err.txt)"
  grep -qF -- "$pat" err.txt || fail "$name: stderr lacks '$pat': $(cat err.txt)"
  echo "ok: $name: $(cat err.txt)"
}
expect_bad "missing --params" "--params: nope.yaml: cannot open" "$bin" run --params nope.yaml --out r.csv
expect_bad "missing --params (lag)" "nope.yaml" "$bin" lag --actuator fan --params nope.yaml
printf 'params:\n  J_fann: 1\n' >bad.yaml
expect_bad "unknown key in an overlay" "bad.yaml:2: key 'J_fann'" "$bin" run --params bad.yaml --out r.csv
printf 'duration_s: 10\nparams_file: missing.yaml\n' >sub/m.yaml
expect_bad "missing params_file" "sub/m.yaml:2: key 'params_file': 'sub/missing.yaml': cannot open" \
  "$bin" run sub/m.yaml --out r.csv
printf 'params_file: b.yaml\n' >sub/a.yaml
printf 'params_file: a.yaml\n' >sub/b.yaml
expect_bad "include loop" "includes itself (sub/a.yaml -> sub/b.yaml -> sub/a.yaml)" \
  "$bin" run sub/a.yaml --out r.csv
printf 'params_file: self.yaml\n' >sub/self.yaml
expect_bad "includes itself" "includes itself" "$bin" run sub/self.yaml --out r.csv
[ ! -e r.csv ] || fail "a results file was written on bad input"

if [ $fails -ne 0 ]; then
  echo "$fails failure(s)"
  exit 1
fi
echo "all passed"
