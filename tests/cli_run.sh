#!/usr/bin/env bash
# cli_run.sh -- `hydrotherm run` end to end on short runs: the CSV header and
# row count, the metrics JSON keys, exit status 0; an interrupted run keeps its
# rows (renamed into place, no temporary left) and exits 1.
# usage: cli_run.sh HYDROTHERM_BINARY SOURCE_DIR
set -u
. "$(dirname "$0")/lib.sh"
ht_test_init "$1" "$2"

# built-in Test 1, 2 s at the 10 ms period: 201 samples (t = 0 included)
"$bin" run --set duration_s=2 --quiet --metrics-json m.json >out.txt 2>err.txt
rc=$?
[ $rc -eq 0 ] || fail "run exit status $rc: $(cat err.txt)"
[ -f results.csv ] || fail "no results.csv in the current directory"
want="t_s,T_engine_K,T_radiator_K,T_ref_K,fan_rpm,pump_rpm,p_load_fan_Pa,p_load_pump_Pa,q_fan_m3s,q_pump_m3s,power_W,u_fan_V,u_pump_V,Q_in_W"
# the '#' lines of the run's meta, then the column names
head -1 results.csv | grep -qx "# hydrotherm .* results" || fail "CSV meta: $(head -1 results.csv)"
grep -v '^#' results.csv | head -1 | grep -q "^$want" ||
  fail "CSV header: $(grep -v '^#' results.csv | head -1 | cut -c1-200)"
rows=$(($(grep -vc '^#' results.csv) - 1))
[ "$rows" -eq 201 ] || fail "$rows CSV rows, expected 201"
for k in ess_K emax_K pavg_W steps rhs_evals jac_evals events err_test_fails reinits wall_s; do
  grep -q "\"$k\": " m.json || fail "metrics JSON lacks $k"
done
for k in ess_K emax_K pavg_W steps rhs_evals jac_evals events; do
  grep -q "$k" out.txt || fail "printed metrics lack $k"
done
if command -v "$HT_PY" >/dev/null; then
  "$HT_PY" -c "import json,sys; json.load(open('m.json'))" || fail "m.json is not JSON"
fi
ls -A | grep -q '\.tmp\.' && fail "temporary file left: $(ls -A)"

# a scenario file with --set applied after it, every 10th sample
"$bin" run "$src/examples/thesis/test08.yaml" --set duration_s=1 --every 10 --out t8.csv \
  --quiet >out.txt 2>err.txt || fail "test08 run: $(cat err.txt)"
rows=$(($(grep -vc '^#' t8.csv) - 1))
[ "$rows" -eq 11 ] || fail "--every 10: $rows rows, expected 11"
grep -q "^test08:" out.txt || fail "scenario name not printed: $(head -1 out.txt)"

# SIGINT stops the run: exit 1, the rows so far are kept under the final name
"$bin" run --set duration_s=100000 --every 10 --quiet --out long.csv >out.txt 2>err.txt &
pid=$!
sleep 1.5
kill -INT $pid
wait $pid
rc=$?
[ $rc -eq 1 ] || fail "interrupted run exit status $rc, expected 1"
[ -f long.csv ] || fail "interrupted run lost its CSV"
[ "$(grep -vc '^#' long.csv)" -gt 2 ] || fail "interrupted run kept no rows"
grep -q "interrupted" err.txt || fail "no 'interrupted' message: $(cat err.txt)"
ls -A | grep -q '\.tmp\.' && fail "temporary file left after SIGINT: $(ls -A)"

if [ $fails -ne 0 ]; then
  echo "$fails failure(s)"
  exit 1
fi
echo "all passed"
