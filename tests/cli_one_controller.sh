#!/usr/bin/env bash
# cli_one_controller.sh -- the controller that simulates is the one that drives
# the bench.  For every shipped scenario (thesis tests 1-20, Figures 4.1 and
# 4.9, open-loop sines on servo and poppet valves): `hydrotherm run` writes its
# sensors and commands at every sample; its sensor columns are replayed to
# `hydrotherm bench --io replay: --lockstep`; the commands the bench loop
# writes (valve voltages, heater power, duties, the four coil outputs) must
# equal, sample by sample, those the simulated controller computed, to the
# bench log's printed precision (6 significant digits), or 1 uV: the replayed
# temperatures carry 10 significant digits (5e-8 K at 322 K), which the PID's
# gain (about 1 V/K) turns into a few 1e-8 V.
# usage: cli_one_controller.sh HYDROTHERM_BINARY SOURCE_DIR
set -u
. "$(dirname "$0")/lib.sh"
ht_test_init "$1" "$2"
ht_fail_fast
. "$(dirname "$0")/vbench.sh"
D=${HT_ONE_CONTROLLER_S:-220}   # seconds of each scenario (22 000 samples)

scenarios=("$src"/examples/thesis/test*.yaml "$src/examples/thesis/step_8V.yaml"
  "$src/examples/thesis/fig4_1_step10V.yaml" "$src/examples/beyond/open_loop_sine.yaml"
  "$src/examples/beyond/open_loop_sine_poppet.yaml")
