#!/usr/bin/env bash
# bench/calib_time.sh -- what the full calibration of the bench set costs (the goal:
# examples/thesis/targets_servo.yaml within 5 minutes on 2 cores).
#
#   bench/calib_time.sh BUILD_DIR OUT_DIR [CALIBRATE OPTIONS...]
#
# Runs `hydrotherm calibrate examples/thesis/targets_servo.yaml --jobs 2` (plus any options given,
# e.g. --no-skip for every run made, --final-runs for the final Jacobian by its own runs) under
# /usr/bin/time, sampling /proc/loadavg every 5 s while it runs.  Printed and written to
# OUT_DIR/calib_time/calib_time.txt: the targets file's version (git blob), iterations,
# evaluations, runs made and results reused per phase (machine-independent counts), the wall time
# with the load average beside it, the CPU time (user + sys) and the estimate for two free cores
# (CPU / 2: an estimate, it assumes the two threads are always busy), and the fitted values.
# The machine is shared: read the counts and the CPU seconds, not the wall time.  Nothing here
# asserts a time.
set -euo pipefail
build=$(cd "$1" && pwd)
out=$2/calib_time
shift 2
src=$(cd "$(dirname "$0")/.." && pwd)
bin=$build/hydrotherm
targets=$src/examples/thesis/targets_servo.yaml
mkdir -p "$out"
cd "$out"
blob=$(git -C "$src" hash-object "$targets" 2>/dev/null || echo unknown)
commit=$(git -C "$src" log -1 --format=%h -- examples/thesis/targets_servo.yaml 2>/dev/null || echo unknown)
: >load.txt
(while :; do cut -d' ' -f1 /proc/loadavg >>load.txt; sleep 5; done) &
sampler=$!
trap 'kill $sampler 2>/dev/null || true' EXIT
load0=$(cut -d' ' -f1-3 /proc/loadavg)
/usr/bin/time -f "%e %U %S" -o time.txt "$bin" calibrate "$targets" --jobs 2 --report report.json \
  --out fitted.yaml "$@" >fit.txt 2>fit.err
kill $sampler 2>/dev/null || true
load1=$(cut -d' ' -f1-3 /proc/loadavg)
python3 - "$blob" "$commit" "$load0" "$load1" "$*" <<'EOT' | tee calib_time.txt
import json, sys
blob, commit, load0, load1, extra = sys.argv[1:6]
wall, user, sys_ = (float(v) for v in open("time.txt").read().split()[-3:])
loads = [float(v) for v in open("load.txt").read().split()] or [float(load0.split()[0])]
r = json.load(open("report.json"))
cpu = user + sys_
print("calibrate examples/thesis/targets_servo.yaml --jobs 2 %s(bench/calib_time.sh)" % (extra + " " if extra else ""))
print("  targets file: git blob %s (last commit touching it %s)" % (blob[:12], commit))
print("  %s after %d iterations: %d evaluations, %d runs made, %d results reused"
      % (r["status"], r["iterations"], r["evaluations"], r["runs"], r["runs_reused"]))
for k, ph in r["phases"].items():
    print("    %-9s %3d evaluations  %5d runs  %5d reused  %7.1f CPU-s in runs"
          % (k, ph["evaluations"], ph["runs"], ph["reused"], ph["run_cpu_s"]))
print("  per group (runs, CPU-s in runs, parameters that cannot reach it):")
for g in r["groups"]:
    print("    %-32s %5d %7.1f  %s" % (g["scenario"].split("/")[-1], g["runs"], g["run_cpu_s"],
                                       ", ".join(g["unreached"]) or "-"))
print("  wall %.1f s (%.2f min) at a load average of %.1f-%.1f (mean %.1f; 1-min averages, 2 cores)"
      % (wall, wall / 60, min(loads), max(loads), sum(loads) / len(loads), ))
print("  CPU %.1f s (user %.1f + sys %.1f); estimate for two free cores: CPU / 2 = %.1f s (%.2f min)"
      % (cpu, user, sys_, cpu / 2, cpu / 120))
print("  cost %.6g -> %.6g, chi2/dof %.4g" % (r["cost_initial"], r["cost_final"], r["chi2_reduced"]))
for k, p in r["parameters"].items():
    print("    %-18s %.6g +- %.3g" % (k, p["value"], p["stderr"] if p["stderr"] is not None else float("inf")))
EOT
