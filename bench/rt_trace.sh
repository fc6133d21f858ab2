#!/usr/bin/env bash
# rt_trace.sh -- why is a period of the real-time loop late?  One traced run.
#
# The run of bench/view_jitter.sh's kind KIND (none, view: --view with nobody
# watching, clients: --view with N `curl -N` readers of the event stream;
# with --pin CPU the loop and the virtual bench on CPU, --cpu) for S seconds,
# recorded with perf (linux-perf): the scheduler's switches and wake-ups on
# every CPU, and the system calls, page faults and mmap-lock acquisitions
# of the bench's and the virtual bench's threads, from their first period.  Then bench/rt_trace.py
# says for every late wake-up (> LATE us) and every overrun what happened:
# when the timer fired, what held the CPU, how long the exchange with the
# virtual bench took and what held the virtual bench's CPU meanwhile, what
# the view's threads did; and per thread the page faults and memory system
# calls (mmap, mprotect, munmap, brk, madvise) of the run.  With --profile
# also a CPU profile of the bench's threads (perf's cpu-clock, one sample per
# 50 us of a thread's CPU time, with call chains): for every late or overrun
# period what the loop's thread ran, and the longest stretch of CPU time one
# sample stood for (a clock that jumped: the CPU was not running this
# machine's code, or had its interrupts off, that long); and every CPU's
# cpu-clock at one sample per 200 us without call chains: where a CPU was when
# a late timer's interrupt came at last (in user space, where interrupts are
# always on: the host had not run that virtual CPU).  Needs root (or
# perf_event_paranoid -1) and tracefs (mounted here when it is not).  A
# measurement, not a test.
# usage: bench/rt_trace.sh [--kind KIND] [--seconds S] [--late US] [--pin CPU] [--clients N] [--profile] [--build DIR] [--keep DIR]
set -u
here=$(cd "$(dirname "$0")" && pwd)
src=$(dirname "$here")
kind=view secs=20 late=1000 pin= nc=3 prof= build=$src/build keep=
usage="usage: $0 [--kind none|view|clients] [--seconds S] [--late US] [--pin CPU] [--clients N] [--profile] [--build DIR] [--keep DIR]"
while [ $# -gt 0 ]; do
  case $1 in
  --kind) kind=$2; shift 2 ;;
  --seconds) secs=$2; shift 2 ;;
  --late) late=$2; shift 2 ;;
  --pin) pin=$2; shift 2 ;;
  --clients) nc=$2; shift 2 ;;
  --profile) prof=1; shift ;;
  --build) build=$2; shift 2 ;;
  --keep) keep=$2; shift 2 ;;
  *) echo "$usage" >&2; exit 2 ;;
  esac
done
case $kind in none | view | clients) ;; *) echo "$usage" >&2; exit 2 ;; esac
BIN=$build/hydrotherm
SCN=$src/examples/thesis/test01.yaml
PY=/usr/bin/python3
[ -x "$BIN" ] || { echo "no $BIN: build first" >&2; exit 2; }
command -v perf >/dev/null || { echo "no perf (Debian: linux-perf)" >&2; exit 2; }
[ -d /sys/kernel/tracing/events ] || mount -t tracefs nodev /sys/kernel/tracing 2>/dev/null ||
  { echo "no tracefs at /sys/kernel/tracing (and it cannot be mounted here)" >&2; exit 2; }
T=${keep:-$(mktemp -d)}
mkdir -p "$T"
PIDS=()
trap 'for p in "${PIDS[@]}"; do kill "$p" 2>/dev/null; done; [ -n "$keep" ] || rm -rf "$T"' EXIT
free_port() { $PY -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1])'; }
cpu=()
[ -n "$pin" ] && cpu=(--cpu "$pin")
echo "# rt_trace: $kind, ${secs} s at 100 Hz${pin:+, loop and virtual bench on CPU $pin}; $(nproc) cores"
echo "# before: $(uptime)"
vp=$(free_port)
view=()
[ "$kind" != none ] && { bp=$(free_port); view=(--view "127.0.0.1:$bp"); }
# both programs are started 1 s late (sleep; exec keeps the process id), so
# that the recording, which follows their process ids, sees their first periods
bash -c 'sleep 1; exec "$@"' _ "$BIN" virtual-bench "$SCN" --listen "127.0.0.1:$vp" --rt-priority 40 --mlock \
  "${cpu[@]}" --once 2>"$T/vb.err" &
