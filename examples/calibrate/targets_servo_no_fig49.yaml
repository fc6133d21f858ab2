# targets_servo_no_fig49.yaml -- examples/thesis/targets_servo.yaml without its
# Figure 4.9 series (Te49, Tr49): the run that isolates what Figure 4.9's day
# does to the fit (docs/fidelity.md, "A bench parameter set fitted to the servo tests").
#   hydrotherm calibrate examples/calibrate/targets_servo_no_fig49.yaml --jobs 2
# targets_servo.yaml -- the bench parameter set: fitted to the thesis's servo-valve
# measurements only (Frick 2007), so that the poppet tests 11-20 (Table 4.4) can
# validate it.  What is fitted and why:
#   eps, Q_out_W           the heat balance (Test 1's fan at ~600 rpm where the model
#                          with Table 4.2 gives 797; docs/physics.md: the gap sits in the
#                          heat balance, not in the air map)
#   K_quad_*               the rotors' loads, taken as purely quadratic (fixed: B = 0;
#                          fan aerodynamics, centrifugal pump): the 8 V step pins
#                          K w^2 = D p at one speed, Table 4.3's power the speeds below it
#   k_ram                  the ram-air coupling (tests 5-8)
#   V_t_fan_m3, V_t_pump_m3  the compressed line volumes (Figure 3.6's lags)
# The conditions are the tests' own (Table 4.3: 12/8 kW, 4 kW, 35 kph; ambient 302 K,
# the middle of the cell's 300-305 K); Figure 4.9's run keeps its day's ambient
# (298.7 K) and takes the heaters' nominal 12 kW with Table 4.2's c_air and C_engine.
# sigma: Table 4.3 prints e_ss to 0.01 K on one run: 0.1 K; e_max 0.5 K; P_avg 10 %;
# "about 600 and 800 rpm": 50 rpm; Figures 4.7/4.8: the model matched within 1.6 %
# Figure 3.6's lags read to 0.01 s.
#   hydrotherm calibrate examples/thesis/targets_servo.yaml --out bench.yaml --report r.json --jobs 2
name: bench_servo_no_fig49
description: "bench parameter set from the servo-valve tests (Table 4.3, Figs 3.6, 4.7-4.9)"
parameters:
  eps:              {lo: 0.3, hi: 1.0, initial: 0.85}
  Q_out_W:          {lo: 0, hi: 6000, initial: 2500}
  K_quad_fan_Nms2:  {lo: 1e-4, hi: 3e-3, log: true, initial: 5.31e-4}
  K_quad_pump_Nms2: {lo: 1e-5, hi: 5e-4, log: true, initial: 7.03e-5}
  k_ram:            {lo: 0, hi: 1, initial: 0.15}
  V_t_fan_m3:       {lo: 1e-3, hi: 0.5, log: true, initial: 0.12}
  V_t_pump_m3:      {lo: 1e-3, hi: 0.5, log: true, initial: 0.015}
fixed:
  # the rotors' loads purely quadratic (fan aerodynamics, centrifugal pump):
  # the 8 V step pins K w^2 = D p at one speed; the M-file's viscous B is off
  B_fan_Nms_rad: 0
  B_pump_Nms_rad: 0
  # the radiator as this isolating run had it: eps on the radiator node (an
  # earlier default; docs/physics.md, "Which temperature eq. (2.36) cools")
  radiator_method: 0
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
  # Figures 4.7/4.8: the 8 V step's steady speeds and load pressures (the M-file's
  # values, which the bench matched within 1.6 % / 1.0 % / 0.3 % / 0.2 %), and the
  # pump's 450 rpm at 2 V (Figure 4.9's caption)
  - {name: fan8V, scenario: ../thesis/step_8V.yaml, set: &f49 {Q_in_W: 12000, c_air_JkgK: 1005.7, C_engine_JK: 90690}, metric: value, signal: fan_rpm, t: 600, target: 955.3, sigma: 19}
  - {name: pump8V, scenario: ../thesis/step_8V.yaml, set: *f49, metric: value, signal: pump_rpm, t: 600, target: 1289.7, sigma: 26}
  - {name: pfan8V, scenario: ../thesis/step_8V.yaml, set: *f49, metric: value, signal: p_load_fan_Pa, t: 600, target: 2.8648e6, sigma: 5.7e4}
  - {name: ppump8V, scenario: ../thesis/step_8V.yaml, set: *f49, metric: value, signal: p_load_pump_Pa, t: 600, target: 1.2667e6, sigma: 2.5e4}
  - {name: pump2V, scenario: ../thesis/step_8V.yaml, set: *f49, metric: value, signal: pump_rpm, t: 250, target: 450, sigma: 20}
  # Figure 3.6: the speed lags at 1 Hz
  - {name: fan_lag, metric: lag_s, actuator: fan, target: 0.23, sigma: 0.01}
  - {name: pump_lag, metric: lag_s, actuator: pump, target: 0.08, sigma: 0.01}
