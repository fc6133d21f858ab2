# bench.yaml -- the bench parameter set: fitted to the thesis's servo-valve tests only (Table 4.3,
# Figures 3.6, 4.7-4.9), the poppet tests 11-20 held out.  The controller's error_scale is fitted
# with the rest (0.923 +- 0.055: the footnote gains act on the error in K, not degF's 1.8).  Made by
#   hydrotherm calibrate examples/calibrate/targets_servo_loop_gain.yaml --out bench.yaml --jobs 2
# stopped with Ctrl-C after 12 iterations (cost change 0.09 per iteration; calibrate writes the
# best point), so "interrupted" below.  The same values as examples/calibrate/bench_loop_gain.yaml.
# The set before, with the degF gain fixed: examples/calibrate/bench_fahrenheit_gain.yaml.
# hydrotherm 0.1.0 calibrate: parameters fitted to examples/calibrate/targets_servo_loop_gain.yaml
# 41 measurements (91 residuals): ess1, emax1, pavg1, ess2, emax2, pavg2, ess3, emax3, pavg3, ess4, emax4, pavg4, ess5, emax5, pavg5, ess6, emax6, pavg6, ess7, emax7, pavg7, ess8, emax8, pavg8, ess9, emax9, pavg9, ess10, emax10, pavg10, fan1, pump1, fan8V, pump8V, pfan8V, ppump8V, pump2V, Te49, Tr49, fan_lag, pump_lag
# cost 180.945 -> 99.0857 (chi2/dof 1.223), 12 iterations, 150 evaluations, interrupted (not converged)
# a parameter overlay: loaded over a scenario, it sets these keys only
params:
  eps: 0.57921561441770431   # +- 0.0129 (initial 0.6)
  Q_out_W: 983.42517259621729   # +- 266 (initial 730)
  K_quad_fan_Nms2: 0.00053121539877369064   # +- 1.86e-05 (initial 0.00053)
  K_quad_pump_Nms2: 7.0605324796522677e-05   # +- 2.33e-06 (initial 7e-05)
  k_ram: 0.017612193541133005   # +- 0.00852 (initial 0.05)
  V_t_fan_m3: 0.00047033236676273136   # +- 0.000277 (initial 0.0005)
  V_t_pump_m3: 0.011454015684432847   # +- 0.00184 (initial 0.012)
  heater_efficiency: 0.87999228717638878   # +- 0.0265 (initial 0.88)
  error_scale: 0.92281287189000683   # +- 0.0549 (initial 1.8)
  # T_amb_fig49 = 296.01275077515015 +- 0.311 (initial 296): T_amb_K of fan8V pump8V pfan8V ppump8V pump2V Te49 Tr49 only, not part of the set
  radiator_method: 3   # fixed in the targets file (not fitted)
  B_fan_Nms_rad: 0   # fixed in the targets file (not fitted)
  B_pump_Nms_rad: 0   # fixed in the targets file (not fitted)
  fan_assembly_inertia: 1   # fixed in the targets file (not fitted)
  tau_thermocouple_s: 1   # fixed in the targets file (not fitted)
  int_min: -1.5   # fixed in the targets file (not fitted)
  T_amb_K: 300   # fixed in the targets file (not fitted)
  pwm_min_pulse_s: 0.0382   # fixed in the targets file (not fitted)
