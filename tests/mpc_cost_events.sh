#!/usr/bin/env bash
# mpc_cost_events.sh -- bench/mpc_cost.c's timed law is the law: on poppet Test 12 (the fan's
# duty through the PWM drive, whose edges are the law's events between samples) its run gives
# the e_ss, e_max and P_avg of `hydrotherm run --set controller=mpc` on the same scenario (a
# wrapper that dropped the events left the valves as the samples set them: on Test 14 e_ss
# 197.5 K).
# usage: mpc_cost_events.sh HT_MPC_COST HYDROTHERM SOURCE_DIR
set -u
cost=$(realpath "$1")
. "$(dirname "$0")/lib.sh"
ht_test_init "$2" "$3"
sc=$src/examples/thesis/test12.yaml
# 200 s: the reference is reached at 17 s and the PWM edges come every second
# from the start; a wrapper without the law's events (next_event, event NULL)
# gives e_ss 17.3 K, e_max 17.3 K, P_avg 37.5 W over 200 s against the run's
# 0.0052 K, 0.0866 K, 310.0 W (most of the test's CPU is the two MPC designs)
d=200
"$cost" "$sc" duration_s=$d >cost.txt 2>&1 || fail "ht_mpc_cost: exit $?: $(cat cost.txt)"
"$bin" run "$sc" --set controller=mpc --set duration_s=$d --out run.csv --every 100 -q >run.txt 2>&1 ||
  fail "run: exit $?"
read -r ce cm cp <<<"$(sed -n 's/.*e_ss \([0-9.e+-]*\) K, e_max \([0-9.e+-]*\) K, P_avg \([0-9.e+-]*\) W.*/\1 \2 \3/p' cost.txt)"
re=$(sed -n 's/^ *ess_K *\([0-9.e+-]*\) .*/\1/p' run.txt)
rm_=$(sed -n 's/^ *emax_K *\([0-9.e+-]*\) .*/\1/p' run.txt)
rp=$(sed -n 's/^ *pavg_W *\([0-9.e+-]*\) .*/\1/p' run.txt)
echo "Test 12, $d s, mpc: ht_mpc_cost e_ss $ce K e_max $cm K P_avg $cp W; run e_ss $re K e_max $rm_ K P_avg $rp W"
[ -n "$ce" ] && [ "$ce" = "$re" ] || fail "e_ss: ht_mpc_cost $ce K, run $re K"
[ -n "$cm" ] && [ "$cm" = "$rm_" ] || fail "e_max: ht_mpc_cost $cm K, run $rm_ K"
awk -v a="$cp" -v b="$rp" 'BEGIN { exit !(a != "" && b != "" && (a - b < 0.051 && b - a < 0.051)) }' ||
  fail "P_avg: ht_mpc_cost $cp W, run $rp W"
ht_finish mpc_cost_events