[ "${#scenarios[@]}" -ge 24 ] || fail "expected 24 scenarios, found ${#scenarios[@]}"
pulsed=0
for f in "${scenarios[@]}"; do
  n=$(basename "$f" .yaml)
  # fig4_1 is a 1 s step response; the others run D seconds
  d=$D
  grep -q '^duration_s: *[0-9.]*$' "$f" && { fd=$(sed -n 's/^duration_s: *//p' "$f"); awk -v a="$fd" -v b="$D" 'BEGIN{exit !(a < b)}' && d=$fd; }
  "$bin" run "$f" --set duration_s="$d" --out "$tmp/$n.sim.csv" >"$tmp/$n.run.out" 2>&1 || { cat "$tmp/$n.run.out"; fail "$n: run failed"; }
  # the sensors the simulated controller read, as a replay file
  awk -F, -f "$src/tests/replay_sensors.awk" "$tmp/$n.sim.csv" >"$tmp/$n.replay.csv"
  "$bin" bench "$f" --io "replay:$tmp/$n.replay.csv" --lockstep --set duration_s="$d" --out "$tmp/$n.log.csv" \
    >"$tmp/$n.bench.out" 2>&1 || { cat "$tmp/$n.bench.out"; fail "$n: bench failed"; }
  # compare row by row: sim row k (t = k h) against bench row k
  res=$(awk -F, -f "$src/tests/replay_compare.awk" "$tmp/$n.sim.csv" "$tmp/$n.log.csv")
  read -r ns nb cmp bad first <<<"$res"
  echo "$n: $nb samples, $cmp values compared, $bad differ ${first:-}"
  [ "$nb" -ge 1 ] && [ "$nb" -ge $((ns - 1)) ] || fail "$n: bench logged $nb samples, the run $ns"
  [ "$bad" -eq 0 ] || fail "$n: the bench loop's commands differ from the simulated controller's ($first)"
  case $n in
    test1[1-9] | test20 | open_loop_sine_poppet)  # poppet: the fan pulses, the pump's valves stay open
      # a duty whose 1 Hz pulse is longer than the shortest the valves detect
      # gives pulses: the fan's coil is on at some samples, off at others
      minp=$(sed -n 's/^pwm_min_pulse_s: *//p' "$f")
      on=$(awk -F, -v minp="${minp:-0}" '/^#/ {next} !h {for (i = 1; i <= NF; ++i) c[$i] = i; h = 1; next}
                    {f += $c["coil_fan_1"]; p += $c["coil_pump_1"]; n++; if ($c["duty_fan"] > minp + 0.02) d++}
                    END {print f + 0, p + 0, n + 0, d + 0}' "$tmp/$n.log.csv")
      read -r f p m d <<<"$on"
      [ "$d" -eq 0 ] || { [ "$f" -gt 0 ] && [ "$f" -lt "$m" ]; } ||
        fail "$n: the fan's coil never pulses ($f of $m samples on, $d with a detectable duty)"
      [ "$d" -eq 0 ] || pulsed=$((pulsed + 1))
      [ "$p" -eq "$m" ] || fail "$n: the pump's valves are not open at every sample ($p of $m)"
      ;;
  esac
done
# With the bench set's lagged thermocouples (tau_thermocouple_s = 1 s) the law
# reads the filters' states: the replay carries those (T_*_sensed_K), and the
# bench loop again writes the run's commands
sc="$src/examples/thesis/test02.yaml"
"$bin" run "$sc" --params "$src/examples/thesis/bench.yaml" --set duration_s=60 --out "$tmp/lag.sim.csv" \
  >/dev/null 2>&1 || fail "lagged: run failed"
grep -v "^#" "$tmp/lag.sim.csv" | head -1 | grep -q T_engine_sensed_K || fail "lagged: the run has no sensed temperature: the lag was not exercised"
awk -F, -f "$src/tests/replay_sensors.awk" "$tmp/lag.sim.csv" >"$tmp/lag.replay.csv"
"$bin" bench "$sc" --params "$src/examples/thesis/bench.yaml" --io "replay:$tmp/lag.replay.csv" --lockstep \
  --set duration_s=60 --out "$tmp/lag.log.csv" >"$tmp/lag.bench.out" 2>&1 || { cat "$tmp/lag.bench.out"; fail "lagged: bench failed"; }
read -r ns nb cmp bad first <<<"$(awk -F, -f "$src/tests/replay_compare.awk" "$tmp/lag.sim.csv" "$tmp/lag.log.csv")"
echo "lagged thermocouples (bench set, test02): $nb samples, $cmp values compared, $bad differ ${first:-}"
[ "$nb" -ge $((ns - 1)) ] && [ "$cmp" -gt 0 ] && [ "${bad:-0}" -eq 0 ] || fail "lagged: the bench loop's commands differ ($first)"
# The same law over Modbus/TCP on loopback: the poppet open-loop scenario
# drives the virtual bench's coil outputs in lock-step; the bench's pump spins
# (its valves are open) and its fan follows the pulses, as in the simulation.
port=$(ht_free_port)
sc="$src/examples/beyond/open_loop_sine_poppet.yaml"
"$bin" virtual-bench "$sc" --listen "127.0.0.1:$port" --lockstep 2>"$tmp/vb.err" &
vb=$!
PIDS+=("$vb")
ht_vbench_wait "$tmp/vb.err" || { cat "$tmp/vb.err"; fail "modbus: the virtual bench did not start"; }
timeout 120 "$bin" bench "$sc" --io "modbus-tcp://127.0.0.1:$port" --lockstep --set duration_s=30 \
  --out "$tmp/mb.csv" >"$tmp/mb.out" 2>&1 || { cat "$tmp/mb.out"; fail "modbus: bench failed"; }
kill $vb 2>/dev/null
"$bin" run "$sc" --set duration_s=30 --out "$tmp/mbref.csv" >/dev/null 2>&1 || fail "modbus: run failed"
res=$(awk -F, 'FNR == 1 { file++ } /^#/ { next }
  !h[file] { for (i = 1; i <= NF; ++i) c[file, $i] = i; h[file] = 1; next }
  file == 1 && $c[1, "t_s"] >= 20 { rf += $c[1, "fan_rpm"]; rp += $c[1, "pump_rpm"]; nr++ }
  file == 2 && $c[2, "t_s"] >= 20 { bf += $c[2, "fan_rpm"]; bp += $c[2, "pump_rpm"]; nb++
                                    on += $c[2, "coil_fan_1"]; pump_open += $c[2, "coil_pump_1"] }
  END { printf "%.2f %.2f %.2f %.2f %d %d %d\n", rf / nr, bf / nb, rp / nr, bp / nb, on, pump_open, nb }' \
  "$tmp/mbref.csv" "$tmp/mb.csv")
read -r rf bf rp bp on popen nb <<<"$res"
echo "modbus lock-step, 20-30 s: fan mean $bf rpm (run $rf), pump mean $bp rpm (run $rp), fan coil on $on of $nb samples, pump valves open $popen"
[ "$on" -gt 0 ] && [ "$on" -lt "$nb" ] || fail "modbus: the fan's coil output does not pulse"
[ "$popen" -eq "$nb" ] || fail "modbus: the pump's valves are not open"
# the bench's plant follows the coils: speeds within 2 % of the simulation's
# (in lock-step a PWM edge between samples lands at the next sample, <= 10 ms late)
awk -v a="$bf" -v b="$rf" -v c="$bp" -v d="$rp" 'BEGIN { exit !(b > 100 && d > 100 && (a - b) ^ 2 <= (0.02 * b) ^ 2 && (c - d) ^ 2 <= (0.02 * d) ^ 2) }' ||
  fail "modbus: the bench's fan/pump ($bf/$bp rpm) do not follow the simulation's ($rf/$rp rpm)"

[ "$pulsed" -ge 1 ] || fail "no poppet scenario pulsed its fan: the coil check checked nothing"
echo "PASS: bench loop == simulated controller for ${#scenarios[@]} scenarios ($pulsed poppet runs pulsed)"
