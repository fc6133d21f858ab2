#!/usr/bin/env bash
# cli_bench_modbus.sh -- `hydrotherm bench` against `hydrotherm virtual-bench`
# over Modbus/TCP on loopback (a real libmodbus server and client).
#   (a) Test 1 shortened to 60 s in lock-step: the logged temperatures match
#       `hydrotherm run` of the same scenario within one count of the map
#       (0.01 K); the virtual bench (--once) ends by itself, status 0, once
#       the bench has gone;
#   (b) the virtual bench killed mid-run: the controller reports the lost
#       bench in one line, exits 1, the log is intact and ends in safe state;
#   (c) the controller killed mid-run: the virtual bench's watchdog trips, and
#       with --once it ends by itself;
#   (d) an open engine thermocouple injected on the bench side: safe state in
#       the same period;
#   (e) SIGTERM stops the controller cleanly with the safe state written;
#   (f) a map that would write outside a range is refused at start;
#   (g) the virtual bench frozen (SIGSTOP: connected but silent): the read
#       times out, the safe state is logged, and after --give-up the run ends
#       as a lost bench; rows without a reading log nan, not zeros;
#   (h) virtual-bench --until S and bench --duration S in lock-step: the plant
#       stops at S and the bench's last safe-state write is still answered
#       (written and confirmed), then the virtual bench ends by itself;
#       nobody in control at S: it ends at once, and a real-time plant that
#       wakes late catches up to S, never past it.
# Every wait is on progress (rows in a log, a line on stderr, a process's end)
# with a generous bound in wall seconds, never a fixed sleep, and the read
# timeouts of the real-time parts are long where the check does not depend on
# them: a loaded machine (load 20 on 2 cores) delays an answer, it does not
# change what is checked.  Every process started is killed at the end.
# usage: cli_bench_modbus.sh HYDROTHERM_BINARY SOURCE_DIR
set -u
. "$(dirname "$0")/lib.sh"
ht_test_init "$1" "$2"
ht_fail_fast
. "$(dirname "$0")/vbench.sh"

"$bin" bench --help >/dev/null 2>&1 || fail "this hydrotherm has no 'bench' command"

# start_bench NAME ARGS... : starts a virtual bench, sets PORT and VB_PID
start_bench() {
  local name=$1
  shift
  PORT=$(ht_free_port)
  "$bin" virtual-bench "$src/examples/thesis/test01.yaml" --listen "127.0.0.1:$PORT" "$@" 2>"$tmp/$name.err" &
  VB_PID=$!
  PIDS+=("$VB_PID")
  ht_vbench_wait "$tmp/$name.err" && return 0
  cat "$tmp/$name.err"
  fail "$name: the virtual bench did not start listening within 5 s"
}

# wait_rows FILE N SECONDS : waits until FILE has N data rows (at most SECONDS of wall time)
wait_rows() {
  local n=0 end=$((SECONDS + $3))
  while [ "$SECONDS" -le "$end" ]; do
    n=$(grep -c '^[0-9]' "$1" 2>/dev/null || true)
    [ "${n:-0}" -ge "$2" ] && return 0
    sleep 0.05
  done
  fail "$1 has ${n:-0} rows, expected $2 within $3 s"
}

# wait_line FILE REGEX SECONDS : waits until a line of FILE matches REGEX; 1 if none did
wait_line() {
  local end=$((SECONDS + $3))
  while [ "$SECONDS" -le "$end" ]; do
    grep -q "$2" "$1" 2>/dev/null && return 0
    sleep 0.05
  done
  return 1
}

# wait_pid PID SECONDS : waits for a child to end (at most SECONDS of wall time), sets RC
wait_pid() {
  local end=$(($2 + SECONDS))
  while [ "$SECONDS" -le "$end" ]; do
    kill -0 "$1" 2>/dev/null || break
    sleep 0.05
  done
  if kill -0 "$1" 2>/dev/null; then
    kill -9 "$1"
    fail "process $1 did not end within $2 s"
  fi
  wait "$1"
  RC=$?
}

# logcols FILE AWK_BODY: runs AWK_BODY on the last data row of a bench log,
# with c[NAME] the column of NAME (the log's header line)
logcols() {
  awk -F, '/^t_s,/ { for (i = 1; i <= NF; ++i) c[$i] = i; next } /^[0-9]/ { last = $0 }
           END { $0 = last; '"$2"' }' "$1"
}

# every data row of a log has the header's number of fields
check_parseable() {
  awk -F, '/^#/ {next} !h {h = NF; next} NF != h {bad++} END {exit bad > 0 || h != 24}' "$1" ||
    fail "$1 is not a parseable log"
}

