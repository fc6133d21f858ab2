#!/usr/bin/env bash
# cli_realtime.sh -- `bench` and `virtual-bench` ask for SCHED_FIFO, locked
# memory and a CPU through one library function: each says the same thing,
# word for word but its own name and priority, whatever this machine allows:
#   (a) as the test runs (granted as root or with an rtprio/memlock limit,
#       refused otherwise): the same grant or refusal lines from both;
#   (b) with CAP_SYS_NICE and CAP_IPC_LOCK dropped and the rtprio limit 0
#       (setpriv, prlimit; skipped when they cannot drop them): both refuse,
#       with the errno text and what would permit it, and run on;
#   (c) in lock-step neither asks (nothing waits for the clock), and says so;
#   (d) --cpu with a CPU this process may use: granted to both, the jitter
#       line names it, the loop's thread runs on it and (with two CPUs or
#       more) a view's threads on the others;
#   (e) --cpu with a CPU that is not there (1023): both refuse, naming the
#       errno text and the CPUs allowed, and run on.
# Every wait is bounded; every process started is killed at the end.
# usage: cli_realtime.sh HYDROTHERM_BINARY SOURCE_DIR
set -u
. "$(dirname "$0")/lib.sh"
ht_test_init "$1" "$2"
ht_fail_fast
SCN=$src/examples/thesis/test01.yaml
. "$(dirname "$0")/vbench.sh"

# pair NAME MODE PREFIX... : a virtual bench (--once) and a bench against it,
# both with the real-time options, under the command PREFIX (may be empty);
# leaves the lines each printed about them in $tmp/NAME.vb and $tmp/NAME.b with
# the program's name and the priority replaced by WHO and PRIO
pair() {
  local name=$1 mode=$2
  shift 2
  local port vb rc
  port=$(ht_free_port)
  "$@" "$bin" virtual-bench "$SCN" --listen "127.0.0.1:$port" $mode --once --rt-priority 40 --mlock \
    2>"$tmp/$name.vberr" &
  vb=$!
  PIDS+=("$vb")
  ht_vbench_wait "$tmp/$name.vberr" || { cat "$tmp/$name.vberr"; fail "($name) the virtual bench did not start"; }
  timeout 60 "$@" "$bin" bench "$SCN" --io "modbus-tcp://127.0.0.1:$port" $mode --duration 0.3 \
    --rt-priority 50 --mlock >"$tmp/$name.out" 2>"$tmp/$name.berr"
  rc=$?
  # at normal priority on a loaded machine a real-time run may overrun and
  # end in the safe state (1): that is the run, not the messages tested here
  [ "$rc" -eq 0 ] || { [ "$rc" -eq 1 ] && grep -q '^hydrotherm: bench: fault at' "$tmp/$name.berr"; } ||
    { cat "$tmp/$name.berr"; fail "($name) bench exited $rc"; }
  for _ in $(seq 1 600); do kill -0 "$vb" 2>/dev/null || break; sleep 0.05; done
  kill -0 "$vb" 2>/dev/null && fail "($name) the virtual bench (--once) did not end after the bench"
  wait "$vb" || fail "($name) the virtual bench exited $?"
  sed -n 's/^hydrotherm: virtual-bench: \(.*\(SCHED_FIFO\|memory\|CPU\).*\)$/WHO: \1/p' "$tmp/$name.vberr" |
    sed 's/priority 40/priority PRIO/' >"$tmp/$name.vb"
  sed -n 's/^hydrotherm: bench: \(.*\(SCHED_FIFO\|memory\|CPU\).*\)$/WHO: \1/p' "$tmp/$name.berr" |
    sed 's/priority 50/priority PRIO/' >"$tmp/$name.b"
  echo "($name) bench:"
  cat "$tmp/$name.berr"
  echo "($name) virtual-bench:"
  cat "$tmp/$name.vberr"
  [ -s "$tmp/$name.b" ] || fail "($name) bench said nothing about SCHED_FIFO, memory or a CPU"
  diff "$tmp/$name.b" "$tmp/$name.vb" || fail "($name) bench and virtual-bench say different things"
}

# (a) as this machine allows
pair a ""
if grep -q 'granted SCHED_FIFO' "$tmp/a.b"; then
  grep -q ', SCHED_FIFO' "$tmp/a.out" || fail "(a) granted, but the jitter line does not say SCHED_FIFO"
