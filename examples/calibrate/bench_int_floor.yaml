# bench_int_floor.yaml -- the floor-fitted servo set: examples/calibrate/targets_servo_int_floor.yaml,
# the gain-fitted set's targets with the PID integrator floor int_min fitted to Figure 4.11's fan
# delay (fan_delay1, 15 +- 2 s) instead of fixed at -1.5 V.  Made by
#   hydrotherm calibrate examples/calibrate/targets_servo_int_floor.yaml --out bench_int_floor.yaml --report r.json --jobs 2
# from the gain-fitted set's values; converged after 5 iterations.  examples/thesis/bench.yaml ships
# the same values (docs/fidelity.md, "A bench parameter set fitted to the servo tests").
# hydrotherm 0.1.0 calibrate: parameters fitted to examples/calibrate/targets_servo_int_floor.yaml
# 42 measurements (92 residuals): ess1, emax1, pavg1, ess2, emax2, pavg2, ess3, emax3, pavg3, ess4, emax4, pavg4, ess5, emax5, pavg5, ess6, emax6, pavg6, ess7, emax7, pavg7, ess8, emax8, pavg8, ess9, emax9, pavg9, ess10, emax10, pavg10, fan1, pump1, fan_delay1, fan8V, pump8V, pfan8V, ppump8V, pump2V, Te49, Tr49, fan_lag, pump_lag
# cost 99.1944 -> 98.0693 (chi2/dof 1.211), 5 iterations, 81 evaluations, converged (cost change 0.00068 below 0.001)
# a parameter overlay: loaded over a scenario, it sets these keys only
params:
  eps: 0.58365680477428206   # +- 0.0129 (initial 0.5792)
  Q_out_W: 929.44300319015269   # +- 273 (initial 983)
  K_quad_fan_Nms2: 0.00053359822951605951   # +- 1.86e-05 (initial 0.0005312)
  K_quad_pump_Nms2: 7.0731195772912934e-05   # +- 2.32e-06 (initial 7.061e-05)
  k_ram: 0.01498339975966961   # +- 0.00851 (initial 0.0176)
  V_t_fan_m3: 0.00045356973819148029   # +- 0.000275 (initial 0.00047)
  V_t_pump_m3: 0.011388614629401926   # +- 0.00182 (initial 0.01145)
  heater_efficiency: 0.87763853177482254   # +- 0.0273 (initial 0.88)
  error_scale: 0.86808351340330892   # +- 0.0555 (initial 0.923)
  int_min: -0.55524455284685104   # +- 0.169 (initial -0.6)
  # T_amb_fig49 = 296.09736490781609 +- 0.313 (initial 296.01): T_amb_K of fan8V pump8V pfan8V ppump8V pump2V Te49 Tr49 only, not part of the set
  radiator_method: 3   # fixed in the targets file (not fitted)
  B_fan_Nms_rad: 0   # fixed in the targets file (not fitted)
  B_pump_Nms_rad: 0   # fixed in the targets file (not fitted)
  fan_assembly_inertia: 1   # fixed in the targets file (not fitted)
  tau_thermocouple_s: 1   # fixed in the targets file (not fitted)
  T_amb_K: 300   # fixed in the targets file (not fitted)
  pwm_min_pulse_s: 0.0385   # fixed in the targets file (not fitted; set after the fit from bench/min_pulse.sh on this set, 0.0382 during it: no servo run pulses)
