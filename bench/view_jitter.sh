#!/usr/bin/env bash
# view_jitter.sh -- does the bench console slow the real-time loop?
#
# bench --rt-priority 50 --mlock at the scenario's 100 Hz against a real-time
# virtual bench (virtual-bench --rt-priority 40 --mlock --once: it says
# whether SCHED_FIFO was granted), on loopback, in RUNS rounds of interleaved
# runs, so that a drift of the machine's load hits every kind alike:
#   none      without a view;
#   view      with --view and nobody watching;
#   clients   with --view and N clients that read the event stream without
#             drawing it (curl -N: the view's streaming alone);
#   browsers  with --view and N headless Chromium pages attached
#             (bench/view_browsers.py: streaming and drawing; the browsers are
#             started before the run and load the page once the view is up,
#             so their start-up is not measured);
#   static    without a view, N headless Chromium pages of the console opened
#             from a file, their event stream made up in the page
#             (bench/view_fake_events.js: the same samples at the same rate,
#             no server, no socket): the browsers' own cost, drawing included;
#   burn      without a view, N busy loops at normal priority: CPU load alone;
# (by default none, view, clients, static and browsers), and with --pin CPU
# two more, where a real bench would put things (and without clients, to stay
# within 15 minutes for --runs 4 --seconds 20 on a quiet machine):
#   none-pinned, browsers-pinned: the loop and the virtual bench on CPU
#             (--cpu: the view's threads move to the other CPUs), the
#             browsers on the other CPUs (taskset).
# --kinds "K1 K2 ..." runs those kinds instead (any kind above also as
# KIND-pinned, with --pin).
# Prints each run's jitter line with the bench's CPU time (user + system, its
# loop's and its view's threads: /usr/bin/time) and, with browsers, the pages'
# CPU time (view_browsers.py), `uptime` before and after, and per kind the
# median p99 and the spread (min-max) of the p99s, the overruns, the median
# CPU times (counts that do not depend on the machine's load), and the
# differences to the run without a view of the same round (median and
# min-max; a pinned kind against none-pinned), then the same as a markdown
# table to paste.  A measurement, not a test: nothing is asserted.
# --spin S passes bench --spin S to every run (the loop polls the clock the
# last S seconds before each deadline instead of being woken from a halt).
# usage: bench/view_jitter.sh [--runs R] [--seconds S] [--browsers N] [--pin CPU] [--kinds LIST] [--spin S] [--build DIR]
set -u
here=$(cd "$(dirname "$0")" && pwd)
src=$(dirname "$here")
runs=9 secs=30 nb=3 pin= kinds= spin=0 build=$src/build
usage="usage: $0 [--runs R] [--seconds S] [--browsers N] [--pin CPU] [--kinds LIST] [--spin S] [--build DIR]"
while [ $# -gt 0 ]; do
  case $1 in
  --runs) runs=$2; shift 2 ;;
  --seconds) secs=$2; shift 2 ;;
  --browsers) nb=$2; shift 2 ;;
  --pin) pin=$2; shift 2 ;;
  --kinds) kinds=$2; shift 2 ;;
  --spin) spin=$2; shift 2 ;;
  --build) build=$2; shift 2 ;;
  *) echo "$usage" >&2; exit 2 ;;
  esac
done
BIN=$build/hydrotherm
SCN=$src/examples/thesis/test01.yaml
PY=/usr/bin/python3
[ -x "$BIN" ] || { echo "no $BIN: build first" >&2; exit 2; }
[ -x /usr/bin/time ] || { echo "no /usr/bin/time (Debian: time)" >&2; exit 2; }
others=
[ -n "$kinds" ] || kinds=${pin:+"none view static browsers none-pinned browsers-pinned"}
[ -n "$kinds" ] || kinds="none view clients static browsers"
for k in $kinds; do
  case $k in
  none | view | clients | browsers | static | burn) ;;
  none-pinned | view-pinned | clients-pinned | browsers-pinned | static-pinned | burn-pinned)
    [ -n "$pin" ] || { echo "$k needs --pin CPU" >&2; exit 2; } ;;
  *) echo "unknown kind '$k' (none, view, clients, browsers, static, burn, and with --pin the same with -pinned)" >&2; exit 2 ;;
  esac