# vbench_ended NAME : the virtual bench VB_PID ends by itself (within 60 s),
# status 0, because its controller has gone
vbench_ended() {
  wait_pid "$VB_PID" 60
  [ "$RC" -eq 0 ] || { cat "$tmp/$1.err"; fail "($1) the virtual bench exited $RC"; }
  grep -q 'virtual-bench: stopped at .* (the controller has gone)$' "$tmp/$1.err" ||
    { cat "$tmp/$1.err"; fail "($1) the virtual bench does not say that its controller has gone"; }
}

# ---- (a) lock-step Test 1, 60 s, against the in-process simulation
start_bench a --lockstep --once
timeout 120 "$bin" bench "$src/examples/thesis/test01.yaml" --io "modbus-tcp://127.0.0.1:$PORT" \
  --lockstep --set duration_s=60 --out "$tmp/a.csv" >"$tmp/a.out" 2>"$tmp/a.cerr" || {
  cat "$tmp/a.cerr"
  fail "(a) bench exited $?"
}
vbench_ended a
timeout 120 "$bin" run "$src/examples/thesis/test01.yaml" --set duration_s=60 --out "$tmp/ref.csv" >/dev/null 2>&1 ||
  fail "(a) run failed"
grep -q '^# hydrotherm .* bench log' "$tmp/a.csv" || fail "(a) no version header"
grep -q '^# scenario: test01' "$tmp/a.csv" || fail "(a) no scenario header"
grep -q "^# sets: .*duration_s=60" "$tmp/a.csv" || fail "(a) no --set list in the header"
grep -q "^# parameter set: .*duration_s=60" "$tmp/a.csv" || fail "(a) no parameter-set header"
check_parseable "$tmp/a.csv"
rows=$(grep -c '^[0-9]' "$tmp/a.csv")
[ "$rows" -eq 6000 ] || fail "(a) $rows rows, expected 6000"
cmp=$(awk -F, 'NR == FNR { if (FNR > 1) { e[sprintf("%.2f", $1)] = $2; r[sprintf("%.2f", $1)] = $3 } next }
  /^#/ || /^t_s/ { next }
  { k = sprintf("%.2f", $1); if (!(k in e)) { miss++; next }
    d = $2 - e[k]; if (d < 0) d = -d; if (d > de) de = d
    d = $3 - r[k]; if (d < 0) d = -d; if (d > dr) dr = d; n++ }
  END { printf "%d %d %.6f %.6f\n", n, miss, de, dr }' "$tmp/ref.csv" "$tmp/a.csv")
echo "(a) rows compared, missing, max |dT_engine| K, max |dT_radiator| K: $cmp"
read -r n miss de dr <<<"$cmp"
[ "$n" -eq 6000 ] && [ "$miss" -eq 0 ] || fail "(a) times do not line up with the run's"
awk -v a="$de" -v b="$dr" 'BEGIN { exit !(a <= 0.01 && b <= 0.01) }' ||
  fail "(a) temperatures differ by more than one count (0.01 K): $de, $dr"

# ---- (b) the virtual bench killed mid-run (real time).  A killed bench closes
# the connection: the controller sees the lost link at once, whatever its read
# timeout (5 s here, so that a starved virtual bench is not taken for a lost one)
start_bench b --realtime
"$bin" bench "$src/examples/thesis/test01.yaml" --io "modbus-tcp://127.0.0.1:$PORT" --duration 120 \
  --give-up 0.5 --timeout 5 --out "$tmp/b.csv" >"$tmp/b.out" 2>"$tmp/b.cerr" &
CB=$!
PIDS+=("$CB")
wait_rows "$tmp/b.csv" 50 60
kill -USR1 "$CB"
wait_line "$tmp/b.cerr" 'jitter p50' 60 || fail "(b) SIGUSR1 gave no jitter report within 60 s"
kill -9 "$VB_PID"
wait_pid "$CB" 60
[ "$RC" -eq 1 ] || fail "(b) bench exited $RC, expected 1"
cat "$tmp/b.cerr"
[ "$(grep -c '^hydrotherm:' "$tmp/b.cerr")" -eq 1 ] || fail "(b) expected exactly one error line"
grep -q '^hydrotherm: bench: lost the bench at t = ' "$tmp/b.cerr" || fail "(b) no 'lost the bench' line"
grep -q 'jitter p50' "$tmp/b.cerr" || fail "(b) SIGUSR1 gave no jitter report"
grep -q 'jitter p50 .* p99 .* max .* overruns' "$tmp/b.out" || fail "(b) no jitter report at the end"
echo "(b) $(cat "$tmp/b.out")"
check_parseable "$tmp/b.csv"
grep -q '^# fault at t_s=.*lost the link' "$tmp/b.csv" || fail "(b) the fault is not in the log"
grep -q '^# end: lost the bench' "$tmp/b.csv" || fail "(b) the log does not record the end"
last=$(grep '^[0-9]' "$tmp/b.csv" | tail -1)
logcols "$tmp/b.csv" '{ exit !($c["safe_state"] == 1 && $c["u_fan_V"] == 10 && $c["u_pump_V"] == 10 && $c["Q_in_W"] == 0) }' ||
  fail "(b) the last row is not in the safe state: $last"

# ---- (c) the controller killed mid-run: the bench watchdog trips
start_bench c --lockstep --watchdog 20 --once
"$bin" bench "$src/examples/thesis/test01.yaml" --io "modbus-tcp://127.0.0.1:$PORT" --lockstep \
  --duration 2000 --out "$tmp/c.csv" >/dev/null 2>&1 &
CC=$!
PIDS+=("$CC")
wait_rows "$tmp/c.csv" 200 60
kill -9 "$CC"
wait_line "$tmp/c.err" 'watchdog tripped' 60
grep 'watchdog' "$tmp/c.err"
grep -q 'virtual-bench: t = .* watchdog tripped' "$tmp/c.err" || fail "(c) the watchdog did not trip within 60 s"
vbench_ended c

# ---- (d) an open thermocouple injected on the bench side
start_bench d --lockstep --open-thermocouple-at 5
timeout 60 "$bin" bench "$src/examples/thesis/test01.yaml" --io "modbus-tcp://127.0.0.1:$PORT" --lockstep \
  --duration 10 --out "$tmp/d.csv" >/dev/null 2>"$tmp/d.cerr"
RC=$?
kill "$VB_PID"
cat "$tmp/d.cerr"
[ "$RC" -eq 1 ] || fail "(d) bench exited $RC, expected 1"
grep -q 'fault at t = 5.000 s: sensor T_engine_K out of range' "$tmp/d.cerr" || fail "(d) no fault line at t = 5 s"
check_parseable "$tmp/d.csv"
awk -F, '/^t_s,/ { for (i = 1; i <= NF; ++i) c[$i] = i; next }
         /^[0-9]/ { if ($1 < 4.9999 && $c["safe_state"] != 0) bad = "safe before the fault at " $1
                    if ($1 > 4.9999 && ($c["safe_state"] != 1 || $c["u_fan_V"] != 10 || $c["u_pump_V"] != 10 ||
                                        $c["Q_in_W"] != 0)) bad = "not safe at " $1 }
         END { if (bad) { print bad; exit 1 } }' "$tmp/d.csv" || fail "(d) safe state not within one period"

# ---- (e) SIGTERM stops the controller cleanly
start_bench e --realtime
"$bin" bench "$src/examples/thesis/test01.yaml" --io "modbus-tcp://127.0.0.1:$PORT" --duration 30 \
  --out "$tmp/e.csv" >/dev/null 2>"$tmp/e.cerr" &
CE=$!
PIDS+=("$CE")
wait_rows "$tmp/e.csv" 20 60
kill -TERM "$CE"
wait_pid "$CE" 60
kill "$VB_PID"
[ "$RC" -eq 1 ] || fail "(e) bench exited $RC after SIGTERM, expected 1"
grep -q 'interrupted' "$tmp/e.cerr" || fail "(e) no interrupted line"
grep -q '^# end: stopped .* safe state written and confirmed (read back)$' "$tmp/e.csv" || fail "(e) the log does not record the safe stop"
check_parseable "$tmp/e.csv"

# ---- (f) a map that would write outside a range is refused at start
printf 'u_fan_V holding 0 u16 0.0001 0 0 10\n' >"$tmp/bad.map"
"$bin" bench "$src/examples/thesis/test01.yaml" --io modbus-tcp://127.0.0.1:1 --map "$tmp/bad.map" 2>"$tmp/f.cerr"
RC=$?
cat "$tmp/f.cerr"
[ "$RC" -eq 2 ] || fail "(f) bad map: exit $RC, expected 2"
grep -q 'outside the register type' "$tmp/f.cerr" || fail "(f) the message does not say why"
printf 'u_pump_V holding 1 u16 0.001 0 0 12\n' >"$tmp/bad2.map"
"$bin" virtual-bench "$src/examples/thesis/test01.yaml" --map "$tmp/bad2.map" 2>"$tmp/f2.cerr"
[ $? -eq 2 ] && grep -q "outside the command's range" "$tmp/f2.cerr" || fail "(f) virtual bench accepted a bad map"
"$bin" virtual-bench "$src/examples/thesis/test01.yaml" --map "$src/examples/bench/io-module.map" \
  --listen 127.0.0.1:1 --until 0.001 2>/dev/null
[ $? -ne 2 ] || fail "(f) the example map was refused"
# ---- (g) the virtual bench frozen: connected but silent (real time: the read
# of the sensors times out, a row without a reading is logged).  A 1 s read
# timeout: a frozen bench makes a read time out, a starved one on a loaded
# machine does not (it answers within a few periods)
start_bench g --realtime
"$bin" bench "$src/examples/thesis/test01.yaml" --io "modbus-tcp://127.0.0.1:$PORT" --duration 120 \
  --give-up 1 --timeout 1 --out "$tmp/g.csv" >/dev/null 2>"$tmp/g.cerr" &
CG=$!
PIDS+=("$CG")
wait_rows "$tmp/g.csv" 30 60
kill -STOP "$VB_PID"
wait_pid "$CG" 60
kill -9 "$VB_PID"
cat "$tmp/g.cerr"
[ "$RC" -eq 1 ] || fail "(g) bench exited $RC, expected 1"
grep -q '^hydrotherm: bench: lost the bench at t = .*timed out' "$tmp/g.cerr" || fail "(g) no 'lost the bench ... timed out' line"
grep -q '^# fault at t_s=.*timed out.*safe state' "$tmp/g.csv" || fail "(g) the timeout is not in the log"
check_parseable "$tmp/g.csv"
last=$(grep '^[0-9]' "$tmp/g.csv" | tail -1)
# the stop lands between two exchanges of a period or inside one: when the
# sensors' read was answered and the commands' write timed out, that period's
# row has its reading (and the run ends within --give-up of it); otherwise the
# rows after the stop have none
if grep -q '^hydrotherm: bench: lost the bench at t = [0-9.]* s: writing the commands timed out' "$tmp/g.cerr"; then
  logcols "$tmp/g.csv" '{ exit !($c["T_engine_K"] != "nan" && $c["safe_state"] == 1 && $c["u_fan_V"] == 10 &&
                              $c["u_pump_V"] == 10 && $c["Q_in_W"] == 0) }' ||
    fail "(g) stopped before the write: the last row should be safe with its reading: $last"
