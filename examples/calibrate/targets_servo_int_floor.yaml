# targets_servo_int_floor.yaml -- the servo set of targets_servo_loop_gain.yaml with the PID
# integrator floor int_min fitted to Figure 4.11's fan delay (fan_delay1) instead of fixed at
# -1.5 V; the initial values are examples/thesis/bench.yaml's (the gain-fitted set).
# The bench parameter set: fitted to the thesis's servo-valve
# measurements only (Frick 2007), so that the poppet tests 11-20 (Table 4.4) can
# validate it.  What is fitted and why:
#   eps, Q_out_W           the heat balance (Test 1's fan at ~600 rpm; the model with
#                          Table 4.2 gives 621 with eq. 2.36 as printed, 797 with eps on
#                          the radiator node; docs/physics.md)
#   K_quad_*               the rotors' loads, taken as purely quadratic (fixed: B = 0;
#                          fan aerodynamics, centrifugal pump): the 8 V step pins
#                          K w^2 = D p at one speed, Table 4.3's power the speeds below it
#   k_ram                  the ram-air coupling (tests 5-8)
#   V_t_fan_m3, V_t_pump_m3  the compressed line volumes (Figure 3.6's lags; the fan
#                          with its real inertia, fixed below, so its lag comes from the
#                          rotor and the line stays stiff enough for the poppet pulses)
#   heater_efficiency      the share of the heaters' power that reaches the coolant
#   T_amb_fig49            Figure 4.9's day's cell air (its runs only)
# The radiator is eq. (2.36) as the thesis prints it: eps on the coolant's inlet
# temperature, T_e - T_amb (radiator_method 3, docs/physics.md); Figure 4.9's
# M-file curve is the same model's (fig4_9_mfile_inlet.csv).
# The conditions are the tests' own (Table 4.3: 12/8 kW, 4 kW, 35 kph); Figure 4.9's
# runs take the heaters' nominal 12 kW with Table 4.2's c_air and C_engine, and
# their own day's ambient T_amb_fig49.
# sigma: Table 4.3 prints e_ss to 0.01 K on one run: 0.1 K; e_max 0.5 K; P_avg 10 %;
# "about 600 and 800 rpm": 50 rpm; Figures 4.7/4.8: the M-file matched the bench
# within 1.6 % / 1.0 % (speeds) and 0.3 % / 0.2 % (pressures): 2 %; Figure 4.9: the
# M-file is within 1.6 K of the bench, so 0.8 K on the project's re-run of the M-file;
# Figure 3.6's lags read to 0.01 s.
#   hydrotherm calibrate examples/calibrate/targets_servo_int_floor.yaml --out bench_int_floor.yaml --report r.json --jobs 2
name: bench_servo
description: "bench parameter set from the servo-valve tests (Table 4.3, Figs 3.6, 4.7-4.9)"
parameters:
  eps:              {lo: 0.3, hi: 1.0, initial: 0.5792}
  Q_out_W:          {lo: 0, hi: 6000, initial: 983}
  K_quad_fan_Nms2:  {lo: 1e-4, hi: 3e-3, log: true, initial: 5.312e-4}
  K_quad_pump_Nms2: {lo: 1e-5, hi: 5e-4, log: true, initial: 7.061e-5}
  k_ram:            {lo: 0, hi: 1, initial: 0.0176}
  V_t_fan_m3:       {lo: 1e-5, hi: 0.5, log: true, initial: 4.70e-4}
  V_t_pump_m3:      {lo: 1e-3, hi: 0.5, log: true, initial: 0.01145}
  # the share of the heaters' rated power that reaches the coolant: the M-file's
  # modeller gave 10.7 BTU/s for the 12 kW heaters (0.94, docs/physics.md); a
  # factor, unlike Q_out, scales the 8 kW tests' heat as it does the 12 kW ones'
  heater_efficiency: {lo: 0.5, hi: 1.0, initial: 0.880}
  # the controller's error scale: 1 reads the error in K, 1.8 in degF (the
  # footnote gains' set point of 120); the fit chooses, with room past both
  error_scale:      {lo: 0.5, hi: 2.5, initial: 0.923}
  # the bench's PID integrator floor, fitted to the one measurement that sees it:
  # Figure 4.11's fan came on "approximately 15 second[s]" after the engine
  # reached its set point, which the thesis puts down to integrator wind-up
  # (fan_delay1 below).  Fixed by hand at -1.5 V it held the gain-fitted set's
  # fan off 26.3 s; free without that measurement it ran to -10 V to lift
  # P_avg (docs/physics.md, "The integrator's lower saturation on the bench")
  int_min:          {lo: -5, hi: 0, initial: -0.6}
  # Figure 4.9's day: its cell air, which the M-file took as 78 degF (298.7 K),
  # fitted for that day's runs alone (only:), beside the fixed Table 4.3 cell
  # below.  Held at 298.7 K it pulled the whole set (docs/fidelity.md, "What had
  # pulled the fit").  Its targets are the M-file's re-run, so the fitted value absorbs the
  # model's distance from the M-file as much as that day's weather (on the
  # shipped set it lies below both 298.7 K and Table 4.3's 300-305 K)
  T_amb_fig49:      {key: T_amb_K, lo: 295, hi: 310, initial: 296.01, only: [fan8V, pump8V, pfan8V, ppump8V, pump2V, Te49, Tr49]}
