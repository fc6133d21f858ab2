#!/usr/bin/env bash
# cli_outputs.sh -- `hydrotherm run`'s output files under hostile conditions:
#  1. a character device (mknod c 1 7, /dev/null), a FIFO, a symlink at --out,
#     --metrics-json, --plot: devices and FIFOs are written through and stay
#     what they are; a symlink is followed (the link stays); a dangling link
#     and a figure on a device are refused with 2;
#  2. a full disk (RLIMIT_FSIZE via `ulimit -f`; a 32 kB tmpfs too when mount
#     is permitted; /dev/full): exit 1, one line, the CSV keeps its complete
#     rows (as many as the message says), no MAT file or figure is put in
#     place truncated, no temporary left;
#  3. --out equal to the scenario, unknown extensions, --out h.mat --plot h.png
#     over an existing h.csv, --out DIR: refused with 2 before the run;
#  4. SIGHUP, SIGPIPE, SIGALRM, SIGUSR1 stop a run like SIGINT: exit 1, the
#     CSV and the MAT file complete up to the signal, no *.tmp.* left;
#  5. a run shorter than a controller period, or not a multiple of it, ends
#     with the state at duration_s;
#  6. a run whose results would pass the size limit is refused up front.
# usage: cli_outputs.sh HYDROTHERM_BINARY SOURCE_DIR
set -u
. "$(dirname "$0")/lib.sh"
ht_test_init "$1" "$2"
mnt=""
# a tmpfs left mounted would keep the directory from its removal
trap '[ -n "$mnt" ] && umount "$mnt" 2>/dev/null; ht_test_exit_' EXIT
notmp() { ls -A "${1:-.}" | grep -q '\.tmp\.' && fail "$2: temporary file left: $(ls -A "${1:-.}")"; }
# the lines of a results CSV after its '#' header lines (the run's meta)
lines() { grep -vc '^#' "$1"; }
# every line of a CSV has as many fields as its header and ends with a newline
complete_csv() {
  [ -s "$1" ] && [ "$(tail -c 1 "$1" | od -An -c | tr -d ' ')" = '\n' ] &&
    awk -F, '/^#/ { next } !n { n = NF } NF != n { bad = 1 } END { exit bad }' "$1"
}
run() { "$bin" run --quiet "$@"; }

# ---- 1. devices, FIFOs, symlinks
# Device nodes of our own (mknod, as root), never the system's: a program that
# replaced what is at --out would otherwise replace /dev/full or /dev/null.
# Without mknod, /dev/full and /dev/null are used only when /dev is not
# writable to us (then nothing can replace them).
full="" null=""
if mknod myfull c 1 7 2>/dev/null && mknod mynull c 1 3 2>/dev/null; then
  full=myfull null=mynull
elif [ ! -w /dev ]; then
  full=/dev/full null=/dev/null
fi
if [ -n "$full" ]; then
  run --set duration_s=2 --out "$full" >out.txt 2>err.txt
  rc=$?
  [ -c "$full" ] || fail "--out on a character device replaced it: $(ls -l "$full")"
  [ $rc -eq 1 ] || fail "--out $full (a full device): exit $rc, expected 1"
  [ "$(wc -l <err.txt)" -eq 1 ] || fail "device full: $(wc -l <err.txt) error lines: $(cat err.txt)"
  grep -q "No space left" err.txt || fail "device full: message: $(cat err.txt)"
  grep -q "results: $full" out.txt && fail "--out $full: reported as written: $(cat out.txt)"
  run --set duration_s=2 --out "$null" --metrics-json "$null" >out.txt 2>err.txt ||
    fail "--out $null: $(cat err.txt)"
  [ -c "$null" ] || fail "--out on the null device replaced it"
  run --set duration_s=2 --out r.csv --metrics-json "$full" >out.txt 2>err.txt
  [ $? -eq 1 ] || fail "--metrics-json on a full device: expected exit 1"
  [ -c "$full" ] || fail "--metrics-json on a character device replaced it"
  run --set duration_s=2 --out r.csv --plot "$null" >out.txt 2>err.txt
  rc=$?
  [ $rc -eq 2 ] || fail "--plot on a device: exit $rc, expected 2"
  [ -c "$null" ] || fail "--plot on a device replaced it"
  [ "$full" = myfull ] && rm -f myfull mynull
