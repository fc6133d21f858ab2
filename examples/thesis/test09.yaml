# test09.yaml -- Frick (2007), Table 4.3 row 9; Figure A.9.
# Servo-solenoid valves, PID, fixed reference, 8 kW heat input, no disturbance.
# Thesis (bench measurement): e_ss = 0.18 K, e_max = 3.4 K, P_avg = 57.64 W.
#
# Fixed set-point tests ran 2000 s with a warm-up: pump at its minimum
# command, fan off, until the engine reaches 322 K (about t = 200 s from
# about 304.5 K in Figure 4.11).
# Ambient: the test cell stayed within 300-305 K; the default 302 K is used.
# Thermal set: Table 4.2 (C_engine 90.69 kJ/K, c_air 1005.7 J/(kg.K)) with the
# heater power of Table 4.3, not the M-file's (Q_in 11.29 kW, c_air 1046.7,
# ambient 298.7 K, C_e 96.85 kJ/K), which are those of the Figure 4.9 run
# (step_8V.yaml): 298.7 K is outside the 300-305 K the thesis gives for these
# tests, and 12/8 kW are the tests' stated heat.  docs/physics.md measures both.
name: test09
description: "Table 4.3 test 9: fixed 322 K, 8 kW, no disturbance"
duration_s: 2000
valve: servo
control: pid
T_engine0_K: 304.5
T_radiator0_K: 304.5
T_ref_offset_K: 322
T_ref_amplitude_K: 0
T_ref_period_s: 300
Q_in_W: 8000
v_ram_ms: 0
