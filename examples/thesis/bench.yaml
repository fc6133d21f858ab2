# bench.yaml -- the bench parameter set: fitted to the thesis's servo-valve
# measurements only (Table 4.3 tests 1-10, Test 1's steady speeds, the 8 V step
# of Figures 4.7/4.8, the pump at 2 V, Figure 4.9 within 1.6 K of the M-file's
# curve, the lags of Figure 3.6), by
#   hydrotherm calibrate examples/thesis/targets_servo.yaml --jobs 2 --out bench.yaml --report r.json
# This file's run started from a first fit's values (the same targets with
# int_min free: it ran to its -10 V bound, docs/physics.md) instead of the
# file's initial values; the record below names that copy.  The fixed values
# (the real fan inertia, Figure D.9's 1 s filter, the integrator floor of
# Figure 4.11) are the bench's, written here by calibrate from `fixed:`.
# Validated on what was not fitted (the poppet tests 11-20 of Table 4.4,
# Test 8's +45 W, Test 11 below Test 1, Test 11's duty and fan band):
#   bash bench/bench_set.sh build OUT examples/thesis/bench.yaml
#   hydrotherm campaign --params examples/thesis/bench.yaml --valves all
# The README ("A bench parameter set fitted to the servo tests") shows both
# tables and what still differs.  A parameter overlay: it sets only these keys.
# The calibrate command's own record of the fit follows.
# hydrotherm 0.1.0 calibrate: parameters fitted to examples/thesis/targets_servo.yaml (warm-started copy)
# 41 measurements (91 residuals): ess1, emax1, pavg1, ess2, emax2, pavg2, ess3, emax3, pavg3, ess4, emax4, pavg4, ess5, emax5, pavg5, ess6, emax6, pavg6, ess7, emax7, pavg7, ess8, emax8, pavg8, ess9, emax9, pavg9, ess10, emax10, pavg10, fan1, pump1, fan8V, pump8V, pfan8V, ppump8V, pump2V, Te49, Tr49, fan_lag, pump_lag
# cost 401.989 -> 399.863 (chi2/dof 4.76), 5 iterations, 60 evaluations, converged (no further decrease)
# 2026-12-15 15:00 UTC
# a parameter overlay: loaded over a scenario, it sets these keys only
params:
  eps: 0.77075389767643654   # +- 0.0281 (initial 0.7625)
  Q_out_W: 1977.8629742038484   # +- 237 (initial 2113)
  K_quad_fan_Nms2: 0.00047237812987898097   # +- 3.23e-05 (initial 0.000471)
  K_quad_pump_Nms2: 6.5316576396657437e-05   # +- 4.3e-06 (initial 6.51e-05)
  k_ram: 0.32185301731558646   # +- 0.287 (initial 0.34)
  V_t_fan_m3: 0.0004142519970383691   # +- 0.000543 (initial 0.00041)
  V_t_pump_m3: 0.012101531833570729   # +- 0.00383 (initial 0.0121)
  B_fan_Nms_rad: 0   # fixed in the targets file (not fitted)
  B_pump_Nms_rad: 0   # fixed in the targets file (not fitted)
  fan_assembly_inertia: 1   # fixed in the targets file (not fitted)
  tau_thermocouple_s: 1   # fixed in the targets file (not fitted)
  int_min: -1.5   # fixed in the targets file (not fitted)
