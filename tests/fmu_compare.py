#!/usr/bin/python3
"""fmu_compare.py -- an FMU run (fmu_importer run) against `hydrotherm run`.

usage: fmu_compare.py RUN.csv METRICS.json FMU.csv FMU_METRICS.txt LABEL [TOL_K TOL_REL]
  the metrics e_ss, e_max, P_avg within TOL_REL relative (default 1e-6);
  T_engine_K and T_radiator_K within TOL_K (default 1e-6 K) at every time
  both have (the results CSV holds 10 significant digits: 5e-8 K at 350 K).
  With tolerances given, the FMU's times need not all be the run's samples."""
import json
import sys

run_csv, metrics_json, fmu_csv, fmu_metrics, label = sys.argv[1:6]
tol_k = float(sys.argv[6]) if len(sys.argv) > 6 else 1e-6
tol_rel = float(sys.argv[7]) if len(sys.argv) > 7 else 1e-6
sparse = len(sys.argv) > 6


def read(path, tcol):
    with open(path) as f:
        line = f.readline()
        while line.startswith("#"):  # a results file's header lines
            line = f.readline()
        head = line.strip().split(",")
        cols = {n: i for i, n in enumerate(head)}
        rows = {}
        for line in f:
            v = line.strip().split(",")
            t = float(v[cols[tcol]])
            rows[round(t * 1e6)] = v
    return cols, rows


rc, rr = read(run_csv, "t_s")
fc, fr = read(fmu_csv, "time")
common = sorted(set(rr) & set(fr))
if (not sparse and len(common) < len(fr) - 1) or len(common) < 10:
    print(f"FAIL: {label}: only {len(common)} of the FMU's {len(fr)} times are in the run's results")
    sys.exit(1)
bad = 0
worst = 0.0
for col in ("T_engine_K", "T_radiator_K"):
    for k in common:
        d = abs(float(rr[k][rc[col]]) - float(fr[k][fc[col]]))
        worst = max(worst, d)
        if d > tol_k:
            if bad < 5:
                print(f"FAIL: {label}: {col} at t = {k / 1e6} s: run {rr[k][rc[col]]}, FMU {fr[k][fc[col]]}")
            bad += 1
m = json.load(open(metrics_json))
fm = dict(line.strip().split("=") for line in open(fmu_metrics) if "=" in line)
for a, b in (("ess_K", "e_ss_K"), ("emax_K", "e_max_K"), ("pavg_W", "P_avg_W")):
    x, y = m[a], float(fm[b])
    if not abs(x - y) <= tol_rel * abs(x):
        print(f"FAIL: {label}: {a}: run {x!r}, FMU {y!r}")
        bad += 1
if bad:
    sys.exit(1)
print(f"{label}: {len(common)} common times, max |dT| = {worst:.3g} K; "
      f"e_ss {fm['e_ss_K']} e_max {fm['e_max_K']} P_avg {fm['P_avg_W']} as the run's")
