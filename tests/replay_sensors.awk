# replay_sensors.awk -- the sensors a simulated controller read, from a run's
# results CSV, as a `hydrotherm bench --io replay:` file.  The thermocouples:
# their lagged states (T_*_sensed_K) where the run has them (tau_thermocouple_s
# > 0), else the node temperatures.  The speed pick-ups read the speed's
# magnitude (docs/register-map.md): a poppet fan drawn back through its check
# valve reads positive.  Used by cli_one_controller.sh and cli_lqi.sh:
#   awk -F, -f tests/replay_sensors.awk RUN.csv > REPLAY.csv
function mag(x) { return x < 0 ? -x : x }
/^#/ { next } # the run's meta
!hdr { hdr = 1; for (i = 1; i <= NF; ++i) c[$i] = i
          te = ("T_engine_sensed_K" in c) ? "T_engine_sensed_K" : "T_engine_K"
          tr = ("T_radiator_sensed_K" in c) ? "T_radiator_sensed_K" : "T_radiator_K"
          print "t_s,T_engine_K,T_radiator_K,T_ambient_K,fan_rpm,pump_rpm"; next }
{ print $c["t_s"] "," $c[te] "," $c[tr] "," $c["T_amb_K"] "," mag($c["fan_rpm"]) "," mag($c["pump_rpm"]) }
