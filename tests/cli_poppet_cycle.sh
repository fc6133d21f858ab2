#!/usr/bin/env bash
# cli_poppet_cycle.sh -- the poppet loop's limit cycle at 8 kW (Test 19,
# Figure 4.14) and what makes it: a coolant transport delay between the
# radiator and the engine (V_hose_m3) on the fixed 600 rpm pump, where the
# fan's duty works at the bottom of its range.  On the bench the fan "cuts
# off" below the set point and comes back after the radiator has warmed; with
# 12 kW (Test 11) the same bench regulates.  docs/poppet-and-lag.md has the
# runs one factor at a time.
#
# On the fitted bench set, over the last quarter of the 2000 s run (the 8 kW loop without a hose
# still rings at 1000-1400 s, and has settled by 1500 s):
#  - Test 19 without a hose regulates: the fan never stops (below 50 rpm);
#  - Test 19 with a 6 L hose (its capacity taken from the radiator node, so
#    the loop's heat capacity is unchanged) cuts the fan out, and the engine
#    falls below the set point by more than the whole band of the run
#    without it;
#  - Test 11 (12 kW) with the same hose keeps the fan running, with a band
#    smaller than Test 19's with the hose.
# The checks compare runs with each other: no expected number is written here.
# usage: cli_poppet_cycle.sh HYDROTHERM_BINARY SOURCE_DIR
set -u
bin=$(realpath "$1")
src=$(realpath "$2")
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fails=0
fail() { echo "FAIL: $*"; fails=$((fails + 1)); }

HOSE=(--set V_hose_m3=0.006 --set C_radiator_JK=9106) # 34180 - 4179000 * 0.006
run() { # name test [--set ...]
  local name=$1 t=$2
  shift 2
  "$bin" run "$src/examples/thesis/test$t.yaml" --params "$src/examples/thesis/bench.yaml" \
    "$@" --every 10 --out "$tmp/$name.csv" -q >/dev/null 2>"$tmp/$name.err" ||
    { fail "$name: the run failed: $(cat "$tmp/$name.err")"; return 1; }
}
# the last quarter of a run: the lowest fan speed [rpm], the largest |e| [K]
# and the largest undershoot T_ref - T_engine [K]
tail_of() {
  python3 - "$1" <<'PY'
import csv, sys
rows = list(csv.DictReader(l for l in open(sys.argv[1]) if l[0] != "#"))
t_end = float(rows[-1]["t_s"])
q = [r for r in rows if float(r["t_s"]) >= 0.75 * t_end]
e = [float(r["T_engine_K"]) - float(r["T_ref_K"]) for r in q]
print(min(float(r["fan_rpm"]) for r in q), max(abs(x) for x in e), max(-x for x in e))
PY
}

run t19 19 && run t19_hose 19 "${HOSE[@]}" && run t11_hose 11 "${HOSE[@]}" || exit 1
read -r fan19 band19 under19 < <(tail_of "$tmp/t19.csv")
read -r fan19h band19h under19h < <(tail_of "$tmp/t19_hose.csv")
read -r fan11h band11h under11h < <(tail_of "$tmp/t11_hose.csv")
echo "Test 19:           lowest fan $fan19 rpm, largest |e| $band19 K, undershoot $under19 K"
echo "Test 19, 6 L hose: lowest fan $fan19h rpm, largest |e| $band19h K, undershoot $under19h K"
echo "Test 11, 6 L hose: lowest fan $fan11h rpm, largest |e| $band11h K, undershoot $under11h K"
py() { python3 -c "import sys; sys.exit(0 if $1 else 1)"; }
py "$fan19 >= 50" || fail "Test 19 without a hose: the fan stops ($fan19 rpm); expected it to regulate"
py "$fan19h < 50" || fail "Test 19 with the hose: the fan never cuts out (lowest $fan19h rpm)"
py "$under19h > $band19" ||
  fail "Test 19 with the hose: undershoot $under19h K is not beyond the band without it ($band19 K)"
py "$fan11h >= 50" || fail "Test 11 with the hose: the fan stops ($fan11h rpm); expected 12 kW to regulate"
py "$band11h < $band19h" || fail "Test 11 with the hose: band $band11h K is not below Test 19's ($band19h K)"

[ "$fails" -eq 0 ] && echo "cli_poppet_cycle: ok"
exit "$fails"
