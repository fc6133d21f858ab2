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
bin=$(realpath "$1")
src=$(realpath "$2")
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
cd "$tmp" || exit 1
fails=0
fail() { echo "FAIL: $*"; fails=$((fails + 1)); }
sc="$src/examples/thesis/test02.yaml"

ess() { sed -n 's/^ *ess_K *\([0-9.e+-]*\) .*/\1/p' "$1"; }
for t in test02 test20; do
  "$bin" run "$src/examples/thesis/$t.yaml" --out pid.csv --every 100 >pid_$t.txt 2>&1 || fail "pid $t run: exit $?"
done
for law in lqi mpc; do
 for sc in "$src/examples/thesis/test02.yaml" "$src/examples/thesis/test20.yaml"; do
  t=$(basename "$sc" .yaml)
  warm=()
  "$bin" run "$sc" --set controller=$law --out $law.csv --every 100 >$law.txt 2>&1 || fail "$law run: exit $?"
  p=$(ess pid_$t.txt)
  l=$(ess $law.txt)
  echo "$(basename "$sc") e_ss: pid $p K, $law $l K"
  awk -v p="$p" -v l="$l" 'BEGIN { exit !(l > 0 && p > 0 && l < p) }' || fail "$law e_ss $l K does not beat pid $p K"

  # the bench loop against a replay of the simulated sensors (servo only: on
  # the poppets the fan turns back to -10 rpm in the first pulses, which the
  # register map's range [0, 5000] refuses in a replay)
  [ "$t" = test20 ] && continue
  d=220
  "$bin" run "$sc" --set controller=$law --set duration_s=$d "${warm[@]}" --out sim.csv >/dev/null 2>&1 || fail "short run"
  awk -F, 'NR == 1 { for (i = 1; i <= NF; ++i) c[$i] = i
                     print "t_s,T_engine_K,T_radiator_K,T_ambient_K,fan_rpm,pump_rpm"; next }
           { print $c["t_s"] "," $c["T_engine_K"] "," $c["T_radiator_K"] "," $c["T_amb_K"] "," $c["fan_rpm"] "," $c["pump_rpm"] }' \
    sim.csv >replay.csv
  "$bin" bench "$sc" --io replay:replay.csv --lockstep --set controller=$law --set duration_s=$d "${warm[@]}" --out log.csv \
    >bench.out 2>&1 || { cat bench.out; fail "bench failed"; }
  res=$(awk -F, '
    function near(a, b,   d, m) { d = a - b; if (d < 0) d = -d; m = (a < 0 ? -a : a); return d <= 1e-6 + 1e-5 * m }
    FNR == 1 { file++ }
    file == 1 && FNR == 1 { for (i = 1; i <= NF; ++i) sc[$i] = i; next }
    file == 1 { ns++; f[ns] = $sc["u_fan_V"]; p[ns] = $sc["u_pump_V"]; q[ns] = $sc["Q_in_W"]; next }
    /^#/ { next }
    file == 2 && !hb { for (i = 1; i <= NF; ++i) bc[$i] = i; hb = 1; next }
    file == 2 { nb++
      if (!near(f[nb], $bc["u_fan_V"]) || !near(p[nb], $bc["u_pump_V"]) || !near(q[nb], $bc["Q_in_W"])) {
        bad++; if (!first) first = sprintf("t=%s sim %s %s bench %s %s", $bc["t_s"], f[nb], p[nb], $bc["u_fan_V"], $bc["u_pump_V"]) } }
    END { printf "%d %d %d %s\n", ns, nb, bad, first }' sim.csv log.csv)
  read -r ns nb bad first <<<"$res"
  echo "$law bench replay: $nb samples, $bad differ ${first:-}"
  [ "$nb" -ge $((ns - 1)) ] && [ "$nb" -gt 1000 ] || fail "bench logged $nb samples, the run $ns"
  [ "${bad:-0}" -eq 0 ] || fail "the bench loop's $law commands differ from the simulated $law's ($first)"
  # the commands move (the law is not a constant)
  awk -F, -v col=u_fan_V 'NR == 1 { for (i = 1; i <= NF; ++i) c[$i] = i; next } NR == 2 { a = $c[col] }
           { if ($c[col] != a) moved = 1 } END { exit !moved }' sim.csv || fail "$law fan command $col never moves"

 done
done
"$bin" run "$sc" --set controller=mpcx --out x.csv >/dev/null 2>err.txt
[ $? -eq 2 ] && [ "$(wc -l <err.txt)" -eq 1 ] || fail "controller=mpcx: $(cat err.txt)"
"$bin" run "$sc" --set controller=lqi --set control=open_loop --out x.csv >/dev/null 2>err.txt
[ $? -eq 2 ] && [ "$(wc -l <err.txt)" -eq 1 ] || fail "lqi with control=open_loop: $(cat err.txt)"

[ "$fails" -eq 0 ] && echo "cli_lqi: all passed"
exit "$fails"