else
  logcols "$tmp/g.csv" '{ exit !($c["T_engine_K"] == "nan" && $c["safe_state"] == 1 && $c["u_fan_V"] == 10 &&
                              $c["u_pump_V"] == 10 && $c["Q_in_W"] == 0) }' ||
    fail "(g) the last row should be safe with no reading (nan): $last"
fi

# ---- (h) --until: the plant stops, the last write is answered, then it ends
start_bench h --lockstep --until 5
timeout 60 "$bin" bench "$src/examples/thesis/test01.yaml" --io "modbus-tcp://127.0.0.1:$PORT" --lockstep \
  --duration 5 --out "$tmp/h.csv" >/dev/null 2>"$tmp/h.cerr" || { cat "$tmp/h.cerr"; fail "(h) bench exited $?"; }
grep -q '^# end: done after 500 periods; safe state written and confirmed (read back)$' "$tmp/h.csv" ||
  fail "(h) the bench's last write was not answered: $(grep '^# end' "$tmp/h.csv")"
grep -q 't = 5.000 s: t_end reached: the plant stops' "$tmp/h.err" || fail "(h) the plant did not stop at 5 s"
vbench_ended h
start_bench h2 --realtime --until 0.05
wait_pid "$VB_PID" 30
[ "$RC" -eq 0 ] && grep -q 'stopped at t = 0.050 s .*(t_end reached, nobody in control)$' "$tmp/h2.err" ||
  { cat "$tmp/h2.err"; fail "(h) nobody in control at --until: exit $RC"; }
# a real-time plant late by more than a period catches up, but never past --until: frozen for
# 1 s right after it listens, at 0.1 s a period it would catch up 5 periods (to 0.5 s)
start_bench h3 --realtime --until 0.3 --set period_s=0.1
kill -STOP "$VB_PID"
sleep 1
kill -CONT "$VB_PID"
wait_pid "$VB_PID" 30
[ "$RC" -eq 0 ] && grep -q 'stopped at t = 0.300 s after 3 periods (t_end reached, nobody in control)$' "$tmp/h3.err" ||
  { cat "$tmp/h3.err"; fail "(h) a late plant caught up past --until: exit $RC"; }
echo "PASS"
