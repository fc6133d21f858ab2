# step_8V.yaml -- Frick (2007), Figure 4.9: thermal response to an open-loop
# 8 V step on both servo valves after a warm-up.
#
# 0-300 s: warm-up, pump valve at 2 V (about 450 rpm in the thesis), fan off;
# from 300 s: 8 V on both valves (Figures 4.7/4.8 give fan ~955 rpm at
# ~2.86 MPa and pump ~1290 rpm at ~1.27 MPa for that step).
# The thermal values are those of the Appendix C M-file that produced the
# simulated curves of Figure 4.9 (inch-pound units converted to SI):
#   C_e  = 51 BTU/degF          -> C_engine_JK 96850 (Table 4.2 says 90.69 kJ/K)
#   Q_in = 10.7 BTU/s           -> Q_in_W 11290 (the bench ran at 12 kW)
#   cp_a = 0.25 BTU/(lbm.degF)  -> c_air_JkgK 1046.7
#   Tinf = 78 degF              -> T_amb_K 298.7
# Both temperatures start at 305 K, where the figure starts.
# Thermal set: the M-file's (above), because Figure 4.9 compares that model
# with the bench; the campaign tests (test01-20.yaml) use Table 4.2 with the
# tests' own heat and ambient (docs/physics.md: the choice and its measurements).
name: step_8V
description: "Figure 4.9: warm-up with the pump at 2 V and the fan off, then 8 V on both valves at 300 s"
duration_s: 1000
control: open_loop
valve: servo
T_engine0_K: 305
T_radiator0_K: 305
T_amb_K: 298.7
u_fan0_V: 0
u_pump0_V: 2
commands:
  - {t_s: 0, u_fan_V: 0, u_pump_V: 2}
  - {t_s: 300, u_fan_V: 8, u_pump_V: 8}
params:
  C_engine_JK: 96850
  Q_in_W: 11290
  c_air_JkgK: 1046.7
