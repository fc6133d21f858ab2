#!/usr/bin/env bash
# cli_linearize.sh -- `hydrotherm linearize`: the JSON keys of the linear model with
# consistent shapes, eigenvalues all stable at an open-loop rest point, the
# --inputs/--outputs selection, and bad input (exit 2, one line, no file).
# usage: cli_linearize.sh HYDROTHERM_BINARY SOURCE_DIR
set -u
. "$(dirname "$0")/lib.sh"
ht_test_init "$1" "$2"

"$bin" linearize "$src/examples/thesis/test01.yaml" --steady --set u_fan0_V=5 --set u_pump0_V=5 --out lin.json >out.txt || fail "steady: exit $?"
grep -q '^eigenvalues:' out.txt || fail "no eigenvalue table: $(cat out.txt)"
"$HT_PY" - <<'PY' || fail "lin.json: keys or shapes"
import json
d = json.load(open("lin.json"))
for k in ["A", "B", "C", "D", "states", "inputs", "outputs", "eigenvalues", "operating_point"]:
    assert k in d, k
nx, nu, ny = len(d["states"]), len(d["inputs"]), len(d["outputs"])
assert [i["name"] for i in d["inputs"]] == ["u_fan_V", "u_pump_V", "Q_in_W", "v_ram_ms"]
assert len(d["A"]) == nx and all(len(r) == nx for r in d["A"])
assert len(d["B"]) == nx and all(len(r) == nu for r in d["B"])
assert len(d["C"]) == ny and all(len(r) == nx for r in d["C"])
assert len(d["D"]) == ny and all(len(r) == nu for r in d["D"])
assert len(d["eigenvalues"]) == nx
names = [s["name"] for s in d["states"]]
assert all(e["state"] in names and e["re"] < 0 for e in d["eigenvalues"])
assert not any("angle" in n for n in names)  # rigid rotors: the angles enter nothing
assert d["operating_point"]["max_rel_rate_per_s"] < 1e-6
PY

"$bin" linearize --inputs Q_in_W,T_amb_K --outputs T_engine_K,power_fan_W --at-time 10 --out l2.json >/dev/null ||
  fail "--inputs/--outputs: exit $?"
"$HT_PY" -c "
import json; d = json.load(open('l2.json'))
assert [i['name'] for i in d['inputs']] == ['Q_in_W', 'T_amb_K']
assert [o['name'] for o in d['outputs']] == ['T_engine_K', 'power_fan_W']
assert d['operating_point']['t_s'] == 10
" || fail "l2.json"

bad() {
  local want=$1; shift
  "$bin" linearize "$@" --out bad.json >/dev/null 2>err.txt
  local st=$?
  [ "$st" -eq "$want" ] || fail "linearize $*: exit $st, expected $want"
  [ "$(wc -l <err.txt)" -eq 1 ] || fail "linearize $*: stderr not one line: $(cat err.txt)"
  [ ! -e bad.json ] || fail "linearize $*: wrote a file"
  rm -f bad.json
}
bad 2 --inputs u_fan_V,nope
bad 2 --outputs no_such_signal
bad 2 --steady --at-time 5
bad 2 --at-time -1
bad 2 --set nokey=1
"$bin" linearize --out lin.mat >/dev/null || fail "--out lin.mat: exit $?"
head -c 10 lin.mat | grep -q "^MATLAB 5.0" || fail "lin.mat is not a MAT v5 file"
"$bin" linearize --out lin.txt >/dev/null 2>err.txt; [ $? -eq 2 ] && [ ! -e lin.txt ] || fail "--out lin.txt accepted"

# the scenario's own fixed commands (0 V: pump and fan stopped) leave 12 kW with no way out:
# no rest, and the message names the state that keeps moving (exit 1, no file)
"$bin" linearize "$src/examples/thesis/test01.yaml" --steady --t-max 500 --out nr.json >/dev/null 2>err.txt
st=$?
[ $st -eq 1 ] && [ ! -e nr.json ] || fail "no rest: exit $st, expected 1 and no file"
grep -q "did not come to rest within 500 s.*temperature of node engine = .* K still changing by 0.13[0-9]* K/s at t = 500 s" err.txt ||
  fail "no rest: the message does not name the engine's rising temperature: $(cat err.txt)"

[ "$fails" -eq 0 ] && echo "cli_linearize: all passed"
exit "$fails"
