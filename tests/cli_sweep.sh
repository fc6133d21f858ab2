#!/usr/bin/env bash
# hydrotherm sweep: grid values, Monte Carlo repeatability with a seed and
# its documented draws (pinned), Latin
# hypercube strata, failed points recorded, --resume after a killed sweep and
# after a cut journal, --jobs 2 byte for byte equal to --jobs 1 (also for
# campaign, lag --sweep-freq and characterize), bad input.
# Args: $1 hydrotherm binary, $2 source dir.
set -u
. "$(dirname "$0")/lib.sh"
ht_test_init "$1" "$2"
ht_fail_fast
sweep() { "$bin" sweep "$@"; }

# --- grid: values, order (last --vary fastest), columns -----------------------
sweep --set duration_s=2 --vary Q_in_W=8000:12000:3 --vary K_P=0.5:0.8:2 --out g.csv -q --jobs 1 ||
  fail "grid sweep exit $?"
[ "$(head -1 g.csv)" = "point,Q_in_W,K_P,ess_K,emax_K,pavg_W,t_reach_s,steps,rhs_evals,jac_evals,status,message" ] ||
  fail "grid header: $(head -1 g.csv)"
got=$(awk -F, 'NR > 1 { printf "%s:%s:%s ", $1, $2, $3 }' g.csv)
[ "$got" = "0:8000:0.5 1:8000:0.8 2:10000:0.5 3:10000:0.8 4:12000:0.5 5:12000:0.8 " ] ||
  fail "grid points: $got"
awk -F, 'NR > 1 && ($11 != "ok" || $8 <= 0 || $9 < $8) { exit 1 }' g.csv || fail "grid rows not ok: $(cat g.csv)"
# a point's row is the run of that point alone: compare with `run --set`
"$bin" run --set duration_s=2 --set Q_in_W=10000 --set K_P=0.8 --out r.csv --metrics-json m.json -q >/dev/null ||
  fail "run exit $?"
steps=$(sed -n 's/.*"steps": \([0-9]*\).*/\1/p' m.json)
[ "$(awk -F, '$1 == 3 { print $8 }' g.csv)" = "$steps" ] || fail "point 3 steps differ from run's $steps"

# --- Monte Carlo: a seed repeats, another seed differs, --jobs does not matter
mc=(--set duration_s=2 --monte-carlo 12 --dist Q_in_W=normal:10000:500 --dist K_P=uniform:0.5:0.8 -q)
sweep "${mc[@]}" --seed 42 --out mc1.csv --jobs 1 || fail "mc exit $?"
sweep "${mc[@]}" --seed 42 --out mc2.csv --jobs 2 || fail "mc --jobs 2 exit $?"
sweep "${mc[@]}" --seed 43 --out mc3.csv --jobs 2 || fail "mc seed 43 exit $?"
cmp -s mc1.csv mc2.csv || fail "the same seed gave other rows with --jobs 2"
cmp -s mc1.csv mc3.csv && fail "seeds 42 and 43 gave the same rows"
# uniform values inside [A, B), and all distinct
awk -F, 'NR > 1 && !($3 >= 0.5 && $3 < 0.8) { exit 1 }' mc1.csv || fail "uniform values outside [0.5, 0.8)"
[ "$(awk -F, 'NR > 1 { print $3 }' mc1.csv | sort -u | wc -l)" -eq 12 ] || fail "repeated uniform values"
# the documented sequence (GSL mt19937 seeded with S; tests/test_sweep.c
# recomputes it with GSL): seed 42's first two points, pinned
sweep --set duration_s=0.1 --monte-carlo 2 --dist Q_in_W=normal:10000:500 --dist K_P=uniform:0.5:0.8 \
  --dist K_I=lognormal:-3.7:0.2 --seed 42 --metrics steps --out pin.csv -q || fail "pinned mc exit $?"
[ "$(cut -d, -f1-4 pin.csv | tail -2 | tr '\n' ' ')" = \
  "0,9840.07380370175,0.7389628952601925,0.03440215317959149 1,9548.823684287538,0.7195981814991683,0.02884640243773413 " ] ||
  fail "seed 42's points are not the documented draws: $(cat pin.csv)"
# normal: 400 points (1 s runs) have mean and sd near MU and SD (5 sigma bounds)
sweep --set duration_s=0.1 --monte-carlo 400 --dist Q_in_W=normal:10000:500 --metrics steps --seed 5 \
  --out n.csv -q || fail "normal mc exit $?"
awk -F, 'NR > 1 { s += $2; q += $2 * $2; n++ } END { m = s / n; sd = sqrt(q / n - m * m);
  if (m < 10000 - 5 * 500 / sqrt(n) || m > 10000 + 5 * 500 / sqrt(n) || sd < 400 || sd > 600) exit 1 }' n.csv ||
  fail "normal sample mean/sd off: $(awk -F, 'NR > 1 { s += $2; n++ } END { print s / n }' n.csv)"

