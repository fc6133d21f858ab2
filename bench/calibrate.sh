#!/usr/bin/env bash
# bench/calibrate.sh -- what a calibration costs.
#
#   bench/calibrate.sh BUILD_DIR OUT_DIR [--quick]
#
# Synthetic data of a closed-loop Test 1 (600 s; --quick 300 s): `hydrotherm
# run` with k_v_m_per_rad 0.04, C_engine_JK 80 000, B_fan_Nms_rad 0.045,
# T_engine_K and fan_rpm every 10 s plus seeded Gaussian noise (0.05 K,
# 5 rpm); then `hydrotherm calibrate` of those three parameters from 30 %
# off with --jobs 1 and --jobs 2, back to back.  Printed and written to
# OUT_DIR/calibrate/calibrate.txt: iterations, evaluations and scenario runs
# (machine-independent counts), the wall time of each fit, of one scenario
# run, their ratios (fit / one run; jobs 1 / jobs 2), and whether the two
# fits agree bit for bit.  Nothing here asserts a time.
set -euo pipefail
build=$(cd "$1" && pwd)
out=$2/calibrate
quick=0
[ "${3:-}" = --quick ] && quick=1
bin=$build/hydrotherm
mkdir -p "$out"
cd "$out"
dur=600
[ $quick = 1 ] && dur=300
now() { date +%s.%N; }

cat >scenario.yaml <<EOT
# Test 1 shortened, period 10 ms as shipped
name: calib_bench
duration_s: $dur
EOT
t0=$(now)
"$bin" run scenario.yaml --set k_v_m_per_rad=0.04 --set C_engine_JK=80000 --set B_fan_Nms_rad=0.045 \
  --out truth.csv >/dev/null
t1=$(now)
awk -F, 'BEGIN { srand(11); print "t_s,T_engine_K,fan_rpm" }
  NR == 1 { for (i = 1; i <= NF; ++i) c[$i] = i; next }
  $1 > 0 && ($1 / 10) == int($1 / 10 + 1e-9) {
    u1 = rand(); u2 = rand(); r = sqrt(-2 * log(u1))
    printf "%s,%.6f,%.4f\n", $1, $c["T_engine_K"] + 0.05 * r * cos(6.283185307 * u2),
           $c["fan_rpm"] + 5 * r * sin(6.283185307 * u2) }' truth.csv >data.csv
cat >targets.yaml <<EOT
parameters:
  k_v_m_per_rad: {lo: 0.005, hi: 0.2, initial: 0.052}
  C_engine_JK: {lo: 20000, hi: 400000, log: true, initial: 56000}
  B_fan_Nms_rad: {lo: 0.005, hi: 0.5, log: true, initial: 0.0585}
measurements:
  - {name: T_engine, scenario: scenario.yaml, series: data.csv, signal: T_engine_K, sigma: 0.05}
  - {name: fan, scenario: scenario.yaml, series: data.csv, signal: fan_rpm, sigma: 5}
EOT
walls=()
for j in 1 2; do
  a=$(now)
  "$bin" calibrate targets.yaml --jobs $j --report report$j.json --out fitted$j.yaml >fit$j.txt 2>fit$j.err
  b=$(now)
  walls+=("$(echo "$b - $a" | bc -l)")
done
one=$(echo "$t1 - $t0" | bc -l)
same=no
cmp -s <(grep -v '^#' fitted1.yaml) <(grep -v '^#' fitted2.yaml) && same=yes
python3 - "$one" "${walls[0]}" "${walls[1]}" "$same" <<'EOT' | tee calibrate.txt
import json, sys
one, w1, w2, same = float(sys.argv[1]), float(sys.argv[2]), float(sys.argv[3]), sys.argv[4]
r = json.load(open("report1.json"))
truth = {"k_v_m_per_rad": 0.04, "C_engine_JK": 80000, "B_fan_Nms_rad": 0.045}
print("calibration of 3 parameters, %d residuals (bench/calibrate.sh)" % len(r["residuals"]))
print("  iterations %d, evaluations %d, scenario runs %d, status: %s"
      % (r["iterations"], r["evaluations"], r["runs"], r["status"]))
for k, p in r["parameters"].items():
    print("  %-15s %.6g +- %.3g (truth %g, %+.2f stderr; start %g)"
          % (k, p["value"], p["stderr"], truth[k], (p["value"] - truth[k]) / p["stderr"], p["initial"]))
print("  chi2/dof %.4f" % r["chi2_reduced"])
print("  wall: one run %.2f s; fit --jobs 1 %.2f s (%.1f runs' worth for %d runs), --jobs 2 %.2f s"
      % (one, w1, w1 / one, r["runs"], w2))
print("  ratio jobs 1 / jobs 2: %.2f; the two fits identical: %s" % (w1 / w2, same))
EOT
