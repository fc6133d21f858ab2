#!/usr/bin/env bash
# lag_figure.sh -- the fan's speed lag against command frequency for the two
# rotor inertias (Figure 3.6's set-up: 5 + 3 sin(2 pi f t) V at 6890 kPa), as
# one figure: docs/lag_vs_freq_inertia.svg and its data docs/lag_vs_freq_inertia.csv.
#   bash bench/lag_figure.sh BUILD      (needs gnuplot)
set -euo pipefail
build=${1:?usage: lag_figure.sh BUILD}
here=$(cd "$(dirname "$0")/.." && pwd)
ht=$build/hydrotherm
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
f=0.1,0.2,0.5,1,2,5
"$ht" lag --actuator fan --sweep-freq --values $f --jobs 2 --csv "$tmp/a.csv" >/dev/null
"$ht" lag --actuator fan --sweep-freq --values $f --jobs 2 --set fan_assembly_inertia=1 --csv "$tmp/b.csv" >/dev/null
"$ht" lag --actuator fan --sweep-freq --values $f --jobs 2 --set fan_assembly_inertia=1 --set V_t_fan_m3=3e-4 \
  --csv "$tmp/c.csv" >/dev/null
out=$here/docs/lag_vs_freq_inertia
{
  echo "# hydrotherm lag --actuator fan --sweep-freq --values $f [--set ...]: lag_s per case"
  echo "freq_Hz,lag_model_J_s,lag_real_J_s,lag_real_J_0.3L_s"
  paste -d, <(tail -n +2 "$tmp/a.csv" | cut -d, -f1,2) <(tail -n +2 "$tmp/b.csv" | cut -d, -f2) \
    <(tail -n +2 "$tmp/c.csv" | cut -d, -f2)
} >"$out.csv"
gnuplot <<GP
set terminal svg size 720,440 font "DejaVu Sans,12"
set output "$out.svg"
set datafile separator ","
set logscale x
set xlabel "command frequency [Hz]"
set ylabel "speed lag behind the command [s]"
set key top right
set grid
set title "Fan lag, Figure 3.6 set-up (5 + 3 sin(2 pi f t) V, 6890 kPa)"
plot "$out.csv" skip 2 using 1:2 with linespoints lw 2 title "model inertia 1.13 kg cm^2, 36.9 L line", \
     "" skip 2 using 1:3 with linespoints lw 2 title "real assembly 1319 kg cm^2, 36.9 L line", \
     "" skip 2 using 1:4 with linespoints lw 2 title "real assembly, 0.3 L line", \
     "-" using 1:2 with points pt 7 ps 1.5 lc rgb "black" title "bench, Figure 3.6: 0.23 s at 1 Hz"
1,0.23
e
GP
echo "wrote $out.svg and $out.csv"
