#!/usr/bin/env bash
# bench_set.sh -- a parameter set against the thesis's bench: what was fitted
# (servo tests 1-10, Figures 3.6, 4.7-4.9) and what was held out (poppet tests
# 11-20 of Table 4.4, Test 8's +45 W, Test 11 below Test 1).
#
#   bash bench/bench_set.sh BUILD OUT [PARAMS.yaml]
#
# Without PARAMS the model's defaults (the M-file's set) are measured.  Writes
# OUT/campaign/ (the campaign's JSON and CSVs), OUT/summary.md (the tables
# docs/fidelity.md shows) and prints the summary.  Every number comes from a hydrotherm
# command run here; the commands are printed in the summary.
set -euo pipefail
build=${1:?usage: bench_set.sh BUILD OUT [PARAMS.yaml]}
out=${2:?usage: bench_set.sh BUILD OUT [PARAMS.yaml]}
params=${3:-}
here=$(cd "$(dirname "$0")/.." && pwd)
ht=$build/hydrotherm
ex=$here/examples/thesis
mkdir -p "$out"
P=()
label="defaults"
if [ -n "$params" ]; then
  P=(--params "$params")
  label=$params
fi

echo "bench_set: campaign (tests 1-20) with ${label}" >&2
"$ht" campaign --valves all --jobs 2 --every 100 --out "$out/campaign" "${P[@]}" > "$out/campaign.txt"

echo "bench_set: Figure 3.6 lags" >&2
lag_fan=$("$ht" lag --actuator fan --json "${P[@]}" | sed -n 's/.*"lag_s": *\([0-9.eE+-]*\).*/\1/p')
lag_pump=$("$ht" lag --actuator pump --json "${P[@]}" | sed -n 's/.*"lag_s": *\([0-9.eE+-]*\).*/\1/p')

echo "bench_set: Figure 4.9 and the 8 V step" >&2
# the bench's heaters at their nominal 12 kW with Table 4.2's c_air and C_engine,
# and that day's cell air as targets_servo.yaml runs it: the fitted T_amb_fig49
# that the overlay carries as a comment ("# T_amb_fig49 = X"; a parameter of
# Figure 4.9's runs only, not of the set), else step_8V.yaml's 298.7 K.  Given
# with --set because the overlay's cell ambient T_amb_K would replace the
# scenario's.  Without a parameter set: the M-file's own run.
S8=()
if [ -n "$params" ]; then
  t49=$(sed -n 's/^ *# T_amb_fig49 = \([0-9.eE+-]*\).*/\1/p' "$params" | head -1)
  S8=(--set Q_in_W=12000 --set c_air_JkgK=1005.7 --set C_engine_JK=90690 --set "T_amb_K=${t49:-298.7}")
fi
"$ht" run "$ex/step_8V.yaml" "${P[@]}" "${S8[@]}" --every 2000 --quiet --out "$out/step_8V.csv" > /dev/null
# the M-file curve Figure 4.9 is compared with: the one of the set's own reading of
# eq. (2.36): the default, radiator_method 3 (inlet), fig4_9_mfile_inlet.csv; a set
# that names radiator_method 0 (constant) fig4_9_mfile.csv (docs/physics.md)
fig49=fig4_9_mfile_inlet.csv
if [ -n "$params" ] && grep -Eq '^ *radiator_method: *(0|constant)\b' "$params"; then
  fig49=fig4_9_mfile.csv
fi

echo "bench_set: the poppets' shortest pulse against the thesis's 350 rpm" >&2
pulse=$(bash "$here/bench/min_pulse.sh" "$build" ${params:+"$params"})
pulse=${pulse%%$'\n'*}

echo "bench_set: Test 11's fan band, every 3rd sample (the campaign's 1 s rows fall on one phase of the 1 Hz pulse)" >&2
"$ht" run "$ex/test11.yaml" "${P[@]}" --every 3 --quiet --out "$out/test11_fine.csv" > /dev/null

python3 - "$out" "$ex" "$label" "$lag_fan" "$lag_pump" "$fig49" "$pulse" <<'EOF'
import csv, json, sys
out, ex, label, lag_fan, lag_pump, fig49, pulse = sys.argv[1:8]
def rows(p):
    with open(p) as f:
        return [r for r in csv.DictReader(l for l in f if not l.startswith('#'))]
def col(rs, name, t0=None, t1=None):
    return [float(r[name]) for r in rs if (t0 is None or float(r['t_s']) >= t0) and (t1 is None or float(r['t_s']) <= t1)]
def mean(v): return sum(v) / len(v)
camp = json.load(open(f"{out}/campaign/campaign.json"))
tests = {t['test']: t for t in camp['tests']} if 'tests' in camp else {}
L = []
L.append(f"Parameter set: `{label}`. Commands: `bash bench/bench_set.sh build OUT{'' if label == 'defaults' else ' ' + label}`"
         f" (runs `hydrotherm campaign --valves all{'' if label == 'defaults' else ' --params ' + label}`,"
         " `hydrotherm lag --actuator fan|pump`, `hydrotherm run examples/thesis/step_8V.yaml`).\n")
