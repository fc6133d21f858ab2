#!/usr/bin/env bash
# cli_figures.sh BINARY SOURCE_DIR -- the figure of a run: run --plot titles it
# with the scenario's name, description and parameter set and shades its
# disturbance windows at the schedule's times; a bench log from the virtual
# bench (its '#' header lines, no power column) is drawn, a PNG of the
# terminal's size, titled from its '# scenario:' line, its heater window found
# in its Q_in_W column; a poppet run draws duties in place of valve commands.
set -uo pipefail
. "$(dirname "$0")/lib.sh"
ht_test_init "$1" "$2"
ht_fail_fast
. "$src/tests/vbench.sh"

# a scenario with a heat window and a ram-air window
cat >fig.yaml <<'EOF'
name: figtest
description: "figure test: 12 kW, +4 kW at 20-40 s, ram air 50-70 s"
duration_s: 90
T_engine0_K: 321
T_radiator0_K: 316
Q_in_W: 12000
heat_disturbance:
  - {t_on_s: 20, t_off_s: 40, dQ_W: 4000}
ram_air:
  - {t_on_s: 50, t_off_s: 70, v_kph: 35}
EOF

"$bin" run fig.yaml --set K_P=0.7 --out r.csv --plot r.png -q >out.txt 2>err.txt ||
  fail "run --plot: $(cat err.txt)"
[ -s r.png ] && [ -s r.gp ] || fail "run --plot: no r.png / r.gp"
# the windows at the schedule's times, shaded across all panels (set before the panels)
grep -q "^set object 1 rect from 20, graph 0 to 40, graph 1 behind" r.gp ||
  fail "run --plot: no heat window at 20-40 s in r.gp: $(grep object r.gp)"
grep -q "^set object 2 rect from 50, graph 0 to 70, graph 1 behind" r.gp ||
  fail "run --plot: no ram-air window at 50-70 s in r.gp: $(grep object r.gp)"
[ "$(grep -n '^set object' r.gp | tail -1 | cut -d: -f1)" -lt "$(grep -n '^set multiplot' r.gp | cut -d: -f1)" ] ||
  fail "the windows are not set before the panels (they would not shade all of them)"
grep -q "'heat +4 kW'" r.gp || fail "run --plot: no 'heat +4 kW' label"
grep -q "'ram air 9.72 m/s'" r.gp || fail "run --plot: no 'ram air 9.72 m/s' label"
# the title: name, description, parameter set
grep -q "^set label 101 'figtest: figure test: 12 kW, +4 kW at 20-40 s, ram air 50-70 s'" r.gp ||
  fail "run --plot: the title is not the scenario's: $(grep 'label 101' r.gp)"
grep -q "^set label 102 'parameter set: thesis bench + --set K_P=0.7'" r.gp ||
  fail "run --plot: no parameter set in the title: $(grep 'label 102' r.gp)"
# the panels of a servo run, the heater power on the valves' right axis, degC
for title in 'Temperatures' 'Tracking error' 'Actuator speeds' 'Valve commands and heater power' \
  'Hydraulic power'; do
  grep -q "^set title '$title'" r.gp || fail "run --plot: no panel '$title'"
done
grep -q "^set ylabel 'Valve command \[V\]'" r.gp || fail "a servo run: no valve commands"
# the script reads columns by number: the CSV's number of a column
colno() { grep -v '^#' "$1" | head -1 | tr ',' '\n' | grep -nx "$2" | cut -d: -f1; }
k=$(colno r.csv Q_in_W)
grep -q "^#   $k Q_in_W\$" r.gp || fail "the script does not name column $k Q_in_W"
grep -q "using 1:(\\\$$k \* 0.001) with lines .* axes x1y2" r.gp || fail "no heater power in kW on the right"
grep -q "set link y2 via y - 273.15" r.gp || fail "no degC axis"

# the windows the CSV's columns give, without the scenario: the same
"$bin" plot r.csv -o c.png >/dev/null 2>err.txt || fail "plot r.csv: $(cat err.txt)"
grep -q "^set object 1 rect from 20, graph 0 to 40" c.gp || fail "plot r.csv: no heat window from Q_in_W"
grep -q "^set object 2 rect from 50, graph 0 to 70" c.gp || fail "plot r.csv: no ram window from v_ram_ms"

# a bench log from the virtual bench, lock-step on loopback
PORT=$(ht_free_port)
"$bin" virtual-bench fig.yaml --listen "127.0.0.1:$PORT" --lockstep 2>vb.err &
PIDS+=($!)
ht_vbench_wait vb.err || fail "the virtual bench did not listen: $(cat vb.err)"
"$bin" bench fig.yaml --io "modbus-tcp://127.0.0.1:$PORT" --lockstep --out log.csv >bench.out 2>&1 ||
  fail "bench: $(cat bench.out)"
head -1 log.csv | grep -q '^#' || fail "the bench log has no '#' header lines"
"$bin" plot log.csv -o log.png >out.txt 2>err.txt || fail "plot of a bench log: $(cat err.txt)"
[ -s log.png ] && [ -s log.gp ] || fail "plot of a bench log: no log.png / log.gp"
# a PNG of the terminal's size: the IHDR's width and height (bytes 17-24)
size=$(od -An -tu1 -j16 -N8 log.png | awk '{ printf "%dx%d", ($1*2^24+$2*2^16+$3*2^8+$4), ($5*2^24+$6*2^16+$7*2^8+$8) }')
[ "$size" = "1300x1500" ] || fail "log.png is $size, expected 1300x1500"
grep -q "^set label 101 'figtest[': ]" log.gp || fail "the bench log's title is not its '# scenario:' line"
grep -q "^set object 1 rect from 20, graph 0 to 40" log.gp || fail "the bench log: no heat window"
grep -q "^set title 'Hydraulic power'" log.gp && fail "the bench log has no power column, yet a power panel"
grep -q "^set title 'Valve commands and heater power'" log.gp || fail "the bench log: no valve panel"

# a poppet run: duties in place of valve commands
"$bin" run "$src/examples/thesis/test11.yaml" --set duration_s=60 --out p.csv --plot p.png -q \
  >/dev/null 2>err.txt || fail "poppet run --plot: $(cat err.txt)"
grep -q "^set ylabel 'Poppet duty \[-\]'" p.gp || fail "a poppet run: no duty axis"
k=$(colno p.csv duty_fan)
grep -q "^#   $k duty_fan\$" p.gp && grep -q "using 1:$k with lines" p.gp || fail "a poppet run: no fan duty"
k=$(colno p.csv u_fan_V)
grep -q "using 1:$k with lines" p.gp && fail "a poppet run draws the (zero) valve commands"
echo PASS