fixed:
  # eq. (2.36) as printed: the air takes eps m_a c_a (T_e - T_amb), with the
  # coolant's inlet temperature, as eq. (2.9) defines eps (docs/physics.md).
  # The reading of the earlier sets, eps on the radiator node (0), fitted this
  # file to a cost of 154.7 against 171.6 here, but held out the poppet tests
  # far worse (docs/fidelity.md, "Eq. (2.36) read as printed")
  radiator_method: 3
  # the rotors' loads purely quadratic (fan aerodynamics, centrifugal pump):
  # the 8 V step pins K w^2 = D p at one speed; the M-file's viscous B is off
  B_fan_Nms_rad: 0
  B_pump_Nms_rad: 0
  # one fan on the bench: its real assembly inertia (1/2 M R^2 = 1319 kg.cm^2,
  # chapter 3) in every run, servo and poppet alike; the fan's lag then comes
  # from the inertia, as the thesis's Figure 3.6 study says, not from the line
  fan_assembly_inertia: 1
  # Figure D.9's unity-gain low pass on each sensed temperature sat in the loop
  # the bench ran (docs/physics.md)
  tau_thermocouple_s: 1
  # the test cell's air during Table 4.3's tests, which the thesis gives only as
  # "within 300-305 K" (Test 1's fan moves about 30 rpm per K): fitted inside
  # those bounds it ran to the lower one (cost 625.7 -> 237.5 at 300.0002 K,
  # interrupted after 11 iterations while it crept along the bound; the previous
  # set at 302 K ended at 399.9), so it is fixed at 300 K.  Figure 4.9's runs
  # have their own day's ambient, T_amb_fig49 above.
  T_amb_K: 300
  # the poppet valves' shortest pulse, for the held-out poppet runs only (no
  # servo run pulses): the thesis gives it as the pulse that "was allowing fan
  # speeds of up to 350 RPM"; on this set's fan that is 0.0385 s
  # (bash bench/min_pulse.sh build examples/thesis/bench.yaml, rerun after a
  # refit).  The poppet scenarios' 0.22 s is that pulse on the built-in
  # defaults' viscous fan load; on this set it gives a 677 rpm peak
  pwm_min_pulse_s: 0.0385
