#!/usr/bin/env bash
# cli_plot.sh BINARY SOURCE_DIR -- figures and result files from the command
# line: run --plot and --out .mat, the plot command, a missing gnuplot (exit 1,
# a clear message), a bad figure name (exit 2, nothing run), no progress line
# when stderr is not a terminal, and --help for every command.
set -uo pipefail
. "$(dirname "$0")/lib.sh"
ht_test_init "$1" "$2"
ht_fail_fast

"$bin" run --set duration_s=30 --out r.csv --out r.mat --plot fig.png >out.txt 2>err.txt ||
  fail "run --plot: $(cat err.txt)"
[ -s r.csv ] && [ -s r.mat ] && [ -s fig.png ] && [ -s fig.gp ] || fail "run --plot: missing files"
[ ! -s err.txt ] || fail "stderr is not a terminal, yet it got: $(cat err.txt)"
ls | grep -q '\.tmp\.' && fail "temporary files left behind"
grep -q "ht_out = 'fig.png'" fig.gp || fail "script does not draw fig.png"

"$bin" run --set duration_s=10 --out only.mat --plot p.svg -q >/dev/null 2>&1 || fail "--out .mat --plot"
[ -s p.svg ] && [ -s p.csv ] && [ -s only.mat ] || fail "--out only.mat --plot p.svg: files"

"$bin" plot r.csv -o r.pdf >/dev/null || fail "plot -o r.pdf"
[ -s r.pdf ] && [ -s r.gp ] || fail "plot: no r.pdf / r.gp"

HT_GNUPLOT=/nonexistent/gnuplot "$bin" plot r.csv -o x.png 2>err.txt
rc=$?
[ $rc -eq 1 ] || fail "missing gnuplot: exit $rc, expected 1"
grep -q "gnuplot" err.txt || fail "missing gnuplot: message '$(cat err.txt)'"

"$bin" run --set duration_s=10 --plot fig.jpg 2>err.txt
rc=$?
[ $rc -eq 2 ] || fail "bad figure name: exit $rc, expected 2"
grep -q ".png, .svg or .pdf" err.txt || fail "bad figure name: '$(cat err.txt)'"

"$bin" plot nosuch.csv 2>/dev/null
[ $? -eq 2 ] || fail "plot of a missing CSV: expected exit 2"

# Figure 3.5-style curves: characterize's CSV drawn one panel per column group
"$bin" characterize --actuator pump --points 3 --csv ch.csv --plot ch.png >/dev/null ||
  fail "characterize --csv --plot"
[ -s ch.png ] && [ -s ch.gp ] || fail "characterize --plot: no ch.png / ch.gp"
grep -q "multiplot layout 2,1" ch.gp || fail "characterize --plot: expected two panels (rpm, p_load)"
"$bin" characterize --actuator pump --points 3 --plot x.png 2>err.txt
[ $? -eq 2 ] || fail "characterize --plot without --csv: expected exit 2"

for c in run campaign plot params; do
  "$bin" "$c" --help >help.txt || fail "$c --help"
  grep -q "exit status" help.txt || fail "$c --help: no exit statuses"
done
"$bin" run --help | grep -q "default: results.csv" || fail "run --help: no defaults"
"$bin" --help | grep -q "2  bad input" || fail "--help: no exit statuses"
echo PASS