else
  echo "(no device nodes of our own and /dev is writable: the device part is skipped)"
fi
mkfifo pipe.csv
timeout 60 cat pipe.csv >from_fifo.csv &
reader=$!
run --set duration_s=2 --out pipe.csv >out.txt 2>err.txt || fail "--out FIFO: $(cat err.txt)"
wait $reader
[ -p pipe.csv ] || fail "--out on a FIFO replaced it"
[ "$(lines from_fifo.csv)" -eq 202 ] || fail "FIFO got $(lines from_fifo.csv) lines, expected 202"
complete_csv from_fifo.csv || fail "FIFO: incomplete CSV"
run --set duration_s=2 --out pipe.csv --plot pipe.png >out.txt 2>err.txt
rc=$?
[ $rc -eq 2 ] || fail "--plot from a FIFO CSV: exit $rc, expected 2"
echo old >target.csv
ln -s target.csv link.csv
run --set duration_s=2 --out link.csv >out.txt 2>err.txt || fail "--out symlink: $(cat err.txt)"
[ -L link.csv ] || fail "--out symlink: the link was replaced"
[ "$(lines target.csv)" -eq 202 ] || fail "--out symlink: the target has $(lines target.csv) lines"
ln -s nowhere.csv dangling.csv
run --set duration_s=2 --out dangling.csv >out.txt 2>err.txt
rc=$?
[ $rc -eq 2 ] || fail "--out dangling symlink: exit $rc, expected 2"
grep -q "symlink" err.txt || fail "dangling symlink: message: $(cat err.txt)"
[ -e nowhere.csv ] && fail "dangling symlink: its target was created"
echo old >r.png
ln -s r.png fig_link.png
run --set duration_s=2 --out r2.csv --plot fig_link.png >out.txt 2>err.txt ||
  fail "--plot symlink: $(cat err.txt)"
[ -L fig_link.png ] || fail "--plot symlink: the link was replaced"
[ "$(head -c 4 r.png | tail -c 3)" = PNG ] || fail "--plot symlink: the target is not the figure"
notmp . "symlinks and devices"
rm -f ./*.csv ./*.mat ./*.png ./*.gp

# ---- 2. a full disk: a file size limit (any user), then a small tmpfs
(
  ulimit -f 64 # 64 blocks of 1 KiB
  run --set duration_s=60 --out big.csv >out.txt 2>err.txt
  echo $? >rc.txt
)
rc=$(cat rc.txt)
[ "$rc" -eq 1 ] || fail "CSV over the file size limit: exit $rc, expected 1"
[ "$(wc -l <err.txt)" -eq 1 ] || fail "CSV over the limit: $(wc -l <err.txt) error lines: $(cat err.txt)"
kept=$(sed -n 's/.*first \([0-9]*\) complete rows.*/\1/p' err.txt)
[ -n "$kept" ] || fail "CSV over the limit: the message does not say what is kept: $(cat err.txt)"
[ -f big.csv ] || fail "CSV over the limit: the complete rows were lost"
[ -n "$kept" ] && [ "$(lines big.csv)" -eq $((kept + 1)) ] ||
  fail "CSV over the limit: file has $(lines big.csv) lines, the message says $kept rows"
complete_csv big.csv || fail "CSV over the limit: a partial row was kept"
grep -q "results: big.csv ($kept rows)" out.txt || fail "CSV over the limit: stdout says $(grep results out.txt)"
(
  ulimit -f 64
  run --set duration_s=60 --out big.mat >out.txt 2>err.txt
  echo $? >rc.txt
)
rc=$(cat rc.txt)
[ "$rc" -eq 1 ] || fail "MAT over the file size limit: exit $rc, expected 1"
[ -e big.mat ] && fail "MAT over the limit: a truncated big.mat was put in place ($(stat -c %s big.mat) bytes)"
grep -q "results: big.mat" out.txt && fail "MAT over the limit: reported as written"
notmp . "file size limit"
rm -f big.csv

