#!/usr/bin/env bash
# cli_physics_keys.sh -- the physics keys of docs/physics.md (k_ram, K_quad_*_Nms2,
# tau_thermocouple_s, radiator_method, UA_out_WK, heater_efficiency) from the
# command line: each at its default gives the same bytes as a run that does
# not name it; away from it the run changes where it should (ram air; the
# sensed columns); `linearize` names the thermocouple states and their 1 s
# poles; out-of-range values exit 2.
# usage: cli_physics_keys.sh HYDROTHERM_BINARY SOURCE_DIR
set -u
. "$(dirname "$0")/lib.sh"
ht_test_init "$1" "$2"

# Test 15 to 800 s: the warm-up and 200 s of the ram air (600-1100 s)
t15="$src/examples/thesis/test15.yaml"
common=(--set duration_s=800 --every 50 -q)
"$bin" run "$t15" "${common[@]}" --out plain.csv >/dev/null 2>&1 || fail "plain run: exit $?"
"$bin" run "$t15" "${common[@]}" --set k_ram=1 --set tau_thermocouple_s=0 --set K_quad_fan_Nms2=0 \
  --set K_quad_pump_Nms2=0 --set radiator_method=inlet --set UA_out_WK=0 --set heater_efficiency=1 \
  --out named.csv >/dev/null 2>&1 || fail "named defaults: exit $?"
cmp -s <(grep -v '^#' plain.csv) <(grep -v '^#' named.csv) || fail "the keys at their defaults change the results"
"$bin" run "$t15" "${common[@]}" --set k_ram=0.2 --out kram.csv >/dev/null 2>&1 || fail "k_ram=0.2: exit $?"
"$HT_PY" - <<'PY' || fail "k_ram=0.2: expected the same warm-up and less ram air after 600 s"
import csv
a = {float(r["t_s"]): r for r in csv.DictReader(l for l in open("plain.csv") if l[0] != "#")}
b = {float(r["t_s"]): r for r in csv.DictReader(l for l in open("kram.csv") if l[0] != "#")}
assert a.keys() == b.keys()
for t in a:
    ma, mb = float(a[t]["m_air_kgs"]), float(b[t]["m_air_kgs"])
    if t < 600:
        assert a[t] == b[t], t            # no ram air yet: identical rows
    elif t >= 610:
        assert float(b[t]["v_ram_ms"]) > 9 and mb < ma, (t, ma, mb)
PY

# the thermocouple lag: two more columns, and the sensed temperature lags a warming engine
"$bin" run "${common[@]}" --set duration_s=100 --set tau_thermocouple_s=1 --out tc.csv >/dev/null 2>&1 ||
  fail "tau_thermocouple_s=1: exit $?"
"$HT_PY" - <<'PY' || fail "tau_thermocouple_s=1: sensed columns"
import csv
rows = list(csv.DictReader(l for l in open("tc.csv") if l[0] != "#"))
r = rows[-1]
assert "T_engine_sensed_K" in r and "T_radiator_sensed_K" in r
lag = float(r["T_engine_K"]) - float(r["T_engine_sensed_K"])
assert 0.01 < lag < 0.5, lag                  # about the warm-up rate times 1 s
PY
grep -v '^#' plain.csv | head -1 | grep -q sensed && fail "the default run has sensed columns"

"$bin" linearize --steady --set tau_thermocouple_s=1 --set control=1 --set u_fan0_V=5 --set u_pump0_V=5 \
  --out lin.json >lin.txt || fail "linearize with the lag: exit $?"
"$HT_PY" - <<'PY' || fail "linearize: the thermocouple states and their poles"
import json
d = json.load(open("lin.json"))
names = [s["name"] for s in d["states"]]
for n in ("engine", "radiator"):
    assert "sensed temperature of node " + n in names, names
assert sum(1 for e in d["eigenvalues"] if abs(e["re"] + 1.0) < 1e-6 and abs(e.get("im", 0.0)) < 1e-9) == 2
PY

for bad in k_ram=1.5 k_ram=-0.1 tau_thermocouple_s=-1 K_quad_fan_Nms2=-1; do
  "$bin" run --set "$bad" --out bad.csv >bad.txt 2>&1
  rc=$?
  [ "$rc" = 2 ] || fail "--set $bad: exit $rc, expected 2"
  [ "$(wc -l <bad.txt)" -le 2 ] || fail "--set $bad: more than a line: $(cat bad.txt)"
  [ -e bad.csv ] && fail "--set $bad: wrote a results file"
  rm -f bad.csv
done

[ "$fails" = 0 ] && echo "cli_physics_keys: all passed"
exit $((fails > 0))
