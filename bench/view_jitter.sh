#!/usr/bin/env bash
# view_jitter.sh -- does the bench console slow the real-time loop?
#
# bench --rt-priority 50 --mlock at the scenario's 100 Hz against a real-time
# virtual bench (virtual-bench --rt-priority 40 --mlock --once: it says
# whether SCHED_FIFO was granted), on loopback, in RUNS rounds of four runs
# each, interleaved so that a drift of the machine's load hits all four
# alike: without a view; with --view and nobody watching; with --view and N
# clients that read the event stream without drawing it (curl -N: the view's
# streaming alone); with --view and N headless Chromium pages attached
# (bench/view_browsers.py: streaming and drawing; the browsers are started
# before the run and load the page once the view is up, so their start-up
# is not measured).  Prints each run's jitter line, `uptime` before and
# after, and per kind the median p99 and the spread (min-max) of the p99s,
# the overruns, and the differences to the run without a view of the same
# round (median and min-max).  A measurement, not a test: nothing is
# asserted.
# usage: bench/view_jitter.sh [--runs R] [--seconds S] [--browsers N] [--build DIR]
set -u
here=$(cd "$(dirname "$0")" && pwd)
src=$(dirname "$here")
runs=9 secs=30 nb=3 build=$src/build
while [ $# -gt 0 ]; do
  case $1 in
  --runs) runs=$2; shift 2 ;;
  --seconds) secs=$2; shift 2 ;;
  --browsers) nb=$2; shift 2 ;;
  --build) build=$2; shift 2 ;;
  *) echo "usage: $0 [--runs R] [--seconds S] [--browsers N] [--build DIR]" >&2; exit 2 ;;
  esac
done
BIN=$build/hydrotherm
SCN=$src/examples/thesis/test01.yaml
PY=/usr/bin/python3
[ -x "$BIN" ] || { echo "no $BIN: build first" >&2; exit 2; }
T=$(mktemp -d)
PIDS=()
trap 'for p in "${PIDS[@]}"; do kill "$p" 2>/dev/null; done; rm -rf "$T"' EXIT
free_port() { $PY -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1])'; }
# wait_for FILE PATTERN SECONDS
wait_for() {
  for _ in $(seq 1 $(($3 * 20))); do grep -q "$2" "$1" 2>/dev/null && return 0; sleep 0.05; done
  return 1
}
echo "# view_jitter: $runs rounds x 4 runs x ${secs} s at 100 Hz, $nb browsers; $(nproc) cores"
echo "# before: $(uptime)"

one() { # MODE -> prints the bench's jitter line
  local mode=$1 vp bp vpid bpid brpid=
  vp=$(free_port)
  "$BIN" virtual-bench "$SCN" --listen "127.0.0.1:$vp" --rt-priority 40 --mlock --once 2>"$T/vb.err" &
  vpid=$!
  PIDS+=("$vpid")
  wait_for "$T/vb.err" listening 10
  local view=()
  if [ "$mode" != none ]; then
    bp=$(free_port)
    view=(--view "127.0.0.1:$bp")
  fi
  if [ "$mode" = browsers ]; then
    rm -f "$T/go"
    $PY "$here/view_browsers.py" "http://127.0.0.1:$bp/" "$nb" $((secs + 30)) "$T/go" >"$T/br.out" 2>&1 &
    brpid=$!
    PIDS+=("$brpid")
    wait_for "$T/br.out" "browsers ready" 300
  fi
  "$BIN" bench "$SCN" --io "modbus-tcp://127.0.0.1:$vp" --duration "$secs" --rt-priority 50 --mlock \
    "${view[@]}" --view-linger 0 >"$T/b.out" 2>"$T/b.err" &
  bpid=$!
  PIDS+=("$bpid")
  if [ "$mode" = browsers ]; then
    wait_for "$T/b.err" "view on" 10
    touch "$T/go"
    wait_for "$T/br.out" "pages open" 130
  fi
  local cpids=()
  if [ "$mode" = clients ]; then # the stream read as fast as it comes, nothing drawn
    wait_for "$T/b.err" "view on" 10
    for _ in $(seq "$nb"); do
      curl -sN "http://127.0.0.1:$bp/events" >/dev/null 2>&1 &
      cpids+=($!)
    done
  fi
  wait "$bpid"
  for c in "${cpids[@]}"; do kill "$c" 2>/dev/null; wait "$c" 2>/dev/null; done
  [ -n "$brpid" ] && { kill "$brpid" 2>/dev/null; wait "$brpid" 2>/dev/null; }
  # the virtual bench ends by itself (--once) once the bench has gone
  for _ in $(seq 1 100); do kill -0 "$vpid" 2>/dev/null || break; sleep 0.05; done
  kill "$vpid" 2>/dev/null
  wait "$vpid" 2>/dev/null
  local line seen= vbrt
  line=$(grep "^bench:" "$T/b.out")
  vbrt=$(grep -o 'granted SCHED_FIFO priority [0-9]*\|SCHED_FIFO priority [0-9]* not permitted' "$T/vb.err" | head -1)
  [ "$mode" = browsers ] && seen=" [$(grep -o '[0-9]* pages open.* in [0-9.]* s' "$T/br.out" | sed 's/ on http[^ ]*//' || echo 'the browsers did not open')]"
  echo "$mode: ${line:-no jitter line: $(tail -1 "$T/b.err")} $(grep -o 'not permitted' "$T/b.err" | sort -u | tr '\n' ' ')[virtual bench: ${vbrt:-?}]$seen"
}
for r in $(seq "$runs"); do
  for mode in none view clients browsers; do
    l=$(one "$mode")
    echo "$r $l"
    echo "$r $l" >>"$T/lines"
  done
done
echo "# after: $(uptime)"
$PY - "$T/lines" <<'EOF'
import re, statistics, sys
p99, over = {}, {}
for line in open(sys.argv[1]):
    r, mode = line.split()[:2]
    m = re.search(r"p99 ([0-9.]+) us.*?(\d+) overruns", line)
    if m:
        p99.setdefault(mode.rstrip(":"), {})[int(r)] = float(m.group(1))
        over.setdefault(mode.rstrip(":"), {})[int(r)] = int(m.group(2))
base = p99.get("none", {})
for mode in ("none", "view", "clients", "browsers"):
    v = p99.get(mode, {})
    if not v:
        print("%-8s no runs" % mode)
        continue
    xs = sorted(v.values())
    o = over[mode]
    s = "%-8s p99 median %.0f us, min-max %.0f-%.0f us, overruns %d (max %d in a run) over %d runs" % (
        mode, statistics.median(xs), xs[0], xs[-1], sum(o.values()), max(o.values()), len(xs))
    if mode != "none":
        d = sorted(v[k] - base[k] for k in v if k in base)
        if d:
            s += "; - none of the same round: median %+.0f us, min-max %+.0f..%+.0f us" % (
                statistics.median(d), d[0], d[-1])
    print(s)
EOF
