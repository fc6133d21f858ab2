#!/usr/bin/env bash
# cli_plot_quoting.sh -- names in generated gnuplot scripts are data, never
# commands (plugin/output/plot.c, the one gnuplot runner):
#   - CSV column names that close a gnuplot string and start a command
#     (`x';system 'touch PWNED';#`, `x'\nsystem 'touch PWNED'\n#`) given to
#     `hydrotherm plot --curves`: the figure draws, no PWNED file appears;
#   - a CSV file name and a figure directory with a single quote: the figure
#     draws (run figure and curves), no PWNED;
#   - characterize --csv "c'h.csv" --plot "c'h.png": drawn;
#   - a CSV file name with newlines (`n'<LF>system 'touch PWNED'<LF>#.csv`),
#     which would end the script's header comment, given to plot or as
#     characterize --csv with --plot: exit 2 with one line (characterize before
#     its runs), no figure, no script, no PWNED.
# usage: cli_plot_quoting.sh HYDROTHERM_BINARY SOURCE_DIR
set -u
. "$(dirname "$0")/lib.sh"
ht_test_init "$1" "$2"
ht_fail_fast
command -v "${HT_GNUPLOT:-gnuplot}" >/dev/null || { echo "SKIP: no gnuplot"; exit 0; }
pwned() { [ -z "$(find "$tmp" -name 'PWNED*' -print -quit)" ] || fail "$1: a PWNED file was created"; }
no_system() { ! grep -q '^ *system' "$1" || fail "$2: '$1' has a system line: $(grep '^ *system' "$1")"; }

# column names that try to leave their string
{
  printf '%s,%s,%s\n' "x';system 'touch PWNED';#" "y';system 'touch PWNED2';#_a" \
    "x'\\nsystem 'touch PWNED3'\\n#_b"
  printf '1,2,3\n2,3,4\n3,5,6\n'
} >cols.csv
"$bin" plot cols.csv --curves -o cols.png >out.txt 2>err.txt
rc=$?
pwned "plot --curves of hostile column names"
[ $rc -eq 0 ] || fail "plot --curves: exit $rc: $(cat err.txt)"
[ -s cols.png ] && [ -s cols.gp ] || fail "plot --curves: no cols.png / cols.gp"
no_system cols.gp "plot --curves"
grep -q "set xlabel 'x'';system ''touch PWNED'';#' noenhanced" cols.gp ||
  fail "plot --curves: the x column's name is not one quoted string: $(grep xlabel cols.gp)"

# a results CSV (and a curves CSV) whose file name holds a single quote
"$bin" run --set duration_s=10 --out r.csv -q >/dev/null 2>err.txt || fail "run: $(cat err.txt)"
cp r.csv "it's.csv"
"$bin" plot "it's.csv" -o q.png >/dev/null 2>err.txt || fail "plot it's.csv: exit $?: $(cat err.txt)"
[ -s q.png ] || fail "plot it's.csv: no q.png"
"$bin" plot "it's.csv" >/dev/null 2>err.txt || fail "plot it's.csv (default figure): $(cat err.txt)"
[ -s "it's.png" ] && [ -s "it's.gp" ] || fail "plot it's.csv: no it's.png / it's.gp"
no_system "it's.gp" "plot it's.csv"
mkdir "d'ir"
cp cols.csv "d'ir/c'ols.csv"
"$bin" plot "d'ir/c'ols.csv" --curves -o "d'ir/f.svg" >/dev/null 2>err.txt ||
  fail "plot --curves in d'ir: exit $?: $(cat err.txt)"
[ -s "d'ir/f.svg" ] || fail "plot --curves in d'ir: no figure"
"$bin" plot "it's.csv" -o "d'ir/r.pdf" >/dev/null 2>err.txt ||
  fail "plot of it's.csv into d'ir: exit $?: $(cat err.txt)"
[ -s "d'ir/r.pdf" ] || fail "plot into d'ir: no figure"
# the curves of a study (characterize --csv --plot) under names with quotes
"$bin" characterize --actuator pump --points 2 --supply-kPa 3450 --csv "c'h.csv" --plot "c'h.png" \
  >/dev/null 2>err.txt || fail "characterize --csv c'h.csv --plot c'h.png: exit $?: $(cat err.txt)"
[ -s "c'h.png" ] && [ -s "c'h.gp" ] || fail "characterize --plot c'h.png: no figure / script"
no_system "c'h.gp" "characterize --plot c'h.png"
pwned "quotes in file names"

# a CSV file name with newlines: refused, nothing drawn
nl="n'
system 'touch PWNED4'
#"
cp r.csv "$nl.csv"
for args in "-o nl.png" ""; do
  # shellcheck disable=SC2086
  "$bin" plot "$nl.csv" $args >out.txt 2>err.txt
  rc=$?
  pwned "plot of a CSV named with newlines ($args)"
  [ $rc -eq 2 ] || fail "plot of a CSV named with newlines ($args): exit $rc, expected 2: $(cat err.txt)"
  [ "$(wc -l <err.txt)" -eq 1 ] || fail "plot of a CSV named with newlines: not one line: $(cat err.txt)"
  grep -q "control character" err.txt || fail "plot of a CSV named with newlines: '$(cat err.txt)'"
done
# ... and as a study's --csv with --plot: refused before the run
"$bin" characterize --actuator pump --points 2 --supply-kPa 3450 --csv "$nl.csv" --plot nl.png \
  >out.txt 2>err.txt
rc=$?
pwned "characterize --csv named with newlines"
[ $rc -eq 2 ] || fail "characterize --csv named with newlines --plot: exit $rc, expected 2: $(cat err.txt)"
[ ! -s out.txt ] || fail "characterize --csv named with newlines: it ran: $(head -c 200 out.txt)"
[ ! -e nl.png ] && [ ! -e nl.gp ] && [ ! -e "$nl.png" ] && [ ! -e "$nl.gp" ] ||
  fail "plot of a CSV named with newlines: a figure or script was written"
ls | grep -q '\.tmp\.' && fail "temporary files left behind"
echo PASS