else
  grep -q 'SCHED_FIFO priority PRIO not permitted (.*; needs CAP_SYS_NICE or an rtprio limit): running at normal priority' \
    "$tmp/a.b" || fail "(a) neither granted nor refused in so many words"
fi

# (b) refused: the capabilities dropped, the rtprio limit 0
drop=(setpriv --inh-caps=-sys_nice,-ipc_lock --bounding-set=-sys_nice,-ipc_lock -- prlimit --rtprio=0:0 --)
if command -v setpriv >/dev/null && command -v prlimit >/dev/null && "${drop[@]}" true 2>/dev/null &&
  ! "${drop[@]}" chrt -f 1 true 2>/dev/null; then
  pair b "" "${drop[@]}"
  grep -qx 'WHO: SCHED_FIFO priority PRIO not permitted (Operation not permitted; needs CAP_SYS_NICE or an rtprio limit): running at normal priority' \
    "$tmp/b.b" || fail "(b) no refusal of SCHED_FIFO"
  grep -q 'SCHED_FIFO' "$tmp/b.out" && fail "(b) refused, but the jitter line says SCHED_FIFO"
else
  echo "(b) skipped: cannot drop CAP_SYS_NICE here (setpriv, prlimit)"
fi

# (c) lock-step: not asked for, said so
pair c --lockstep
grep -qx 'WHO: lock-step: SCHED_FIFO not asked for (nothing waits for the clock): running at normal priority' "$tmp/c.b" ||
  fail "(c) lock-step did not say that it does not ask for SCHED_FIFO"
# (d) a CPU this process may use: the first of its list (0-3, 1,3 -> 0, 1)
allowed=$(sed -n 's/^Cpus_allowed_list:[[:space:]]*//p' /proc/self/status)
cpu=${allowed%%[-,]*}
pair d "--cpu $cpu"
grep -q "^WHO: granted .*CPU $cpu\$" "$tmp/d.b" || fail "(d) CPU $cpu (of $allowed) not granted"
grep -q ", CPU $cpu\$" "$tmp/d.out" || fail "(d) granted, but the jitter line does not say CPU $cpu"
# the loop's thread on it, a view's threads (started before) on the others
vport=$(ht_free_port)
port=$(ht_free_port)
"$bin" virtual-bench "$SCN" --listen "127.0.0.1:$port" --once 2>"$tmp/dv.vberr" &
PIDS+=($!)
ht_vbench_wait "$tmp/dv.vberr" || fail "(d) the virtual bench did not start"
"$bin" bench "$SCN" --io "modbus-tcp://127.0.0.1:$port" --duration 4 --cpu "$cpu" --view "127.0.0.1:$vport" \
  >"$tmp/dv.out" 2>"$tmp/dv.berr" &
bp=$!
PIDS+=("$bp")
for _ in $(seq 1 200); do grep -q "granted CPU $cpu" "$tmp/dv.berr" && break; sleep 0.05; done
grep -q "granted CPU $cpu" "$tmp/dv.berr" || { cat "$tmp/dv.berr"; fail "(d) bench --view --cpu $cpu: not granted"; }
loop_cpus=$(sed -n 's/^Cpus_allowed_list:[[:space:]]*//p' "/proc/$bp/status")
[ "$loop_cpus" = "$cpu" ] || fail "(d) the loop's thread may run on CPUs $loop_cpus, not $cpu alone"
if [ "$allowed" != "$cpu" ]; then
  n=0
  for t in /proc/$bp/task/*; do
    [ "${t##*/}" = "$bp" ] && continue
    c=$(sed -n 's/^Cpus_allowed_list:[[:space:]]*//p' "$t/status")
    n=$((n + 1))
    case ",$c," in
    *",$cpu,"* | *",$cpu-"* | *"-$cpu,"*) fail "(d) the view's thread $(cat "$t/comm") may run on the loop's CPU ($c)" ;;
    esac
  done
  [ "$n" -ge 2 ] || fail "(d) bench --view has $n threads besides the loop (expected the view's collector and server)"
fi
wait "$bp" || { cat "$tmp/dv.berr"; fail "(d) bench --view --cpu $cpu exited $?"; }

# (e) a CPU that is not there: refused alike, the run goes on
pair e "--cpu 1023"
grep -qx "WHO: CPU 1023 not permitted (Invalid argument; this process may run on CPUs $allowed): running on any of them" \
  "$tmp/e.b" || fail "(e) no refusal of CPU 1023"
grep -q ', CPU' "$tmp/e.out" && fail "(e) refused, but the jitter line names a CPU"
echo "PASS"
