#!/usr/bin/env bash
# cli_bench_inputs.sh -- bad input to `virtual-bench`, `bench` and `run` is
# refused in one line naming the thing, with exit status 2:
#   --listen that does not resolve, 0127.0.0.1 / 127.1 (not dotted decimal),
#   port 0, a bare IPv6 address, a non-loopback address without
#   --allow-remote; a bench host that does not resolve; a directory given as
#   scenario or register map; replay files with bad fields.
# The bench's --io refuses the same IPv4 forms (octal, hex, short) and ports.
# And what should work does: --listen localhost:P, [::1]:P and
# [::ffff:127.0.0.1]:P serve, and a bench connects to modbus-tcp://localhost:P,
# modbus-tcp://[::1]:P and modbus-tcp://[::ffff:127.0.0.1]:P.
# Every wait is bounded; every process started is killed at the end.
# usage: cli_bench_inputs.sh HYDROTHERM_BINARY SOURCE_DIR
set -u
. "$(dirname "$0")/lib.sh"
ht_test_init "$1" "$2"
ht_fail_fast
SCN="$src/examples/thesis/test01.yaml"
. "$(dirname "$0")/vbench.sh"

# refused WHAT EXPECT CMD... : exit 2, exactly one line on stderr containing EXPECT, nothing on stdout
refused() {
  local what=$1 expect=$2
  shift 2
  timeout 20 "$@" >"$tmp/out" 2>"$tmp/err"
  local rc=$?
  echo "$what: exit $rc: $(cat "$tmp/err")"
  [ "$rc" -eq 2 ] || fail "$what: exit $rc, expected 2"
  [ "$(wc -l <"$tmp/err")" -eq 1 ] || fail "$what: expected one line on stderr, got: $(cat "$tmp/err")"
  grep -qF -- "$expect" "$tmp/err" || fail "$what: the message does not say '$expect'"
  [ ! -s "$tmp/out" ] || fail "$what: printed on stdout: $(cat "$tmp/out")"
  grep -q listening "$tmp/err" && fail "$what: says listening"
  return 0
}

refused "listen garbage.host" "'garbage.host.invalid' does not resolve" \
  "$bin" virtual-bench "$SCN" --listen garbage.host.invalid:15020
refused "listen 0127.0.0.1" "'0127.0.0.1': expected a dotted-decimal IPv4 address" \
  "$bin" virtual-bench "$SCN" --listen 0127.0.0.1:15020
refused "listen 127.1" "'127.1': expected a dotted-decimal" "$bin" virtual-bench "$SCN" --listen 127.1:15020
refused "listen port 0" "--listen '127.0.0.1:0': port '0': expected a decimal number 1-65535" "$bin" virtual-bench "$SCN" --listen 127.0.0.1:0
refused "listen ::1:P" "an IPv6 address goes in brackets" "$bin" virtual-bench "$SCN" --listen ::1:15020
refused "listen 0.0.0.0" "--allow-remote is needed" "$bin" virtual-bench "$SCN" --listen 0.0.0.0:15020
refused "listen [::]" "--allow-remote is needed" "$bin" virtual-bench "$SCN" --listen '[::]:15020'
refused "bench garbage.host" "host 'garbage.host.invalid' does not resolve" \
  "$bin" bench "$SCN" --io modbus-tcp://garbage.host.invalid:1502
# the bench's --io goes through the same address parser as --listen: no octal,
# hex or short IPv4 forms (inet_aton would connect 0127.0.0.1 to 87.0.0.1)
for h in 0127.0.0.1 0x7f.0.0.1 127.1 2130706433 127.0.0.01; do
  refused "bench --io $h" "'$h': expected a dotted-decimal IPv4 address" \
    "$bin" bench "$SCN" --io "modbus-tcp://$h:15020" --duration 0.1
done
refused "bench --io port 0" "port '0': expected a decimal number 1-65535" \
  "$bin" bench "$SCN" --io modbus-tcp://127.0.0.1:0 --duration 0.1
refused "bench --io port 65536" "port '65536': expected a decimal number 1-65535" \
  "$bin" bench "$SCN" --io modbus-tcp://127.0.0.1:65536 --duration 0.1
refused "listen 0x7f.0.0.1" "'0x7f.0.0.1': expected a dotted-decimal" "$bin" virtual-bench "$SCN" --listen 0x7f.0.0.1:15020
refused "run DIR" "$tmp: is a directory: expected a regular file (a YAML scenario file)" "$bin" run "$tmp"
refused "bench --map DIR" "register map $tmp: is a directory" \
  "$bin" bench "$SCN" --io modbus-tcp://127.0.0.1:1 --map "$tmp"
refused "virtual-bench --map DIR" "register map $tmp: is a directory" "$bin" virtual-bench "$SCN" --map "$tmp"
printf 't_s,T_engine_K,T_radiator_K,T_ambient_K,fan_rpm,pump_rpm\n0,330,,302,0,600\n' >"$tmp/r.csv"
refused "replay empty field" "r.csv:2: column 3 (T_radiator_K): '' is not a finite number" \
  "$bin" bench "$SCN" --io "replay:$tmp/r.csv" --lockstep --duration 0.05
printf 't_s,T_engine_K,T_radiator_K,T_ambient_K,fan_rpm,pump_rpm\n0,330abc,320,302,0,600\n' >"$tmp/r.csv"
refused "replay 330abc" "r.csv:2: column 2 (T_engine_K): '330abc'" \
  "$bin" bench "$SCN" --io "replay:$tmp/r.csv" --lockstep --duration 0.05
[ -e "$tmp/log.csv" ] && fail "a log was written for bad input"

# serves NAME LISTEN URIHOST : a lock-step virtual bench on LISTEN, a bench through URIHOST
serves() {
  local name=$1 listen=$2 urihost=$3 port
  port=$(ht_free_port)
  "$bin" virtual-bench "$SCN" --lockstep --listen "$listen:$port" 2>"$tmp/$name.err" &
  local vb=$!
  PIDS+=("$vb")
  ht_vbench_wait "$tmp/$name.err"
  cat "$tmp/$name.err"
  grep -q "listening on" "$tmp/$name.err" || fail "$name: the virtual bench did not listen within 5 s"
  timeout 60 "$bin" bench "$SCN" --io "modbus-tcp://$urihost:$port" --lockstep --duration 1 \
    --out "$tmp/$name.csv" >/dev/null 2>"$tmp/$name.cerr" || {
    cat "$tmp/$name.cerr"
    fail "$name: bench against $urihost:$port exited $?"
  }
  kill "$vb"
  [ "$(grep -c '^[0-9]' "$tmp/$name.csv")" -eq 100 ] || fail "$name: expected 100 rows"
}
serves localhost localhost localhost
# an IPv4-mapped IPv6 address is the IPv4 address it maps, on both sides; the
# virtual bench says what it bound
serves v4mapped '[::ffff:127.0.0.1]' '[::ffff:127.0.0.1]'
grep -q 'listening on 127.0.0.1:' "$tmp/v4mapped.err" || fail "v4mapped: the address bound is not reported as 127.0.0.1"
if "$HT_PY" -c 'import socket; s=socket.socket(socket.AF_INET6); s.bind(("::1",0))' 2>/dev/null; then
  serves ipv6 '[::1]' '[::1]'
else
  echo "no IPv6 loopback here: [::1] not tried"
fi
echo PASS
