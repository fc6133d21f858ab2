# bench_fahrenheit_gain.yaml -- the bench parameter set with the controller's error read in
# degF (error_scale 1.8, the built-in default, not fitted): the set examples/thesis/bench.yaml
# was before the loop gain was fitted, kept for reference.  Made by
#   hydrotherm calibrate examples/thesis/targets_servo.yaml --out bench.yaml --report r.json --jobs 2
# (converged, cost 180.9 -> 171.6).  The numbers in the docs labelled "the degF-gain set" were
# measured on it; examples/thesis/bench.yaml (error_scale fitted, 0.923) replaced it.
# hydrotherm 0.1.0 calibrate: parameters fitted to examples/thesis/targets_servo.yaml
# 41 measurements (91 residuals): ess1, emax1, pavg1, ess2, emax2, pavg2, ess3, emax3, pavg3, ess4, emax4, pavg4, ess5, emax5, pavg5, ess6, emax6, pavg6, ess7, emax7, pavg7, ess8, emax8, pavg8, ess9, emax9, pavg9, ess10, emax10, pavg10, fan1, pump1, fan8V, pump8V, pfan8V, ppump8V, pump2V, Te49, Tr49, fan_lag, pump_lag
# cost 180.945 -> 171.583 (chi2/dof 2.092), 3 iterations, 41 evaluations, converged (cost change 0.00046 below 0.001)
# a parameter overlay: loaded over a scenario, it sets these keys only
params:
  eps: 0.59718631118604082   # +- 0.0169 (initial 0.6)
  Q_out_W: 732.36542966175443   # +- 304 (initial 730)
  K_quad_fan_Nms2: 0.00052845892063956858   # +- 2.41e-05 (initial 0.00053)
  K_quad_pump_Nms2: 7.0505027412657542e-05   # +- 3.04e-06 (initial 7e-05)
  k_ram: 0.028582569103284276   # +- 0.0096 (initial 0.05)
  V_t_fan_m3: 0.00045913181391325319   # +- 0.000362 (initial 0.0005)
  V_t_pump_m3: 0.011476607527649058   # +- 0.00241 (initial 0.012)
  heater_efficiency: 0.87875613130318064   # +- 0.0283 (initial 0.88)
  # T_amb_fig49 = 296.15968684542912 +- 0.386 (initial 296): T_amb_K of fan8V pump8V pfan8V ppump8V pump2V Te49 Tr49 only, not part of the set
  radiator_method: 3   # fixed in the targets file (not fitted)
  B_fan_Nms_rad: 0   # fixed in the targets file (not fitted)
  B_pump_Nms_rad: 0   # fixed in the targets file (not fitted)
  fan_assembly_inertia: 1   # fixed in the targets file (not fitted)
  tau_thermocouple_s: 1   # fixed in the targets file (not fitted)
  int_min: -1.5   # fixed in the targets file (not fitted)
  T_amb_K: 300   # fixed in the targets file (not fitted)
  pwm_min_pulse_s: 0.0382   # fixed in the targets file (not fitted)
