#!/usr/bin/env bash
# cli_bench_spin.sh -- bench --spin S: the loop sleeps to S before each
# deadline and polls the clock up to it, and stays a loop a signal can stop:
#   (a) --spin 0.003 against a virtual bench for 1 s: 100 periods, as without it;
#   (b) --spin 0.01, the whole period (it polls all the time), for 600 s:
#       SIGINT ends it within 10 s, with the interrupt reported and the safe
#       state written (the poll looks at the stop flag);
#   (c) a negative spin is refused with one line naming the option.
# No wall time is asserted beyond the bound of (b).
# usage: cli_bench_spin.sh HYDROTHERM_BINARY SOURCE_DIR
set -u
. "$(dirname "$0")/lib.sh"
ht_test_init "$1" "${2:-.}"
. "$src/tests/vbench.sh"
SCN=$src/examples/thesis/test01.yaml
PIDS=()
trap 'for p in "${PIDS[@]}"; do kill -9 "$p" 2>/dev/null; done; rm -rf "$tmp"' EXIT

serve() { # NAME -> port in $port, pid in $vb
  port=$(ht_free_port)
  "$bin" virtual-bench "$SCN" --listen "127.0.0.1:$port" --once 2>"$1.vberr" &
  vb=$!
  PIDS+=("$vb")
  ht_vbench_wait "$1.vberr" || fail "($1) the virtual bench did not start: $(cat "$1.vberr")"
}

# (a)
serve a
timeout 60 "$bin" bench "$SCN" --io "modbus-tcp://127.0.0.1:$port" --duration 1 --spin 0.003 -q >a.out 2>a.err
rc=$?
# a loaded machine may overrun into the safe state (exit 1); the count is what is tested
[ "$rc" -eq 0 ] || [ "$rc" -eq 1 ] || fail "(a) bench --spin exited $rc: $(cat a.err)"
grep -q "^bench: 100 periods" a.out || fail "(a) not 100 periods: $(cat a.out a.err)"
wait "$vb"

# (b)
serve b
"$bin" bench "$SCN" --io "modbus-tcp://127.0.0.1:$port" --duration 600 --spin 0.01 -q >b.out 2>b.err &
bp=$!
PIDS+=("$bp")
sleep 1
kill -INT "$bp"
ended=0
for _ in $(seq 1 200); do kill -0 "$bp" 2>/dev/null || { ended=1; break; }; sleep 0.05; done
[ "$ended" = 1 ] || fail "(b) bench --spin 0.01 did not end within 10 s of SIGINT"
wait "$bp"
grep -qi "interrupt" b.err || fail "(b) no interrupt reported: $(cat b.err)"
grep -qi "safe state" b.err || fail "(b) no safe state reported: $(cat b.err)"
kill "$vb" 2>/dev/null

# (c)
ht_refused "(c) --spin -1" "$bin" bench "$SCN" --io "modbus-tcp://127.0.0.1:1" --spin -1
grep -q -- "--spin" "$tmp/err.txt" || fail "(c) the refusal does not name --spin: $(cat "$tmp/err.txt")"

ht_finish cli_bench_spin