def tab(nos, title):
    L.append(f"| {title} | e_ss model / bench [K] | e_max model / bench [K] | P_avg model / bench [W] | P_avg ratio |")
    L.append("|---|---|---|---|---|")
    for n in nos:
        t = tests[n]
        m, th = t['model'], t['thesis']
        L.append(f"| {n} | {m['ess_K']:.2f} / {th['ess_K']:.2f} | {m['emax_K']:.2f} / {th['emax_K']:.1f} | "
                 f"{m['pavg_W']:.0f} / {th['pavg_W']:.0f} | {m['pavg_W'] / th['pavg_W']:.2f} |")
    L.append("")
tab(range(1, 11), "servo test (fitted)")
tab(range(11, 21), "poppet test (held out)")
t1 = rows(f"{out}/campaign/test01.csv")
t8 = rows(f"{out}/campaign/test08.csv")
t11 = rows(f"{out}/test11_fine.csv")
dP8 = mean(col(t8, 'power_W', 1000, 2000)) - mean(col(t8, 'power_W', 500, 1000))
s8 = rows(f"{out}/step_8V.csv")
ref = rows(f"{ex}/{fig49}")
by_t = {round(float(r['t_s'])): r for r in s8}
dev = max(max(abs(float(by_t[round(float(r['t_s']))]['T_engine_K']) - float(r['T_engine_K'])),
              abs(float(by_t[round(float(r['t_s']))]['T_radiator_K']) - float(r['T_radiator_K'])))
          for r in ref if round(float(r['t_s'])) in by_t)
at = lambda t, k: float(by_t[t][k])
duty = col(t11, 'duty_fan', 1500, 2000) if 'duty_fan' in t11[0] else []
fan11 = col(t11, 'fan_rpm', 1500, 2000)
L.append("| quantity | model | bench (thesis) |")
L.append("|---|---|---|")
L.append(f"| Test 1 fan / pump, mean 1500-2000 s [rpm] | {mean(col(t1, 'fan_rpm', 1500, 2000)):.0f} / {mean(col(t1, 'pump_rpm', 1500, 2000)):.0f} | about 600 / 800 |")
L.append(f"| fan / pump lag, Figure 3.6 [s] | {float(lag_fan):.3f} / {float(lag_pump):.3f} | 0.23 / 0.08 |")
L.append(f"| 8 V step: fan, pump at 600 s [rpm] | {at(600, 'fan_rpm'):.0f} / {at(600, 'pump_rpm'):.0f} | M-file 955 / 1290 (bench within 1.6 % / 1.0 %) |")
L.append(f"| 8 V step: fan, pump load pressure [MPa] | {at(600, 'p_load_fan_Pa') / 1e6:.3f} / {at(600, 'p_load_pump_Pa') / 1e6:.3f} | M-file 2.865 / 1.267 (bench within 0.3 % / 0.2 %) |")
L.append(f"| pump at 2 V (t = 240 s) [rpm] | {at(240, 'pump_rpm'):.0f} | 450 |")
L.append(f"| Figure 4.9: largest distance from the project's re-run of the M-file ({fig49}) [K] | {dev:.2f} (against the M-file, not the bench) | the M-file is within 1.6 K of the bench |")
L.append(f"| Test 8: power during the disturbance minus before [W] | {dP8:+.0f} | about +45 |")
e1, e11 = tests[1]['model'], tests[11]['model']
L.append(f"| Test 11 below Test 1 in e_max and P_avg | {'yes' if e11['emax_K'] < e1['emax_K'] and e11['pavg_W'] < e1['pavg_W'] else 'no'}"
         f" ({e11['emax_K']:.2f} vs {e1['emax_K']:.2f} K, {e11['pavg_W']:.0f} vs {e1['pavg_W']:.0f} W) | yes (3.8 vs 4.8 K, 123 vs 159 W) |")
if duty:
    L.append(f"| Test 11 fan duty, 1500-2000 s | {min(duty):.2f} .. {max(duty):.2f} | 0 .. 0.30 |")
# the poppet tests held the pump at 600 rpm with its poppets open (Table 4.4; pump_open_rad_s)
pp = [mean(col(rows(f"{out}/campaign/test{n:02d}.csv"), 'pump_rpm', 500, 2000)) for n in range(11, 21)]
L.append(f"| poppet tests 11-20: pump, mean 500-2000 s [rpm] | {min(pp):.1f} .. {max(pp):.1f} | 600 |")
# the band: the run's own fan_rpm_max - fan_rpm_min (the swing over each 1 s PWM period), averaged
band11 = [a - b for a, b in zip(col(t11, 'fan_rpm_max', 1500, 2000), col(t11, 'fan_rpm_min', 1500, 2000))]
L.append(f"| Test 11 fan speed, 1500-2000 s: mean, band [rpm] | {mean(fan11):.0f}, {mean(band11):.0f} | 553, about 250 |")
L.append(f"| the poppets' shortest pulse for a 350 rpm fan peak (bench/min_pulse.sh) | {pulse.split(' gives')[0]} | \"up to 350 RPM\" |")
text = "\n".join(L) + "\n"
open(f"{out}/summary.md", "w").write(text)
print(text)
EOF
