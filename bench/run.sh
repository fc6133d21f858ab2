#!/usr/bin/env bash
# bench/run.sh -- build and run the hydrotherm benchmark (bench/README.md).
#
#   bench/run.sh [--quick] [--no-callgrind] [--build DIR]
#
# 1. ht_bench: Test 1 and the campaign through Simbody and through the plain-C
#    yardstick; table on stdout, JSON in DIR/bench-out/bench.json.
#    Then ht_mpc_cost: the MPC's solve time per sample over Test 2.
#    Then bench/parallel.sh: campaign and sweep with --jobs 1/2 and mpirun -n 1/2,
#    and bench/calibrate.sh: a three-parameter calibration with --jobs 1/2.
# 2. callgrind on ht_rhs_cost (Test 1, 20 s; 5 s with --quick) for the Simbody
#    path, the yardstick path and the yardstick RHS alone in a loop, then
#    instructions per RHS: total Ir / RHS evaluations, and the inclusive Ir of
#    CVODE's RHS callback (rhs_tramp in libht_cvode, the one door every RHS call
#    of both paths goes through) / RHS evaluations.  Instruction counts are
#    repeatable where wall time is not.  Nothing here asserts a timing.
set -euo pipefail

here=$(cd "$(dirname "$0")" && pwd)
src=$(dirname "$here")
build=${HT_BENCH_BUILD:-$src/build-bench}
quick=0
callgrind=1
while [ $# -gt 0 ]; do
  case "$1" in
    --quick) quick=1 ;;
    --no-callgrind) callgrind=0 ;;
    --build) build=$2; shift ;;
    -h|--help) sed -n '2,14p' "$0"; exit 0 ;;
    *) echo "run.sh: unknown option '$1'" >&2; exit 2 ;;
  esac
  shift
done

cmake -S "$src" -B "$build" -DHT_WERROR=ON >/dev/null
cmake --build "$build" -j2 --target ht_bench ht_rhs_cost ht_mpc_cost >/dev/null
out=$build/bench-out
mkdir -p "$out"

bench_args=(--json "$out/bench.json")
[ $quick = 1 ] && bench_args+=(--quick)
"$build/bench/ht_bench" "${bench_args[@]}" | tee "$out/bench.txt"
echo "JSON: $out/bench.json"

# 1a. the MPC's solve time per sample over Test 2 (bench/mpc_cost.c)
echo
(cd "$src" && "$build/bench/ht_mpc_cost" examples/thesis/test02.yaml) | tee "$out/mpc_cost.txt"

# 1b. independent runs in parallel: campaign/sweep --jobs, sweep under mpirun
#     (bench/parallel.sh; HT_BENCH_PARALLEL=0 skips it)
if [ "${HT_BENCH_PARALLEL:-1}" != 0 ]; then
  cmake --build "$build" -j2 --target hydrotherm >/dev/null
  echo
  bash "$here/parallel.sh" "$build" "$out" $([ $quick = 1 ] && echo --quick)
fi

# 1c. a calibration: evaluations, runs and wall time (bench/calibrate.sh;
#     HT_BENCH_CALIBRATE=0 skips it)
if [ "${HT_BENCH_CALIBRATE:-1}" != 0 ]; then
  cmake --build "$build" -j2 --target hydrotherm >/dev/null
  echo
  bash "$here/calibrate.sh" "$build" "$out" $([ $quick = 1 ] && echo --quick)
fi

[ $callgrind = 1 ] || exit 0
if ! command -v valgrind >/dev/null; then
  echo "run.sh: valgrind not found; skipping instruction counts" >&2
  exit 0
fi

dur=20
loop_n=200000
[ $quick = 1 ] && { dur=6; loop_n=50000; }

# inclusive Ir of the first function whose name matches $2 in callgrind file $1
inclusive() {
  callgrind_annotate --inclusive=yes --threshold=100 "$1" 2>/dev/null |
    awk -v re="$2" '$0 ~ re && !done { gsub(",", "", $1); print $1; done = 1 }'
}
total_ir() { awk '/^(summary|totals):/ && !done { print $2; done = 1 }' "$1"; }
field() { tr ' ' '\n' <<<"$1" | sed -n "s/^$2=//p"; }

echo
echo "instructions per RHS (valgrind --tool=callgrind; Test 1 for ${dur} s and $((dur / 2)) s of simulated time):"
# one callgrind run: prints "rhs_evals total_Ir inclusive_Ir_in_fn"
measure() {
  local cg=$1 fn=$2
  shift 2
  local line
  line=$(valgrind --tool=callgrind --callgrind-out-file="$cg" "$build/bench/ht_rhs_cost" "$@" 2>/dev/null)
  echo "$(field "$line" rhs_evals) $(total_ir "$cg") $(inclusive "$cg" "$fn")"
}
{
  printf '%-10s %10s %14s %10s %12s %12s\n' path rhs_evals total_Ir Ir/rhs Ir/rhs_marg Ir_in_rhs
  for path in simbody yardstick loop; do
    if [ $path = loop ]; then
      read -r n tot inc < <(measure "$out/callgrind.loop.out" 'yd_rhs' loop --n $loop_n)
      read -r n2 tot2 _ < <(measure "$out/callgrind.loop.half.out" 'yd_rhs' loop --n $((loop_n / 2)))
    else
      read -r n tot inc < <(measure "$out/callgrind.$path.out" 'rhs_tramp' $path --duration $dur)
      read -r n2 tot2 _ < <(measure "$out/callgrind.$path.half.out" 'rhs_tramp' $path --duration $((dur / 2)))
    fi
    awk -v p=$path -v n="$n" -v t="$tot" -v i="${inc:-0}" -v n2="$n2" -v t2="$tot2" 'BEGIN {
      printf "%-10s %10d %14d %10.0f %12.0f %12s\n", p, n, t, t / n, (t - t2) / (n - n2),
             (p == "loop" ? "-" : i > 0 ? sprintf("%.0f", i / n) : "?") }'
  done
} | tee "$out/callgrind.txt"
cat <<EOF
Ir/rhs      whole program / RHS evaluations (includes start-up: Simbody topology, loading;
            for the loop also the 300 s run that warms the plant up)
Ir/rhs_marg (Ir(${dur} s) - Ir($((dur / 2)) s)) / (RHS difference): marginal cost per RHS of a run,
            start-up cancelled; per-sample work (controller, realize for signals) and the
            integrator's own work included
Ir_in_rhs   inclusive Ir inside the RHS callback (rhs_tramp of libht_cvode, the door every RHS of
            both paths goes through) / RHS evaluations.  For the loop the marginal figure is the
            one to read: yd_rhs alone at a warm operating point (fan and pump running)
Files: $out/callgrind.*.out
EOF
