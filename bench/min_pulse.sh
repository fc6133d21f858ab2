#!/usr/bin/env bash
# min_pulse.sh -- the poppet valves' shortest pulse (pwm_min_pulse_s) that a
# parameter set implies: the thesis (chapter 4, Test 19) says the shortest pulse
# the valves detect "was allowing fan speeds of up to 350 RPM".  The pulse is a
# property of the valves, but the thesis gives it only through that speed, so
# the pulse that gives it depends on the fan's load and line in the set.
#
#   bash bench/min_pulse.sh BUILD [PARAMS.yaml] [RPM]
#   HT_PULSE_AT=L bash bench/min_pulse.sh BUILD [PARAMS.yaml]   # only the peak for a pulse of L s
#
# Open loop, one fan poppet pulsed at 1 Hz with a pulse of L seconds (duty L),
# the real fan inertia, the pump open at 600 rpm (the poppet scenarios'
# conditions); the fan's peak over 50-60 s (the periodic state) is bisected
# on L to RPM (default 350).  Prints L and the peak, and the peak at the
# scenario files' 0.22 s for comparison.
set -euo pipefail
build=${1:?usage: min_pulse.sh BUILD [PARAMS.yaml] [RPM]}
params=${2:-}
target=${3:-350}
ht=$build/hydrotherm
P=()
[ -n "$params" ] && P=(--params "$params")
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

# the periodic peak of the fan for a pulse of L s
peak() {
  "$ht" run "${P[@]}" --set valve=poppet --set control=open_loop --set u_fan0_V="$("${HT_PY:-python3}" -c "print(10 * $1)")" \
    --set pwm_min_pulse_s=0 --set fan_assembly_inertia=1 --set pump_open_rad_s=62.8319 \
    --set duration_s=60 --out "$tmp/p.csv" -q >/dev/null 2>&1 ||
    { echo "min_pulse: the run with a $1 s pulse failed" >&2; exit 1; }
  "${HT_PY:-python3}" - "$tmp/p.csv" <<'PY'
import csv, sys
print(max(float(r["fan_rpm"]) for r in csv.DictReader(l for l in open(sys.argv[1]) if l[0] != "#") if float(r["t_s"]) > 50))
PY
}

if [ -n "${HT_PULSE_AT:-}" ]; then
  peak "$HT_PULSE_AT"
  exit 0
fi

lo=0.005 hi=0.5
p_lo=$(peak $lo) p_hi=$(peak $hi)
"${HT_PY:-python3}" -c "import sys; sys.exit(0 if $p_lo < $target < $p_hi else 1)" ||
  { echo "min_pulse: $target rpm is not between the peaks of $lo s ($p_lo rpm) and $hi s ($p_hi rpm)" >&2; exit 1; }
for _ in $(seq 12); do
  mid=$("${HT_PY:-python3}" -c "print(0.5 * ($lo + $hi))")
  if "${HT_PY:-python3}" -c "import sys; sys.exit(0 if $(peak "$mid") < $target else 1)"; then lo=$mid; else hi=$mid; fi
done
L=$("${HT_PY:-python3}" -c "print(f'{0.5 * ($lo + $hi):.4f}')")
echo "pwm_min_pulse_s = $L s gives a fan peak of $(peak "$L" | xargs printf '%.1f') rpm (target $target rpm)"
echo "the scenario files' 0.22 s gives $(peak 0.22 | xargs printf '%.1f') rpm"