vpid=$!
PIDS+=("$vpid")
bash -c 'sleep 1.5; exec "$@"' _ "$BIN" bench "$SCN" --io "modbus-tcp://127.0.0.1:$vp" --duration "$secs" \
  --rt-priority 50 --mlock "${cpu[@]}" "${view[@]}" >"$T/b.out" 2>"$T/b.err" &
bpid=$!
PIDS+=("$bpid")
perf record -q -a -k CLOCK_MONOTONIC -o "$T/sched.data" -e sched:sched_switch -e sched:sched_waking \
  -- sleep $((secs + 4)) >/dev/null 2>"$T/perf1.err" &
p1=$!
perf record -q -k CLOCK_MONOTONIC -o "$T/threads.data" -p "$bpid,$vpid" -e raw_syscalls:sys_enter \
  -e raw_syscalls:sys_exit -e exceptions:page_fault_user -e mmap_lock:mmap_lock_start_locking \
  >/dev/null 2>"$T/perf2.err" &
p2=$!
p3=
if [ -n "$prof" ]; then
  perf record -q -k CLOCK_MONOTONIC -o "$T/prof.data" -p "$bpid" -e cpu-clock -c 50000 -g \
    >/dev/null 2>"$T/perf3.err" &
  p3=$!
  perf record -q -a -k CLOCK_MONOTONIC -o "$T/all.data" -e cpu-clock -c 200000 -- sleep $((secs + 4)) \
    >/dev/null 2>"$T/perf4.err" &
  p3="$p3 $!"
fi
for _ in $(seq 200); do grep -q granted "$T/b.err" && break; sleep 0.05; done
if [ "$kind" = clients ]; then
  for _ in $(seq "$nc"); do
    curl -sN "http://127.0.0.1:$bp/events" >/dev/null 2>&1 &
    PIDS+=($!)
  done
fi
sleep 1
# the threads' names: the loop is the bench's first
: >"$T/threads"
for p in "$bpid" "$vpid"; do
  for t in /proc/$p/task/*; do
    echo "${t##*/} $([ "$p" = "$vpid" ] && echo vbench || echo bench) $(cat "$t/comm")" >>"$T/threads"
  done
done
wait "$bpid"
kill "$vpid" 2>/dev/null
wait "$vpid" 2>/dev/null
kill -INT "$p2" "$p1" $p3 2>/dev/null
wait "$p2" "$p1" $p3 2>/dev/null
echo "# after: $(uptime)"
echo "# $(grep '^bench:' "$T/b.out")"
# one time-ordered text of both recordings (rt_trace.py sorts it)
{
  perf script -i "$T/sched.data" -F comm,tid,cpu,time,event,trace 2>/dev/null
  perf script -i "$T/threads.data" -F comm,tid,cpu,time,event,trace 2>/dev/null
} >"$T/trace.txt"
# the profile: a sample a block (its header line, then its call chain, leaf first)
if [ -n "$prof" ]; then
  perf script -i "$T/prof.data" -F tid,time,period,ip,sym,dso 2>/dev/null >"$T/prof.txt"
  perf script -i "$T/all.data" -F comm,tid,cpu,time,ip,sym,dso 2>/dev/null >"$T/all.txt"
fi
$PY "$here/rt_trace.py" "$T/threads" "$T/trace.txt" "$late" ${prof:+"$T/prof.txt" "$T/all.txt"}