done
if [ -n "$pin" ]; then
  # the CPUs this shell may use, less the loop's: where the browsers go
  others=$($PY -c 'import os, sys; c = sorted(os.sched_getaffinity(0) - {int(sys.argv[1])}); print(",".join(map(str, c)))' "$pin")
  $PY -c 'import os, sys; sys.exit(int(sys.argv[1]) not in os.sched_getaffinity(0))' "$pin" && [ -n "$others" ] ||
    { echo "--pin $pin: needs a CPU this shell may use and at least one other ($(nproc) here)" >&2; exit 2; }
fi
T=$(mktemp -d)
PIDS=()
trap 'for p in "${PIDS[@]}"; do kill "$p" 2>/dev/null; done; rm -rf "$T"' EXIT
# the page of kind static: the console's own page, the made-up stream first
$PY - "$src/plugin/view/page.html" "$here/view_fake_events.js" "$T/static.html" <<'EOF'
import sys
page, fake = open(sys.argv[1]).read(), open(sys.argv[2]).read()
at = page.index("<script>")
open(sys.argv[3], "w").write(page[:at] + "<script>\n" + fake + "</script>\n" + page[at:])
EOF
free_port() { $PY -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1])'; }
# wait_for FILE PATTERN SECONDS
wait_for() {
  for _ in $(seq 1 $(($3 * 20))); do grep -q "$2" "$1" 2>/dev/null && return 0; sleep 0.05; done
  return 1
}
echo "# view_jitter: $runs rounds x $(echo $kinds | wc -w) runs ($kinds) x ${secs} s at 100 Hz, $nb browsers; $(nproc) cores${pin:+; pinned: loop and virtual bench on CPU $pin, browsers on $others}"
echo "# before: $(uptime)"

one() { # KIND -> prints the bench's jitter line
  local kind=$1 mode=${1%-pinned} vp bp vpid bpid brpid=
  local cpu=() on=()
  if [ "$kind" != "$mode" ]; then
    cpu=(--cpu "$pin")
    on=(taskset -c "$others")
  fi
  vp=$(free_port)
  "$BIN" virtual-bench "$SCN" --listen "127.0.0.1:$vp" --rt-priority 40 --mlock "${cpu[@]}" --once 2>"$T/vb.err" &
  vpid=$!
  PIDS+=("$vpid")
  wait_for "$T/vb.err" listening 10
  local view=() url=
  if [ "$mode" != none ] && [ "$mode" != static ] && [ "$mode" != burn ]; then
    bp=$(free_port)
    view=(--view "127.0.0.1:$bp")
  fi
  [ "$mode" = browsers ] && url=http://127.0.0.1:$bp/
  [ "$mode" = static ] && url=file://$T/static.html
  if [ -n "$url" ]; then
    rm -f "$T/go"
    "${on[@]}" $PY "$here/view_browsers.py" "$url" "$nb" $((secs + 30)) "$T/go" >"$T/br.out" 2>&1 &
    brpid=$!
    PIDS+=("$brpid")
    wait_for "$T/br.out" "browsers ready" 300
  fi
  /usr/bin/time -o "$T/b.time" -f "%U %S" "$BIN" bench "$SCN" --io "modbus-tcp://127.0.0.1:$vp" --duration "$secs" --rt-priority 50 --mlock --spin "$spin" "${cpu[@]}" \
    "${view[@]}" --view-linger 0 >"$T/b.out" 2>"$T/b.err" &
  bpid=$!
  PIDS+=("$bpid")
  if [ -n "$url" ]; then
    [ "$mode" = browsers ] && wait_for "$T/b.err" "view on" 10
    touch "$T/go"
    # until the pages show a live sample, or the run is over without them
    while kill -0 "$bpid" 2>/dev/null && ! grep -q "pages open" "$T/br.out"; do sleep 0.05; done
  fi
  local cpids=()
  if [ "$mode" = clients ]; then # the stream read as fast as it comes, nothing drawn
    wait_for "$T/b.err" "view on" 10
    for _ in $(seq "$nb"); do
      "${on[@]}" curl -sN "http://127.0.0.1:$bp/events" >/dev/null 2>&1 &
      cpids+=($!)
    done
  fi
  if [ "$mode" = burn ]; then # as many busy loops as browsers, nothing else
    for _ in $(seq "$nb"); do
      "${on[@]}" $PY -c 'while True: pass' &
      cpids+=($!)
    done
  fi
  wait "$bpid"
  for c in "${cpids[@]}"; do kill "$c" 2>/dev/null; wait "$c" 2>/dev/null; done
  [ -n "$brpid" ] && { kill "$brpid" 2>/dev/null; wait "$brpid" 2>/dev/null; }
  # the bench has gone: the virtual bench is not measured, it is stopped
  # (SIGTERM) rather than waited for (--once would end it 2 s later)
  kill "$vpid" 2>/dev/null
  wait "$vpid" 2>/dev/null
  local line seen= vbrt
  line=$(grep "^bench:" "$T/b.out")
  vbrt=$(grep -o 'granted SCHED_FIFO priority [0-9]*\|SCHED_FIFO priority [0-9]* not permitted' "$T/vb.err" | head -1)
  if [ -n "$url" ]; then
    seen=$(grep -o '[0-9]* pages open.* in [0-9.]* s' "$T/br.out" | sed 's/ on [^ ]*//')
    local used
    used=$(grep -o '[0-9]* pages used [0-9.]* CPU s in [0-9.]* s' "$T/br.out")
    seen=" [${seen:-no page showed a live sample within the run}${used:+; $used}]"
  fi
  # the bench's CPU time: the loop's and the view's threads (machine-independent)
  local bcpu
  bcpu=$(awk 'NF == 2 && $1 ~ /^[0-9.]+$/ { printf "%.2f", $1 + $2 }' "$T/b.time" 2>/dev/null)
  echo "$kind: ${line:-no jitter line: $(tail -1 "$T/b.err")} [bench CPU ${bcpu:-?} s] $(grep -o 'not permitted' "$T/b.err" | sort -u | tr '\n' ' ')[virtual bench: ${vbrt:-?}]$seen"
}
for r in $(seq "$runs"); do
  for kind in $kinds; do
    l=$(one "$kind")
    echo "$r $l"
    echo "$r $l" >>"$T/lines"
  done