# --- Latin hypercube: one point in each of N strata for every key ---------------
lhs=(--set duration_s=0.1 --monte-carlo 20 --dist Q_in_W=uniform:8000:12000 --dist K_P=uniform:0.5:0.8
  --metrics steps --seed 9 -q)
sweep "${lhs[@]}" --lhs --out lhs.csv || fail "lhs exit $?"
strata() { awk -F, -v c="$2" -v a="$3" -v b="$4" 'NR > 1 { print int(($c - a) / (b - a) * 20) }' "$1" | sort -n | tr '\n' ' '; }
all=$(seq 0 19 | tr '\n' ' ')
[ "$(strata lhs.csv 2 8000 12000)" = "$all" ] || fail "LHS Q_in_W strata: $(strata lhs.csv 2 8000 12000)"
[ "$(strata lhs.csv 3 0.5 0.8)" = "$all" ] || fail "LHS K_P strata: $(strata lhs.csv 3 0.5 0.8)"
sweep "${lhs[@]}" --out plain.csv || fail "plain mc exit $?"
[ "$(strata plain.csv 2 8000 12000)" != "$all" ] || fail "plain Monte Carlo is stratified too: the check proves nothing"

# --- failed points are recorded, the others still run ----------------------------
# a value outside the key's range (normal with a huge SD) -> bad_value
sweep --set duration_s=0.1 --monte-carlo 6 --dist Q_in_W=normal:10000:100000 --seed 3 --out bad.csv -q 2>bad.err
rc=$?
[ $rc -eq 1 ] || fail "a bad_value point: expected exit 1, got $rc"
nbad=$(awk -F, 'NR > 1 && $10 == "bad_value"' bad.csv | wc -l)
nok=$(awk -F, 'NR > 1 && $10 == "ok"' bad.csv | wc -l)
[ "$nbad" -ge 1 ] && [ "$nok" -ge 1 ] && [ $((nbad + nok)) -eq 6 ] || fail "bad_value rows: $(cat bad.csv)"
awk -F, 'NR > 1 && $10 == "bad_value" && !($2 < 0 && $11 ~ /out of range/) { exit 1 }' bad.csv ||
  fail "bad_value row does not say why: $(cat bad.csv)"
grep -q "point [0-9]* bad_value" bad.err || fail "no stderr line for the bad point"
# a solver failure (the stiff fan line of cli_solver_failure.sh) beside a point that runs
# fails at t = 173 s when the fan starts: the 300 s point fails, the 100 s one runs
sweep --set V_t_fan_m3=1e-9 --set beta_Pa=1e11 --set rtol=1e-12 --set atol_scale=1e-9 \
  --vary duration_s=300:100:2 --metrics t_end_s,steps --out sf.csv -q 2>sf.err
rc=$?
[ $rc -eq 1 ] || fail "a solver failure: expected exit 1, got $rc"
awk -F, 'NR == 2 && !($5 == "failed" && $6 ~ /run failed at t = / && $3 < 300) { exit 1 }
  NR == 3 && !($5 == "ok" && $3 == 100) { exit 1 }' sf.csv || fail "solver failure rows: $(cat sf.csv)"

# --- --resume: a cut journal, and a sweep killed while running --------------------
grid=(--set duration_s=200 --vary Q_in_W=8000:12000:10)
sweep "${grid[@]}" -q --out full.csv --jobs 1 || fail "full sweep exit $?"
[ ! -e full.csv.part ] || fail "journal left after a complete sweep"
# journal with rows out of order, a duplicate and a last row cut short
{ head -1 full.csv; sed -n '5p;3p;8p;3p' full.csv; sed -n '9p' full.csv | head -c 20; } >cut.csv.part
sweep "${grid[@]}" -q --out cut.csv --resume --jobs 2 >cut.out || fail "resume exit $?"
cmp -s full.csv cut.csv || fail "resumed sweep differs from the whole one: $(diff full.csv cut.csv)"
[ ! -e cut.csv.part ] || fail "journal left after the resumed sweep"
"$bin" sweep "${grid[@]}" --out cut.csv --resume >again.out 2>&1 || fail "resume of a finished sweep exit $?"
grep -q "10 points (0 run now" again.out || fail "resume of a finished CSV ran points again: $(cat again.out)"
# kill -9 while it runs: only the running points are lost
"$bin" sweep "${grid[@]}" -q --out k.csv --jobs 2 &
pid=$!
for _ in $(seq 1 200); do
  [ -e k.csv.part ] && [ "$(wc -l <k.csv.part)" -ge 4 ] && break
  sleep 0.05
