#!/usr/bin/env bash
# cli_tune.sh -- `hydrotherm tune` (cli/cli_tune.c, ht_tune_run of plugin/studies/tune.c): the PID's gains over two
# servo scenarios (600 s of tests 2 and 4, 5 evaluations) on two threads:
# the tuned cost is not above the start's; the overlay it writes, loaded over
# the scenarios (--evaluate), gives that cost again to all printed digits and
# `hydrotherm run --set` with its values the same e_ss; one thread gives the
# same result as two.  Bad input (an unknown law, bad weights, servo and
# poppet scenarios together) exits 2 with one line.
# Plants (--plant): the LQI designed on test02.yaml, 300 s, on eps=0.483 and the
# bench set: J over both is the mean of each one's J; a plant's run is `run --set
# PLANT --design-set controller=lqi` (designed on the file, run on the plant), not the
# plant-less run nor the law designed on the plant, and with --design-set the
# law designed on it; --jobs 1 and 2 give the same (2-evaluation) tune; bad
# specs (a bad value, an unknown key, a missing file, a word, an empty item, the
# file not first, a changed law or valves, 66 runs) exit 2 with one line naming
# the spec, before any run; --out over a plant's overlay is refused.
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

# plants: the LQI designed on test02.yaml (300 s) and run on plants it was not designed on.
# own.yaml loads nothing: the scenario's own weights.
lq="--controller lqi --set duration_s=300"
printf 'params: {}\n' >own.yaml
bset="$src/examples/calibrate/bench_loop_gain.yaml"
# shellcheck disable=SC2086
"$bin" tune "$s2" $lq --plant eps=0.483 --plant "$bset" --evaluate own.yaml --jobs 2 >pj2.txt 2>&1 ||
  fail "evaluate on two plants: exit $?: $(cat pj2.txt)"
cat pj2.txt
[ "$(grep -c ', plant ' pj2.txt)" -eq 2 ] || fail "not one line per scenario x plant"
# shellcheck disable=SC2086
"$bin" tune "$s2" $lq --plant eps=0.483 --evaluate own.yaml >pe.txt 2>&1 || fail "evaluate on eps: exit $?"
# shellcheck disable=SC2086
"$bin" tune "$s2" $lq --plant "$bset" --evaluate own.yaml >pb.txt 2>&1 || fail "evaluate on bench: exit $?"
j2=$(sed -n 's/^J = //p' pj2.txt)
je=$(sed -n 's/^J = //p' pe.txt)
jb=$(sed -n 's/^J = //p' pb.txt)
# J over the two plants is the mean of each plant's J (each printed to 10 significant digits)
awk -v a="$j2" -v e="$je" -v b="$jb" 'BEGIN { d = a - (e + b) / 2; if (d < 0) d = -d; exit !(a > 0 && d <= 1e-9 * a) }' ||
  fail "J over eps and bench $j2, not the mean of $je and $jb"
for f in pe pb; do
  grep -qxF "$(grep ', plant ' $f.txt)" pj2.txt || fail "$f's line is not the two-plant evaluation's: $(cat $f.txt)"
done
echo "J over two plants $j2 = mean of $je and $jb"
# designed on the scenario, run on the plant: hydrotherm run with the plant's --set and the law
# designed on the file alone; neither the plant-less run nor the law designed on the plant
rm_() { sed -n 's/^.*, plant eps=0.483: e_ss \([0-9.]*\) K, e_max \([0-9.]*\) K, P_avg \([0-9.]*\) W$/\1 \2 \3/p' "$1"; }
read -r te tm tp <<<"$(rm_ pe.txt)"
rrun() { "$bin" run "$s2" --set controller=lqi --set duration_s=300 "$@" --out r.csv --every 1000 >"$tmp/rr.txt" 2>&1 || fail "run $*: exit $?"; }
rrun --set eps=0.483 --design-set controller=lqi --design-set duration_s=300
[ "$(ht_metric ess_K rr.txt) $(ht_metric emax_K rr.txt)" = "$te $tm" ] &&
  awk -v a="$(ht_metric pavg_W rr.txt)" -v b="$tp" 'BEGIN { d = a - b; if (d < 0) d = -d; exit !(d <= 0.006) }' ||
  fail "tune on plant eps=0.483 gives $te $tm $tp, run --set eps=0.483 --design-set: $(ht_metric ess_K rr.txt) $(ht_metric emax_K rr.txt) $(ht_metric pavg_W rr.txt)"
