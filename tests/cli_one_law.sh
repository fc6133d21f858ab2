#!/usr/bin/env bash
# cli_one_law.sh -- the scenario's `controller:` is the law every command
# runs (one library call builds a scenario's world: ht_scenario_build).
# Test 2 for 300 s with controller=lqi and with controller=mpc: run, sweep
# (a one-point grid) and calibrate (a metric target evaluated at the initial
# point) give the same e_ss to 10 significant digits, different from the
# PID's (sweep used to run the PID in the law's place and matched the PID).
# usage: cli_one_law.sh HYDROTHERM_BINARY SOURCE_DIR
set -u
. "$(dirname "$0")/lib.sh"
ht_test_init "$1" "$2"
ht_fail_fast
SCN="$src/examples/thesis/test02.yaml"
passed=0

ess_run() { # LAW -> e_ss of `run`
  "$bin" run "$SCN" --set controller="$1" --set duration_s=300 --out /dev/null \
    --metrics-json "run_$1.json" >/dev/null 2>err || fail "run $1: $(cat err)"
  sed -n 's/.*"ess_K": *\([-0-9.eE+]*\).*/\1/p' "run_$1.json"
}
ess_sweep() { # LAW -> e_ss of `sweep`
  "$bin" sweep "$SCN" --set controller="$1" --vary duration_s=300:300:1 --metrics ess_K \
    --out "sw_$1.csv" >/dev/null 2>err || fail "sweep $1: $(cat err)"
  awk -F, 'NR == 2 {print $3}' "sw_$1.csv"
}
same() { # A B WHAT: equal to 10 significant digits
  awk -v a="$1" -v b="$2" 'BEGIN { d = a - b; if (d < 0) d = -d; s = a < 0 ? -a : a;
                                    exit !(d <= 1e-10 * s + 1e-15) }' || fail "$3: $1 against $2"
}

pid=$(ess_run pid)
for law in lqi mpc; do
  r=$(ess_run "$law")
  s=$(ess_sweep "$law")
  echo "$law: run e_ss $r K, sweep $s K (pid: $pid K)"
  [ -n "$r" ] && [ -n "$s" ] || fail "$law: no e_ss"
  same "$r" "$s" "$law: sweep's e_ss differs from run's"
  if awk -v a="$r" -v b="$pid" 'BEGIN { d = a - b; exit !(d < 1e-6 && d > -1e-6) }'; then
    fail "$law: e_ss $r is the PID's"
  fi
  passed=$((passed + 1))
done

# calibrate evaluates the same run: its report's model value at the initial
# point is run's e_ss at those parameters
cat >t.yaml <<EOF
parameters:
  tau_thermocouple_s: {lo: 0, hi: 1, initial: 0.5}
measurements:
  - {name: e, scenario: $SCN, metric: ess_K, target: 0.05, sigma: 0.01,
     set: {controller: 1, duration_s: 300}}
EOF
"$bin" calibrate t.yaml --max-iter 1 --report rep.json >/dev/null 2>err
rc=$?
[ "$rc" -le 1 ] || fail "calibrate: exit $rc: $(cat err)"
c=$("$HT_PY" -c "import json; print(json.load(open('rep.json'))['residuals'][0]['initial'])")
"$bin" run "$SCN" --set controller=lqi --set duration_s=300 --set tau_thermocouple_s=0.5 \
  --out /dev/null --metrics-json cal.json >/dev/null 2>err || fail "run: $(cat err)"
r=$(sed -n 's/.*"ess_K": *\([-0-9.eE+]*\).*/\1/p' cal.json)
echo "lqi: calibrate's initial model e_ss $c K, run's $r K"
same "$r" "$c" "calibrate's e_ss differs from run's"
passed=$((passed + 1))

# linearize runs the scenario's law to the operating point
"$bin" linearize "$SCN" --set controller=lqi --set duration_s=300 --at-time 100 --out lin.json \
  >/dev/null 2>err || fail "linearize with controller=lqi: $(cat err)"
passed=$((passed + 1))
echo "$passed passed, 0 failed"
