#!/usr/bin/env bash
# cli_bode.sh -- `hydrotherm bode`: the 1 Hz lag of the linear model for the
# Figure 3.6 set-up agrees with `hydrotherm lag` (the nonlinear plant, 5 +
# 3 sin(2 pi t) V) within 3 %, for both fan inertias (fan_assembly_inertia 0
# and 1); the CSV columns; --check prints both; bad input exits 2.
# usage: cli_bode.sh HYDROTHERM_BINARY SOURCE_DIR
set -u
. "$(dirname "$0")/lib.sh"
ht_test_init "$1" "$2"

for J in 0 1; do
  "$bin" bode --input u_fan_V --output fan_rpm --freq-Hz 1:1:1 --set fan_assembly_inertia=$J \
    --csv b$J.csv >/dev/null || fail "bode J=$J: exit $?"
  lag=$("$bin" lag --actuator fan --json --set fan_assembly_inertia=$J) || fail "lag J=$J: exit $?"
  lag_s=$(echo "$lag" | sed -E 's/.*"lag_s": ([^,]+),.*/\1/')
  bode_s=$(awk -F, 'NR == 2 { print $5 }' b$J.csv)
  awk -v a="$bode_s" -v b="$lag_s" 'BEGIN { d = (a - b) / b; if (d < 0) d = -d; exit !(d <= 0.03 && b > 0) }' ||
    fail "J=$J: bode 1 Hz lag $bode_s s vs lag $lag_s s: more than 3 % apart"
  echo "fan_assembly_inertia=$J: bode $bode_s s, lag $lag_s s"
done
head -1 b0.csv | grep -q '^freq_Hz,magnitude,magnitude_dB,phase_deg,lag_s$' || fail "csv header: $(head -1 b0.csv)"

"$bin" bode --input u_pump_V --output pump_rpm --freq-Hz 0.5:2:3 --check >chk.txt || fail "--check: exit $?"
grep -q 'sim_lag_s' chk.txt || fail "--check prints no time-domain column: $(cat chk.txt)"
[ "$(grep -cE '^ +[0-9.]+ .*%' chk.txt)" -eq 3 ] || fail "--check: expected 3 checked rows: $(cat chk.txt)"

"$bin" bode "$src/examples/thesis/test01.yaml" --input Q_in_W --output T_engine_K --set u_fan0_V=5 \
  --set u_pump0_V=5 --freq-Hz 1e-4:1e-1:4 --csv t.csv >/dev/null || fail "bode FILE: exit $?"
# the engine temperature lags the heat: the phase falls with frequency
awk -F, 'NR > 2 && $4 >= prev { bad = 1 } NR > 1 { prev = $4 } END { exit bad }' t.csv || fail "phase not falling: $(cat t.csv)"

bad() { ht_refused "bode $*" "$bin" bode "$@"; }
bad --input u_fan_V
bad --input u_fan_V --output fan_rpm --freq-Hz 2:1:3
bad --input u_fan_V --output pump_rpm --check
bad --input Q_in_W --output fan_rpm
bad "$src/examples/thesis/test01.yaml" --input u_fan_V --output fan_rpm --check
bad --input u_fan_V --output fan_rpm --check --offset-V 8
bad --input u_fan_V --output nope
bad --input u_fan_V --output fan_rpm --plot x.png

ht_finish cli_bode
