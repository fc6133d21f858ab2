#!/usr/bin/env bash
# cli_files_hostile.sh -- the one set of file and name rules
# (include/hydrotherm/hydrotherm_files.h) as `run` and `bench` meet them:
#   - a FIFO, /dev/zero or a directory as scenario, --params overlay or
#     register map is refused at once (exit 2, one line), never blocks;
#   - a NUL byte in a scenario is refused with its line and column;
#   - a scenario name with a newline or a '/' is refused where it enters (it
#     would write a fake header row into the bench log);
#   - an output that is an input of the run (the scenario, the --params
#     overlay, a params_file: include) is refused before the run, with exit 2,
#     the input unchanged and no results file written;
#   - a temporary file left by a killed run (kill -9) is removed by the next
#     run of the same output.
# usage: cli_files_hostile.sh HYDROTHERM_BINARY SOURCE_DIR
set -u
. "$(dirname "$0")/lib.sh"
ht_test_init "$1" "$2"
ht_fail_fast

# refused WHAT EXPECT CMD... : exit 2 within 10 s, one line on stderr with EXPECT
refused() {
  local what=$1 expect=$2
  shift 2
  timeout 10 "$@" >out 2>err
  local rc=$?
  echo "$what: exit $rc: $(head -c 300 err)"
  [ "$rc" -eq 2 ] || fail "$what: exit $rc, expected 2 (124: it blocked)"
  [ "$(wc -l <err)" -eq 1 ] || fail "$what: expected one line on stderr, got: $(cat err)"
  grep -qF -- "$expect" err || fail "$what: the message does not say '$expect'"
}

printf 'params:\n  Q_in_W: 9000\n' >ov.yaml
printf 'name: inc\nparams_file: ov.yaml\nduration_s: 2\n' >inc.yaml
cp ov.yaml ov.orig
cp inc.yaml inc.orig
mkfifo fifo

# inputs that are not regular files
refused "scenario FIFO" "fifo: is a FIFO: expected a regular file" "$bin" run fifo
refused "--params FIFO" "fifo: is a FIFO: expected a regular file (a YAML parameter overlay)" \
  "$bin" run --params fifo
refused "scenario /dev/zero" "/dev/zero: is a character device" "$bin" run /dev/zero
refused "--params /dev/zero" "/dev/zero: is a character device" "$bin" run --params /dev/zero
printf 'name: x\nparams_file: fifo\n' >incfifo.yaml
refused "params_file: FIFO" "expected a regular file" "$bin" run incfifo.yaml
refused "bench --map FIFO" "fifo: is a FIFO" "$bin" bench "$src/examples/thesis/test01.yaml" \
  --io replay:none.csv --map fifo
refused "bench replay FIFO" "fifo: is a FIFO" "$bin" bench "$src/examples/thesis/test01.yaml" \
  --io replay:fifo

refused "plot FIFO" "fifo: is a FIFO: expected a regular file (a results CSV)" "$bin" plot fifo -o f.png

# a NUL byte: line and column
printf 'name: nul\nduration_s: 2\x00\n' >nul.yaml
refused "NUL in a scenario" "nul.yaml:2: column 14: a NUL byte" "$bin" run nul.yaml

# names that would leave their place
printf 'name: "t\\n# t_s,T_engine_K\\n0,999"\nduration_s: 2\n' >nl.yaml
refused "newline in a name" "the scenario's name" "$bin" run nl.yaml
printf 'name: "../../x"\nduration_s: 2\n' >sl.yaml
refused "'/' in a name" "'/' at character 3" "$bin" run sl.yaml
# the bench log: the same scenario is refused before any log exists
refused "bench with a newline in the name" "the scenario's name" "$bin" bench nl.yaml \
  --io replay:none.csv --out log.csv
[ ! -e log.csv ] || fail "bench wrote a log for a refused scenario"

# outputs over inputs: refused up front, the inputs unchanged, nothing written
refused "--metrics-json over --params" "is a YAML parameter overlay 'ov.yaml'" \
  "$bin" run --params ov.yaml --metrics-json ov.yaml --set duration_s=2 --out r1.csv
[ ! -e r1.csv ] || fail "the refused run wrote r1.csv"
refused "--metrics-json over a params_file: include" "is a params_file: overlay 'ov.yaml'" \
  "$bin" run inc.yaml --metrics-json ov.yaml --out r2.csv
[ ! -e r2.csv ] || fail "the refused run wrote r2.csv"
refused "--out over the scenario" "is a YAML scenario file 'inc.yaml'" \
  "$bin" run inc.yaml --out inc.yaml
ln -s ov.yaml link.csv
refused "--out through a symlink to the overlay" "is a YAML parameter overlay" \
  "$bin" run --params ov.yaml --set duration_s=2 --out link.csv
cmp -s ov.yaml ov.orig || fail "ov.yaml was changed"
cmp -s inc.yaml inc.orig || fail "inc.yaml was changed"

# a killed run's temporary file is removed by the next run of the same output
"$bin" run --set duration_s=20000 --every 10 --out k.csv >/dev/null 2>&1 &
kp=$!
PIDS+=("$kp")
for _ in $(seq 1 200); do
  ls k.csv.tmp.* >/dev/null 2>&1 && break
  sleep 0.05
