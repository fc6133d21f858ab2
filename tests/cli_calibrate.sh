#!/usr/bin/env bash
# cli_calibrate.sh -- `hydrotherm calibrate` end to end.
#   (a) a bench log recorded through the Modbus loopback (virtual bench in
#       lock-step, its plant with C_engine_JK = 110 000; the controller runs
#       Test 1 as shipped): calibrating C_engine_JK from the thesis's 90 690
#       against the log's T_engine_K recovers the bench's value to 0.1 %;
#   (b) the report has the keys docs/calibrate.md lists, the overlay loads: a scenario
#       with its params: block runs exactly as --set with the fitted value;
#       --plot draws the series;
#   (c) bad targets files: one line naming file:line, exit 2, nothing written;
#   (d) a lag target (Figure 3.6's set-up, ht_lag_run): the pump's line volume
#       fitted to the thesis's 0.08 s, and `hydrotherm lag` with the fitted
#       value measures 0.080 s.
# usage: cli_calibrate.sh HYDROTHERM_BINARY SOURCE_DIR
set -u
. "$(dirname "$0")/lib.sh"
ht_test_init "$1" "$2"
ht_fail_fast
. "$(dirname "$0")/vbench.sh"
"$bin" calibrate --help | grep -q "cost_initial" || fail "--help does not describe the report"

# ---- (a) a bench log over Modbus/TCP on loopback
port=$(ht_free_port)
"$bin" virtual-bench "$src/examples/thesis/test01.yaml" --listen "127.0.0.1:$port" --lockstep \
  --set C_engine_JK=110000 2>"$tmp/vb.err" &
VB=$!
PIDS+=("$VB")
ht_vbench_wait "$tmp/vb.err" || { cat "$tmp/vb.err"; fail "the virtual bench did not start"; }
timeout 120 "$bin" bench "$src/examples/thesis/test01.yaml" --io "modbus-tcp://127.0.0.1:$port" --lockstep \
  --set duration_s=120 --out "$tmp/bench.csv" >"$tmp/bench.out" 2>&1 || { cat "$tmp/bench.out"; fail "bench failed"; }
kill $VB 2>/dev/null
wait $VB 2>/dev/null
cat >"$tmp/targets.yaml" <<EOT
# the bench's engine heat capacity from its warm-up (log quantized to 0.01 K)
parameters:
  C_engine_JK: {lo: 30000, hi: 300000, log: true}
measurements:
  - {name: T_engine, scenario: $src/examples/thesis/test01.yaml, set: {duration_s: 120},
     series: bench.csv, signal: T_engine_K, stride: 100, sigma: 0.003}
EOT
mkdir "$tmp/fig"
"$bin" calibrate "$tmp/targets.yaml" --out "$tmp/fitted.yaml" --report "$tmp/report.json" --plot "$tmp/fig" \
  --jobs 2 >"$tmp/cal.out" 2>"$tmp/cal.err" || { cat "$tmp/cal.out" "$tmp/cal.err"; fail "calibrate failed"; }
cat "$tmp/cal.out"
! grep -qE '[0-9]{4}-[0-9]{2}-[0-9]{2}|UTC' "$tmp/fitted.yaml" || fail "the overlay carries a date: $(grep -E 'UTC' "$tmp/fitted.yaml")"
grep -q "^calibrate: iteration 1 " "$tmp/cal.err" || fail "no progress line per iteration"
"$HT_PY" - "$tmp/report.json" <<'EOT' || fail "(a)/(b) report"
import json, sys
r = json.load(open(sys.argv[1]))
for k in ("parameters", "cost_initial", "cost_final", "residuals", "evaluations", "correlation",
          "unidentifiable"):
    assert k in r, k
p = r["parameters"]["C_engine_JK"]
assert set(p) == {"value", "stderr", "initial", "at_bound"} and p["at_bound"] is None, p
assert p["initial"] == 90690, p
assert abs(p["value"] / 110000 - 1) < 1e-3, p          # the bench's value to 0.1 %
assert 0 < p["stderr"] < 0.01 * p["value"], p
res = r["residuals"]
assert len(res) == 120 and set(res[0]) == {"name", "target", "sigma", "initial", "final"}, res[0]
assert max(abs(x["final"] - x["target"]) for x in res) < 0.02     # two counts of the log
assert r["cost_final"] < 1e-4 * r["cost_initial"], r
assert r["evaluations"] > 2 and r["runs_outside_bounds"] == 0
print("(a) C_engine_JK %.1f +- %.2f J/K (bench 110000, start 90690), cost %.4g -> %.4g, %d evaluations"
      % (p["value"], p["stderr"], r["cost_initial"], r["cost_final"], r["evaluations"]))
EOT
[ -s "$tmp/fig/T_engine.png" ] && [ -s "$tmp/fig/T_engine.csv" ] || fail "(b) --plot drew nothing"
ls "$tmp" "$tmp/fig" | grep -q '\.tmp\.' && fail "(b) a temporary file was left"

# ---- (b) the overlay is a parameter set: loaded over a scenario it sets the fitted value
grep -q "^# .*calibrate: parameters fitted to" "$tmp/fitted.yaml" || fail "(b) no comment header"
v=$(awk '/^  C_engine_JK:/ { print $2 }' "$tmp/fitted.yaml")
{ cat "$src/examples/thesis/test01.yaml"; grep -v '^#' "$tmp/fitted.yaml"; } >"$tmp/with_overlay.yaml"
"$bin" run "$tmp/with_overlay.yaml" --set duration_s=30 --out "$tmp/o.csv" >/dev/null 2>&1 || fail "(b) overlay run"
"$bin" run "$src/examples/thesis/test01.yaml" --set duration_s=30 --set "C_engine_JK=$v" --out "$tmp/s.csv" \
  >/dev/null 2>&1 || fail "(b) --set run"
