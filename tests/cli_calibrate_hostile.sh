#!/usr/bin/env bash
# cli_calibrate_hostile.sh -- `hydrotherm calibrate` against hostile targets
# files, series and output paths (each case failed on the code before the
# files module was used here):
#   names      a measurement, parameter, only: or targets name with a newline,
#              a quote or a '/' is refused where it enters (exit 2, the file,
#              line and key 'name'): no gnuplot command runs (no PWNED), no
#              file lands outside --plot DIR, no key is injected into the
#              overlay; a targets file whose own path holds a newline cannot
#              inject a key through the overlay's comment header;
#   inputs     --out/--report/--plot naming the targets file, a scenario it
#              uses, a params_file: include or a series, --out and --report
#              naming one file: exit 2, every input unchanged byte for byte;
#              a wrong extension: exit 2; nothing written;
#   streams    a FIFO as the targets file or a series, /dev/zero as a series:
#              refused at once (exit 2), not blocking or growing;
#   series     a NUL byte (line and column), a column name given twice (both
#              columns), a row outside the run without window: (its line and
#              time): exit 2; rows a window: leaves out are counted on stderr;
#   numbers    sigma 1e-300, target 1e308, target 1e999: exit 2; a cost that
#              overflows during the fit: exit 1, no overlay;
#   signals    SIGHUP during the fit, and SIGTERM twice: exit 1 with the
#              best-point overlay and status "interrupted";
#   warnings   a parameter that ends on its bound is named on stderr; --plot
#              without a series target: exit 2, no empty folder.
# usage: cli_calibrate_hostile.sh HYDROTHERM_BINARY SOURCE_DIR
set -u
. "$(dirname "$0")/lib.sh"
ht_test_init "$1" "$2"
ok() { echo "ok: $*"; }

# a short measured series: the model's own engine temperature over 20 s
"$bin" run --set duration_s=20 --out r.csv >/dev/null 2>&1 || { echo "FAIL: run"; exit 1; }
cp r.csv r.csv.orig
cat >sc.yaml <<'EOT'
name: short
duration_s: 20
params_file: inc.yaml
EOT
printf 'params:\n  B_fan_Nms_rad: 0.001\n' >inc.yaml
cp sc.yaml sc.yaml.orig
cp inc.yaml inc.yaml.orig

# targets NAME_LINE: a series target whose measurement is named NAME_LINE
# (a YAML scalar as written) in FILE
targets() { # FILE NAME_SCALAR [SERIES] [EXTRA_FIELDS]
  cat >"$1" <<EOT
parameters:
  C_engine_JK: {lo: 30000, hi: 300000, log: true}
measurements:
  - {name: $2, scenario: sc.yaml, series: ${3:-r.csv}, signal: T_engine_K, stride: 10,
     sigma: 0.01${4:-}}
EOT
}
# expect2 CASE PATTERN CMD...: exit 2, one stderr line matching PATTERN
expect2() {
  local name=$1 pat=$2
  shift 2
  timeout 10 "$@" >"$tmp/$name.out" 2>"$tmp/$name.err"
  local rc=$?
  if [ "$rc" -ne 2 ]; then
    fail "$name: exit $rc, expected 2 ($(head -c 300 "$tmp/$name.err"))"
    return 1
  fi
  if ! grep -q -e "$pat" "$tmp/$name.err"; then
    fail "$name: message '$(head -c 300 "$tmp/$name.err")' lacks '$pat'"
    return 1
  fi
  [ "$(wc -l <"$tmp/$name.err")" -eq 1 ] || { fail "$name: not one line: $(cat "$tmp/$name.err")"; return 1; }
  ok "$name: $(cat "$tmp/$name.err")"
}

# ---- names: command execution through the gnuplot script
mkdir w1 && cd w1 && cp ../r.csv ../sc.yaml ../inc.yaml .
targets t.yaml "\"q'\\nsystem 'touch PWNED'\\n#\""
expect2 name_gnuplot "t.yaml:4: key 'name': measurement name" "$bin" calibrate t.yaml --plot pdx
[ -n "$(find "$tmp" -name PWNED)" ] && fail "name_gnuplot: a PWNED file was made: $(find "$tmp" -name PWNED)"
[ -e pdx ] && fail "name_gnuplot: --plot pdx was made though the input was refused"
cd "$tmp"

# ---- names: a path out of --plot DIR
mkdir -p w2/a/b && cd w2/a/b && cp "$tmp/r.csv" "$tmp/sc.yaml" "$tmp/inc.yaml" .
targets t.yaml '"../../x"'
expect2 name_traversal "t.yaml:4: key 'name': measurement name '../../x': '/'" "$bin" calibrate t.yaml --plot pd
found=$(find "$tmp/w2" -name 'x.*')
[ -n "$found" ] && fail "name_traversal: wrote outside the plot dir: $found"
cd "$tmp"

