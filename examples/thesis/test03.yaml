# test03.yaml -- Frick (2007), Table 4.3 row 3; Figure A.3.
# Servo-solenoid valves, PID, fixed reference, 8 kW heat input, 4 kW heat.
# Thesis (bench measurement): e_ss = 0.17 K, e_max = 3.9 K, P_avg = 82.18 W.
#
# Fixed set-point tests ran 2000 s with a warm-up: pump at its minimum
# command, fan off, until the engine reaches 322 K (about t = 200 s from
# about 304.5 K in Figure 4.11).
# Disturbance window 600-1100 s: the thesis chose durations so the system
# reaches steady state before, during and after the disturbance, and the
# figure's labels show those three segments.  The window ends 400 s before
# the last quarter (1500-2000 s) over which e_ss is taken, so the recovery
# from the disturbance (300-400 s in the model) is over by then.
# Ambient: the test cell stayed within 300-305 K; the default 302 K is used.
# Thermal set: Table 4.2 (C_engine 90.69 kJ/K, c_air 1005.7 J/(kg.K)) with the
# heater power of Table 4.3, not the M-file's (Q_in 11.29 kW, c_air 1046.7,
# ambient 298.7 K, C_e 96.85 kJ/K), which are those of the Figure 4.9 run
# (step_8V.yaml): 298.7 K is outside the 300-305 K the thesis gives for these
# tests, and 12/8 kW are the tests' stated heat.  docs/physics.md measures both.
name: test03
description: "Table 4.3 test 3: fixed 322 K, 8 kW, 4 kW heat"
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
heat_disturbance:       # two more 2 kW heaters
  - {t_on_s: 600, t_off_s: 1100, dQ_W: 4000}
