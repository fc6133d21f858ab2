#!/usr/bin/env bash
# cli_margins.sh -- `hydrotherm margins`: the three loops of Test 1's LQI are printed with their
# crossover, phase, delay and gain margins, the pump valve's delay margin at the default keys
# 10-13 s (11.8 s; test_margins_delay checks the both-valves margin, 10.6 s, against the
# nonlinear plant; at lq_weight_u_V 1 it was 2.9 s); the design options are
# run's: designed on the run's own configuration they change nothing (the same text), designed
# on the scenario file while the plant has a radiator 30 % less effective they give other
# margins than the law designed on that plant; a bad --design-set value is refused under its own
# name (exit 2, one line); a poppet scenario is refused (exit 2).  linearize takes the design
# options the same way.
# usage: cli_margins.sh HYDROTHERM_BINARY SOURCE_DIR
set -u
. "$(dirname "$0")/lib.sh"
ht_test_init "$1" "$2"
sc=$src/examples/thesis/test01.yaml

"$bin" margins "$sc" --set controller=lqi >a.txt 2>err.txt || fail "margins lqi: exit $?: $(cat err.txt)"
cat a.txt
for row in "fan valve" "pump valve" "both valves"; do
  grep -q "^$row " a.txt || fail "no row '$row'"
done
grep -q "nominal closed loop stable" a.txt || fail "the nominal loop is not reported stable"
dm=$(awk '/^pump valve/ { print $5 }' a.txt)
awk -v d="$dm" 'BEGIN { exit !(d >= 10 && d <= 13) }' || fail "pump valve delay margin '$dm' s: expected 10-13 s"

"$bin" margins "$sc" --set controller=lqi --design-set controller=lqi >b.txt 2>err.txt || fail "design on itself: exit $?"
cmp -s a.txt b.txt || fail "designed on the run's own configuration, the margins differ: $(diff a.txt b.txt)"
"$bin" margins "$sc" --set controller=lqi --set eps=0.483 >c.txt 2>err.txt || fail "eps: exit $?"
"$bin" margins "$sc" --set controller=lqi --set eps=0.483 --design-set controller=lqi >d.txt 2>err.txt ||
  fail "eps designed on the file: exit $?"
cmp -s c.txt d.txt && fail "designed on the file or on the run's plant: the same margins"

"$bin" margins "$sc" --set controller=lqi --design-set eps=abc >/dev/null 2>err.txt
rc=$?
[ $rc -eq 2 ] && [ "$(wc -l <err.txt)" -eq 1 ] && grep -q -- "--design-set eps=abc" err.txt ||
  fail "--design-set eps=abc: exit $rc: $(cat err.txt)"
"$bin" margins "$src/examples/thesis/test11.yaml" >/dev/null 2>err.txt
rc=$?
[ $rc -eq 2 ] && grep -q poppet err.txt || fail "a poppet scenario: exit $rc: $(cat err.txt)"

# linearize takes the design options as run does: the LQI that runs Test 1 to 50 s designed on the
# run's own configuration is the same model, bit for bit; designed on the file while the plant
# has the radiator 30 % less effective, another one
lin() { "$bin" linearize "$sc" --set controller=lqi --set duration_s=50 --at-time 50 "$@" >/dev/null 2>err.txt ||
  fail "linearize $*: exit $?: $(cat err.txt)"; }
lin --out la.json
lin --design-set controller=lqi --design-set duration_s=50 --out lb.json
cmp -s la.json lb.json || fail "linearize designed on the run's own configuration: another model"
lin --set eps=0.483 --out lc.json
lin --set eps=0.483 --design-set controller=lqi --out ld.json
cmp -s lc.json ld.json && fail "linearize designed on the file or on the run's plant: the same model"

[ "$fails" -eq 0 ] && echo "cli_margins: all passed"
exit "$fails"