# ---- names: a key injected into the overlay
mkdir w3 && cd w3 && cp "$tmp/r.csv" "$tmp/sc.yaml" "$tmp/inc.yaml" .
targets t.yaml '"Te\nQ_in_W: 1000000\n#"'
expect2 name_overlay "t.yaml:4: key 'name': measurement name 'Te?Q_in_W" "$bin" calibrate t.yaml --out ov.yaml
[ -e ov.yaml ] && grep -q '^Q_in_W' ov.yaml && fail "name_overlay: the overlay has a top-level Q_in_W"
[ -e ov.yaml ] && fail "name_overlay: an overlay was written for a refused targets file"
# a scoped parameter's name and an only: entry, the targets file's name:
cat >tp.yaml <<'EOT'
parameters:
  "T_day\nQ_in_W: 1": {key: T_amb_K, lo: 295, hi: 310, only: [Te]}
measurements:
  - {name: Te, scenario: sc.yaml, series: r.csv, signal: T_engine_K, stride: 10, sigma: 0.01}
EOT
expect2 name_param "tp.yaml:2: key 'parameters': parameter name" "$bin" calibrate tp.yaml --out ov.yaml
cat >to.yaml <<'EOT'
parameters:
  T_day: {key: T_amb_K, lo: 295, hi: 310, only: ["Te\nQ_in_W: 1"]}
measurements:
  - {name: Te, scenario: sc.yaml, series: r.csv, signal: T_engine_K, stride: 10, sigma: 0.01}
EOT
expect2 name_only "to.yaml:2: key 'only': measurement name" "$bin" calibrate to.yaml --out ov.yaml
targets tn0.yaml Te
{ printf 'name: "a\\nQ_in_W: 1"\n'; cat tn0.yaml; } >tn.yaml
expect2 name_targets "tn.yaml:1: key 'name': targets name" "$bin" calibrate tn.yaml --out ov.yaml
[ -e ov.yaml ] && fail "names: an overlay was written"
# where names leave: the targets file's own path is a comment of the overlay
nl=$'t\nQ_in_W: 1000000\n.yaml'
targets "$nl" Te
"$bin" calibrate "$nl" --out ov.yaml >nl.out 2>&1 || { fail "path_comment: calibrate failed: $(tail -2 nl.out)"; }
if [ -e ov.yaml ]; then
  grep -q '^Q_in_W' ov.yaml && fail "path_comment: the targets path put a top-level Q_in_W into the overlay"
  grep -q '^# .*fitted to t?Q_in_W: 1000000?.yaml' ov.yaml || fail "path_comment: header '$(head -1 ov.yaml)'"
  ok "path_comment: $(head -1 ov.yaml)"
fi
cd "$tmp"

# ---- inputs: no output replaces an input of the run
mkdir w4 && cd w4 && cp "$tmp/r.csv" "$tmp/sc.yaml" "$tmp/inc.yaml" .
targets t.yaml Te
cp r.csv log.json
targets tj.yaml Te log.json
cp t.yaml t.yaml.orig
cp tj.yaml tj.yaml.orig
cp log.json log.json.orig
expect2 out_targets "--out: output file .t.yaml. is a YAML file .t.yaml. read by this run" "$bin" calibrate t.yaml --out t.yaml
expect2 out_scenario "--out: output file .sc.yaml. is a YAML scenario file .sc.yaml. read by this run" "$bin" calibrate t.yaml --out sc.yaml
expect2 out_include "--out: output file .inc.yaml. is a params_file: overlay .inc.yaml. read by this run" "$bin" calibrate t.yaml --out inc.yaml
expect2 report_csv "--report: output file .r.csv. is a series CSV .r.csv. read by this run" \
  "$bin" calibrate t.yaml --report r.csv
expect2 report_ext "--report 'rep.txt': unknown file type: expected a name ending in .json" \
  "$bin" calibrate t.yaml --report rep.txt
expect2 report_series "--report: output file .log.json. is a series CSV .log.json. read by this run" "$bin" calibrate tj.yaml --report log.json
expect2 out_is_report "--report 'f.yaml': unknown file type" "$bin" calibrate t.yaml --out f.yaml --report f.yaml
echo keep >same.file
cp same.file same.file.orig
ln -s same.file o.yaml
ln -s same.file o.json
expect2 out_same_file "--report 'o.json' is the file --out names as well" \
  "$bin" calibrate t.yaml --out o.yaml --report o.json
expect2 out_ext "--out 'fit.txt': unknown file type" "$bin" calibrate t.yaml --out fit.txt
mkdir pd_in && cp r.csv pd_in/Te.csv
cat >tp.yaml <<'EOT'
parameters:
  C_engine_JK: {lo: 30000, hi: 300000, log: true}
