# hydrotherm 0.1.0 calibrate: parameters fitted to examples/thesis/targets_servo.yaml
# 41 measurements (91 residuals): ess1, emax1, pavg1, ess2, emax2, pavg2, ess3, emax3, pavg3, ess4, emax4, pavg4, ess5, emax5, pavg5, ess6, emax6, pavg6, ess7, emax7, pavg7, ess8, emax8, pavg8, ess9, emax9, pavg9, ess10, emax10, pavg10, fan1, pump1, fan8V, pump8V, pfan8V, ppump8V, pump2V, Te49, Tr49, fan_lag, pump_lag
# cost 647.722 -> 237.498 (chi2/dof 2.827), 5 iterations, 55 evaluations, converged (cost change 1e-05 below 0.001)
# a parameter overlay: loaded over a scenario, it sets these keys only
params:
  eps: 0.74383182510399548   # +- 0.021 (initial 0.85)
  Q_out_W: 1935.6135725851727   # +- 183 (initial 2500)
  K_quad_fan_Nms2: 0.00050187400329240663   # +- 2.63e-05 (initial 0.000531)
  K_quad_pump_Nms2: 6.7430669385819665e-05   # +- 3.39e-06 (initial 7.03e-05)
  k_ram: 0.15594218020566053   # +- 0.0701 (initial 0.15)
  V_t_fan_m3: 0.00044110396914984922   # +- 0.000412 (initial 0.001)
  V_t_pump_m3: 0.01184116060772689   # +- 0.00289 (initial 0.015)
  B_fan_Nms_rad: 0   # fixed in the targets file (not fitted)
  B_pump_Nms_rad: 0   # fixed in the targets file (not fitted)
  fan_assembly_inertia: 1   # fixed in the targets file (not fitted)
  tau_thermocouple_s: 1   # fixed in the targets file (not fitted)
  int_min: -1.5   # fixed in the targets file (not fitted)
  T_amb_K: 300   # fixed in the targets file (not fitted)
  radiator_method: 0   # added: the reading of eq. (2.36) this set was fitted with (eps on the radiator node)
