#!/usr/bin/env bash
# Hostile input to the studies commands (sweep, tune, bode, linearize) and the
# model-based design: outputs over inputs and of unknown kinds refused before
# any work (inputs unchanged byte for byte, nothing created), a FIFO input
# refused, bad journals refused with line and field, an existing journal not
# thrown away, ranges (--at-time, --freq-Hz, --weights, grid size, period_s of
# a design), SIGTERM / SIGHUP ending linearize, bode, the LQI design and a
# sweep within seconds, and a run of 1e7 s starting at once in little memory.
# Args: $1 hydrotherm binary, $2 source dir.
set -u
bin=$1
src=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
cd "$tmp"
# HT_KEEP_GOING=1: report every failed check, not only the first (to see
# which checks an older binary fails)
nfail=0
fail() {
  echo "FAIL: $*" >&2
  [ "${HT_KEEP_GOING:-0}" = 1 ] || exit 1
  nfail=$((nfail + 1))
  return 1
}
# expect_bad WHAT PATTERN CMD...: exit 2 and PATTERN in the message
expect_bad() {
  local what=$1 pat=$2
  shift 2
  timeout 60 "$@" >out.txt 2>err.txt
  local rc=$?
  [ $rc -eq 2 ] || { fail "$what: expected exit 2, got $rc: $(head -c 300 err.txt)"; return; }
  grep -q -- "$pat" err.txt || fail "$what: no '$pat' in: $(head -c 300 err.txt)"
}
# wait_rc PID LIMIT: waits at most LIMIT s for PID; its exit status in $rc
wait_rc() {
  local pid=$1 limit=$2 t=0
  while kill -0 "$pid" 2>/dev/null && [ "$t" -lt $((limit * 10)) ]; do
    sleep 0.1
    t=$((t + 1))
  done
  if kill -0 "$pid" 2>/dev/null; then
    kill -KILL "$pid"
    wait "$pid" 2>/dev/null
    rc="still running after ${limit}s"
    return
  fi
  wait "$pid"
  rc=$?
}

cp "$src/examples/thesis/test01.yaml" sc.yaml
cp sc.yaml sc.orig
grid=(sc.yaml --vary Q_in_W=8000:12000:3 --set duration_s=20 -q --jobs 1)

# --- outputs over inputs, unknown kinds, directories: refused, nothing written
expect_bad "sweep --out the scenario" "read by this run" "$bin" sweep "${grid[@]}" --out sc.yaml
cmp -s sc.yaml sc.orig || fail "sweep changed its scenario"
[ ! -e sc.yaml.part ] || fail "sweep left a journal of a refused output"
expect_bad "bode --csv the scenario" "read by this run" "$bin" bode sc.yaml --input u_fan_V \
  --output fan_rpm --csv sc.yaml
cmp -s sc.yaml sc.orig || fail "bode changed its scenario"
expect_bad "linearize --out the scenario" "read by this run" "$bin" linearize sc.yaml --out sc.yaml
cmp -s sc.yaml sc.orig || fail "linearize changed its scenario"
cp sc.yaml t.yaml
expect_bad "tune --out its scenario" "read by this run" "$bin" tune t.yaml --max-evals 1 --out t.yaml
cmp -s t.yaml sc.orig || fail "tune changed its scenario"
expect_bad "sweep --out r.txt" "expected a name ending in .csv or .mat" "$bin" sweep "${grid[@]}" --out r.txt
expect_bad "sweep --out without extension" "expected a name ending in" "$bin" sweep "${grid[@]}" --out r
[ ! -e r.txt ] && [ ! -e r ] && [ ! -e r.txt.part ] || fail "a refused --out was created"
mkdir d.csv
start=$(date +%s)
expect_bad "sweep --out DIR" "is a directory" "$bin" sweep sc.yaml --vary Q_in_W=8000:12000:3 \
  --set duration_s=2000 -q --out d.csv
[ $(($(date +%s) - start)) -le 5 ] || fail "sweep --out DIR ran the sweep before refusing"
expect_bad "tune --out gains.txt" "expected a name ending in .yaml or .yml" "$bin" tune sc.yaml \
  --out gains.txt
expect_bad "bode --csv x.txt" "expected a name ending in .csv" "$bin" bode --input u_fan_V \
  --output fan_rpm --csv x.txt
[ ! -e gains.txt ] && [ ! -e x.txt ] || fail "a refused output was created"