measurements:
  - {name: Te, scenario: sc.yaml, series: pd_in/Te.csv, signal: T_engine_K, stride: 10, sigma: 0.01}
EOT
cp pd_in/Te.csv Te.csv.orig
expect2 plot_series "--plot: output file .pd_in/Te.csv. is a series CSV .pd_in/Te.csv. read by this run" "$bin" calibrate tp.yaml --plot pd_in
for f in t.yaml tj.yaml log.json; do cmp -s "$f" "$f.orig" || fail "inputs: $f was changed"; done
cmp -s pd_in/Te.csv Te.csv.orig || fail "inputs: pd_in/Te.csv was changed"
cmp -s sc.yaml "$tmp/sc.yaml.orig" || fail "inputs: sc.yaml was changed"
cmp -s inc.yaml "$tmp/inc.yaml.orig" || fail "inputs: inc.yaml was changed"
cmp -s r.csv "$tmp/r.csv.orig" || fail "inputs: r.csv was changed"
[ -e f.yaml ] || [ -e fit.txt ] || [ -e rep.txt ] && fail "inputs: an output was written"
cmp -s same.file same.file.orig || fail "inputs: same.file was written"
ls | grep -q '\.tmp\.' && fail "inputs: a temporary file was left"
cd "$tmp"

# ---- streams: a FIFO and /dev/zero are refused at once
mkdir w5 && cd w5 && cp "$tmp/r.csv" "$tmp/sc.yaml" "$tmp/inc.yaml" .
mkfifo fifo.yaml fifo.csv
expect2 fifo_targets "fifo.yaml.*FIFO" "$bin" calibrate fifo.yaml
targets tf.yaml Te fifo.csv
expect2 fifo_series "fifo.csv.*FIFO" "$bin" calibrate tf.yaml
targets tz.yaml Te /dev/zero
s0=$(date +%s)
expect2 dev_zero "/dev/zero.*expected a regular file" "$bin" calibrate tz.yaml
[ $(($(date +%s) - s0)) -le 3 ] || fail "dev_zero: took more than 3 s"
cd "$tmp"

# ---- series: NUL, duplicate columns, rows outside the run
mkdir w6 && cd w6 && cp "$tmp/sc.yaml" "$tmp/inc.yaml" .
printf 't_s,T_engine_K\n0,304.5\n1,30\0004.5\n2,304.6\n' >nul.csv
targets t.yaml Te nul.csv
expect2 series_nul "nul.csv:3: column 5: a NUL byte" "$bin" calibrate t.yaml
printf 't_s,T_engine_K,T_engine_K\n0,304.5,1\n1,304.6,2\n' >dup.csv
targets t.yaml Te dup.csv
expect2 series_dup "column 3 'T_engine_K' has the name of column 2" "$bin" calibrate t.yaml
awk -F, 'NR == 1 || NR % 100 == 2 { print $1 "," $2 } END { print "30,305" }' <(grep -v "^#" "$tmp/r.csv") >late.csv
targets t.yaml Te late.csv
expect2 series_late "late.csv' line 23: t_s = 30 is outside the run \[0, 20\]" "$bin" calibrate t.yaml
{ echo 't_s,T_engine_K'; echo '-1,304'; awk -F, 'NR > 1 && NR % 100 == 2 { print $1 "," $2 }' <(grep -v "^#" "$tmp/r.csv"); } >early.csv
targets t.yaml Te early.csv
expect2 series_early "early.csv' line 2: t_s = -1 is outside the run" "$bin" calibrate t.yaml
targets t.yaml Te late.csv ", window: [0, 10]"
"$bin" calibrate t.yaml >win.out 2>win.err || fail "series_window: exit $? ($(tail -1 win.err))"
grep -q "^calibrate: Te: 11 rows of its log lie outside its window" win.err ||
  fail "series_window: no count of the rows left out: $(head -3 win.err)"
cd "$tmp"

