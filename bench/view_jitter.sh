#!/usr/bin/env bash
# view_jitter.sh -- does the bench console slow the real-time loop?
#
# bench --rt-priority 50 --mlock at the scenario's 100 Hz against a real-time
# virtual bench (under chrt -f 40 when permitted), on loopback, RUNS times
# each: without a view, with --view and nobody watching, with --view and N
# headless Chromium pages attached (bench/view_browsers.py).  Prints each
# run's jitter line (p50, p99, max, overruns) and the medians of p99.  A
# measurement, not a test: nothing is asserted.
# usage: bench/view_jitter.sh [--runs R] [--seconds S] [--browsers N] [--build DIR]
set -u
here=$(cd "$(dirname "$0")" && pwd)
src=$(dirname "$here")
runs=3 secs=15 nb=3 build=$src/build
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
[ -x "$BIN" ] || { echo "no $BIN: build first" >&2; exit 2; }
T=$(mktemp -d)
PIDS=()
trap 'for p in "${PIDS[@]}"; do kill "$p" 2>/dev/null; done; rm -rf "$T"' EXIT
free_port() { python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1])'; }
chrt_vb=()
chrt -f 40 true 2>/dev/null && chrt_vb=(chrt -f 40)
echo "# view_jitter: $runs runs x ${secs} s at 100 Hz, $nb browsers; virtual bench ${chrt_vb[*]:-at normal priority}; $(nproc) cores"

one() { # MODE -> prints the bench's jitter line
  local mode=$1 vp bp vpid bpid brpid=
  vp=$(free_port)
  "${chrt_vb[@]}" "$BIN" virtual-bench "$SCN" --listen "127.0.0.1:$vp" 2>"$T/vb.err" &
  vpid=$!
  PIDS+=("$vpid")
  for _ in $(seq 100); do grep -q listening "$T/vb.err" && break; sleep 0.05; done
  local view=()
  if [ "$mode" != none ]; then
    bp=$(free_port)
    view=(--view "127.0.0.1:$bp")
  fi
  "$BIN" bench "$SCN" --io "modbus-tcp://127.0.0.1:$vp" --duration "$secs" --rt-priority 50 --mlock \
    "${view[@]}" --view-linger 0 >"$T/b.out" 2>"$T/b.err" &
  bpid=$!
  PIDS+=("$bpid")
  if [ "$mode" = browsers ]; then
    for _ in $(seq 100); do grep -q "view on" "$T/b.err" && break; sleep 0.05; done
    /usr/bin/python3 "$here/view_browsers.py" "http://127.0.0.1:$bp/" "$nb" "$secs" >"$T/br.out" 2>&1 &
    brpid=$!
  fi
  wait "$bpid"
  [ -n "$brpid" ] && { kill "$brpid" 2>/dev/null; wait "$brpid" 2>/dev/null; }
  kill "$vpid" 2>/dev/null
  wait "$vpid" 2>/dev/null
  local line seen=
  line=$(grep "^bench:" "$T/b.out")
  [ "$mode" = browsers ] && seen=" [$(grep -o '[0-9]* pages open' "$T/br.out" || echo 'the browsers did not open')]"
  echo "$mode: ${line:-no jitter line: $(tail -1 "$T/b.err")} $(grep -o 'not permitted' "$T/b.err" | sort -u | tr '\n' ' ')$seen"
}
for mode in none view browsers; do
  : >"$T/p99.$mode"
  for r in $(seq "$runs"); do
    l=$(one "$mode")
    echo "$l"
    echo "$l" | sed -n 's/.*p99 \([0-9.]*\) us.*/\1/p' >>"$T/p99.$mode"
  done
done
for mode in none view browsers; do
  echo "median p99 ($mode): $(sort -n "$T/p99.$mode" | awk '{a[NR]=$1} END {print NR ? a[int((NR+1)/2)] : "?"}') us"
done
