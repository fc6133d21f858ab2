#!/usr/bin/env bash
# cli_lqi.sh -- the LQI and MPC laws (controller = lqi | mpc, plugin/linear/): on servo Test 2
# (sinusoidal reference, 3000 s) and poppet Test 20 (the fan's duty through the
# PWM drive) each one's e_ss beats the PID's of the same run
# length; and the same law drives the bench loop: the simulation's sensors
# replayed to `hydrotherm bench --io replay: --lockstep --set controller=lqi`
# give the commands the simulated law computed, sample by sample (as
# cli_one_controller.sh checks for the built-in law).  Bad input: an unknown
# law exits 2.
# usage: cli_lqi.sh HYDROTHERM_BINARY SOURCE_DIR
set -u
. "$(dirname "$0")/lib.sh"
ht_test_init "$1" "$2"
sc="$src/examples/thesis/test02.yaml"

ess() { sed -n 's/^ *ess_K *\([0-9.e+-]*\) .*/\1/p' "$1"; }
for t in test02 test20; do
  "$bin" run "$src/examples/thesis/$t.yaml" --out pid.csv --every 100 >pid_$t.txt 2>&1 || fail "pid $t run: exit $?"
done
turned_back=0  # poppet runs whose fan turned back below -1 rpm (the replay's |fan_rpm|)
for law in lqi mpc; do
 for sc in "$src/examples/thesis/test02.yaml" "$src/examples/thesis/test20.yaml"; do
  t=$(basename "$sc" .yaml)
  warm=()
  "$bin" run "$sc" --set controller=$law --out $law.csv --every 100 >$law.txt 2>&1 || fail "$law run: exit $?"
  p=$(ess pid_$t.txt)
  l=$(ess $law.txt)
  echo "$(basename "$sc") e_ss: pid $p K, $law $l K"
  awk -v p="$p" -v l="$l" 'BEGIN { exit !(l > 0 && p > 0 && l < p) }' || fail "$law e_ss $l K does not beat pid $p K"

  # the bench loop against a replay of the simulated sensors, on the servo and
  # the poppet valves.  The speed pick-ups read the speed's magnitude (the
  # poppet fan turns back to about -10 rpm in its first pulses, drawn through
  # the check valve): the replay gets |fan_rpm|, what the bench's counter would
  # have logged and what the simulated sensor reads
  d=220
  "$bin" run "$sc" --set controller=$law --set duration_s=$d "${warm[@]}" --out sim.csv >/dev/null 2>&1 || fail "short run"
  awk -F, -f "$src/tests/replay_sensors.awk" sim.csv >replay.csv
  "$bin" bench "$sc" --io replay:replay.csv --lockstep --set controller=$law --set duration_s=$d "${warm[@]}" --out log.csv \
    >bench.out 2>&1 || { cat bench.out; fail "bench failed"; }
  # row by row: the commands, and on the poppets the duties and the four coils
  res=$(awk -F, -f "$src/tests/replay_compare.awk" sim.csv log.csv)
  read -r ns nb cmp bad first <<<"$res"
  echo "$law bench replay ($t): $nb samples, $cmp values compared, $bad differ ${first:-}"
  [ "$nb" -ge $((ns - 1)) ] && [ "$nb" -gt 1000 ] || fail "bench logged $nb samples, the run $ns"
  [ "${bad:-0}" -eq 0 ] || fail "the bench loop's $law commands differ from the simulated $law's ($first)"
  # the commands move (the law is not a constant): the fan's voltage, on the
  # poppets its duty
  col=u_fan_V
  [ "$t" = test20 ] && col=duty_fan
  awk -F, -v col=$col 'NR == 1 { for (i = 1; i <= NF; ++i) c[$i] = i; next } NR == 2 { a = $c[col] }
           { if ($c[col] != a) moved = 1 } END { exit !moved }' sim.csv || fail "$law fan command $col never moves"
  if [ "$t" = test20 ]; then  # its pulses reached the coil; did the fan turn back?
    awk -F, 'NR == 1 { for (i = 1; i <= NF; ++i) c[$i] = i; next }
             { if ($c["coil1_fan"] > 0.5) on = 1 } END { exit !on }' sim.csv ||
      fail "$law on the poppets: the fan's coil never pulsed"
    awk -F, 'NR == 1 { for (i = 1; i <= NF; ++i) c[$i] = i; next }
             { if ($c["fan_rpm"] < -1) back = 1 } END { exit !back }' sim.csv && turned_back=$((turned_back + 1))
  fi

 done
done
[ "$turned_back" -ge 1 ] || fail "no poppet run turned its fan back: the replay's |fan_rpm| was not exercised"
"$bin" run "$sc" --set controller=mpcx --out x.csv >/dev/null 2>err.txt
[ $? -eq 2 ] && [ "$(wc -l <err.txt)" -eq 1 ] || fail "controller=mpcx: $(cat err.txt)"
"$bin" run "$sc" --set controller=lqi --set control=open_loop --out x.csv >/dev/null 2>err.txt
[ $? -eq 2 ] && [ "$(wc -l <err.txt)" -eq 1 ] || fail "lqi with control=open_loop: $(cat err.txt)"

[ "$fails" -eq 0 ] && echo "cli_lqi: all passed"
exit "$fails"
