#!/usr/bin/env bash
# fmu.sh -- Test 1's FMU (written at build time by hydrotherm_add_fmu) out of
# the build tree: its archive and XML by the standard's rules and the
# checked-in value references (fmu_check.py), the libraries it resolves with
# LD_LIBRARY_PATH empty (none in the build or source tree), and runs through
# the test importer (fmu_importer.c, dlopen only) against `hydrotherm run`:
# communication steps of 0.01 s and 0.37 s (metrics within 1e-6 relative,
# temperatures within 1e-6 K: their ends are controller samples, which the
# run stops at too), 0.0137 s (neither the period nor a multiple of it: the
# integrator also stops at each step's end, so its steps differ from the
# run's; within 10 x rtol (1e-6) x 350 K = 3.5e-3 K and 1e-3 relative), a state serialized halfway and restored in
# a second instance (bit for bit, also under external control with the
# environment inputs stepped), the environment inputs reaching the plant, two instances
# on two threads (bit for bit), and the error paths through the logger.
# The FMI 3.0 FMU of Test 1 the same way: its rules, ldd, steps of 0.01 s and
# 0.37 s against the run, a serialized state restored bit for bit.
# usage: fmu.sh HYDROTHERM SOURCE_DIR FMU_IMPORTER TEST1.fmu BUILD_DIR DURATION_S
#               FMU3_IMPORTER TEST1_FMI3.fmu
set -u
. "$(dirname "$0")/lib.sh"
ht_test_init "$1" "$2"
ht_fail_fast
IMP=$3
FMU=$4
BUILD=$5
DUR=$6
IMP3=$7
FMU3=$8
PY=/usr/bin/python3
[ -s "$FMU" ] || fail "$FMU was not written"
cp "$FMU" "$tmp/Test1.fmu"
"$PY" "$src/tests/fmu_check.py" "$tmp/Test1.fmu" "$tmp/x" "$src/tests/fmu_vr.txt" || fail "fmu_check.py"
so="$tmp/x/binaries/linux64/Test1.so"
# the libraries: none from the build or source tree, the project's from the FMU
check_ldd() {
  local so=$1 dir
  dir=$(dirname "$so")
  deps=$(LD_LIBRARY_PATH= ldd "$so") || fail "ldd $so"
  echo "$deps" | grep -q "not found" && fail "ldd: $(echo "$deps" | grep "not found")"
  for d in "$BUILD" "$src"; do
    real=$(cd "$d" && pwd -P)
    echo "$deps" | grep -q -- "=> $real/" && fail "a library resolves into $real: $(echo "$deps" | grep -- "=> $real/")"
  done
  echo "$deps" | grep -q "libhydrotherm.so.0 => $dir/" || fail "libhydrotherm does not come from the FMU: $deps"
  echo "$deps" | grep -q "libht_cvode.so => $dir/" || fail "libht_cvode does not come from the FMU: $deps"
  echo "ldd (LD_LIBRARY_PATH empty): libhydrotherm and libht_cvode from the FMU's $(basename "$dir"), nothing from the build tree"
}
check_ldd "$so"
export LD_LIBRARY_PATH=

"$bin" run "$src/examples/thesis/test01.yaml" --set duration_s="$DUR" --out "$tmp/run.csv" \
  --metrics-json "$tmp/run.json" >"$tmp/run.log" 2>&1 || fail "hydrotherm run: $(cat "$tmp/run.log")"
for h in 0.01 0.37; do
  "$IMP" "$tmp/x" run "$h" "$DUR" "$tmp/fmu_$h.csv" >"$tmp/fmu_$h.txt" || fail "fmu_importer run $h: $(cat "$tmp/fmu_$h.txt")"
  "$PY" "$src/tests/fmu_compare.py" "$tmp/run.csv" "$tmp/run.json" "$tmp/fmu_$h.csv" "$tmp/fmu_$h.txt" \
    "Test 1 to $DUR s, steps of $h s" || fail "the FMU with steps of $h s differs from hydrotherm run"
done
# a step that is not a multiple of the period: extra stops of the integrator
short=$(awk -v d="$DUR" 'BEGIN {print d < 600 ? d : 600}')
if [ "$short" = "$DUR" ]; then # the run above is this one
  ln -s run.csv "$tmp/run_s.csv" && ln -s run.json "$tmp/run_s.json" || fail "ln -s"
else
  "$bin" run "$src/examples/thesis/test01.yaml" --set duration_s="$short" --out "$tmp/run_s.csv" \
    --metrics-json "$tmp/run_s.json" >"$tmp/run_s.log" 2>&1 || fail "hydrotherm run: $(cat "$tmp/run_s.log")"
fi
"$IMP" "$tmp/x" run 0.0137 "$short" "$tmp/fmu_0137.csv" >"$tmp/fmu_0137.txt" || fail "fmu_importer run 0.0137"
"$PY" "$src/tests/fmu_compare.py" "$tmp/run_s.csv" "$tmp/run_s.json" "$tmp/fmu_0137.csv" "$tmp/fmu_0137.txt" \
  "Test 1 to $short s, steps of 0.0137 s" 3.5e-3 1e-3 || fail "the FMU with steps of 0.0137 s"
half=$(awk -v d="$DUR" 'BEGIN {print d / 2}')
"$IMP" "$tmp/x" save 0.37 "$half" "$DUR" || fail "serialized state"
"$IMP" "$tmp/x" save 0.25 "$half" "$DUR" ext || fail "serialized state under external control"
"$IMP" "$tmp/x" threads 0.5 "$short" || fail "threads"
"$IMP" "$tmp/x" env 0.5 "$short" || fail "environment inputs"
"$IMP" "$tmp/x" errors || fail "errors"
# FMI 3.0
[ -s "$FMU3" ] || fail "$FMU3 was not written"
cp "$FMU3" "$tmp/Test1_3.fmu"
"$PY" "$src/tests/fmu_check.py" "$tmp/Test1_3.fmu" "$tmp/x3" "$src/tests/fmu_vr.txt" || fail "fmu_check.py (FMI 3.0)"
check_ldd "$tmp/x3/binaries/x86_64-linux/Test1.so"
for h in 0.01 0.37; do
  "$IMP3" "$tmp/x3" run "$h" "$DUR" "$tmp/fmu3_$h.csv" >"$tmp/fmu3_$h.txt" || fail "fmu3_importer run $h: $(cat "$tmp/fmu3_$h.txt")"
  "$PY" "$src/tests/fmu_compare.py" "$tmp/run.csv" "$tmp/run.json" "$tmp/fmu3_$h.csv" "$tmp/fmu3_$h.txt" \
    "FMI 3.0: Test 1 to $DUR s, steps of $h s" || fail "the FMI 3.0 FMU with steps of $h s differs from hydrotherm run"
done
"$IMP3" "$tmp/x3" save 0.37 "$half" "$DUR" || fail "FMI 3.0 serialized state"
echo "PASS"
