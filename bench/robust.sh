#!/usr/bin/env bash
# bench/robust.sh -- the robustness matrix of the control laws: PID, LQI and MPC on thesis tests
# 1, 2 (servo valves; fixed, sine) and 11, 12 (poppet valves; fixed, sine), the model-based laws
# designed on the scenario file alone (the defaults), each run on a plant it was not designed on.
#
#   bench/robust.sh [BUILD_DIR] [OUT_DIR]      (defaults: build, BUILD_DIR/robust)
#
# HT_ROBUST_TESTS="01 02" and HT_ROBUST_PLANTS="eps heat" run a part of it.
#
# Each run: `hydrotherm run examples/thesis/testNN.yaml --set controller=LAW PLANT
# --design-set controller=LAW` -- the --design-set names the law only, so the law is designed on
# the scenario file without the plant's --params/--set (the PID is designed on nothing).  The
# plants (PLANT):
#   bench     --params examples/thesis/bench.yaml (the refitted bench set)
#   eps       --set eps=0.483                 (radiator effectiveness -30 %, default 0.69)
#   heat      --set Q_in_W=18000              (heat +50 %: the law asks for 18 kW, designed at 12)
#   ram       --set v_ram_ms=9.7222           (35 kph ram air, not in the design)
#   gain      --set orifice_scale=0.1017928   (both valves' flow gain x2)
#   lag       --set tau_thermocouple_s=5      (5 s thermocouple lag, the design has none)
#   combined  all of bench, eps, heat, ram, gain and lag at once
# A 3 s command delay has no key in the model: it is not in the matrix.
# OUT/robust.md: one row per test and plant, each law's e_ss / e_max / P_avg ("fail": the run
# failed).  Nothing is asserted here; tests/cli_robust.sh checks a shortened matrix.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
src=$(dirname "$here")
build=$(realpath "${1:-$src/build}")
out=${2:-$build/robust}
mkdir -p "$out"
bin=$build/hydrotherm
ex=$src/examples/thesis
tests=${HT_ROBUST_TESTS:-01 02 11 12}
plants=${HT_ROBUST_PLANTS:-bench eps heat ram gain lag combined}

plant_args() {
  case $1 in
    bench) echo "--params $ex/bench.yaml" ;;
    eps) echo "--set eps=0.483" ;;
    heat) echo "--set Q_in_W=18000" ;;
    ram) echo "--set v_ram_ms=9.7222" ;;
    gain) echo "--set orifice_scale=0.1017928" ;;
    lag) echo "--set tau_thermocouple_s=5" ;;
    combined)
      echo "--params $ex/bench.yaml --set eps=0.483 --set Q_in_W=18000 --set v_ram_ms=9.7222" \
        "--set orifice_scale=0.1017928 --set tau_thermocouple_s=5" ;;
    *) echo "robust.sh: unknown plant '$1'" >&2; exit 2 ;;
  esac
}

# one run: test plant law -> OUT/test_plant_law.txt (the metrics) and .cmd (the command)
jobs_file=$out/jobs.txt
: >"$jobs_file"
for t in $tests; do
  for p in $plants; do
    for law in pid lqi mpc; do
      design=""
      [ "$law" = pid ] || design="--design-set controller=$law"
      cmd="$bin run $ex/test$t.yaml --set controller=$law $(plant_args "$p") $design --out $out/run_${t}_${p}_$law.csv -q"
      echo "$cmd" >"$out/${t}_${p}_$law.cmd"
      echo "${t}_${p}_$law" >>"$jobs_file"
    done
  done
done
run_one() {
  local out=$1 name=$2
  if sh "$out/$name.cmd" >"$out/$name.txt" 2>"$out/$name.err"; then :; else echo fail >>"$out/$name.txt"; fi
  rm -f "$out/run_$name.csv"
}
export -f run_one
xargs -P 2 -I{} bash -c 'run_one "$0" {}' "$out" <"$jobs_file"

. "$src/tests/lib.sh" # ht_metric
cell() {
  local f=$out/$1.txt
  if grep -q '^fail' "$f"; then echo "fail"; return; fi
  printf '%.2f / %.2f / %.0f' "$(ht_metric ess_K "$f")" "$(ht_metric emax_K "$f")" "$(ht_metric pavg_W "$f")"
}
{
  echo "| test | plant | PID e_ss / e_max K / P_avg W | LQI | MPC |"
  echo "|---|---|---|---|---|"
  for t in $tests; do
    for p in $plants; do
      echo "| $t | $p | $(cell "${t}_${p}_pid") | $(cell "${t}_${p}_lqi") | $(cell "${t}_${p}_mpc") |"
    done
  done
  echo
  echo "Commands: \`hydrotherm run examples/thesis/testNN.yaml --set controller=LAW PLANT --design-set controller=LAW\` (bench/robust.sh)."
} >"$out/robust.md"
cat "$out/robust.md"
