# replay_compare.awk -- a simulated run's results CSV (first file) against a
# `hydrotherm bench` log (second file), row by row: the valve commands, the
# heater power, the duties and the four coil outputs.  A column the run does
# not have is skipped.  Prints "ns nb compared differ first-difference".
# The run's rows are read along with the log's (getline), not kept.
# Used by cli_one_controller.sh and cli_lqi.sh:
#   awk -F, -f tests/replay_compare.awk RUN.csv BENCH_LOG.csv
function near(a, b,   d, m) { d = a - b; if (d < 0) d = -d; m = (a < 0 ? -a : a); return d <= 1e-6 + 1e-5 * m }
# the run's next data row split into r[] (its header into sc[] first); 0 at its end
function sim_row(   line) {
  while ((getline line < run) > 0) {
    if (line ~ /^#/) continue # the run's meta
    nr = split(line, r, ",")
    if (!hs) { for (i = 1; i <= nr; ++i) sc[r[i]] = i; hs = 1; continue }
    ns++
    return 1
  }
  return 0
}
BEGIN {
  # the same signals by their results-CSV and bench-log names
  np = split("u_fan_V u_pump_V Q_in_W duty_fan duty_pump coil1_fan coil2_fan coil1_pump coil2_pump", sp, " ")
  split("u_fan_V u_pump_V Q_in_W duty_fan duty_pump coil_fan_1 coil_fan_2 coil_pump_1 coil_pump_2", bp, " ")
  run = ARGV[1]
  ARGV[1] = ""
  sim_row() # its header and its first data row (ns = 1) or none (ns = 0)
}
/^#/ { next } # the bench log's meta
!hb { for (i = 1; i <= NF; ++i) bc[$i] = i; hb = 1; next }
{
  nb++
  if (ns < nb && !sim_row()) split("", r) # the run has fewer rows: this row against empty cells
  for (p = 1; p <= np; ++p) {
    if (!(sp[p] in sc)) continue
    cmp++
    if (!near(r[sc[sp[p]]], $bc[bp[p]])) {
      bad++
      if (!first) first = sprintf("t=%s %s sim %s bench %s", $bc["t_s"], sp[p], r[sc[sp[p]]], $bc[bp[p]])
    }
  }
}
END { while (sim_row()); printf "%d %d %d %d %s\n", ns, nb, cmp, bad, first }
