# bench.yaml -- the bench parameter set: fitted to the thesis's servo-valve
# measurements only (Table 4.3 tests 1-10, Test 1's steady speeds, the 8 V step
# of Figures 4.7/4.8, the pump at 2 V, Figure 4.9 within 1.6 K of the M-file's
# curve, the lags of Figure 3.6), by
#   hydrotherm calibrate examples/thesis/targets_servo.yaml --jobs 2 --out bench.yaml --report r.json
# and validated on what was not fitted (the poppet tests 11-20 of Table 4.4,
# Test 8's +45 W, Test 11 below Test 1):
#   bash bench/bench_set.sh build OUT examples/thesis/bench.yaml
#   hydrotherm campaign --params examples/thesis/bench.yaml --valves all
# The README ("A bench parameter set fitted to the servo tests") shows both
# tables and what still differs.  A parameter overlay: it sets only these keys.
# The calibrate command's own record of the fit follows.
# hydrotherm 0.1.0 calibrate: parameters fitted to examples/thesis/targets_servo.yaml
# 41 measurements (91 residuals): ess1, emax1, pavg1, ess2, emax2, pavg2, ess3, emax3, pavg3, ess4, emax4, pavg4, ess5, emax5, pavg5, ess6, emax6, pavg6, ess7, emax7, pavg7, ess8, emax8, pavg8, ess9, emax9, pavg9, ess10, emax10, pavg10, fan1, pump1, fan8V, pump8V, pfan8V, ppump8V, pump2V, Te49, Tr49, fan_lag, pump_lag
# cost 656.137 -> 428.061 (chi2/dof 5.096), 8 iterations, 91 evaluations, converged (small step)
# 2026-12-15 13:16 UTC
# a parameter overlay: loaded over a scenario, it sets these keys only
params:
  eps: 0.77120152397489383   # +- 0.0291 (initial 0.85)
  Q_out_W: 1954.2596804793163   # +- 245 (initial 2500)
  K_quad_fan_Nms2: 0.00047235785347579906   # +- 3.34e-05 (initial 0.000531)
  K_quad_pump_Nms2: 6.541293771043315e-05   # +- 4.45e-06 (initial 7.03e-05)
  k_ram: 0.30774834429006559   # +- 0.27 (initial 0.15)
  V_t_fan_m3: 0.07973410071952601   # +- 0.067 (initial 0.12)
  V_t_pump_m3: 0.012081832734583927   # +- 0.00396 (initial 0.015)
  B_fan_Nms_rad: 0   # fixed in the targets file (not fitted)
  B_pump_Nms_rad: 0   # fixed in the targets file (not fitted)
