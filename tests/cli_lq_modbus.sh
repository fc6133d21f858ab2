#!/usr/bin/env bash
# cli_lq_modbus.sh -- the model-based laws drive the virtual bench over
# Modbus/TCP on loopback, in lock-step, as they drive the simulation: for
# controller = lqi and mpc on Test 2 (servo valves, 120 s), `hydrotherm bench
# --io modbus-tcp:// --lockstep` against `hydrotherm virtual-bench --lockstep`
# and `hydrotherm run` of the same scenario and law:
#  - the engine temperature the bench logs equals the simulation's within one
#    register quantum (0.01 K) at every sample;
#  - the mean valve commands over 0-60 s and 60-120 s are equal within one
#    command quantum (0.001 V): the same law on the same plant;
#  - sample by sample the commands differ only by what the sensors'
#    quantization (0.01 K, 0.1 rpm, 1 kPa) does through the Kalman filter:
#    rms below 0.05 V (measured: 0.007-0.023 V).
# A bench loop running another law (the PID, or the law without its state)
# fails the means by volts.
# usage: cli_lq_modbus.sh HYDROTHERM_BINARY SOURCE_DIR
set -u
. "$(dirname "$0")/lib.sh"
ht_test_init "$1" "$2"
ht_fail_fast
. "$(dirname "$0")/vbench.sh"
sc="$src/examples/thesis/test02.yaml"
for law in lqi mpc; do
  port=$(ht_free_port)
  "$bin" virtual-bench "$sc" --listen "127.0.0.1:$port" --lockstep 2>"$tmp/vb.err" &
  vb=$!
  PIDS+=("$vb")
  ht_vbench_wait "$tmp/vb.err" || { cat "$tmp/vb.err"; fail "$law: the virtual bench did not start"; }
  timeout 300 "$bin" bench "$sc" --io "modbus-tcp://127.0.0.1:$port" --lockstep --set controller=$law \
    --set duration_s=120 --out "$tmp/mb.csv" >"$tmp/mb.out" 2>&1 || { cat "$tmp/mb.out"; fail "$law: bench failed"; }
  kill $vb 2>/dev/null
  wait $vb 2>/dev/null
  "$bin" run "$sc" --set controller=$law --set duration_s=120 --quiet --out "$tmp/ref.csv" >/dev/null 2>&1 ||
    fail "$law: run failed"
  "$HT_PY" - "$tmp/ref.csv" "$tmp/mb.csv" "$law" <<'EOF' || fail "$law: the bench does not follow the simulation"
import csv, math, sys
ref, mb, law = sys.argv[1:4]
def rows(p):
    with open(p) as f:
        return [r for r in csv.DictReader(l for l in f if not l.startswith('#'))]
sim = {round(float(r['t_s']) * 100): r for r in rows(ref)}
bench = rows(mb)
ok = True
worst_T, n = 0.0, 0
for t0, t1 in ((0, 60), (60, 120)):
    d, ms, mb_, k = [], [0.0, 0.0], [0.0, 0.0], 0
    for r in bench:
        t = float(r['t_s'])
        s = sim.get(round(t * 100))
        if s is None or not (t0 <= t < t1):
            continue
        k += 1
        worst_T = max(worst_T, abs(float(r['T_engine_K']) - float(s['T_engine_K'])))
        for i, c in enumerate(('u_fan_V', 'u_pump_V')):
            d.append(float(r[c]) - float(s[c]))
            ms[i] += float(s[c])
            mb_[i] += float(r[c])
    n += k
    rms = math.sqrt(sum(x * x for x in d) / len(d))
    print(f"{law} {t0}-{t1} s: {k} samples, mean u_fan {ms[0]/k:.4f}/{mb_[0]/k:.4f} V, "
          f"u_pump {ms[1]/k:.4f}/{mb_[1]/k:.4f} V (simulated/bench), rms difference {rms:.4f} V")
    ok &= k >= 5900 and all(abs(ms[i] - mb_[i]) / k <= 0.001 for i in range(2)) and rms < 0.05
print(f"{law}: engine temperature, worst |bench - simulated| {worst_T:.4f} K over {n} samples")
ok &= n >= 11900 and worst_T <= 0.01
sys.exit(0 if ok else 1)
EOF
done
echo "PASS: the LQI and the MPC drive the virtual bench over Modbus as they drive the simulation"
