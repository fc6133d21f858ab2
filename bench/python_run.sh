#!/usr/bin/env bash
# bench/python_run.sh -- what running from Python costs.
#
#   bench/python_run.sh [--runs N] [--build DIR] [--duration S]
#
# Test 1 (examples/thesis/test01.yaml, 2000 s at 10 ms: 200 001 samples)
#   cli     `hydrotherm run test01.yaml --out r.csv -q`, the whole process
#   python  Scenario(test01.yaml).run(): build, initialize, run, every sample
#           into a pandas DataFrame, timed inside one Python process (the
#           interpreter and its imports are a notebook's, already there)
#   python+ the same as a whole process (`python3 -c ...`: interpreter start,
#           import numpy/pandas/hydrotherm, run, DataFrame)
# N runs (default 5) of each, in turn (a load change on a shared machine hits
# each alike); the median wall time of each and python / cli.
#
# Then the cost of a control law written in Python: one period of a
# proportional law (one comparison and a dict of three commands) called
# through the library's controller ops (the GIL taken, the sensors handed
# over, the commands read back and clamped): hydrotherm.controller_cost over
# 100 000 calls; and the same law running Test 1's plant against the built-in
# PID (the run's wall time over its 200 001 periods).
# Uses Debian's /usr/bin/python3 (numpy, pandas) and build/python.  Nothing
# here asserts a time.
set -euo pipefail

here=$(cd "$(dirname "$0")" && pwd)
src=$(dirname "$here")
build=$src/build
runs=5
duration=""
while [ $# -gt 0 ]; do
  case "$1" in
    --runs) runs=$2; shift 2 ;;
    --build) build=$(cd "$2" && pwd); shift 2 ;;
    --duration) duration=$2; shift 2 ;;
    -h|--help) sed -n '2,24p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "python_run.sh: unknown option '$1'" >&2; exit 2 ;;
  esac
done
py=/usr/bin/python3
bin=$build/hydrotherm
[ -x "$bin" ] || { echo "python_run.sh: no $bin (build first)" >&2; exit 2; }
[ -f "$build/python/hydrotherm/__init__.py" ] || { echo "python_run.sh: no $build/python/hydrotherm (HT_PYTHON)" >&2; exit 2; }
export PYTHONPATH=$build/python
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
scen=$src/examples/thesis/test01.yaml
sets=()
pysets="{}"
if [ -n "$duration" ]; then
  sets=(--set "duration_s=$duration")
  pysets="{'duration_s': $duration}"
fi

cli_w="" cli_c="" py_w="" py_c="" pp_w="" pp_c=""
for ((i = 0; i < runs; ++i)); do
  /usr/bin/time -o "$tmp/time.txt" -f "%e %U %S" "$bin" run "$scen" "${sets[@]}" --out "$tmp/r.csv" -q >/dev/null
  read -r e u s <"$tmp/time.txt"
  cli_w+="$e " cli_c+="$(awk -v u="$u" -v s="$s" 'BEGIN { print u + s }') "
  read -r e c < <("$py" -c "
import time, hydrotherm as ht, pandas
sc = ht.Scenario('$scen', set=$pysets)
w, c = time.perf_counter(), time.process_time()
df = sc.run()
w, c = time.perf_counter() - w, time.process_time() - c
assert len(df) > 1
print(w, c)")
  py_w+="$e " py_c+="$c "
  /usr/bin/time -o "$tmp/time.txt" -f "%e %U %S" "$py" -c "
import hydrotherm as ht
df = ht.Scenario('$scen', set=$pysets).run()
assert len(df) > 1"
  read -r e u s <"$tmp/time.txt"
  pp_w+="$e " pp_c+="$(awk -v u="$u" -v s="$s" 'BEGIN { print u + s }') "
done
median() { tr ' ' '\n' <<<"$1" | grep . | sort -g | awk '{ v[NR] = $1 } END { print (NR % 2) ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2 }'; }
row() { # label wall cpu [against-wall against-cpu]
  if [ $# -gt 3 ]; then
    printf '  %-44s %8.3f %8.3f %8.2fx %8.2fx\n' "$1" "$2" "$3" "$(echo "$2 / $4" | bc -l)" "$(echo "$3 / $5" | bc -l)"
  else
    printf '  %-44s %8.3f %8.3f\n' "$1" "$2" "$3"
  fi
}
cw=$(median "$cli_w") cc=$(median "$cli_c")
echo "Test 1${duration:+ ($duration s)}, $runs runs each, medians"
printf '  %-44s %8s %8s %9s %9s\n' "" wall_s cpu_s x_cli x_cli_cpu
row "cli: hydrotherm run --out r.csv" "$cw" "$cc"
row "python: Scenario.run() to a DataFrame" "$(median "$py_w")" "$(median "$py_c")" "$cw" "$cc"
row "python process: start, imports, run, frame" "$(median "$pp_w")" "$(median "$pp_c")" "$cw" "$cc"

"$py" - "$scen" "$pysets" <<'EOF'
import sys, time
import hydrotherm as ht

class P:
    period = 0.01
    def step(self, t, s):
        return {"u_fan_V": min(10.0, max(0.0, 2.0 * (s.T_engine_K - 318.0))),
                "u_pump_V": 4.0, "Q_heater_W": 12000.0}

c = ht.controller_cost(P(), 100000)
print("a Python law, one period through the controller ops: %.2f us (%d calls)"
      % (1e6 * c["per_call_s"], c["calls"]))
sc = ht.Scenario(sys.argv[1], set=eval(sys.argv[2]))
def timed(**kw):
    w = sc.world(**kw)
    t = time.process_time(); w.run(every=1 << 40); t = time.process_time() - t
    return t, w.metrics()["events"]
best = {}
for _ in range(3):  # the least CPU time of three runs of each
    for name, kw in (("pid", {}), ("python", {"controller": P()})):
        t, n = timed(**kw)
        best[name] = min(best.get(name, t), t)
print("Test 1's plant, CPU time of the run: built-in PID %.3f s, the Python law %.3f s: "
      "%.2f us more per period (%d periods)"
      % (best["pid"], best["python"], 1e6 * (best["python"] - best["pid"]) / n, n))
EOF