"$bin" run "$src/examples/thesis/test01.yaml" --set duration_s=30 --out "$tmp/d.csv" >/dev/null 2>&1 || fail "(b) run"
# the rows after the '#' lines (the run's meta: its files and --set differ)
rows() { grep -v '^#' "$1"; }
cmp -s <(rows "$tmp/o.csv") <(rows "$tmp/s.csv") || fail "(b) the overlay does not give the fitted value"
cmp -s <(rows "$tmp/o.csv") <(rows "$tmp/d.csv") && fail "(b) the overlay changed nothing"
echo "(b) overlay C_engine_JK=$v: the same run as --set"

# ---- (c) bad targets files
bad() { # NAME LINE TEXT: exit 2 and one line "FILE:LINE:"
  printf '%s\n' "$3" >"$tmp/$1.yaml"
  "$bin" calibrate "$tmp/$1.yaml" --out "$tmp/$1.out.yaml" >"$tmp/$1.o" 2>"$tmp/$1.e"
  rc=$?
  [ "$rc" -eq 2 ] || fail "(c) $1: exit $rc, expected 2"
  [ "$(wc -l <"$tmp/$1.e")" -eq 1 ] || { cat "$tmp/$1.e"; fail "(c) $1: not one line"; }
  grep -q "^hydrotherm: $tmp/$1.yaml:$2:" "$tmp/$1.e" || { cat "$tmp/$1.e"; fail "(c) $1: no file:line $2"; }
  [ -e "$tmp/$1.out.yaml" ] && fail "(c) $1: wrote an output"
  echo "(c) $(cat "$tmp/$1.e")"
}
bad unknown_key 2 $'parameters:\n  C_engine_J: {lo: 1e4, hi: 1e6}\nmeasurements:\n  - {scenario: x.yaml, metric: ess_K, target: 0, sigma: 1}'
bad bad_bound 2 $'parameters:\n  C_engine_JK: {lo: 1e4, hi: nope}\nmeasurements: []'
bad no_sigma 4 $'parameters:\n  C_engine_JK: {lo: 1e4, hi: 1e6}\nmeasurements:\n  - {metric: pavg_W, target: 150}'
bad bad_column 4 $'parameters:\n  C_engine_JK: {lo: 1e4, hi: 1e6}\nmeasurements:\n  - {series: bench.csv, signal: T_engine_K, column: Te, sigma: 1, set: {duration_s: 120}}'
bad no_signal 5 $'parameters:\n  C_engine_JK: {lo: 1e4, hi: 1e6}\nmeasurements:\n  - {metric: mean, window: [0, 10], target: 1, sigma: 1,\n     signal: T_enigne_K, set: {duration_s: 10}}'
"$bin" calibrate "$tmp/none.yaml" 2>/dev/null
[ $? -eq 2 ] || fail "(c) a missing targets file: expected exit 2"

# ---- (d) a lag target
cat >"$tmp/lag.yaml" <<'EOT'
parameters:
  V_t_pump_m3: {lo: 1e-3, hi: 0.2, log: true, initial: 0.02}
measurements:
  - {name: pump_lag, metric: lag_s, actuator: pump, target: 0.08, sigma: 0.005}
EOT
"$bin" calibrate "$tmp/lag.yaml" --out "$tmp/lag_fit.yaml" --jobs 2 >"$tmp/lag.out" 2>&1 || { cat "$tmp/lag.out"; fail "(d) calibrate"; }
vt=$(awk '/^  V_t_pump_m3:/ { print $2 }' "$tmp/lag_fit.yaml")
lag=$("$bin" lag --actuator pump --set "V_t_pump_m3=$vt" --json | "$HT_PY" -c 'import json,sys; print(json.load(sys.stdin)["lag_s"])')
echo "(d) V_t_pump_m3 = $vt m^3 gives a pump lag of $lag s (target 0.08 s, from 0.223 s)"
awk -v l="$lag" 'BEGIN { exit !(l > 0.0799 && l < 0.0801) }' || fail "(d) the fitted line volume gives $lag s"
# ---- (e) Ctrl-C: the fit stops after the iteration under way and still writes
# its best point (status "interrupted", exit 1); without the handler the
# program's own SIGINT flag was never read and the fit ran to its end
"$bin" calibrate "$tmp/targets.yaml" --cost-tol 0 --max-iter 200 --out "$tmp/int.yaml" --report "$tmp/int.json" \
  --jobs 1 >"$tmp/int.out" 2>"$tmp/int.err" &
CP=$!
for _ in $(seq 1 600); do grep -q "^calibrate: iteration 0 " "$tmp/int.err" && break; sleep 0.1; done
kill -INT $CP
wait $CP
rc=$?
cat "$tmp/int.err" | tail -2
[ "$rc" -eq 1 ] || fail "(e) interrupted calibrate: exit $rc, expected 1"
grep -q "interrupted (not converged) after" "$tmp/int.out" || { cat "$tmp/int.out"; fail "(e) no interrupted status"; }
grep -q "^  C_engine_JK: " "$tmp/int.yaml" || fail "(e) no overlay written"
"$HT_PY" -c "import json,sys; r=json.load(open(sys.argv[1])); assert 'interrupted' in r['status'], r['status']" \
  "$tmp/int.json" || fail "(e) report"
echo "(e) $(head -1 "$tmp/int.out")"
echo "PASS: calibrate"
