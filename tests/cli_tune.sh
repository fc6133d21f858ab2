#!/usr/bin/env bash
# cli_tune.sh -- `hydrotherm tune` (cli/cli_tune.c, ht_tune_run of plugin/studies/tune.c): the PID's gains over two
# servo scenarios (600 s of tests 2 and 4, 5 evaluations) on two threads:
# the tuned cost is not above the start's; the overlay it writes, loaded over
# the scenarios (--evaluate), gives that cost again to all printed digits and
# `hydrotherm run --set` with its values the same e_ss; one thread gives the
# same result as two.  Bad input (an unknown law, bad weights, servo and
# poppet scenarios together) exits 2 with one line.
# usage: cli_tune.sh HYDROTHERM_BINARY SOURCE_DIR
set -u
. "$(dirname "$0")/lib.sh"
ht_test_init "$1" "$2"
s2="$src/examples/thesis/test02.yaml"
s4="$src/examples/thesis/test04.yaml"

"$bin" tune "$s2" "$s4" --set duration_s=600 --max-evals 5 --jobs 2 --out g.yaml >t2.txt 2>t2.err || fail "tune: exit $?"
cat t2.txt
read -r j0 j1 <<<"$(sed -n 's/^  J \([0-9.e+-]*\) -> \([0-9.e+-]*\)$/\1 \2/p' t2.txt)"
awk -v a="$j0" -v b="$j1" 'BEGIN { exit !(a > 0 && b > 0 && b <= a) }' || fail "tuned J $j1 above the start's $j0"
grep -q '^params:$' g.yaml || fail "no params: mapping in the overlay"
# the gains in the library's one number format (ht_format_shortest): no digit
# fewer reads back as the same double (0.6, not 0.59999999999999998)
long=$(awk '/^params:/ { p = 1; next } p { v = $2; m = v; sub(/[eE].*/, "", m); gsub(/[^0-9]/, "", m); sub(/^0+/, "", m); sub(/0+$/, "", m)
  n = length(m); if (n > 1 && sprintf("%." (n - 1) "g", v) + 0 == v + 0) print $1 v }' g.yaml)
[ -z "$long" ] || fail "the overlay's values are not in their shortest form: $long"
"$bin" tune "$s2" "$s4" --set duration_s=600 --evaluate g.yaml >ev.txt 2>&1 || fail "evaluate: exit $?"
je=$(sed -n 's/^J = //p' ev.txt)
[ "$je" = "$j1" ] || fail "the overlay gives J $je, tune reported $j1"
echo "tuned J $j0 -> $j1; the overlay gives $je"
# the same gains through run --set
sets=$(awk '/^params:/ { p = 1; next } p { sub(":", "", $1); printf " --set %s=%s", $1, $2 }' g.yaml)
# shellcheck disable=SC2086
"$bin" run "$s2" --set duration_s=600 $sets --out r.csv --every 1000 >run.txt 2>&1 || fail "run with the gains"
er=$(sed -n 's/^ *ess_K *\([0-9.e+-]*\) .*/\1/p' run.txt)
et=$(sed -n 's/^.*test02.yaml: e_ss \([0-9.]*\) K.*/\1/p' ev.txt)
awk -v a="$er" -v b="$et" 'BEGIN { d = a - b; if (d < 0) d = -d; exit !(d < 6e-5) }' || fail "run --set e_ss $er, tune's $et"
"$bin" tune "$s2" "$s4" --set duration_s=600 --max-evals 5 --jobs 1 --out g1.yaml >t1.txt 2>/dev/null || fail "tune --jobs 1"
cmp -s g.yaml g1.yaml || fail "--jobs 1 and --jobs 2 tune differently"

for bad in "--controller foo" "--weights e=1,x=2" "--weights e=-1"; do
  # shellcheck disable=SC2086
  "$bin" tune "$s2" $bad >/dev/null 2>err.txt
  st=$?
  [ "$st" -eq 2 ] && [ "$(wc -l <err.txt)" -eq 1 ] || fail "tune $bad: exit $st, $(cat err.txt)"
done
"$bin" tune "$s2" "$src/examples/thesis/test12.yaml" >/dev/null 2>err.txt
st=$?
[ "$st" -eq 2 ] && [ "$(wc -l <err.txt)" -eq 1 ] || fail "servo with poppet: exit $st, $(cat err.txt)"

[ "$fails" -eq 0 ] && echo "cli_tune: all passed"
exit "$fails"