# --- a FIFO input is refused, not waited on
mkfifo ff
expect_bad "tune --evaluate FIFO" "FIFO" timeout 10 "$bin" tune sc.yaml --evaluate ff

# --- ranges
expect_bad "linearize --at-time 1e300" "0 <= S <= duration_s = 2000" "$bin" linearize sc.yaml --at-time 1e300
expect_bad "linearize --at-time past duration_s" "duration_s = 2000" "$bin" linearize sc.yaml --at-time 2001
expect_bad "bode --freq-Hz 1e-300:1e300:5" "1e-06 <= A < B <= 1000" "$bin" bode --input u_fan_V \
  --output fan_rpm --freq-Hz 1e-300:1e300:5
expect_bad "bode --freq-Hz B < A" "A < B" "$bin" bode --input u_fan_V --output fan_rpm --freq-Hz 10:1:3
expect_bad "tune --weights e=1e308" "e = '1e308' is not a number from 0 to 1e6" "$bin" tune sc.yaml --weights e=1e308
expect_bad "tune --weights e=1,e=2" "e given twice" "$bin" tune sc.yaml --weights e=1,e=2
expect_bad "tune --weights ''" "'' is not e=W" "$bin" tune sc.yaml --weights ""
expect_bad "sweep grid of 1e7 points" "expected at most 1000000" "$bin" sweep sc.yaml \
  --vary Q_in_W=8000:12000:10000 --vary T_amb_K=290:300:1000 -q --out big.csv
[ ! -e big.csv.part ] || fail "a refused grid left a journal"
start=$(date +%s)
expect_bad "lqi at period_s 1e-5" "period_s = 1e-05 s: expected >= 0.001 s" "$bin" run \
  --set duration_s=5 --set controller=lqi --set period_s=1e-5 --out l.csv
[ $(($(date +%s) - start)) -le 5 ] || fail "lqi at period_s 1e-5 was not refused up front"
[ ! -e l.csv ] || fail "a refused lqi run wrote its CSV"

# --- the journal: checked row by row on --resume; kept without it
"$bin" sweep "${grid[@]}" --out full.csv || fail "sweep exit $?"
head -1 full.csv >hdr
row1=$(sed -n 2p full.csv)
mutate() { # NAME ROW-TEXT: a journal of the header and that row; --resume must refuse it
  { cat hdr; printf '%s\n' "$2"; } >m.csv.part
  cp m.csv.part m.orig
  expect_bad "journal $1" "line 2: field" "$bin" sweep "${grid[@]}" --out m.csv --resume
  cmp -s m.csv.part m.orig || fail "journal $1: the refused journal was changed"
  [ ! -e m.csv ] || fail "journal $1: an output was written"
  rm -f m.csv.part
}
mutate "4 fields" "0,8000,1.5,ok"
mutate "abc metric" "$(echo "$row1" | awk -F, -v OFS=, '{ $3 = "abc"; print }')"
mutate "status weird" "$(echo "$row1" | awk -F, -v OFS=, '{ $10 = "weird"; print }')"
mutate "unterminated quote" "$(echo "$row1" | awk -F, -v OFS=, '{ $10 = "failed"; $11 = "\"oops"; print }')"
mutate "value off the grid" "$(echo "$row1" | awk -F, -v OFS=, '{ $2 = "8500"; print }')"
mutate "point out of range" "$(echo "$row1" | awk -F, -v OFS=, '{ $1 = "7"; print }')"
grep -q "field 3 (ess_K)" <(
  { cat hdr; echo "$row1" | awk -F, -v OFS=, '{ $3 = "abc"; print }'; } >m.csv.part
  "$bin" sweep "${grid[@]}" --out m.csv --resume 2>&1
) || fail "journal abc metric: the message does not name the field"
rm -f m.csv.part
# without --resume an existing journal is refused, not thrown away
{ cat hdr; echo "$row1"; } >k.csv.part
cp k.csv.part k.orig
expect_bad "journal without --resume" "exists: --resume to continue it, or remove it" \
  "$bin" sweep "${grid[@]}" --out k.csv
cmp -s k.csv.part k.orig || fail "the journal was changed without --resume"

