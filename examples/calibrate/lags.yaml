# lags.yaml -- the compressed line volumes that give the thesis's measured
# speed lags of Figure 3.6 (fan 0.23 s, pump 0.08 s; 5 + 3 sin(2 pi t) V at
# 6890 / 3450 kPa).  With the M-file's lines (36.9 L and 119.6 L) the model
# gives 0.183 s and 0.223 s.  Two measurements, two parameters: the fit is
# exact and the standard errors come from the sigmas alone.
#   hydrotherm calibrate examples/calibrate/lags.yaml --out lines.yaml
name: lags
parameters:
  V_t_fan_m3: {lo: 1e-3, hi: 0.5, log: true}
  V_t_pump_m3: {lo: 1e-3, hi: 0.5, log: true}
measurements:
  - {name: fan_lag, metric: lag_s, actuator: fan, target: 0.23, sigma: 0.01}
  - {name: pump_lag, metric: lag_s, actuator: pump, target: 0.08, sigma: 0.01}
