#!/usr/bin/env bash
# cli_lag.sh -- `hydrotherm lag` and `hydrotherm characterize`: the JSON line,
# the sweep tables and CSV columns, the lag growing with J (both default
# inertias in the J sweep), Figure 3.5 monotone in spool position, and bad
# input (exit 2, one line on stderr, no file written).
# The tables are the library's (ht_lag_study_run, ht_char_study): a sweep's
# failed point is a row of '-' with its message on stderr and no CSV row, a
# point that did not settle is marked '?' and ends the grid after its row.
# usage: cli_lag.sh HYDROTHERM_BINARY SOURCE_DIR
set -u
. "$(dirname "$0")/lib.sh"
ht_test_init "$1" "${2:-.}"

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

# a sweep whose first value cannot run (0.1 Hz: no period in 5 s): its row
# is '-' and the sweep goes on; bad input, so exit 2
"$bin" lag --actuator fan --sweep-freq --values 0.1,1 --t-max 5 --csv h.csv >out 2>err
rc=$?
[ $rc -eq 2 ] || fail "failed point: exit $rc, expected 2"
grep -Eq '^ +0\.1 +- +- +- +-$' out || fail "failed point: no row of '-': $(cat out)"
grep -Eq '^ +1 +0\.[0-9]{4} .*\(not periodic yet\)$' out || fail "failed point: the next value's row: $(cat out)"
[ "$(grep -c 'holds no complete period' err)" -eq 1 ] || fail "failed point: stderr: $(cat err)"
[ "$(wc -l <h.csv)" -eq 2 ] && grep -q '^1,' h.csv || fail "failed point: h.csv: $(cat h.csv)"

# a grid whose points do not settle in 3 s: marked '?', the table ends after
# that row, no CSV, exit 1
"$bin" characterize --actuator fan --points 3 --t-max 3 --csv e.csv >out 2>err
rc=$?
[ $rc -eq 1 ] || fail "unsettled: exit $rc, expected 1"
[ "$(grep -c '?' out)" -eq 1 ] && tail -1 out | grep -Eq '^ +0\.500( +[0-9.]+\?){3}$' ||
  fail "unsettled: the table: $(cat out)"
[ ! -e e.csv ] || fail "unsettled: e.csv written"

bad() {
  local name=$1; shift
  ht_refused "$name" "$@"
  grep -q '^hydrotherm: ' "$tmp/err.txt" || fail "$name: stderr: $(cat "$tmp/err.txt")"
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

ht_finish cli_lag
