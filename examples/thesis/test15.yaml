# test15.yaml -- Frick (2007), Table 4.4 row 15; Figure B.5.
# Solenoid poppet valves (1 Hz PWM on the fan), PID, fixed reference, 12 kW heat input, 35 kph ram air.
# Thesis (bench measurement): e_ss = 0.40 K, e_max = 3.8 K, P_avg = 93.36 W.
# Same profile as test05.yaml (Table 4.3 row 5): reference, heat and
# disturbance windows copied from it.
#
# Poppet runs: the PID output is the duty of a 1 Hz pulse on one fan poppet
# (footnote 2 gains K_f_fan_poppet, K_P_poppet, K_I_poppet, K_D_poppet are the
# defaults); the pump's poppets stay open (duty_pump = 1).
# fan_assembly_inertia: 1 -- the fan must freewheel on its inertia through the
# check valve while its poppet is shut (ch. 2).  With the model's 1.13 kg.cm^2
# the freewheel time constant J/B is about 2 ms, so the model fan would stop
# within every off-time; the real assembly (1/2 M R^2 = 1319 kg.cm^2, ch. 3)
# gives J/B of about 2.5 s, which is what carries the fan through a pulse.
# pump_open_rad_s: 62.8319 (600 rpm) -- the thesis held the pump at 600 rpm
# with its poppets open.  The supply pressure that does so is solved from the
# steady state of the open pump circuit under the run's own loads
# (ht_circuit_open_supply): p_L carries the load through D, the poppet passes
# D w + p_L/R_i.  On the built-in defaults that is 891.5 kPa (p_L = B w / D =
# 589.3 kPa, 302.2 kPa across the poppet); under a parameter overlay with other
# pump loads (an earlier examples/thesis/bench.yaml: 556 kPa) it follows them, so the
# pump runs at 600 rpm with either set.
#
# Fixed set-point tests ran 2000 s with a warm-up: fan off (here the pump
# runs at 600 rpm throughout), until the engine reaches 322 K (about t = 200 s from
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
name: test15
description: "Table 4.4 test 15: fixed 322 K, 12 kW, 35 kph ram air, poppet valves"
duration_s: 2000
valve: poppet
# The valves' shortest detectable pulse (chapter 4: it "was allowing fan speeds
# of up to 350 RPM"): 0.22 s is the pulse that gives a fan peak of 350 rpm on
# the built-in defaults (open loop, real fan inertia, the M-file's viscous fan
# load; see docs/poppet-and-lag.md); a parameter set with another fan load
# carries its own (examples/thesis/bench.yaml: 0.0385 s, bench/min_pulse.sh).
pwm_min_pulse_s: 0.22
control: pid
fan_assembly_inertia: 1
pump_open_rad_s: 62.8319
T_engine0_K: 304.5
T_radiator0_K: 304.5
T_ref_offset_K: 322
T_ref_amplitude_K: 0
T_ref_period_s: 300
Q_in_W: 12000
v_ram_ms: 0
ram_air:                # about 35 kph of ram air
  - {t_on_s: 600, t_off_s: 1100, v_kph: 35}
