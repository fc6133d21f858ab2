#!/usr/bin/env bash
# bench/goals.sh -- the goal tables of the model-based control laws: PID (thesis gains), tuned PID,
# LQI and MPC on the thesis tests 1-20 (e_ss, e_max, P_avg of each run).
#
#   bench/goals.sh [BUILD_DIR] [OUT_DIR] [PARAMS.yaml]
#                      (defaults: build, BUILD_DIR/goals, the model's defaults)
#
# With PARAMS (e.g. examples/thesis/bench.yaml) every tune and run loads that
# parameter overlay first (--params), so the PID is tuned on that set too.
# HT_GOALS_LAWS="lqi mpc" re-runs only those laws' runs and keeps the other
# runs already in OUT_DIR (after a change to one law; default: all four).
#
# 1. The tuned PID: `hydrotherm tune` over the servo sine tests 2 and 4 and
#    over the poppet sine tests 12 and 14 (full length, default weights
#    e=1,m=0,p=0.002, 30 evaluations), overlays OUT/pid_servo.yaml and
#    OUT/pid_poppet.yaml.
# 2. Every test under each law: `hydrotherm run examples/thesis/testNN.yaml
#    [--set controller=lqi|mpc | the overlay's gains as --set]`, two at a time.
# 3. OUT/goals.md: the table, each cell e_ss / e_max / P_avg, and the
#    commands.  Nothing is asserted here; tests/cli_lqi.sh and test_mpc.c test.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
src=$(dirname "$here")
build=$(realpath "${1:-$src/build}")
out=${2:-$build/goals}
mkdir -p "$out"
bin=$build/hydrotherm
ex=$src/examples/thesis
params=()
if [ -n "${3:-}" ]; then params=(--params "$(realpath "$3")"); fi
cd "$src"

[ -f "$out/pid_servo.yaml" ] || "$bin" tune "$ex/test02.yaml" "$ex/test04.yaml" "${params[@]}" --max-evals 30 --jobs 2 \
  --out "$out/pid_servo.yaml" >"$out/tune_servo.txt" 2>"$out/tune_servo.log"
[ -f "$out/pid_poppet.yaml" ] || "$bin" tune "$ex/test12.yaml" "$ex/test14.yaml" "${params[@]}" --max-evals 30 --jobs 2 \
  --out "$out/pid_poppet.yaml" >"$out/tune_poppet.txt" 2>"$out/tune_poppet.log"
sets_of() { awk '/^params:/ { p = 1; next } p { sub(":", "", $1); printf " --set %s=%s", $1, $2 }' "$1"; }
tuned_servo=$(sets_of "$out/pid_servo.yaml")
tuned_poppet=$(sets_of "$out/pid_poppet.yaml")

jobs=()
laws=${HT_GOALS_LAWS:-pid tuned lqi mpc}
for n in $(seq -w 1 20); do
  for law in $laws; do jobs+=("$law $n"); done
done
run_one() {
  law=$1 n=$2
  case $law in
    pid) args="" ;;
    tuned) if [ "$n" -gt 10 ]; then args=$tuned_poppet; else args=$tuned_servo; fi ;;
    *) args="--set controller=$law" ;;
  esac
  # shellcheck disable=SC2086
  "$bin" run "$ex/test$n.yaml" $P $args --out "$out/run_${law}_$n.csv" --every 1000 >"$out/run_${law}_$n.txt" 2>&1 || true
  rm -f "$out/run_${law}_$n.csv"
  echo "hydrotherm run examples/thesis/test$n.yaml $P $args" >"$out/cmd_${law}_$n.txt"
}
export -f run_one
P="${params[*]:-}"
export bin ex out tuned_servo tuned_poppet P
printf '%s\n' "${jobs[@]}" | xargs -P 2 -L 1 bash -c 'run_one $0 $1'

. "$src/tests/lib.sh" # ht_metric
m() { ht_metric "$2" "$out/run_$1.txt"; }
{
  echo "| test | PID e_ss / e_max / P_avg | tuned PID | LQI | MPC |"
  echo "|---|---|---|---|---|"
  for n in $(seq -w 1 20); do
    row="| $((10#$n))"
    for law in pid tuned lqi mpc; do
      if grep -q ess_K "$out/run_${law}_$n.txt"; then
        row="$row | $(printf '%.2f / %.2f / %.0f' "$(m ${law}_$n ess_K)" "$(m ${law}_$n emax_K)" "$(m ${law}_$n pavg_W)")"
      else
        row="$row | failed"
      fi
    done
    echo "$row |"
  done
  echo
  echo "tuned PID, servo:$tuned_servo"
  echo "tuned PID, poppet:$tuned_poppet"
} >"$out/goals.md"
cat "$out/goals.md"