# --- signals end the work within seconds; exit 1 with "interrupted"
signal_case() { # NAME SIGNAL AFTER PATTERN CMD...
  local name=$1 sig=$2 after=$3 pat=$4
  shift 4
  "$@" >sig.out 2>sig.err &
  local pid=$!
  sleep "$after"
  kill "-$sig" "$pid"
  wait_rc "$pid" 10
  [ "$rc" = 1 ] || fail "$name: after SIG$sig expected exit 1 within 10 s, got '$rc': $(cat sig.err)"
  grep -q -- "$pat" sig.err || fail "$name: no '$pat' in: $(cat sig.err)"
}
signal_case "linearize --at-time" TERM 1 "interrupted by SIGTERM" "$bin" linearize sc.yaml \
  --at-time 2000 --set period_s=1e-5
signal_case "bode --at-time" TERM 1 "interrupted by SIGTERM" "$bin" bode sc.yaml --input u_fan_V \
  --output fan_rpm --at-time 2000 --set period_s=1e-5
signal_case "linearize --steady" HUP 1 "interrupted by SIGHUP" "$bin" linearize sc.yaml --steady \
  --set period_s=1e-4 --t-max 1e6
signal_case "lqi design in tune" TERM 1 "design interrupted" "$bin" tune sc.yaml --controller lqi \
  --set period_s=1e-3 --max-evals 1 --jobs 1
# the sweep's SIGHUP comes once its journal has a row (on progress, not after a fixed time: a
# sanitized build under load needed more than 1.5 s for the first point)
"$bin" sweep sc.yaml --vary Q_in_W=8000:12000:40 --set duration_s=400 -q --jobs 1 --out h.csv \
  >sig.out 2>sig.err &
pid=$!
for _ in $(seq 600); do
  [ -e h.csv.part ] && [ "$(wc -l <h.csv.part)" -ge 2 ] && break
  kill -0 "$pid" 2>/dev/null || break
  sleep 0.1
done
kill -HUP "$pid"
wait_rc "$pid" 10
[ "$rc" = 1 ] || fail "sweep: after SIGHUP expected exit 1 within 10 s, got '$rc': $(cat sig.err)"
grep -q -- "interrupted by SIGHUP" sig.err || fail "sweep: no 'interrupted by SIGHUP' in: $(cat sig.err)"
[ -e h.csv.part ] || fail "sweep: SIGHUP lost the journal"
[ "$(wc -l <h.csv.part)" -ge 2 ] || fail "sweep: SIGHUP journal has no rows"
[ ! -e h.csv ] || fail "sweep: SIGHUP wrote the output of an unfinished sweep"
ls ./*.tmp.* >/dev/null 2>&1 && fail "temporary files left: $(ls ./*.tmp.*)"

# --- a run of 1e7 s starts at once and stays small (the e_ss ring grows with
# the time simulated, not the time asked for): after 2 s its peak memory is
# within 50 MB of a run asked for 1e4 s on the same binary (an ASan build
# takes more of both; the old ring of a 1e7 s run alone took 1 GB)
peak_after_2s() { # DURATION CSV -> VmHWM in kB after 2 s, then SIGTERM
  "$bin" run --set duration_s="$1" --every 1000000000 --out "$2" >/dev/null 2>"$2.err" &
  local p=$!
  sleep 2
  awk '/VmHWM/ { print $2 }' "/proc/$p/status" 2>/dev/null || echo 0
  kill -TERM "$p"
  wait_rc "$p" 10
  echo "$rc" >"$2.rc"
}
ref=$(peak_after_2s 1e4 short.csv)
hwm=$(peak_after_2s 1e7 long.csv)
rc=$(cat long.csv.rc)
echo "peak memory after 2 s: ${hwm} kB asked 1e7 s, ${ref} kB asked 1e4 s"
[ "$rc" = 1 ] || fail "run of 1e7 s: expected exit 1 after SIGTERM, got '$rc': $(cat long.csv.err)"
[ "${hwm:-0}" -gt 0 ] && [ "${ref:-0}" -gt 0 ] && [ "$hwm" -lt $((ref + 51200)) ] ||
  fail "run of 1e7 s: peak memory ${hwm} kB against ${ref} kB for 1e4 s (expected within 50 MB)"
t_last=$(tail -1 long.csv | cut -d, -f1)
awk -v t="$t_last" 'BEGIN { exit !(t > 10) }' || fail "run of 1e7 s: reached only t = $t_last s in 2 s"
[ "$nfail" -eq 0 ] || { echo "$nfail checks failed" >&2; exit 1; }
echo "ok (peak ${hwm} kB, t = $t_last s in 2 s)"
