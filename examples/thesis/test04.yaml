# test04.yaml -- Frick (2007), Table 4.3 row 4; Figure A.4.
# Servo-solenoid valves, PID, sinusoidal reference, 8 kW heat input, 4 kW heat.
# Thesis (bench measurement): e_ss = 1.30 K, e_max = 3.0 K, P_avg = 95.15 W.
#
# Sine tests ran 3000 s and began with the engine at or just below its
# initial reference (T_e <= 322 K, chapter 4), hence 321.5 K (radiator 316 K).
# Disturbance window 1000-2000 s: the thesis chose durations so the system
# reaches steady state before, during and after the disturbance, and the
# figure's labels show those three segments; the window is the middle
# third of the 3000 s run.
# Ambient: the test cell stayed within 300-305 K; the default 302 K is used.
# Thermal set: Table 4.2 (C_engine 90.69 kJ/K, c_air 1005.7 J/(kg.K)) with the
# heater power of Table 4.3, not the M-file's (Q_in 11.29 kW, c_air 1046.7,
# ambient 298.7 K, C_e 96.85 kJ/K), which are those of the Figure 4.9 run
# (step_8V.yaml): 298.7 K is outside the 300-305 K the thesis gives for these
# tests, and 12/8 kW are the tests' stated heat.  docs/physics.md measures both.
name: test04
description: "Table 4.3 test 4: sine 322 + 1.11 sin(2 pi t/300 s) K, 8 kW, 4 kW heat"
duration_s: 3000
valve: servo
control: pid
T_engine0_K: 321.5
T_radiator0_K: 316
T_ref_offset_K: 322
T_ref_amplitude_K: 1.11
T_ref_period_s: 300
Q_in_W: 8000
v_ram_ms: 0
heat_disturbance:       # two more 2 kW heaters
  - {t_on_s: 1000, t_off_s: 2000, dQ_W: 4000}