done
ls k.csv.tmp.* >/dev/null 2>&1 || fail "the long run made no temporary file"
kill -9 "$kp"
wait "$kp" 2>/dev/null
stale=$(ls k.csv.tmp.*)
echo "left by kill -9: $stale"
"$bin" run --set duration_s=1 --out k.csv >/dev/null 2>err || fail "the next run failed: $(cat err)"
[ -s k.csv ] || fail "the next run wrote no k.csv"
if ls k.csv.tmp.* >/dev/null 2>&1; then fail "the stale temporary file is still there: $(ls k.csv.tmp.*)"; fi
# a temporary file of a process that still runs is left alone
sleep 30 &
lp=$!
PIDS+=("$lp")
: >"k.csv.tmp.$lp.abcdef"
"$bin" run --set duration_s=1 --out k.csv >/dev/null 2>&1 || fail "run with a live temp failed"
[ -e "k.csv.tmp.$lp.abcdef" ] || fail "a running process's temporary file was removed"
# the bench log (--out): written in place as it goes, under the same rules
"$bin" run --set duration_s=30 --out sim.csv >/dev/null 2>err || fail "run for the replay: $(cat err)"
awk -F, -f "$src/tests/replay_sensors.awk" sim.csv >r.csv
cp r.csv r.orig
SCN="$src/examples/thesis/test01.yaml"
refused "bench --out over the replay log" "is a replay log 'r.csv'" \
  "$bin" bench "$SCN" --io replay:r.csv --lockstep --out r.csv
cmp -s r.csv r.orig || fail "the replay log was changed"
cp "$SCN" sc.yaml
cp sc.yaml sc.orig
refused "bench --out over the scenario" "is a YAML scenario file 'sc.yaml'" \
  "$bin" bench sc.yaml --io replay:r.csv --lockstep --out sc.yaml
refused "bench --out over the --params overlay" "is a YAML parameter overlay 'ov.yaml'" \
  "$bin" bench sc.yaml --params ov.yaml --io replay:r.csv --lockstep --out ov.yaml
cmp -s sc.yaml sc.orig || fail "the scenario was changed"
cmp -s ov.yaml ov.orig || fail "the overlay was changed"
ln -s nowhere/x.csv dangling.csv
refused "bench --out a dangling symlink" "symlink to a missing file" \
  "$bin" bench sc.yaml --io replay:r.csv --lockstep --out dangling.csv
[ ! -e nowhere ] || fail "the dangling link's target directory was created"
refused "bench --out log.txt" "expected a name ending in .csv" \
  "$bin" bench sc.yaml --io replay:r.csv --lockstep --out log.txt

# SIGHUP (a closed terminal) stops the bench as SIGINT does: the safe state
# is written and confirmed and the log says so (it used to kill the process,
# leaving the bench at its last commands); against a virtual bench on loopback
. "$src/tests/vbench.sh"
port=$(ht_free_port)
"$bin" virtual-bench sc.yaml --listen "127.0.0.1:$port" 2>vb.err &
vp=$!
PIDS+=("$vp")
ht_vbench_wait vb.err || fail "the virtual bench did not listen: $(cat vb.err)"
"$bin" bench sc.yaml --io "modbus-tcp://127.0.0.1:$port" --duration 30 --out hup.csv >/dev/null 2>err &
bp=$!
PIDS+=("$bp")
for _ in $(seq 1 200); do
  [ "$(grep -vc '^#' hup.csv 2>/dev/null || echo 0)" -gt 20 ] && break
  sleep 0.05
done
kill -HUP "$bp"
wait "$bp"
rc=$?
kill "$vp" 2>/dev/null
echo "bench on SIGHUP: exit $rc: $(cat err)"
[ "$rc" -eq 1 ] || fail "bench on SIGHUP: exit $rc, expected 1"
grep -q "^# end: stopped after [0-9]* periods; safe state written and confirmed" hup.csv ||
  fail "the log does not end with the safe state confirmed: $(tail -2 hup.csv)"

# a log that hits a file size limit (as a full disk): exit 1, one line saying
# how many rows are kept, and the file ends with its last complete row
(ulimit -f 16; "$bin" bench sc.yaml --io replay:r.csv --lockstep --out full.csv >out 2>err)
rc=$?
echo "bench over ulimit -f 16: exit $rc: $(cat err)"
[ "$rc" -eq 1 ] || fail "bench with a full log: exit $rc, expected 1"
grep -q "writing the log 'full.csv' failed: File too large: it keeps its header and [0-9]* complete period rows" err ||
  fail "the message does not say what the log keeps: $(cat err)"
kept=$(sed -n 's/.*header and \([0-9]*\) complete period rows.*/\1/p' err)
rows=$(grep -vc '^#' full.csv)
rows=$((rows - 1)) # the column header
[ "$rows" -eq "$kept" ] || fail "the log has $rows rows, the message says $kept"
[ "$kept" -gt 10 ] || fail "only $kept rows kept"
[ "$(tail -c 1 full.csv | od -An -c | tr -d ' ')" = '\n' ] || fail "the log ends mid-row"
hdr=$(grep -v '^#' full.csv | head -1 | awk -F, '{print NF}')
last=$(tail -1 full.csv | awk -F, '{print NF}')
[ "$hdr" -eq "$last" ] || fail "the last row has $last fields, the header $hdr"
[ "$(stat -c %s full.csv)" -le 16384 ] || fail "the log is larger than the limit"
echo "1 passed, 0 failed"
