#!/usr/bin/env bash
# cli_shortest_pulse.sh -- the poppets' shortest pulse that the shipped files
# carry gives the thesis's fan peak: "the shortest pulse detectable by the
# valves was allowing fan speeds of up to 350 RPM" (chapter 4).  The pulse is
# known only through that speed, so it belongs to a parameter set: 0.22 s in
# the poppet scenarios on the built-in defaults, and the fitted bench set's
# own pwm_min_pulse_s under examples/thesis/bench.yaml.  A refit that changes
# the fan's load without re-deriving the pulse (bench/min_pulse.sh) fails here.
# Tolerance 5 %: the thesis states the speed to two figures.
# usage: cli_shortest_pulse.sh HYDROTHERM_BINARY SOURCE_DIR
set -u
. "$(dirname "$0")/lib.sh"
ht_test_init "$1" "$2"
build=$(dirname "$bin")

# the pulse a YAML file sets (the first 'pwm_min_pulse_s:' line)
pulse_of() { sed -n 's/^ *pwm_min_pulse_s: *\([0-9.eE+-]*\).*/\1/p' "$1" | head -1; }

check() { # label pulse [params]
  local label=$1 L=$2 peak
  shift 2
  [ -n "$L" ] || { fail "$label: no pwm_min_pulse_s"; return; }
  peak=$(HT_PULSE_AT=$L bash "$src/bench/min_pulse.sh" "$build" "$@") || { fail "$label: the run failed"; return; }
  echo "$label: pwm_min_pulse_s = $L s gives a fan peak of $peak rpm (thesis: up to 350)"
  "$HT_PY" -c "import sys; sys.exit(0 if abs($peak - 350) <= 0.05 * 350 else 1)" ||
    fail "$label: $peak rpm is not within 5 % of 350 rpm"
}

check "test19.yaml on the defaults" "$(pulse_of "$src/examples/thesis/test19.yaml")"
check "examples/thesis/bench.yaml" "$(pulse_of "$src/examples/thesis/bench.yaml")" "$src/examples/thesis/bench.yaml"
check "examples/calibrate/bench_loop_gain.yaml" "$(pulse_of "$src/examples/calibrate/bench_loop_gain.yaml")" \
  "$src/examples/calibrate/bench_loop_gain.yaml"
# and the check can fail: the scenarios' pulse under the bench set is far off
peak=$(HT_PULSE_AT=0.22 bash "$src/bench/min_pulse.sh" "$build" "$src/examples/thesis/bench.yaml")
"$HT_PY" -c "import sys; sys.exit(0 if $peak > 1.2 * 350 else 1)" ||
  fail "0.22 s under the bench set: expected far above 350 rpm, got $peak"

[ "$fails" -eq 0 ] && echo "cli_shortest_pulse: ok"
exit "$fails"
