#!/usr/bin/env bash
# cli_lag.sh -- `hydrotherm lag` and `hydrotherm characterize`: the JSON line,
# the sweep tables and CSV columns, the lag growing with J (both default
# inertias in the J sweep), Figure 3.5 monotone in spool position, and bad
# input (exit 2, one line on stderr, no file written).
# usage: cli_lag.sh HYDROTHERM_BINARY SOURCE_DIR
set -u
. "$(dirname "$0")/lib.sh"
ht_test_init "$1" "$2"

out=$("$bin" lag --actuator fan --json) || fail "lag --json: exit $?"
echo "$out" | grep -Eq '^\{"lag_s": [0-9.e-]+, "phase_deg": [0-9.e-]+, "amplitude_rpm": [0-9.e-]+' ||
  fail "lag --json: $out"

"$bin" lag --actuator fan --sweep-J --csv J.csv >/dev/null || fail "sweep-J: exit $?"
head -1 J.csv | grep -q '^J_kgm2,lag_s,phase_deg,amplitude_rpm' || fail "J.csv header: $(head -1 J.csv)"
grep -q '^0.000112984829,' J.csv || fail "J sweep lacks the model inertia 1.13 kg.cm^2"
grep -q '^0.131881' J.csv || fail "J sweep lacks the fan assembly 1319 kg.cm^2"
awk -F, 'NR > 2 && $2 <= prev { bad = 1 } NR > 1 { prev = $2 } END { exit bad }' J.csv ||
  fail "lag does not grow with J: $(cat J.csv)"

"$bin" lag --actuator pump --sweep-freq --values 0.5,1,2 --csv f.csv >/dev/null || fail "sweep-freq: exit $?"
head -1 f.csv | grep -q '^freq_Hz,lag_s,phase_deg,amplitude_rpm' || fail "f.csv header"
[ "$(wc -l <f.csv)" -eq 4 ] || fail "f.csv: $(wc -l <f.csv) lines, expected 4"

"$bin" characterize --actuator fan --points 3 --csv c.csv >/dev/null || fail "characterize: exit $?"
head -1 c.csv | grep -q '^x_over_xmax,rpm_3450kPa,rpm_5170kPa,rpm_6890kPa' || fail "c.csv header: $(head -1 c.csv)"
awk -F, 'NR == 3 { if (!($2 < $3 && $3 < $4)) bad = 1 } NR == 4 { if (!($4 > 0)) bad = 1 } END { exit bad }' c.csv ||
  fail "characterize: speed not rising with supply pressure: $(cat c.csv)"

bad() {
  local name=$1; shift
  "$@" >/dev/null 2>err
  local rc=$?
  [ $rc -eq 2 ] || fail "$name: exit $rc, expected 2"
  [ "$(wc -l <err)" -eq 1 ] || fail "$name: stderr: $(cat err)"
  grep -q '^hydrotherm: ' err || fail "$name: stderr: $(cat err)"
}
bad no-actuator "$bin" lag
bad bad-actuator "$bin" lag --actuator blower
bad clipped "$bin" lag --actuator fan --offset-V 8 --amplitude-V 3
bad bad-key "$bin" lag --actuator fan --set J_fan=1
bad csv-no-sweep "$bin" lag --actuator fan --csv x.csv
bad both-sweeps "$bin" lag --actuator fan --sweep-J --sweep-freq
bad bad-supply "$bin" characterize --actuator pump --supply-kPa 100,x
bad bad-points "$bin" characterize --actuator fan --points 1
[ ! -e x.csv ] || fail "a file was written on bad input"

[ $fails -eq 0 ] && echo "cli_lag: all checks passed"
exit $((fails > 0))
