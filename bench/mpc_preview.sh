#!/usr/bin/env bash
# bench/mpc_preview.sh -- the scheduled MPC's preview across the schedules' switches: thesis tests
# 3, 4 (a 4 kW heat step), 7 and 8 (heat and 35 kph ram air) with controller = mpc, lq_schedule 0
# and 1, and at lq_schedule = 1 mpc_preview_points 0 (the whole horizon on the point at t) and 1
# (each step on the point of its own time), on the defaults and on examples/thesis/bench.yaml.
#
#   bench/mpc_preview.sh [BUILD_DIR] [OUT_DIR]      (defaults: build, BUILD_DIR/mpc_preview)
#
# Each run: `hydrotherm run examples/thesis/testNN.yaml [--params examples/thesis/bench.yaml]
# --set controller=mpc --set lq_schedule=S [--set mpc_preview_points=P]`.  Printed per run: e_ss,
# e_max, P_avg (the run's metrics), and per switch (600/1100 s on tests 3 and 7, 1000/2000 s on 4
# and 8) the largest |T_e - T_ref| and its integral of squares over [t_s - 100 s, t_s + 300 s],
# and the commands' largest change from one sample to the next within [t_s - 1 s, t_s + 3 s]
# (the jump at the switch) and elsewhere after 400 s.  Nothing is asserted.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
src=$(dirname "$here")
build=$(realpath "${1:-$src/build}")
out=${2:-$build/mpc_preview}
mkdir -p "$out"
bin=$build/hydrotherm
ex=$src/examples/thesis
py=/usr/bin/python3
printf '# hydrotherm mpc_preview\n# revision: %s\n# load: %s\n' "$(git -C "$src" rev-parse --short HEAD 2>/dev/null || echo unknown)" "$(uptime)" > "$out/mpc_preview.txt"
for set in defaults bench; do
  params=()
  [ "$set" = bench ] && params=(--params "$ex/bench.yaml")
  for nn in 03 04 07 08; do
    case $nn in 03 | 07) sw=600,1100 ;; *) sw=1000,2000 ;; esac
    for v in "0 1" "1 0" "1 1"; do
      read -r s p <<<"$v"
      tag=test$nn-$set-s$s-p$p
      nice -n 10 "$bin" run "$ex/test$nn.yaml" "${params[@]}" --set controller=mpc --set lq_schedule=$s \
        --set mpc_preview_points=$p --out "$out/$tag.csv" --metrics-json "$out/$tag.json" -q > /dev/null
      "$py" - "$out/$tag.csv" "$out/$tag.json" "$sw" "test$nn $set lq_schedule=$s mpc_preview_points=$p" <<'PY' | tee -a "$out/mpc_preview.txt"
import json, sys
import numpy as np, pandas as pd
csv, js, sw, name = sys.argv[1], sys.argv[2], [float(x) for x in sys.argv[3].split(',')], sys.argv[4]
m = json.load(open(js))
d = pd.read_csv(csv, comment='#')  # the results file begins with '#' header lines
t, e = d.t_s.values, d.e_K.values
dt = np.median(np.diff(t))
cells = ['e_ss %.3f e_max %.3f P_avg %.1f' % (m['ess_K'], m['emax_K'], m['pavg_W'])]
for ts in sw:
    w = (t >= ts - 100) & (t <= ts + 300)
    cells.append('%g s: max|e| %.3f ISE %.3f' % (ts, np.abs(e[w]).max(), np.sum(e[w] ** 2) * dt))
for col in ('u_fan_V', 'u_pump_V'):
    du, tm = np.abs(np.diff(d[col].values)), t[1:]
    near = np.zeros_like(tm, bool)
    js_ = []
    for ts in sw:
        w = (tm >= ts - 1) & (tm <= ts + 3)
        near |= w
        js_.append('%.2f' % du[w].max())
    cells.append('%s jump %s V, elsewhere %.3f V' % (col[2:-2], '/'.join(js_), du[(~near) & (tm > 400)].max()))
print('%s: %s' % (name, '; '.join(cells)))
PY
    done
  done
done
