#!/usr/bin/env bash
# cli_robust.sh -- the model-based laws on plants they were not designed on (a shortened
# bench/robust.sh): LQI and MPC designed on the scenario file (--design-set names the law only),
# run on a radiator 30 % less effective, 50 % more heat and both valves' flow gain doubled.  On
# fixed-reference Test 1 neither keeps an offset (e_ss <= 0.05 K: the integral goes on through the
# fan while the pump sits at its bound), the pump rests at the design's speed (within 1 rpm) and
# P_avg is at most 5 % above the PID's; on sine Test 2 both stay stable (e_max below 3 K); with a
# 3 s command delay (within the default keys' delay margins) neither keeps an offset on Test 1;
# the MPC under 35 kph ram air it was not designed for holds Test 2 within 0.3 K (its integral
# goes on through the pump while the fan sits at its floor) and its nominal Test 1 overshoots the
# reference by less than 0.3 K after the warm-up (its integral held over the first prediction step), and holds Test 2 on the bench set;
# the LQI with its preview of the sine holds poppet Test 12 on the bench set within 0.1 K and
# spends on Test 2 there at most 5 % more than the PID.  And the
# design options themselves: designing on the run's own configuration is the run without them,
# bit for bit; the design on the file differs from the design on the run's plant; a bad
# --design-set key is refused (exit 2).
# usage: cli_robust.sh HYDROTHERM_BINARY SOURCE_DIR
set -u
. "$(dirname "$0")/lib.sh"
ht_test_init "$1" "$2"
ex=$src/examples/thesis

# the mean of a results column over the last 500 s (the header lines '#' skipped)
tail_mean() {
  awk -F, -v col="$2" '/^#/ {next} !h {for (i = 1; i <= NF; ++i) if ($i == col) c = i; h = 1; next}
    {t[n] = $1; v[n++] = $c} END {for (i = 0; i < n; ++i) if (t[i] >= t[n - 1] - 500) {s += v[i]; k++}
    if (k) printf "%.6g", s / k}' "$1"
}
# the laws' pump speed at rest on the plant they were designed on (the design's)
for law in lqi mpc; do
  "$bin" run "$ex/test01.yaml" --set controller=$law --out r.csv --every 100 -q >m.txt 2>&1 ||
    fail "test01 $law: exit $?: $(cat m.txt)"
  eval "rpm0_$law=$(tail_mean r.csv pump_rpm)"
done
for plant in eps=0.483 Q_in_W=18000 orifice_scale=0.1017928; do
  # the PID's power on this plant (Test 1)
  "$bin" run "$ex/test01.yaml" --set "$plant" --out r.csv --every 100 -q >m.txt 2>&1 ||
    fail "test01 pid $plant: exit $?: $(cat m.txt)"
  p_pid=$(ht_metric pavg_W m.txt)
  for law in lqi mpc; do
    for t in 01 02; do
      "$bin" run "$ex/test$t.yaml" --set controller=$law --set "$plant" --design-set controller=$law \
        --out r.csv --every 100 -q >m.txt 2>&1 || fail "test$t $law $plant: exit $?: $(cat m.txt)"
      e=$(ht_metric ess_K m.txt)
      x=$(ht_metric emax_K m.txt)
      echo "test$t, $law designed on the file, run with $plant: e_ss $e K, e_max $x K"
      if [ $t = 01 ]; then
        ht_le "$e" 0.05 || fail "test01 $law on $plant: e_ss $e K > 0.05 K (a steady offset)"
        # the steady work is the fan's: the pump rests at the design's speed (its own integral;
        # without it, on eps, 1398 rpm against the design's 825), and the power is the PID's or
        # less (without it +8 %)
        p=$(ht_metric pavg_W m.txt)
        rpm=$(tail_mean r.csv pump_rpm)
        eval "rpm0=\$rpm0_$law"
        echo "  P_avg $p W (PID $p_pid W), pump at rest $rpm rpm (designed at $rpm0 rpm)"
        ht_le "$p" "$(awk -v a="$p_pid" 'BEGIN { print 1.05 * a }')" ||
          fail "test01 $law on $plant: P_avg $p W > 1.05 x the PID's $p_pid W"
        awk -v a="$rpm" -v b="$rpm0" 'BEGIN { d = a - b; exit !(d < 1 && d > -1) }' ||
          fail "test01 $law on $plant: the pump rests at $rpm rpm, not the design's $rpm0 rpm"
      else
        ht_le "$x" 3.0 || fail "test02 $law on $plant: e_max $x K"
      fi
    done
  done
done

# a 3 s command delay, within the default keys' delay margins (>= 10.6 s; with lq_weight_u_V 1 the
# LQI's was 2.86 s and it oscillated, docs/control.md "Robust margins"): both laws hold Test 1
# without an offset
for law in lqi mpc; do
  "$bin" run "$ex/test01.yaml" --set controller=$law --set command_delay_s=3 \
    --design-set controller=$law --out r.csv --every 100 -q >m.txt 2>&1 || fail "test01 $law delay: exit $?: $(cat m.txt)"
  e=$(ht_metric ess_K m.txt)
  echo "test01, $law, run with a 3 s command delay: e_ss $e K"
  ht_le "$e" 0.05 || fail "test01 $law with a 3 s command delay: e_ss $e K > 0.05 K"
done