mkdir small
if mount -t tmpfs -o size=32k tmpfs small 2>/dev/null; then
  mnt=$tmp/small
  run --set duration_s=5 --out small/r.mat >out.txt 2>err.txt
  rc=$?
  [ $rc -eq 1 ] || fail "MAT on a full tmpfs: exit $rc, expected 1"
  [ -e small/r.mat ] && fail "MAT on a full tmpfs: truncated file put in place"
  run --set duration_s=5 --out small/r.csv >out.txt 2>err.txt
  rc=$?
  [ $rc -eq 1 ] || fail "CSV on a full tmpfs: exit $rc, expected 1"
  complete_csv small/r.csv || fail "CSV on a full tmpfs: complete rows not kept"
  rm -f small/r.csv
  run --set duration_s=20 --out r.csv --plot small/fig.png >out.txt 2>err.txt
  rc=$?
  [ $rc -eq 1 ] || fail "figure on a full tmpfs: exit $rc, expected 1"
  [ -e small/fig.png ] && fail "figure on a full tmpfs: truncated PNG put in place"
  [ -e small/fig.gp ] && [ ! -s small/fig.gp ] && fail "figure on a full tmpfs: empty .gp left"
  grep -q "figure: " out.txt && fail "figure on a full tmpfs: reported as drawn"
  notmp small "full tmpfs"
  umount small && mnt=""
else
  echo "(mount not permitted: the tmpfs part is skipped; the file size limit covers it)"
fi

# ---- 3. refused before the run
cp "$src/examples/thesis/test01.yaml" scen.yaml
cp scen.yaml scen.orig
for out in scen.yaml; do
  run scen.yaml --set duration_s=2 --out "$out" >out.txt 2>err.txt
  rc=$?
  [ $rc -eq 2 ] || fail "--out the scenario file: exit $rc, expected 2"
  cmp -s scen.yaml scen.orig || fail "--out the scenario file: the scenario was overwritten"
done
run scen.yaml --set duration_s=2 --metrics-json scen.yaml >out.txt 2>err.txt
[ $? -eq 2 ] || fail "--metrics-json the scenario file: expected exit 2"
cmp -s scen.yaml scen.orig || fail "--metrics-json the scenario file: overwritten"
for out in r.txt noext r.CSV.bak; do
  run --set duration_s=2 --out "$out" >out.txt 2>err.txt
  rc=$?
  [ $rc -eq 2 ] || fail "--out $out: exit $rc, expected 2"
  grep -q "\.csv or \.mat" err.txt || fail "--out $out: message does not name .csv and .mat: $(cat err.txt)"
  [ -e "$out" ] && fail "--out $out: created"