rrun --set eps=0.483
awk -v a="$(ht_metric pavg_W rr.txt)" -v b="$tp" 'BEGIN { d = a - b; if (d < 0) d = -d; exit !(d > 1) }' ||
  fail "the plant's law is the one designed on the plant (P_avg $(ht_metric pavg_W rr.txt), tune's $tp)"
# with design options the law is designed on them: designed on eps and run on eps is run --set eps
# shellcheck disable=SC2086
"$bin" tune "$s2" $lq --plant eps=0.483 --design-set controller=lqi --design-set duration_s=300 \
  --design-set eps=0.483 --evaluate own.yaml >pd.txt 2>&1 || fail "evaluate with --design-set: exit $?"
read -r de dm dp <<<"$(rm_ pd.txt)"
[ "$(ht_metric ess_K rr.txt) $(ht_metric emax_K rr.txt)" = "$de $dm" ] ||
  fail "designed on eps, run on eps: $de $dm, run --set eps=0.483: $(ht_metric ess_K rr.txt) $(ht_metric emax_K rr.txt)"
# shellcheck disable=SC2086
"$bin" tune "$s2" $lq --evaluate own.yaml >p0.txt 2>&1 || fail "evaluate without plants: exit $?"
read -r ne _ np_ <<<"$(sed -n 's/^.*test02.yaml: e_ss \([0-9.]*\) K, e_max \([0-9.]*\) K, P_avg \([0-9.]*\) W$/\1 \2 \3/p' p0.txt)"
[ -n "$ne" ] && [ "$ne $np_" != "$te $tp" ] || fail "the plant does not change the run: $ne $np_ and $te $tp"
# a short tune over the two plants (2 evaluations): the same on one thread as on two, the plants
# in the overlay
for j in 1 2; do
  # shellcheck disable=SC2086
  "$bin" tune "$s2" $lq --plant eps=0.483 --plant "$bset" --max-evals 1 --jobs $j --out gp$j.yaml >tp$j.txt 2>/dev/null ||
    fail "tune on two plants, --jobs $j: exit $?"
done
cmp -s gp1.yaml gp2.yaml && [ "$(grep -v '^  overlay: ' tp1.txt)" = "$(grep -v '^  overlay: ' tp2.txt)" ] || fail "--jobs 1 and --jobs 2 tune over the plants differently"
grep -q "^# plants: eps=0.483 .*bench_loop_gain.yaml$" gp2.yaml || fail "the overlay does not name the plants: $(cat gp2.yaml)"
read -r j0 j1 <<<"$(sed -n 's/^  J \([0-9.e+-]*\) -> \([0-9.e+-]*\)$/\1 \2/p' tp2.txt)"
[ "$j0" = "$j2" ] || fail "the tune's start J $j0, the evaluation's $j2"
# bad plants: one line naming the spec, exit 2, before any run (nothing on stdout)
for spec in eps=abc nosuchkey=1 missing.yaml notafile eps=0.5,,Q_in_W=1 "eps=0.5,$bset" controller=pid valve=1 ""; do
  # shellcheck disable=SC2086
  "$bin" tune "$s2" $lq --plant eps=0.483 --plant "$spec" --evaluate own.yaml >bad.txt 2>err.txt
  st=$?
  [ "$st" -eq 2 ] && [ "$(wc -l <err.txt)" -eq 1 ] && [ ! -s bad.txt ] && grep -qF "plant '$spec'" err.txt ||
    fail "--plant '$spec': exit $st, $(cat err.txt) $(cat bad.txt)"
done
"$bin" tune "$s2" $lq --plant missing.yaml >/dev/null 2>err.txt
grep -q "plant 'missing.yaml': missing.yaml: cannot open" err.txt || fail "a missing overlay: $(cat err.txt)"
# the plant's overlay is an input: --out refuses to write over it
printf 'params:\n  eps: 0.5\n' >pl.yaml
cp pl.yaml pl.orig
ht_refused "--out the plant's overlay" "$bin" tune "$s2" --plant pl.yaml --max-evals 1 --out pl.yaml
grep -q "read by this run" err.txt && cmp -s pl.yaml pl.orig || fail "--out over the plant's overlay: $(cat err.txt)"
many=()
for k in $(seq 1 33); do many+=(--plant "eps=0.$((400 + k))"); done
ht_refused "66 runs" "$bin" tune "$s2" "$s4" $lq "${many[@]}"
grep -q "2 scenarios x 33 plants: expected at most 64 runs" err.txt || fail "66 runs: $(cat err.txt)"

[ "$fails" -eq 0 ] && echo "cli_tune: all passed"
exit "$fails"