measurements:
  # Table 4.3, servo tests 1-10
  - {name: ess1, scenario: ../thesis/test01.yaml, metric: ess_K, target: 0.15, sigma: 0.1}
  - {name: emax1, scenario: ../thesis/test01.yaml, metric: emax_K, target: 4.8, sigma: 0.5}
  - {name: pavg1, scenario: ../thesis/test01.yaml, metric: pavg_W, target: 159.13, sigma: 15.91}
  - {name: ess2, scenario: ../thesis/test02.yaml, metric: ess_K, target: 1.2, sigma: 0.1}
  - {name: emax2, scenario: ../thesis/test02.yaml, metric: emax_K, target: 4.1, sigma: 0.5}
  - {name: pavg2, scenario: ../thesis/test02.yaml, metric: pavg_W, target: 160.47, sigma: 16.05}
  - {name: ess3, scenario: ../thesis/test03.yaml, metric: ess_K, target: 0.17, sigma: 0.1}
  - {name: emax3, scenario: ../thesis/test03.yaml, metric: emax_K, target: 3.9, sigma: 0.5}
  - {name: pavg3, scenario: ../thesis/test03.yaml, metric: pavg_W, target: 82.18, sigma: 8.22}
  - {name: ess4, scenario: ../thesis/test04.yaml, metric: ess_K, target: 1.3, sigma: 0.1}
  - {name: emax4, scenario: ../thesis/test04.yaml, metric: emax_K, target: 3.0, sigma: 0.5}
  - {name: pavg4, scenario: ../thesis/test04.yaml, metric: pavg_W, target: 95.15, sigma: 9.52}
  - {name: ess5, scenario: ../thesis/test05.yaml, metric: ess_K, target: 0.2, sigma: 0.1}
  - {name: emax5, scenario: ../thesis/test05.yaml, metric: emax_K, target: 4.7, sigma: 0.5}
  - {name: pavg5, scenario: ../thesis/test05.yaml, metric: pavg_W, target: 111.18, sigma: 11.12}
  - {name: ess6, scenario: ../thesis/test06.yaml, metric: ess_K, target: 1.2, sigma: 0.1}
  - {name: emax6, scenario: ../thesis/test06.yaml, metric: emax_K, target: 4.0, sigma: 0.5}
  - {name: pavg6, scenario: ../thesis/test06.yaml, metric: pavg_W, target: 134.15, sigma: 13.42}
  - {name: ess7, scenario: ../thesis/test07.yaml, metric: ess_K, target: 0.2, sigma: 0.1}
  - {name: emax7, scenario: ../thesis/test07.yaml, metric: emax_K, target: 3.6, sigma: 0.5}
  - {name: pavg7, scenario: ../thesis/test07.yaml, metric: pavg_W, target: 79.94, sigma: 7.99}
  - {name: ess8, scenario: ../thesis/test08.yaml, metric: ess_K, target: 1.2, sigma: 0.1}
  - {name: emax8, scenario: ../thesis/test08.yaml, metric: emax_K, target: 3.4, sigma: 0.5}
  - {name: pavg8, scenario: ../thesis/test08.yaml, metric: pavg_W, target: 84.26, sigma: 8.43}
  - {name: ess9, scenario: ../thesis/test09.yaml, metric: ess_K, target: 0.18, sigma: 0.1}
  - {name: emax9, scenario: ../thesis/test09.yaml, metric: emax_K, target: 3.4, sigma: 0.5}
  - {name: pavg9, scenario: ../thesis/test09.yaml, metric: pavg_W, target: 57.64, sigma: 5.76}
  - {name: ess10, scenario: ../thesis/test10.yaml, metric: ess_K, target: 1.2, sigma: 0.1}
  - {name: emax10, scenario: ../thesis/test10.yaml, metric: emax_K, target: 4.3, sigma: 0.5}
  - {name: pavg10, scenario: ../thesis/test10.yaml, metric: pavg_W, target: 72.18, sigma: 7.22}
  # Test 1's steady speeds (thesis text after Figure 4.13: about 600 and 800 rpm)
  - {name: fan1, scenario: ../thesis/test01.yaml, metric: mean, signal: fan_rpm, window: [1500, 2000], target: 600, sigma: 50}
  - {name: pump1, scenario: ../thesis/test01.yaml, metric: mean, signal: pump_rpm, window: [1500, 2000], target: 800, sigma: 50}
  # Figure 4.11: the fan comes on about 15 s after Test 1's engine reaches its set
  # point (the first time at or above 20 rpm, linear between samples); read off
  # the figure as 200 s and 215 s: 2 s
  - {name: fan_delay1, scenario: ../thesis/test01.yaml, metric: delay_s, signal: fan_rpm, level: 20, target: 15, sigma: 2}
  # Figures 4.7/4.8: the 8 V step's steady speeds and load pressures (the M-file's
  # values, which the bench matched within 1.6 % / 1.0 % / 0.3 % / 0.2 %), and the
  # pump's 450 rpm at 2 V (Figure 4.9's caption)
  - {name: fan8V, scenario: ../thesis/step_8V.yaml, set: &f49 {Q_in_W: 12000, c_air_JkgK: 1005.7, C_engine_JK: 90690}, metric: value, signal: fan_rpm, t: 600, target: 955.3, sigma: 19}
  - {name: pump8V, scenario: ../thesis/step_8V.yaml, set: *f49, metric: value, signal: pump_rpm, t: 600, target: 1289.7, sigma: 26}
  - {name: pfan8V, scenario: ../thesis/step_8V.yaml, set: *f49, metric: value, signal: p_load_fan_Pa, t: 600, target: 2.8648e6, sigma: 5.7e4}
  - {name: ppump8V, scenario: ../thesis/step_8V.yaml, set: *f49, metric: value, signal: p_load_pump_Pa, t: 600, target: 1.2667e6, sigma: 2.5e4}
  - {name: pump2V, scenario: ../thesis/step_8V.yaml, set: *f49, metric: value, signal: pump_rpm, t: 250, target: 450, sigma: 20}
  # Figure 4.9: the project's re-run of the M-file (engine and radiator, every 40 s);
  # the thesis puts the M-file within 1.6 K of the bench
  - {name: Te49, scenario: ../thesis/step_8V.yaml, set: *f49, series: ../thesis/fig4_9_mfile_inlet.csv, signal: T_engine_K, stride: 2, sigma: 0.8}
  - {name: Tr49, scenario: ../thesis/step_8V.yaml, set: *f49, series: ../thesis/fig4_9_mfile_inlet.csv, signal: T_radiator_K, stride: 2, sigma: 0.8}
  # Figure 3.6: the speed lags at 1 Hz
  - {name: fan_lag, metric: lag_s, actuator: fan, target: 0.23, sigma: 0.01}
  - {name: pump_lag, metric: lag_s, actuator: pump, target: 0.08, sigma: 0.01}