done
echo keep >h.csv
run --set duration_s=2 --out h.mat --plot h.png >out.txt 2>err.txt
rc=$?
[ $rc -eq 2 ] || fail "--out h.mat --plot h.png over h.csv: exit $rc, expected 2"
[ "$(cat h.csv)" = keep ] || fail "--plot overwrote an existing h.csv"
[ -e h.mat ] && fail "--plot refusal: h.mat written"
mkdir d
start=$(date +%s%N)
run --set duration_s=2000 --out d >out.txt 2>err.txt
rc=$?
[ $rc -eq 2 ] || fail "--out DIR: exit $rc, expected 2"
grep -q "directory" err.txt || fail "--out DIR: message: $(cat err.txt)"
grep -q "results:" out.txt && fail "--out DIR: results reported: $(cat out.txt)"
run --set duration_s=2 --metrics-json d >out.txt 2>err.txt
[ $? -eq 2 ] || fail "--metrics-json DIR: expected exit 2"
run --set duration_s=2 --out r.csv --metrics-json r.csv >out.txt 2>err.txt
[ $? -eq 2 ] || fail "--metrics-json equal to --out: expected exit 2"
run --set duration_s=2 --out r.csv --compress >out.txt 2>err.txt
[ $? -eq 2 ] || fail "--compress without a .mat: expected exit 2"
notmp . "refusals"
rm -f ./*.csv ./*.mat

# ---- 4. signals during a run
for sig in HUP PIPE ALRM USR1 INT TERM; do
  rm -f s.csv s.mat
  "$bin" run --quiet --set duration_s=2000 --out s.csv --out s.mat >out.txt 2>err.txt &
  pid=$!
  # once the run is under way: its CSV has passed the first 1 MiB buffer
  for ((k = 0; k < 400; ++k)); do
    [ "$(cat s.csv.tmp.* 2>/dev/null | wc -c)" -gt 1048576 ] && break
    sleep 0.05
  done
  kill -"$sig" $pid
  wait $pid
  rc=$?
  [ $rc -eq 1 ] || fail "SIG$sig: exit $rc, expected 1"
  grep -q "interrupted" err.txt || fail "SIG$sig: message: $(cat err.txt)"
  [ -f s.csv ] || fail "SIG$sig: CSV lost"
  [ -f s.mat ] || fail "SIG$sig: MAT lost"
  complete_csv s.csv || fail "SIG$sig: incomplete CSV"
  n=$(($(lines s.csv) - 1))
  grep -q "results: s.mat ($n rows)" out.txt || fail "SIG$sig: MAT rows differ from CSV's $n: $(grep results out.txt)"
  notmp . "SIG$sig"
done

# ---- 5. the last state is written
run --set duration_s=50 --set period_s=7 --out p7.csv >out.txt 2>err.txt || fail "period 7: $(cat err.txt)"
[ "$(tail -1 p7.csv | cut -d, -f1)" = 50 ] || fail "period 7: last row at t = $(tail -1 p7.csv | cut -d, -f1), expected 50"
[ "$(lines p7.csv)" -eq 10 ] || fail "period 7: $(lines p7.csv) lines, expected 10 (0, 7, ..., 49, 50)"
run --set duration_s=50 --set period_s=100 --out p100.csv >out.txt 2>err.txt || fail "period 100: $(cat err.txt)"
[ "$(tail -1 p100.csv | cut -d, -f1)" = 50 ] || fail "period 100: last row at t = $(tail -1 p100.csv | cut -d, -f1)"
[ "$(tail -1 p100.csv | cut -d, -f2)" != 304.5 ] || fail "period 100: last row is the initial state"
run --set duration_s=2 --every 7 --out e7.csv >out.txt 2>err.txt || fail "--every 7: $(cat err.txt)"
[ "$(tail -1 e7.csv | cut -d, -f1)" = 2 ] || fail "--every 7: last row at t = $(tail -1 e7.csv | cut -d, -f1), expected 2"
run --set duration_s=2 --out e1.csv >out.txt 2>err.txt
[ "$(lines e1.csv)" -eq 202 ] || fail "duration a multiple of the period: $(lines e1.csv) lines, expected 202 (no repeated row)"

# ---- 6. the size limit
run --set duration_s=1e7 --out huge.csv >out.txt 2>err.txt
rc=$?
[ $rc -eq 2 ] || fail "duration_s=1e7: exit $rc, expected 2"
grep -q "GB limit" err.txt && grep -q -- "--every" err.txt && grep -q -- "--force" err.txt ||
  fail "size limit: message: $(cat err.txt)"
[ -e huge.csv ] && fail "size limit: file created"
run --set duration_s=1e7 --out huge.mat >out.txt 2>err.txt
[ $? -eq 2 ] || fail "duration_s=1e7 MAT: expected exit 2"
notmp . "size limit"

# ---- the run's meta: the '#' lines parse back to the run's inputs
mkdir meta && cd meta || exit 1
printf 'params:\n  C_engine_JK: 95000\n' >over.yaml
printf 'params:\n  C_engine_JK: 90000\n' >dover.yaml
scn="$src/examples/thesis/test01.yaml"
run "$scn" --params over.yaml --set duration_s=2 --set rtol=1e-7 --integrator rkm --out m.csv \
  --design-params dover.yaml --design-set T_amb_K=300 --design-set 'v_ram_ms=2' \
  --out m.mat --metrics-json m.json >out.txt 2>err.txt || fail "meta run: $(cat err.txt)"
field() { sed -n "s/^# $1: *//p" m.csv; }
[ "$(head -1 m.csv | cut -d' ' -f1-2)" = "# hydrotherm" ] || fail "meta: first line $(head -1 m.csv)"
[ "$(field scenario_path)" = "$scn" ] || fail "meta: scenario_path '$(field scenario_path)'"
[ "$(field scenario_sha256)" = "$(sha256sum "$scn" | cut -d' ' -f1)" ] ||
  fail "meta: scenario hash $(field scenario_sha256), sha256sum says $(sha256sum "$scn")"
