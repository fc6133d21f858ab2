#!/usr/bin/env bash
# poppet_factors.sh -- the 8 kW poppet overcooling (Table 4.4 tests 13, 17, 19:
# e_ss 2.42 / 2.40 / 2.48 K on the bench, about their e_max) against the
# candidate mechanisms, one factor at a time, with tests 11 and 15 (12 kW,
# bench e_ss 0.19 / 0.40 K) as the control.
#
#   bash bench/poppet_factors.sh BUILD OUT PARAMS.yaml [ROWS.txt]
#
# Each row is one `hydrotherm campaign --tests 11,13,15,17,19 --params PARAMS
# --every 10 --set ...` (ROWS.txt: one row a line, "label|--set K=V --set
# ...", '#' lines skipped; default: the rows below).  Prints a markdown table:
# per test e_ss / e_max [K] / P_avg [W], and for Test 19's last quarter
# (1500-2000 s) the mean of T_e - T_ref [K] (below zero: the engine sits below
# its set point) and the share of the time the fan is below 20 rpm (off).
# Nothing is fitted to tests 11-20 here.
set -euo pipefail
build=${1:?usage: poppet_factors.sh BUILD OUT PARAMS.yaml [ROWS.txt]}
out=${2:?usage: poppet_factors.sh BUILD OUT PARAMS.yaml [ROWS.txt]}
params=${3:?usage: poppet_factors.sh BUILD OUT PARAMS.yaml [ROWS.txt]}
ht=$build/hydrotherm
mkdir -p "$out"
rows=$out/rows.txt
if [ -n "${4:-}" ]; then
  cp "$4" "$rows"
else
  cat > "$rows" <<'EOF'
the set as it is|
(a) no shortest pulse: pwm_min_pulse_s=0|--set pwm_min_pulse_s=0
(a) the shortest pulse as a floor: pwm_min_floor=1|--set pwm_min_floor=1
(a) a duty deadband of 0.10 (pwm_min_pulse_s=0.10)|--set pwm_min_pulse_s=0.10
(a) a duty resolution of 0.05: pwm_duty_step=0.05|--set pwm_duty_step=0.05
(b) opening 3x: tau_open_s=0.1 (0.03)|--set tau_open_s=0.1
(b) closing 3x: tau_close_s=0.1 (0.04)|--set tau_close_s=0.1
(c) no freewheel: R_cav_Pa_s_m3=1e12 (1e8: the check valve)|--set R_cav_Pa_s_m3=1e12
(c) coast with the M-file's viscous load: B_fan_Nms_rad=0.0531 (0)|--set B_fan_Nms_rad=0.0531029
(c) no coast: fan_assembly_inertia=0 (1)|--set fan_assembly_inertia=0
(d) PWM period 2 s: pwm_freq_Hz=0.5 (1)|--set pwm_freq_Hz=0.5
(d) PWM period 0.5 s: pwm_freq_Hz=2 (1)|--set pwm_freq_Hz=2
EOF
fi
i=0
while IFS='|' read -r label sets; do
  [[ -z "$label" || "$label" == \#* ]] && continue
  i=$((i + 1))
  d=$out/row$i
  echo "poppet_factors: row $i: $label" >&2
  # shellcheck disable=SC2086
  "$ht" campaign --tests 11,13,15,17,19 --params "$params" --every 10 --jobs 2 --quiet --out "$d" $sets \
    > "$d.txt" 2> "$d.err" || { echo "poppet_factors: row $i failed: $(tail -1 "$d.err")" >&2; continue; }
  printf '%s|%s\n' "$label" "$sets" > "$d.label"
done < "$rows"

/usr/bin/python3 - "$out" "$params" <<'EOF'
import csv, glob, json, os, sys
out, params = sys.argv[1:3]
def rows(p):
    with open(p) as f:
        return list(csv.DictReader(l for l in f if not l.startswith('#')))
tests = [11, 13, 15, 17, 19]
print(f"Parameter set `{params}`; each row `hydrotherm campaign --tests 11,13,15,17,19 --params {params} "
      "--every 10 --set ...`. Cells: e_ss / e_max [K] / P_avg [W]; Test 19, 1500-2000 s: mean T_e - T_ref [K], "
      "share of the time with the fan below 20 rpm.\n")
print("| run | " + " | ".join(f"Test {n}" for n in tests) + " | Test 19: mean e, fan off |")
print("|---" * (len(tests) + 2) + "|")
bench = None
for lab in sorted(glob.glob(f"{out}/row*.label"), key=lambda p: int(p.split('row')[-1].split('.')[0])):
    d = lab[:-len('.label')]
    label, sets = open(lab).read().rstrip('\n').split('|', 1)
    camp = json.load(open(f"{d}/campaign.json"))
    by = {t['test']: t for t in camp['tests']}
    bench = by
    cells = [f"{by[n]['model']['ess_K']:.2f} / {by[n]['model']['emax_K']:.2f} / {by[n]['model']['pavg_W']:.1f}" for n in tests]
    q = [r for r in rows(f"{d}/test19.csv") if float(r['t_s']) >= 1500]
    e = sum(float(r['T_engine_K']) - float(r['T_ref_K']) for r in q) / len(q)
    off = sum(float(r['fan_rpm']) < 20 for r in q) / len(q)
    print(f"| {label} | " + " | ".join(cells) + f" | {e:+.2f}, {off:.0%} |")
if bench:
    cells = [f"{bench[n]['thesis']['ess_K']:.2f} / {bench[n]['thesis']['emax_K']:.2f} / {bench[n]['thesis']['pavg_W']:.2f}" for n in tests]
    print("| bench (Table 4.4) | " + " | ".join(cells) + " | not given |")
EOF
