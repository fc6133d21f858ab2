#!/usr/bin/env bash
# bench/tune_robust.sh -- the LQI's and the MPC's weights (lq_weight_e_K, lq_weight_P_W,
# lq_weight_u_V) tuned on one thesis test over a set of plants of the robustness matrix
# (bench/robust.sh), the laws designed on the scenario file alone (the defaults), and every law,
# default and tuned, evaluated on every plant of the matrix: the plants it was tuned on and the
# ones it was not.
#
#   bench/tune_robust.sh [BUILD_DIR] [OUT_DIR]      (defaults: build, BUILD_DIR/tune_robust)
#
# HT_TUNE_TEST (default 02), HT_TUNE_WEIGHTS (tune's --weights, default e=1,m=0,p=0.002),
# HT_TUNE_EVALS (--max-evals, default 40), HT_TUNE_SETS (the tuning sets, NAME:PLANT+PLANT...,
# default "A:bench+eps+heat+ram B:bench+eps+heat"), HT_TUNE_LAWS (default "lqi mpc"),
# HT_TUNE_JOBS (--jobs, default 2).
#
# The plants are robust.sh's (its plant_args, read from that file: one list), each given to
# `hydrotherm tune` as a --plant spec (--params F -> F, --set K=V -> K=V, comma-joined).
#   tune:     hydrotherm tune testNN.yaml --controller LAW --weights W --plant SPEC... --out F
#   evaluate: hydrotherm tune testNN.yaml --controller LAW --plant SPEC(every plant) --evaluate F
# (the PID and the default laws with an empty overlay, 'params: {}': the scenario's own keys).
# OUT/tune_robust.md: per plant each column's e_ss / e_max / P_avg (K, K, W), '*' where the cell
# misses the goal of issue "model-based control that holds on a plant it was not designed on"
# (sine tests: e_ss below the PID's and at most 0.3 K, P_avg at most 5 % above the PID's), and
# the tuned weights.  Nothing is asserted here.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
src=$(dirname "$here")
build=$(realpath "${1:-$src/build}")
out=${2:-$build/tune_robust}
mkdir -p "$out"
bin=$build/hydrotherm
test=${HT_TUNE_TEST:-02}
weights=${HT_TUNE_WEIGHTS:-e=1,m=0,p=0.002}
evals=${HT_TUNE_EVALS:-40}
sets=${HT_TUNE_SETS:-A:bench+eps+heat+ram B:bench+eps+heat}
laws=${HT_TUNE_LAWS:-lqi mpc}
jobs=${HT_TUNE_JOBS:-2}
all_plants="bench eps heat ram gain lag delay combined"
scen=$src/examples/thesis/test$test.yaml
# shellcheck disable=SC2034  # read by robust.sh's plant_args
bench_set=$src/examples/calibrate/bench_loop_gain.yaml

def=$(sed -n '/^plant_args() {$/,/^}$/p' "$src/bench/robust.sh")
[ -n "$def" ] || { echo "tune_robust.sh: no plant_args in bench/robust.sh" >&2; exit 2; }
eval "$def"
spec() { plant_args "$1" | sed 's/--params //; s/--set //g; s/  */,/g'; }

printf 'params: {}\n' >"$out/own.yaml"
plant_opts() { local p; for p in "$@"; do printf ' --plant %s' "$(spec "$p")"; done; }

# evaluate LAW OVERLAY NAME: every plant -> OUT/NAME.eval
evaluate() {
  local cmd
  # shellcheck disable=SC2086
  cmd="$bin tune $scen --controller $1 --jobs $jobs$(plant_opts $all_plants) --evaluate $2"
  echo "$cmd" >"$out/$3.eval.cmd"
  $cmd >"$out/$3.eval" 2>"$out/$3.eval.err"
}

evaluate pid "$out/own.yaml" pid
cols="pid"
for law in $laws; do
  evaluate "$law" "$out/own.yaml" "$law"
  cols="$cols $law"
  for s in $sets; do
    name=${s%%:*}
    plants=${s#*:}
    plants=${plants//+/ }
    # shellcheck disable=SC2086
    cmd="$bin tune $scen --controller $law --weights $weights --max-evals $evals --jobs $jobs$(plant_opts $plants) --out $out/${law}_$name.yaml"
    echo "$cmd" >"$out/${law}_$name.tune.cmd"
    t0=$(date +%s)
    $cmd >"$out/${law}_$name.tune" 2>"$out/${law}_$name.tune.err"
    echo "$law $name: $(($(date +%s) - t0)) s wall, load $(cut -d' ' -f1-3 /proc/loadavg)" >>"$out/times.txt"
    evaluate "$law" "$out/${law}_$name.yaml" "${law}_$name"
    cols="$cols ${law}_$name"
  done
done

# the metrics of plant P in column C: "e_ss e_max P_avg"
metrics() {
  local s
  s=$(spec "$2")
  awk -v s="$s" 'index($0, ", plant " s ": ") {
    sub(/.*, plant [^:]*: /, ""); gsub(/[^0-9. ]/, " "); print $1, $2, $3 }' "$out/$1.eval"
}
{
  echo "Test $test, weights $weights, $evals evaluations; '*' misses the goal (e_ss < PID's and <= 0.3 K, P_avg <= 1.05 PID's)"
  echo
  printf '| plant |'
  for c in $cols; do printf ' %s |' "$c"; done
  echo
  printf '|---|'
  for c in $cols; do printf -- '---|'; done
  echo
  declare -A met
  for p in $all_plants; do
    read -r pe pm pp <<<"$(metrics pid "$p")"
    printf '| %s | %.2f / %.2f / %.0f |' "$p" "$pe" "$pm" "$pp"
    for c in $cols; do
      [ "$c" = pid ] && continue
      read -r e m pw <<<"$(metrics "$c" "$p")"
      ok=$(awk -v e="$e" -v p="$pw" -v pe="$pe" -v pp="$pp" 'BEGIN { print (e < pe && e <= 0.3 && p <= 1.05 * pp) ? 1 : 0 }')
      met[$c]=$((${met[$c]:-0} + ok))
      printf ' %.2f / %.2f / %.0f%s |' "$e" "$m" "$pw" "$([ "$ok" = 1 ] || echo ' *')"
    done
    echo
  done
  printf '| cells met |  |'
  for c in $cols; do [ "$c" = pid ] || printf ' %s of 8 |' "${met[$c]}"; done
  echo
  echo
  for c in $cols; do
    [ -f "$out/$c.yaml" ] || continue
    printf -- '- %s: %s (%s)\n' "$c" "$(awk '/^params:/ { p = 1; next } p { printf "%s %s ", $1, $2 }' "$out/$c.yaml")" \
      "$(sed -n 's/^  J \(.*\)$/J \1/p' "$out/$c.tune")"
  done
} >"$out/tune_robust.md"
cat "$out/tune_robust.md"
