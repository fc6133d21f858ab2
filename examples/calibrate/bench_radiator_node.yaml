# bench_radiator_node.yaml -- the bench set as shipped before the radiator was read as eq. (2.36)
# prints it (commit 67c96a5): fitted to examples/thesis/targets_servo.yaml with radiator_method 0
# (eps on the radiator node, T_r - T_amb) and Figure 4.9's series fig4_9_mfile.csv.  Kept for the
# comparison of the two readings in docs/fidelity.md ("Eq. (2.36) read as printed").  Two lines are added to
# what shipped: pwm_min_pulse_s, the shortest poppet pulse, which this set needs for the thesis's
# 350 rpm (bench/min_pulse.sh build examples/calibrate/bench_radiator_node.yaml; the set shipped
# without it, and the poppet scenarios' 0.22 s gave 677 rpm), and radiator_method: 0, the reading
# it was fitted with, so that it keeps it whatever the built-in default.
# hydrotherm 0.1.0 calibrate: parameters fitted to examples/thesis/targets_servo.yaml
# 41 measurements (91 residuals): ess1, emax1, pavg1, ess2, emax2, pavg2, ess3, emax3, pavg3, ess4, emax4, pavg4, ess5, emax5, pavg5, ess6, emax6, pavg6, ess7, emax7, pavg7, ess8, emax8, pavg8, ess9, emax9, pavg9, ess10, emax10, pavg10, fan1, pump1, fan8V, pump8V, pfan8V, ppump8V, pump2V, Te49, Tr49, fan_lag, pump_lag
# cost 159.911 -> 154.731 (chi2/dof 1.887), 3 iterations, 43 evaluations, converged (no further decrease)
# a parameter overlay: loaded over a scenario, it sets these keys only
params:
  eps: 0.85305372532330637   # +- 0.0314 (initial 0.85)
  Q_out_W: 1427.4040398083796   # +- 317 (initial 1400)
  K_quad_fan_Nms2: 0.00053022777837694469   # +- 2.29e-05 (initial 0.00053)
  K_quad_pump_Nms2: 6.9695951859847076e-05   # +- 2.86e-06 (initial 7e-05)
  k_ram: 0.051500713784756298   # +- 0.0266 (initial 0.05)
  V_t_fan_m3: 0.00046192328745930889   # +- 0.000344 (initial 0.0005)
  V_t_pump_m3: 0.011565758181881717   # +- 0.0023 (initial 0.012)
  heater_efficiency: 0.96187118728546417   # +- 0.029 (initial 0.95)
  # T_amb_fig49 = 301.17399563392678 +- 0.387 (initial 301): T_amb_K of fan8V pump8V pfan8V ppump8V pump2V Te49 Tr49 only, not part of the set
  B_fan_Nms_rad: 0   # fixed in the targets file (not fitted)
  B_pump_Nms_rad: 0   # fixed in the targets file (not fitted)
  fan_assembly_inertia: 1   # fixed in the targets file (not fitted)
  tau_thermocouple_s: 1   # fixed in the targets file (not fitted)
  int_min: -1.5   # fixed in the targets file (not fitted)
  T_amb_K: 300   # fixed in the targets file (not fitted)
  pwm_min_pulse_s: 0.0383   # added: bench/min_pulse.sh (the thesis's 350 rpm on this set)
  radiator_method: 0   # added: the reading of eq. (2.36) this set was fitted with (eps on the radiator node)
