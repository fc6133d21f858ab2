#!/usr/bin/env bash
# A solver failure: exit 1, one line naming the time, the step size and the
# state component that failed, and the results up to that time kept and
# parseable.  The failure is provoked with a fan line ~10^7 times stiffer than
# the bench's (V_t 1e-9 m^3, beta 1e11 Pa) at a 1e-12 relative tolerance,
# where CVODE's error test fails repeatedly at the step-size floor.
# Args: $1 hydrotherm binary, $2 source dir.
set -u
. "$(dirname "$0")/lib.sh"
ht_test_init "$1" "$2"
ht_fail_fast

"$bin" run --set V_t_fan_m3=1e-9 --set beta_Pa=1e11 --set rtol=1e-12 --set atol_scale=1e-9 \
  --set duration_s=300 --out r.csv -q >out.txt 2>err.txt
rc=$?
[ $rc -eq 1 ] || fail "expected exit 1 for a solver failure, got $rc"
[ "$(wc -l <err.txt)" -eq 1 ] || fail "expected one error line, got: $(cat err.txt)"
grep -q "CVODE failed at t = " err.txt || fail "no failure time in: $(cat err.txt)"
grep -q "h = " err.txt || fail "no step size in: $(cat err.txt)"
grep -q "largest local error in y\[[0-9]*\] (" err.txt || fail "no state component in: $(cat err.txt)"
grep -q "results up to t = " err.txt || fail "does not say what was kept: $(cat err.txt)"
[ -s r.csv ] || fail "no results kept"
t_fail=$(sed -n 's/.*run failed at t = \([0-9.]*\) s.*/\1/p' err.txt)
awk -F, -v tf="$t_fail" '/^#/ { next } !hdr { hdr = 1; if ($1 != "t_s") exit 1; next }
  { if (NF < 14) exit 2; last = $1 } END { if (last + 0.011 < tf || last > tf + 1e-9) exit 3 }' r.csv ||
  fail "results CSV malformed or not up to t = $t_fail s"
echo PASS