# the MPC under 35 kph ram air (not in its design): the fan sits at its floor, the pump has the
# authority; held while the fan was at its floor, the integral gathered only the positive errors
# (e_ss 0.84 K); going on through the pump it holds the sine within 0.3 K (0.24 K)
"$bin" run "$ex/test02.yaml" --set controller=mpc --set v_ram_ms=9.7222 --design-set controller=mpc \
  --out r.csv --every 100 -q >m.txt 2>&1 || fail "test02 mpc ram: exit $?: $(cat m.txt)"
e=$(ht_metric ess_K m.txt)
echo "test02, mpc designed on the file, run with 35 kph ram air: e_ss $e K"
ht_le "$e" 0.3 || fail "test02 mpc under ram air: e_ss $e K > 0.3 K"

# the MPC on Test 2 on the bench set: the run starts 0.5 K below the sine with the fan in its band
# and never reaches the reference; with the integral held until it did, e_ss was 0.15 K (0.04 K)
"$bin" run "$ex/test02.yaml" --set controller=mpc --params "$src/examples/calibrate/bench_loop_gain.yaml" \
  --design-set controller=mpc --out r.csv --every 100 -q >m.txt 2>&1 || fail "test02 mpc bench: exit $?: $(cat m.txt)"
e=$(ht_metric ess_K m.txt)
echo "test02, mpc designed on the file, run on the bench set: e_ss $e K"
ht_le "$e" 0.1 || fail "test02 mpc on the bench set: e_ss $e K > 0.1 K (the integral held too long)"

# the LQI's preview of the sine (lqi_preview_s): on the bench set it follows poppet Test 12 within
# 0.1 K (0.04 K; reacting only, lqi_preview_s=0, 0.34 K: T_e swung 1.39 K for the reference's
# 1.11 K) and spends on servo Test 2 at most 5 % more than the PID (182 against 175 W; 204 W without)
bs=$src/examples/calibrate/bench_loop_gain.yaml
"$bin" run "$ex/test12.yaml" --set controller=lqi --params "$bs" --design-set controller=lqi \
  --out r.csv --every 100 -q >m.txt 2>&1 || fail "test12 lqi bench: exit $?: $(cat m.txt)"
e=$(ht_metric ess_K m.txt)
echo "test12, lqi designed on the file, run on the bench set: e_ss $e K"
ht_le "$e" 0.1 || fail "test12 lqi on the bench set: e_ss $e K > 0.1 K (no preview of the sine?)"
"$bin" run "$ex/test02.yaml" --params "$bs" --out r.csv --every 100 -q >m.txt 2>&1 ||
  fail "test02 pid bench: exit $?: $(cat m.txt)"
p_pid=$(ht_metric pavg_W m.txt)
"$bin" run "$ex/test02.yaml" --set controller=lqi --params "$bs" --design-set controller=lqi \
  --out r.csv --every 100 -q >m.txt 2>&1 || fail "test02 lqi bench: exit $?: $(cat m.txt)"
p=$(ht_metric pavg_W m.txt)
echo "test02, lqi designed on the file, run on the bench set: P_avg $p W (PID $p_pid W)"
ht_le "$p" "$(awk -v a="$p_pid" 'BEGIN { print 1.05 * a }')" ||
  fail "test02 lqi on the bench set: P_avg $p W > 1.05 x the PID's $p_pid W"

# the MPC's nominal Test 1: its integral held over the first prediction step (its first solve left
# both moves free for 2 s and wound -35 K s: e_max 1.12 K at lq_weight_u_V 0.3); the overshoot
# after the warm-up is small
"$bin" run "$ex/test01.yaml" --set controller=mpc --out r.csv --every 100 -q >m.txt 2>&1 ||
  fail "test01 mpc: exit $?: $(cat m.txt)"
x=$(ht_metric emax_K m.txt)
echo "test01, mpc: e_max $x K"
ht_le "$x" 0.3 || fail "test01 mpc: e_max $x K > 0.3 K (the warm-up wound the integral)"

# designed on the run's own configuration: the run without the design options, bit for bit
sc=$ex/test01.yaml
"$bin" run "$sc" --set controller=lqi --set duration_s=400 --out a.csv -q >a.txt 2>&1 || fail "run a"
"$bin" run "$sc" --set controller=lqi --set duration_s=400 --design-set controller=lqi \
  --design-set duration_s=400 --out b.csv -q >b.txt 2>&1 || fail "run b"
cmp -s <(grep -v "^#" a.csv) <(grep -v "^#" b.csv) || fail "designed on the run's own configuration, the results differ"
# on a changed plant the design on the file is another law than the design on the plant
"$bin" run "$sc" --set controller=lqi --set eps=0.483 --set duration_s=400 --out c.csv -q >c.txt 2>&1 || fail "run c"
"$bin" run "$sc" --set controller=lqi --set eps=0.483 --set duration_s=400 --design-set controller=lqi \
  --out d.csv -q >d.txt 2>&1 || fail "run d"
cmp -s <(grep -v "^#" c.csv) <(grep -v "^#" d.csv) && fail "designed on the file or on the run's plant: the same results"
"$bin" run "$sc" --set controller=lqi --design-set nokey=1 --out e.csv >/dev/null 2>err.txt
[ $? -eq 2 ] && [ "$(wc -l <err.txt)" -eq 1 ] || fail "--design-set nokey=1: $(cat err.txt)"

ht_finish cli_robust