done
echo "# after: $(uptime)"
$PY - "$T/lines" $kinds <<'EOF'
import re, statistics, sys
p99, mx, over, bcpu, pcpu = {}, {}, {}, {}, {}
for line in open(sys.argv[1]):
    r, kind = line.split()[:2]
    kind = kind.rstrip(":")
    m = re.search(r"p99 ([0-9.]+) us, max ([0-9.]+) us, (\d+) overruns", line)
    if m:
        p99.setdefault(kind, {})[int(r)] = float(m.group(1))
        mx.setdefault(kind, {})[int(r)] = float(m.group(2))
        over.setdefault(kind, {})[int(r)] = int(m.group(3))
    m = re.search(r"bench CPU ([0-9.]+) s", line)
    if m:
        bcpu.setdefault(kind, []).append(float(m.group(1)))
    m = re.search(r"pages used ([0-9.]+) CPU s", line)
    if m:
        pcpu.setdefault(kind, []).append(float(m.group(1)))
kinds = sys.argv[2:]
rows = []
for kind in kinds:
    v = p99.get(kind, {})
    if not v:
        print("%-16s no runs" % kind)
        continue
    xs = sorted(v.values())
    o = over[kind]
    s = "%-16s p99 median %.0f us, min-max %.0f-%.0f us, overruns %d (max %d in a run) over %d runs" % (
        kind, statistics.median(xs), xs[0], xs[-1], sum(o.values()), max(o.values()), len(xs))
    base_kind = "none-pinned" if kind.endswith("-pinned") else "none"
    diff = ""
    if kind != base_kind:
        base = p99.get(base_kind, {})
        d = sorted(v[k] - base[k] for k in v if k in base)
        if d:
            s += "; - %s of the same round: median %+.0f us, min-max %+.0f..%+.0f us" % (
                base_kind, statistics.median(d), d[0], d[-1])
            diff = "%+.0f (%+.0f..%+.0f) vs %s" % (statistics.median(d), d[0], d[-1], base_kind)
    if kind in bcpu:
        s += "; the bench's CPU (its loop and view) median %.2f s" % statistics.median(bcpu[kind])
    if kind in pcpu:
        s += "; the pages' CPU median %.2f s" % statistics.median(pcpu[kind])
    print(s)
    ks = sorted(v)
    rows.append("| %s | %s | %.0f (%.0f-%.0f) | %s | %s | %s |" % (
        kind, ", ".join("%.0f" % v[k] for k in ks), statistics.median(xs), xs[0], xs[-1], diff,
        ", ".join("%.0f" % mx[kind][k] for k in ks), ", ".join(str(o[k]) for k in ks)))
print()
print("| run | p99 of each run [us] | median p99 (min-max) [us] | p99 - baseline, same round: median (min-max) [us] | max of each run [us] | overruns |")
print("|---|---|---|---|---|---|")
print("\n".join(rows))
EOF