# ---- numbers
mkdir w7 && cd w7 && cp "$tmp/sc.yaml" "$tmp/inc.yaml" "$tmp/r.csv" .
metric() { # FILE TARGET SIGMA [SIGNAL]
  cat >"$1" <<EOT
parameters:
  C_engine_JK: {lo: 30000, hi: 300000, log: true}
measurements:
  - {name: m, scenario: sc.yaml, metric: mean, signal: ${4:-T_engine_K}, target: $2, sigma: $3}
EOT
}
metric t.yaml 304 1e-300
expect2 sigma_tiny "t.yaml:4: key 'm': sigma = 1e-300: expected sigma > 1e-150" "$bin" calibrate t.yaml --out ov.yaml
metric t.yaml 1e308 1
expect2 target_huge "t.yaml:4: key 'm': target 1e+308 with sigma 1: |target| / sigma" "$bin" calibrate t.yaml --out ov.yaml
metric t.yaml 1e999 1
expect2 target_inf "t.yaml:4: key 'm': target: '1e999' is not a number" "$bin" calibrate t.yaml --out ov.yaml
# accepted at entry, but the model's 3.4 MPa over sigma 1e-149 squares to inf
metric t.yaml 0 1e-149 p_fan_supply_port_Pa
timeout 60 "$bin" calibrate t.yaml --out ov.yaml >inf.out 2>inf.err
rc=$?
[ "$rc" -eq 1 ] || fail "cost_inf: exit $rc, expected 1 ($(tail -1 inf.err))"
grep -q "the cost is not finite, the fit failed" inf.err || fail "cost_inf: message $(tail -1 inf.err)"
[ -e ov.yaml ] && fail "cost_inf: an overlay was written"
grep -q converged inf.out && fail "cost_inf: claimed converged"
[ "$rc" -eq 1 ] && ok "cost_inf: $(tail -1 inf.err)"
cd "$tmp"

# ---- signals: SIGHUP (and SIGTERM twice) during a fit keep the best point
mkdir w8 && cd w8
"$bin" run --set duration_s=600 --out r600.csv >/dev/null 2>&1
cat >t.yaml <<'EOT'
parameters:
  C_engine_JK: {lo: 30000, hi: 300000, initial: 40000, log: true}
measurements:
  - {name: Te, set: {duration_s: 600}, series: r600.csv, signal: T_engine_K, stride: 10, sigma: 0.01}
EOT
for sig in HUP TERM2; do
  rm -f ov.yaml rep.json
  "$bin" calibrate t.yaml --cost-tol 0 --max-iter 200 --jobs 1 --out ov.yaml --report rep.json \
    >s.out 2>s.err &
  CP=$!
  for _ in $(seq 1 300); do grep -q "^calibrate: iteration 0 " s.err && break; sleep 0.05; done
  if [ "$sig" = HUP ]; then
    kill -HUP $CP
  else
    kill -TERM $CP
    sleep 0.05
    kill -TERM $CP
  fi
  wait $CP
  rc=$?
  [ "$rc" -eq 1 ] || fail "signal $sig: exit $rc, expected 1"
  grep -q "interrupted (not converged) after" s.out || fail "signal $sig: no interrupted status: $(head -1 s.out)"
  grep -q "^  C_engine_JK: " ov.yaml 2>/dev/null || fail "signal $sig: no best-point overlay"
  grep -q '"status": "interrupted' rep.json 2>/dev/null || fail "signal $sig: no report"
  ls | grep -q '\.tmp\.' && fail "signal $sig: a temporary file was left"
  [ "$rc" -eq 1 ] && ok "signal $sig: $(grep 'stopped' s.err | head -1); $(head -1 s.out)"
done
cd "$tmp"

# ---- warnings: a parameter on its bound; --plot without a series
mkdir w9 && cd w9 && cp "$tmp/sc.yaml" "$tmp/inc.yaml" "$tmp/r.csv" .
cat >t.yaml <<'EOT'
parameters:
  C_engine_JK: {lo: 30000, hi: 60000, log: true}
measurements:
  - {name: Te, scenario: sc.yaml, series: r.csv, signal: T_engine_K, stride: 10, sigma: 0.01}
EOT
"$bin" calibrate t.yaml --report b.json >b.out 2>b.err || fail "bound: exit $?"
grep -q "^calibrate: warning: parameter C_engine_JK ends at 6.*upper bound 60000 (within 1 % of" b.err ||
  fail "bound: no warning: $(grep -v iteration b.err | head -2)"
# the report says it too: the parameter's at_bound and the same line in warnings
"$HT_PY" - b.json b.err <<'PY' || fail "bound: the report does not carry the warning"
import json, sys
r = json.load(open(sys.argv[1]))
assert r["parameters"]["C_engine_JK"]["at_bound"] == "upper", r["parameters"]
w = [l.split("calibrate: warning: ", 1)[1].strip() for l in open(sys.argv[2]) if "warning: parameter" in l]
assert r["warnings"] == w, (r["warnings"], w)
PY
grep "warning" b.err | sed 's/^/ok: bound: /'
cat >m.yaml <<'EOT'
parameters:
  C_engine_JK: {lo: 30000, hi: 300000, log: true}
measurements:
  - {name: m, scenario: sc.yaml, metric: mean, signal: T_engine_K, target: 305, sigma: 0.1}
EOT
expect2 plot_no_series "--plot 'figs': the targets file has no series measurement" "$bin" calibrate m.yaml --plot figs
[ -e figs ] && fail "plot_no_series: the folder figs was made"
cd "$tmp"

if [ "$fails" -ne 0 ]; then
  echo "FAIL: calibrate hostile inputs: $fails failures"
  exit 1
fi
echo "PASS: calibrate hostile inputs"