done
kill -9 $pid 2>/dev/null
wait $pid 2>/dev/null
[ -e k.csv ] && fail "killed sweep wrote the final output"
kept=$(($(wc -l <k.csv.part) - 1))
sweep "${grid[@]}" --out k.csv --resume --jobs 2 >k.out 2>&1 || fail "resume after kill exit $?"
cmp -s full.csv k.csv || fail "sweep resumed after kill -9 differs: $(diff full.csv k.csv)"
ran=$(sed -n 's/.*10 points (\([0-9]*\) run now.*/\1/p' k.out)
[ "$ran" -eq $((10 - kept)) ] || fail "resume ran $ran points, expected $((10 - kept)) ($kept kept)"
# a journal of another sweep is refused, nothing is run
{ head -1 full.csv; sed -n '2p' full.csv | sed 's/^0,8000,/0,8001,/'; } >o.csv.part
sweep "${grid[@]}" -q --out o.csv --resume 2>o.err
rc=$?
[ $rc -eq 2 ] || fail "another sweep's journal: expected exit 2, got $rc"
grep -q "other values" o.err || fail "another sweep's journal: $(cat o.err)"

# --- --jobs 2 equals --jobs 1, byte for byte -----------------------------------------
sweep "${grid[@]}" -q --out j2.csv --jobs 2 || fail "--jobs 2 exit $?"
cmp -s full.csv j2.csv || fail "sweep --jobs 2 differs from --jobs 1"
"$bin" campaign --tests 1-4 --set duration_s=150 --out c1 --jobs 1 -q >c1.txt || fail "campaign --jobs 1"
"$bin" campaign --tests 1-4 --set duration_s=150 --out c2 --jobs 2 -q >c2.txt || fail "campaign --jobs 2"
# the rows (the '#' lines carry each run's start time)
for t in 01 02 03 04; do
  cmp -s <(grep -v '^#' c1/test$t.csv) <(grep -v '^#' c2/test$t.csv) || fail "campaign test$t.csv differs with --jobs 2"
done
# everything but the wall times and the directory name
norm() { grep -v '"wall_s"\|"meta"' "$1" | sed 's|c[12]/|cX/|g'; }
[ "$(norm c1/campaign.json)" = "$(norm c2/campaign.json)" ] || fail "campaign.json differs with --jobs 2"
cut -c1-60 c1.txt | sed 's|c1/|cX/|g' >c1.cut
cut -c1-60 c2.txt | sed 's|c2/|cX/|g' >c2.cut
cmp -s c1.cut c2.cut || fail "campaign table differs with --jobs 2: $(diff c1.cut c2.cut)"
"$bin" lag --actuator pump --sweep-freq --values 1,2,5 --jobs 1 --csv l1.csv >l1.txt || fail "lag --jobs 1"
"$bin" lag --actuator pump --sweep-freq --values 1,2,5 --jobs 2 --csv l2.csv >l2.txt || fail "lag --jobs 2"
cmp -s l1.csv l2.csv || fail "lag sweep CSV differs with --jobs 2"
[ "$(sed 's/l1.csv//' l1.txt)" = "$(sed 's/l2.csv//' l2.txt)" ] || fail "lag table differs with --jobs 2"
"$bin" characterize --actuator fan --points 4 --supply-kPa 3450,6890 --jobs 1 --csv h1.csv >h1.txt || fail "characterize --jobs 1"
"$bin" characterize --actuator fan --points 4 --supply-kPa 3450,6890 --jobs 2 --csv h2.csv >h2.txt || fail "characterize --jobs 2"
cmp -s h1.csv h2.csv || fail "characterize CSV differs with --jobs 2"
[ "$(sed 's/h1.csv//' h1.txt)" = "$(sed 's/h2.csv//' h2.txt)" ] || fail "characterize table differs with --jobs 2"