[ "$(field overlay_path)" = over.yaml ] || fail "meta: overlay_path '$(field overlay_path)'"
[ "$(field overlay_sha256)" = "$(sha256sum over.yaml | cut -d' ' -f1)" ] || fail "meta: overlay hash"
[ "$(field sets)" = "duration_s=2 rtol=1e-7" ] && [ "$(field nsets)" = 2 ] || fail "meta: sets '$(field sets)'"
[ "$(field design_params_path)" = dover.yaml ] || fail "meta: design_params_path '$(field design_params_path)'"
[ "$(field design_params_sha256)" = "$(sha256sum dover.yaml | cut -d' ' -f1)" ] || fail "meta: design overlay hash"
[ "$(field design_sets)" = "T_amb_K=300 v_ram_ms=2" ] && [ "$(field design_nsets)" = 2 ] ||
  fail "meta: design_sets '$(field design_sets)', design_nsets '$(field design_nsets)'"
[ "$(field integrator)" = rkm ] && [ "$(field rtol)" = 1e-07 ] || fail "meta: integrator, rtol"
[ "$(field controller)" = pid ] && [ "$(field period_s)" = 0.01 ] && [ "$(field duration_s)" = 2 ] ||
  fail "meta: controller, period, duration"
[ "$(field version)" = "$("$bin" --version | awk '{ print $2 }')" ] || fail "meta: version '$(field version)'"
field date | grep -qE '^[0-9]{4}-[0-9]{2}-[0-9]{2}T[0-9]{2}:[0-9]{2}:[0-9]{2}Z$' || fail "meta: date '$(field date)'"
grep -v '^#' m.csv | head -1 | grep -q '^t_s,' || fail "meta: the column names do not follow the '#' lines"
# the metrics JSON: the same meta (numbers as numbers), units from the one
# metric list, the keys that differ from the defaults
/usr/bin/python3 - m.json m.csv m.mat <<'PY' || fail "meta: metrics JSON, MAT meta"
import json, sys
import scipy.io
m = json.load(open(sys.argv[1]))
csv = {l[2:].split(":", 1)[0]: l[2:].split(":", 1)[1].strip() for l in open(sys.argv[2])
       if l.startswith("# ") and ":" in l}
meta = m["meta"]
for k, v in meta.items():
    if isinstance(v, str):
        assert v == csv[k], (k, v, csv[k])
    else:
        assert isinstance(v, (int, float)) and v == float(csv[k]), (k, v, csv[k])
assert meta["rtol"] == 1e-7 and meta["nsets"] == 2
assert meta["design_sets"] == "T_amb_K=300 v_ram_ms=2" and meta["design_nsets"] == 2, meta
# the MAT file's meta struct: the same fields (and its own format, rows), text
# as text, numbers as doubles
mat = scipy.io.loadmat(sys.argv[3])["meta"][0, 0]
assert set(mat.dtype.names) == set(meta) | {"format", "rows"}, set(mat.dtype.names) ^ set(meta)
for k, v in meta.items():
    x = mat[k]
    if isinstance(v, str):
        assert (str(x[0]) if x.size else "") == v, (k, x, v)
    else:
        assert float(x[0, 0]) == v, (k, x, v)
assert m["params"] == {"C_engine_JK": 95000, "duration_s": 2, "rtol": 1e-7}, m["params"]
u = m["units"]
assert u["ess_K"] == "K" and u["pavg_W"] == "W" and u["t_reach_s"] == "s" and u["E_in_J"] == "J", u
assert set(u) == set(m) - {"name", "units", "meta", "params"}, set(m) ^ set(u)
PY
cd .. && rm -rf meta

if [ $fails -ne 0 ]; then
  echo "$fails failure(s)"
  exit 1
fi
echo "all passed"
