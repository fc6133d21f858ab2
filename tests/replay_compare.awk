# replay_compare.awk -- a simulated run's results CSV (first file) against a
# `hydrotherm bench` log (second file), row by row: the valve commands, the
# heater power, the duties and the four coil outputs.  A column the run does
# not have is skipped.  Prints "ns nb compared differ first-difference".
# Used by cli_one_controller.sh and cli_lqi.sh:
#   awk -F, -f tests/replay_compare.awk RUN.csv BENCH_LOG.csv
function near(a, b,   d, m) { d = a - b; if (d < 0) d = -d; m = (a < 0 ? -a : a); return d <= 1e-6 + 1e-5 * m }
BEGIN {
  # the same signals by their results-CSV and bench-log names
  np = split("u_fan_V u_pump_V Q_in_W duty_fan duty_pump coil1_fan coil2_fan coil1_pump coil2_pump", sp, " ")
  split("u_fan_V u_pump_V Q_in_W duty_fan duty_pump coil_fan_1 coil_fan_2 coil_pump_1 coil_pump_2", bp, " ")
}
FNR == 1 { file++ }
/^#/ { next } # the '#' lines of both files (the run's meta, the bench log's)
file == 1 && !hs { for (i = 1; i <= NF; ++i) sc[$i] = i; hs = 1; next }
file == 1 { ns++; for (p = 1; p <= np; ++p) if (sp[p] in sc) v[ns, p] = $sc[sp[p]]; next }
file == 2 && !hb { for (i = 1; i <= NF; ++i) bc[$i] = i; hb = 1; next }
file == 2 {
  nb++
  for (p = 1; p <= np; ++p) {
    if (!(sp[p] in sc)) continue
    cmp++
    if (!near(v[nb, p], $bc[bp[p]])) {
      bad++
      if (!first) first = sprintf("t=%s %s sim %s bench %s", $bc["t_s"], sp[p], v[nb, p], $bc[bp[p]])
    }
  }
}
END { printf "%d %d %d %d %s\n", ns, nb, cmp, bad, first }