# --- --keep-runs: the time series of every point, the same rows ---------------------
sweep --set duration_s=2 --vary Q_in_W=8000:12000:2 --out kr.csv --keep-runs kr -q || fail "--keep-runs exit $?"
sweep --set duration_s=2 --vary Q_in_W=8000:12000:2 --out nk.csv -q || fail "sweep exit $?"
cmp -s kr.csv nk.csv || fail "--keep-runs changed the rows"
# each point's file is the one `run` writes for that point (the same run path and sink)
for pq in 000000:8000 000001:12000; do
  p=${pq%%:*} q=${pq#*:}
  [ "$(grep -vc '^#' kr/point_$p.csv)" -eq 202 ] || fail "kr/point_$p.csv: expected 201 samples"
  "$bin" run --set duration_s=2 --set Q_in_W=$q --out kr_run.csv -q >/dev/null || fail "run Q_in_W=$q"
  cmp -s <(grep -v '^#' kr/point_$p.csv) <(grep -v '^#' kr_run.csv) ||
    fail "kr/point_$p.csv differs from run's results for Q_in_W=$q"
  # its header names the point: the sweep's --set and the point's value, as run's does
  grep -qx "# sets: duration_s=2 Q_in_W=$q" kr/point_$p.csv ||
    fail "kr/point_$p.csv: its header does not name the point's --set values"
  # the built-in scenario by one name (HT_BUILTIN_SCENARIO) in both
  diff <(grep '^# \(scenario\|sets\|nsets\|integrator\|rtol\|atol_scale\|controller\|period_s\|duration_s\):' kr/point_$p.csv) \
    <(grep '^# \(scenario\|sets\|nsets\|integrator\|rtol\|atol_scale\|controller\|period_s\|duration_s\):' kr_run.csv) >/dev/null ||
    fail "kr/point_$p.csv: its header differs from run's for Q_in_W=$q"
  grep -qx "# scenario: built-in Test 1" kr/point_$p.csv || fail "kr/point_$p.csv: $(grep '^# scenario:' kr/point_$p.csv), expected built-in Test 1"
done

# --- MAT output, figure ----------------------------------------------------------------
if "$bin" sweep --help | grep -q "FILE.mat" && sweep --set duration_s=0.1 --vary K_P=0.5:0.8:2 --out s.mat -q 2>/dev/null; then
  [ -s s.mat ] || fail "no MAT file"
fi
if command -v gnuplot >/dev/null; then
  sweep --set duration_s=1 --vary Q_in_W=8000:12000:3 --vary K_P=0.5:0.8:2 --out p.csv --plot p.png -q ||
    fail "--plot exit $?"
  [ -s p.png ] && grep -q "palette" p.gp || fail "no 2-D map"
fi

# --- progress on a terminal (script gives the sweep a tty), none with --quiet -----------
if command -v script >/dev/null; then
  script -qec "$bin sweep --set duration_s=300 --vary Q_in_W=8000:12000:8 --jobs 1 --out tty.csv" /dev/null >tty.out 2>&1 </dev/null
  grep -q "sweep: [0-9]*/8 points, 0 failed, [0-9.]* points/s, .* left" tty.out ||
    fail "no progress line on a tty: $(tr '\r' '\n' <tty.out | head -5)"
  script -qec "$bin sweep --set duration_s=300 --vary Q_in_W=8000:12000:8 --jobs 1 --out tty.csv -q" /dev/null >ttyq.out 2>&1 </dev/null
  grep -q "points/s" ttyq.out && fail "progress line with --quiet"
fi

# --- bad input: one line, exit 2, nothing written ---------------------------------------
expect_bad() {
  local want=$1
  shift
  rm -f bi.csv bi.csv.part
  "$bin" sweep "$@" --out bi.csv -q >/dev/null 2>bi.err
  local rc=$?
  [ $rc -eq 2 ] || fail "sweep $*: expected exit 2, got $rc"
  [ "$(wc -l <bi.err)" -eq 1 ] || fail "sweep $*: expected one error line, got: $(cat bi.err)"
  grep -q -- "$want" bi.err || fail "sweep $*: '$want' not in: $(cat bi.err)"
  [ ! -e bi.csv ] && [ ! -e bi.csv.part ] || fail "sweep $*: wrote a file"
}
expect_bad "unknown key 'Q_inW'" --vary Q_inW=1:2:3
expect_bad "outside its range" --vary Q_in_W=-5:2:3
expect_bad "expected KEY=A:B:N" --vary Q_in_W=1:2
expect_bad "normal:MU:SD" --monte-carlo 3 --dist Q_in_W=gauss:1:2
expect_bad "needs at least one --dist" --monte-carlo 3
expect_bad "not both" --vary Q_in_W=1:2:3 --monte-carlo 3 --dist K_P=uniform:0:1
expect_bad "unknown metric" --vary Q_in_W=1:2:3 --metrics ess_K,foo
expect_bad "no points" --set duration_s=1
expect_bad "--jobs" --vary Q_in_W=1:2:3 --jobs 0
expect_bad "--plot-metric" --vary K_P=0.5:0.6:2 --metrics ess_K --plot-metric steps

# a grid of decimal steps holds its decimals, printed shortest: 0.3, not
# 0.30000000000000004 (0.1 + 0.8 * 2 / 8 in doubles)
sweep --vary K_P=0.1:0.9:9 --set duration_s=0.5 --metrics ess_K --out dec.csv -q >/dev/null 2>&1 ||
  fail "decimal grid: exit $?"
got=$(cut -d, -f2 dec.csv | tail -n +2 | tr '\n' ' ')
[ "$got" = "0.1 0.2 0.3 0.4 0.5 0.6 0.7 0.8 0.9 " ] || fail "decimal grid: K_P values '$got'"
echo PASS
